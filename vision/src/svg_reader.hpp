// svg_input.cpp's reader (vision/src only): the SVG element walk, its transforms, and the
// path data flattened to polylines (svg_path.cpp).
#pragma once

#include <libxml/tree.h>

#include <cmath>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "sketchbot/vision/svg_input.hpp"

namespace sketchbot::vision::svgread {

// 2×3 affine: x' = a x + c y + e, y' = b x + d y + f (SVG's matrix(a b c d e f)).
struct Affine {
  double a = 1, b = 0, c = 0, d = 1, e = 0, f = 0;
  [[nodiscard]] cv::Point2d apply(const cv::Point2d& p) const {
    return {a * p.x + c * p.y + e, b * p.x + d * p.y + f};
  }
  [[nodiscard]] Affine then(const Affine& m) const {  // this, then m... as matrices: *this · m
    return {a * m.a + c * m.b, b * m.a + d * m.b,     a * m.c + c * m.d,
            b * m.c + d * m.d, a * m.e + c * m.f + e, b * m.e + d * m.f + f};
  }
  // The largest stretch of the linear part: how much a local length can grow.
  [[nodiscard]] double max_scale() const {
    const double p = a * a + b * b, q = c * c + d * d, r = a * c + b * d;
    const double tr = p + q, det = p * q - r * r;
    return std::sqrt(std::max(0.0, 0.5 * (tr + std::sqrt(std::max(0.0, tr * tr - 4 * det)))));
  }
};

struct Failure {
  std::string msg;
};

std::string attr(xmlNode* n, const char* name);

bool has_attr(xmlNode* n, const char* name);

std::string name_of(xmlNode* n);

// An inkscape:label (any namespace prefix "label" from Inkscape's namespace).
std::string label_of(xmlNode* n);

bool is_layer(xmlNode* n);

// A CSS property from style="a: b; c: d", or the presentation attribute.
std::string property(xmlNode* n, const char* name);

struct Scanner {
  std::string_view s;
  std::size_t i = 0;
  void skip_sep() {
    while (i < s.size() && (std::isspace(static_cast<unsigned char>(s[i])) || s[i] == ',')) ++i;
  }
  void skip_ws() {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  }
  [[nodiscard]] bool done() {
    skip_sep();
    return i >= s.size();
  }
  // An SVG number: sign, digits, fraction, exponent; "1.5.5" is two numbers.
  bool number(double& out) {
    skip_sep();
    const std::size_t start = i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    bool digits = false;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, digits = true;
    if (i < s.size() && s[i] == '.') {
      ++i;
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, digits = true;
    }
    if (!digits) {
      i = start;
      return false;
    }
    if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
      std::size_t j = i + 1;
      if (j < s.size() && (s[j] == '+' || s[j] == '-')) ++j;
      if (j < s.size() && std::isdigit(static_cast<unsigned char>(s[j]))) {
        while (j < s.size() && std::isdigit(static_cast<unsigned char>(s[j]))) ++j;
        i = j;
      }
    }
    const std::string tok(s.substr(start, i - start));
    char* end = nullptr;
    out = std::strtod(tok.c_str(), &end);
    return std::isfinite(out);
  }
  bool flag(bool& out) {  // an arc flag: a single 0 or 1, no separator needed after it
    skip_sep();
    if (i < s.size() && (s[i] == '0' || s[i] == '1')) {
      out = s[i++] == '1';
      return true;
    }
    return false;
  }
};

// A length in user units: a number with an optional absolute unit (CSS: 96 px to the inch).
std::optional<double> length(const std::string& v, double if_missing, bool* bad = nullptr);

// Millimetres per unit of a root width/height, or 0 for none or a relative unit.
double mm_of(const std::string& v, double* value);

std::optional<Affine> parse_transform(const std::string& t);

struct Reader {
  Reader(const std::string& file, const SvgOptions& o) : file_name(file), opt(o) {}
  const std::string& file_name;
  const SvgOptions& opt;
  double tol = 0;  // root user units
  SvgDrawing out;
  std::size_t points = 0;
  std::set<std::string> notes;

