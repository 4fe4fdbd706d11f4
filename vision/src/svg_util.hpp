// The parts every SVG we write shares (internal to vision_plan).
#pragma once

#include <string>
#include <string_view>

namespace sketchbot::vision::svg {

void xml_escape(std::string& out, std::string_view s);

/// The document's head, in millimetres: the <svg> element with the Inkscape namespace (for
/// layers) and the view (x, y, w, h), the title, and the drawing region's outline from (0, 0)
/// to (region_w, region_h). The caller adds the layers and "</svg>\n".
void begin(std::string& out, double x, double y, double w, double h, std::string_view title,
           double region_w, double region_h);

}  // namespace sketchbot::vision::svg
