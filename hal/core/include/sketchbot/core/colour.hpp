// Colours as people write them for pens (CSS: #rrggbb, #rgb, rgb(r, g, b), basic names), as
// 8-bit RGB. Header-only; start-up and host code.
#pragma once

#include <array>
#include <cctype>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>

namespace sketchbot::core {

namespace detail {

struct NamedColour {
  const char* name;
  unsigned char r, g, b;
};
// CSS's basic colours and a few that pens come in.
constexpr NamedColour kColours[] = {
    {"black", 0, 0, 0},           {"white", 255, 255, 255},    {"red", 255, 0, 0},
    {"green", 0, 128, 0},         {"lime", 0, 255, 0},         {"blue", 0, 0, 255},
    {"yellow", 255, 255, 0},      {"cyan", 0, 255, 255},       {"aqua", 0, 255, 255},
    {"magenta", 255, 0, 255},     {"fuchsia", 255, 0, 255},    {"gray", 128, 128, 128},
    {"grey", 128, 128, 128},      {"silver", 192, 192, 192},   {"maroon", 128, 0, 0},
    {"olive", 128, 128, 0},       {"navy", 0, 0, 128},         {"teal", 0, 128, 128},
    {"purple", 128, 0, 128},      {"orange", 255, 165, 0},     {"brown", 165, 42, 42},
    {"pink", 255, 192, 203},      {"darkgray", 169, 169, 169}, {"darkgrey", 169, 169, 169},
    {"lightgray", 211, 211, 211}, {"lightgrey", 211, 211, 211}};

inline int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace detail

inline std::optional<std::array<unsigned char, 3>> parse_colour(std::string_view css) {
  while (!css.empty() && std::isspace(static_cast<unsigned char>(css.front())))
    css.remove_prefix(1);
  while (!css.empty() && std::isspace(static_cast<unsigned char>(css.back()))) css.remove_suffix(1);
  std::array<unsigned char, 3> rgb{};
  if (!css.empty() && css.front() == '#') {
    const std::string_view h = css.substr(1);
    if (h.size() != 3 && h.size() != 6) return std::nullopt;
    for (char c : h)
      if (detail::hex_digit(c) < 0) return std::nullopt;
    for (std::size_t k = 0; k < 3; ++k) {
      rgb[k] = h.size() == 3 ? static_cast<unsigned char>(detail::hex_digit(h[k]) * 17)
                             : static_cast<unsigned char>(detail::hex_digit(h[2 * k]) * 16 +
                                                          detail::hex_digit(h[2 * k + 1]));
    }
    return rgb;
  }
  std::string lower(css);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower.rfind("rgb(", 0) == 0 && lower.back() == ')') {
    int v[3];
    char tail = 0;
    if (std::sscanf(lower.c_str(), "rgb(%d ,%d ,%d )%c", &v[0], &v[1], &v[2], &tail) != 3)
      return std::nullopt;
    for (std::size_t k = 0; k < 3; ++k) {
      if (v[k] < 0 || v[k] > 255) return std::nullopt;
      rgb[k] = static_cast<unsigned char>(v[k]);
    }
    return rgb;
  }
  for (const detail::NamedColour& n : detail::kColours)
    if (lower == n.name) return std::array<unsigned char, 3>{n.r, n.g, n.b};
  return std::nullopt;
}

inline std::string colour_hex(const std::array<unsigned char, 3>& rgb) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", rgb[0], rgb[1], rgb[2]);
  return buf;
}

}  // namespace sketchbot::core
