// Reading SVG line art (Inkscape, vpype, hand-written) as polylines, as a pen plotter does:
// every path command (M L H V C S Q T A Z, absolute and relative), line, polyline, polygon, rect
// (rounded too), circle and ellipse; nested groups, transforms and nested svg viewports. Curves
// are flattened so that no point of the curve is farther than the tolerance from the polyline.
// Fill, stroke width and colour are ignored (each noted once); hidden elements (display:none,
// visibility:hidden, as attributes or in style) and layers not asked for are skipped; text,
// images and use references are skipped with a note; defs, clip paths, masks, markers,
// patterns, symbols and metadata draw nothing. The XML is parsed by libxml2 (no network, no
// DTD, no entity expansion). docs/sketch-plan.md, "SVG input".
#pragma once

#include <functional>
#include <span>
#include <string>
#include <vector>

#include "sketchbot/core/result.hpp"
#include "sketchbot/vision/trace.hpp"

namespace sketchbot::vision {

/// The root viewport: the page in user units (the viewBox, else 0 0 width height), and the
/// physical size of a user unit when the root's width and height give one (else 0).
struct SvgPage {
  double x = 0, y = 0, w = 0, h = 0;
  double mm_per_unit = 0;
};

struct SvgOptions {
  /// The flattening tolerance in root user units, given the page (the caller's map decides
  /// what a user unit is on the paper).
  std::function<double(const SvgPage&)> tolerance;
  /// Top-level groups (layers) to read, by id or inkscape:label; empty = every visible one.
  std::vector<std::string> layers;
};

/// A pen of the drawing: an Inkscape layer's label, or a colour; its colour as #rrggbb.
struct SvgPen {
  std::string name, colour;
};

struct SvgDrawing {
  SvgPage page;
  Polylines lines;  ///< root user units, y down (as the SVG draws)
  /// The pens, in drawing order. A pen is a colour (the stroke's, else the fill's, else
  /// black, as #rrggbb), named by the first Inkscape layer (a top-level group with
  /// inkscape:groupmode="layer") that draws in it. Layers go in order: those whose label
  /// starts with a number by that number, then the others in document order; layers of one
  /// colour share a pen, and lines outside every layer join the pen of their colour, or a new
  /// one after the layers'. Empty: one pen.
  std::vector<SvgPen> pens;
  std::vector<int> line_pen;  ///< each line's pen (an index into pens); empty with one pen
  int shapes = 0;             ///< elements that drew something
  double tolerance = 0;
  std::vector<std::string> notes;  ///< what was ignored or skipped, one line each
};

/// Bounds on what is read: bigger inputs are refused with a message.
inline constexpr std::size_t kMaxSvgBytes = 64u << 20;
inline constexpr std::size_t kMaxSvgPoints = 10'000'000;

/// Parses `text` (the file's bytes; `path` names it in messages). Not thread-safe (libxml2's
/// error handler is global while it parses). Errors are one line:
/// "path:line:column: ..." for XML that is not well formed, "path:line: <element id="...">: ..."
/// for an element whose geometry cannot be read (bad path data names the character), a root
/// that is not <svg>, a page of no size, a layer asked for that is not there, nothing drawn.
Result<SvgDrawing> read_svg(std::span<const char> text, const std::string& path,
                            const SvgOptions& options);

/// True when the bytes look like SVG: optional BOM and whitespace, then "<?xml" or "<svg" or a
/// comment or doctype, and "<svg" somewhere in the first 4 KiB.
bool looks_like_svg(std::span<const char> text);

}  // namespace sketchbot::vision
