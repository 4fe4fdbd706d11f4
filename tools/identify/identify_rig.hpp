// sketch-calibrate identify's arm: the backend driven once a period along a joint-space
// reference, each cycle's reading recorded, and the pen tip watched. Offline tool code.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "common/bring_up.hpp"
#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/hal/backend.hpp"
#include "sketchbot/motion/geometry.hpp"

namespace sketchbot::tools::identify {

using Joints = std::array<double, hal::kMaxJoints>;

/// A reference at time t: the joints, their rates, and a torque to add (effort backends).
struct RefPoint {
  Joints q{}, qd{}, tau{};
};
using Reference = std::function<void(double t, RefPoint& r)>;

/// What each cycle read and sent.
struct Record {
  std::vector<double> t;
  std::vector<Joints> q, tau, u;  ///< measured positions and torques; the positions sent
};

class Rig {
 public:
  /// `min_height_m`: the pen tip (from the measured joints) must stay this far above the
  /// paper, or the run stops.
  Rig(const config::RobotConfig& cfg, const motion::PathGeometry& g, BringUp& up,
      double min_height_m);

  /// Runs `ref` for `duration_s` from the clock's next cycle; the readings into `rec` when
  /// given. "" or why it stopped (a fault, a signal unless not `stoppable`, with `watch` the
  /// pen too low).
  std::string run(const Reference& ref, double duration_s, Record* rec, bool watch = true,
                  bool stoppable = true);
  /// A cosine move in joint space from where the reference last was to `to`, at the set-up's
  /// approach speed (the legs sketchd's approach takes: the pen is not watched). The way back
  /// is not `stoppable`: a signal has already asked for it.
  std::string move_to(const Joints& to, bool stoppable = true);

  /// Effort backends: the joints' models whose weight is added to every command (the set-up's
  /// until the fits replace them).
  void set_models(const std::vector<config::JointConfig::Model>& m) { models_ = m; }

  /// NAO position servos: every command biased as the backend's gravity feed-forward does
  /// with these (chain order): −τ_weight/k, and friction/k ahead in the reference's direction.
  struct ServoCompensation {
    std::array<double, 5> gain_nm_rad{}, friction_nm{};
    double pen_kg = 0;
    std::array<double, 3> tool_m{};
  };
  void set_compensation(const ServoCompensation& c) {
    comp_ = c;
    compensate_ = true;
  }

  [[nodiscard]] bool effort() const { return effort_; }
  [[nodiscard]] double period_s() const { return period_; }
  [[nodiscard]] const Joints& last() const { return last_ref_; }
  [[nodiscard]] const hal::JointState& state() const { return state_; }
  /// Reads once (the first measurement, before anything is sent); "" or why not.
  std::string first_read();
  /// The pen tip's height above the paper at joints `q` (table frame).
  [[nodiscard]] double height_m(const Joints& q) const;
  /// The pen tip in the table frame at joints `q`.
  [[nodiscard]] Eigen::Vector3d tip_table(const Joints& q) const;

  static bool stop_requested();
  static void request_stop();

 private:
  const config::RobotConfig& cfg_;
  const motion::PathGeometry& g_;
  BringUp& up_;
  double min_height_m_;
  bool effort_;
  double period_;
  std::int64_t next_ns_ = 0;
  Joints last_ref_{};
  std::vector<config::JointConfig::Model> models_;
  ServoCompensation comp_;
  bool compensate_ = false;
  void compensate(const RefPoint& r, hal::JointCommand& cmd) const;
  hal::JointState state_{};
};

}  // namespace sketchbot::tools::identify