  [[noreturn]] void fail_at(xmlNode* n, const std::string& what) {
    std::string id = attr(n, "id");
    throw Failure{file_name + ":" + std::to_string(xmlGetLineNo(n)) + ": <" + name_of(n) +
                  (id.empty() ? "" : " id=\"" + id + "\"") + ">: " + what};
  }
  xmlNode* current = nullptr;  // the element being read, for messages
  [[noreturn]] void too_many() {
    fail_at(current, "more than " + std::to_string(kMaxSvgPoints) + " points after flattening");
  }
  // Room for `more` points, counting what is drawn already.
  void grow(const std::vector<cv::Point2d>& pts, std::size_t more) {
    if (points + pts.size() + more > kMaxSvgPoints) too_many();
  }
  // The pens: layers and colours met so far, and each line's key into them.
  struct PenKey {
    int layer = -1;      // index into layers, or -1 outside every layer
    std::string colour;  // #rrggbb
  };
  struct Layer {
    std::string name, colour;  // its label (or id); the stroke colour of its first line
  };
  std::vector<Layer> layers;
  std::vector<PenKey> line_keys;
  int layer_ctx = -1;
  std::string stroke_ctx = "none";
  std::string fill_ctx = "black";
  void emit(Polyline l, xmlNode* n) {
    if (l.points.size() < 2) return;
    line_keys.push_back(pen_key(n));
    points += l.points.size();
    if (points > kMaxSvgPoints)
      fail_at(n, "more than " + std::to_string(kMaxSvgPoints) + " points after flattening");
    for (const cv::Point2d& p : l.points)
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) fail_at(n, "a coordinate is not finite");
    out.lines.push_back(std::move(l));
  }
  double num(xmlNode* n, const char* name, double if_missing = 0) {
    bool bad = false;
    const std::string v = attr(n, name);
    const auto x = length(v, if_missing, &bad);
    if (!x) fail_at(n, std::string(name) + "=\"" + v + "\" is not a length in user units");
    return *x;
  }

  // Flattening, all in root user units (a Bézier's control points transform exactly).
  void cubic(std::vector<cv::Point2d>& pts, cv::Point2d p0, cv::Point2d p1, cv::Point2d p2,
             cv::Point2d p3, int depth = 0);
  // An elliptical arc in local coordinates (centre, radii, x-axis rotation phi, from angle t0
  // over dt), appended through the CTM; the first point is not emitted.
  void arc(std::vector<cv::Point2d>& pts, const Affine& ctm, cv::Point2d c, double rx, double ry,
           double phi, double t0, double dt);
  void ellipse(xmlNode* n, const Affine& ctm, double cx, double cy, double rx, double ry);

  void path(xmlNode* n, const Affine& ctm);

  // SVG's endpoint arc (implementation notes F.6.5 and F.6.6: radii scaled up when too small).
  // C, S, Q and T: the curve from cur (S and T reflect the last control point), flattened.
  void curve_to(std::vector<cv::Point2d>& pts, const Affine& ctm, char up, char prev,
                const std::function<cv::Point2d()>& pt, cv::Point2d& cur, cv::Point2d& last_ctrl);
  void arc_to(std::vector<cv::Point2d>& pts, const Affine& ctm, cv::Point2d p1, double rx,
              double ry, double phi, bool large, bool sweep, cv::Point2d p2);

  void shape(xmlNode* n, const Affine& ctm, const std::string& inherited_fill);

  // A nested svg's viewport: x, y, width, height and viewBox (xMidYMid meet).
  Affine viewport(xmlNode* n);

  bool hidden(xmlNode* n);
  // The pen of a line drawn by n: its layer, and its stroke colour (else its fill's, else
  // black) as #rrggbb.
  PenKey pen_key(xmlNode* n);
  // The pens from the keys (SvgDrawing::pens), and each line's index into them.
  void resolve_pens();

  // `fill` is the inherited fill (SVG's initial value is black).
  void walk(xmlNode* parent, const Affine& ctm, int depth, bool top, const std::string& fill);
  int hidden_layers = 0;
  std::set<std::string> found;
};

}  // namespace sketchbot::vision::svgread
