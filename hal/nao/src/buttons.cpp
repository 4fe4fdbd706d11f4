#include "sketchbot/hal/nao/buttons.hpp"

#include <cmath>
#include <cstdlib>

namespace sketchbot::hal::nao {

namespace {

bool number(std::string_view s, double& out) {
  if (s.empty()) return false;
  const std::string t(s);
  char* end = nullptr;
  out = std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size() && std::isfinite(out);
}

}  // namespace

Result<ButtonPress> parse_press(std::string_view spec) {
  const std::string text(spec);
  const std::size_t at = spec.find('@');
  const auto bad = [&](const std::string& why) {
    return fail("'" + text + "': " + why +
                " (BUTTON@SECONDS[:HOLD], BUTTON one of chest, head-front, head-middle, "
                "head-rear)");
  };
  if (at == std::string_view::npos) return bad("no @");
  ButtonPress p;
  const std::string_view name = spec.substr(0, at);
  for (const NaoButton& b : kNaoButtons)
    if (name == b.word) p.bit = b.bit;
  if (p.bit == 0) return bad("unknown button '" + std::string(name) + "'");
  std::string_view when = spec.substr(at + 1);
  const std::size_t colon = when.find(':');
  if (colon != std::string_view::npos) {
    if (!number(when.substr(colon + 1), p.hold_s) || p.hold_s <= 0 || p.hold_s > 3600)
      return bad("the hold is not a time in seconds (0 to 3600)");
    when = when.substr(0, colon);
  }
  if (!number(when, p.at_s) || p.at_s < 0) return bad("the time is not seconds >= 0");
  return p;
}

std::uint8_t pressed_at(const std::vector<ButtonPress>& presses, double t_s) noexcept {
  std::uint8_t down = 0;
  for (const ButtonPress& p : presses)
    if (t_s >= p.at_s && t_s < p.at_s + p.hold_s) down = static_cast<std::uint8_t>(down | p.bit);
  return down;
}

}  // namespace sketchbot::hal::nao
