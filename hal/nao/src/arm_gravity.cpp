#include "sketchbot/hal/nao/arm_gravity.hpp"

#include <cmath>

namespace sketchbot::hal::nao {
namespace {

using V = std::array<double, 3>;
using M = std::array<V, 3>;  // rows

V mul(const M& r, const V& v) {
  return {r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
          r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
          r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2]};
}
M mul(const M& a, const M& b) {
  M c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) c[i][j] += a[i][k] * b[k][j];
  return c;
}
V add(const V& a, const V& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
V sub(const V& a, const V& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
// Rotation about the x (0), y (1) or z (2) axis.
M rot(int axis, double a) {
  const double c = std::cos(a), s = std::sin(a);
  if (axis == 0) return {{{1, 0, 0}, {0, c, -s}, {0, s, c}}};
  if (axis == 1) return {{{c, 0, s}, {0, 1, 0}, {-s, 0, c}}};
  return {{{c, -s, 0}, {s, c, 0}, {0, 0, 1}}};
}

}  // namespace

std::array<double, kArmChain> right_arm_gravity_nm(const std::array<double, kArmChain>& q,
                                                   double pen_kg,
                                                   const std::array<double, 3>& tool_m) noexcept {
  // RShoulderPitch at (0, -98, 100) mm about y; RShoulderRoll there about z; RElbowYaw at
  // (105, -15, 0) about x; RElbowRoll there about z; RWristYaw at (55.95, 0, 0) about x.
  constexpr std::array<int, kArmChain> kAxis = {1, 2, 0, 2, 0};
  constexpr std::array<V, kArmChain> kOffset = {
      {{0, 0, 0}, {0, 0, 0}, {0.105, -0.015, 0}, {0, 0, 0}, {0.05595, 0, 0}}};
  std::array<V, kArmChain> origin{}, axis{}, com{};
  V o{0.0, -0.098, 0.100};
  M r{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  for (std::size_t k = 0; k < kArmChain; ++k) {
    o = add(o, mul(r, kOffset[k]));
    origin[k] = o;
    const auto a = static_cast<std::size_t>(kAxis[k]);
    axis[k] = {r[0][a], r[1][a], r[2][a]};
    r = mul(r, rot(kAxis[k], q[k]));
    com[k] = add(o, mul(r, kRightArmLinks[k].com_m));
  }
  const V tool = add(o, mul(r, tool_m));
  constexpr double g = 9.81;
  std::array<double, kArmChain> tau{};
  for (std::size_t j = 0; j < kArmChain; ++j) {
    // τ = axis · Σ (c − o) × (m g), with g = (0, 0, −g): (r × F) = (−r_y F_z, r_x F_z, 0).
    double t = 0;
    auto moment = [&](const V& c, double m) {
      const V d = sub(c, origin[j]);
      const double fz = -m * g;
      t += axis[j][0] * (d[1] * fz) + axis[j][1] * (-d[0] * fz);
    };
    for (std::size_t k = j; k < kArmChain; ++k) moment(com[k], kRightArmLinks[k].mass_kg);
    moment(tool, pen_kg);
    tau[j] = t;
  }
  return tau;
}

}  // namespace sketchbot::hal::nao
