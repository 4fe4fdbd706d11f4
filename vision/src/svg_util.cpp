#include "svg_util.hpp"

#include <cstdio>

namespace sketchbot::vision::svg {

void xml_escape(std::string& out, std::string_view s) {
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
}

void begin(std::string& out, double x, double y, double w, double h, std::string_view title,
           double region_w, double region_h) {
  char buf[400];
  out += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  std::snprintf(buf, sizeof buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" "
                "xmlns:inkscape=\"http://www.inkscape.org/namespaces/inkscape\" "
                "width=\"%.3fmm\" height=\"%.3fmm\" viewBox=\"%.3f %.3f %.3f %.3f\">\n",
                w, h, x, y, w, h);
  out += buf;
  out += "<title>";
  xml_escape(out, title);
  out += "</title>\n";
  std::snprintf(buf, sizeof buf,
                "<rect id=\"region\" x=\"0\" y=\"0\" width=\"%.3f\" height=\"%.3f\" fill=\"none\" "
                "stroke=\"#bbbbbb\" stroke-width=\"0.2\"/>\n",
                region_w, region_h);
  out += buf;
}

}  // namespace sketchbot::vision::svg
