// What both NAO backends (LoLA, DCM) do with the body: map our joints (config order) onto the
// NAO's 25, turn a JointCommand into 25 positions and stiffnesses, ramp stiffness, and watch
// the joints' temperature status. Real-time safe after configure(): no allocation.
//
// Joints: the config's joints are driven with the command's position (clamped to their
// limits) and stiffness. Every other joint is commanded at its measured position with
// stiffness 0 (limp: nothing else is energised, the safe default for a seated robot), unless
// `other_stiffness` gives it a stiffness; then it is held where it stood at activate().
// Temperature status, every tick, on the driven joints: 2 (very hot, stiffness reduced by more
// than 30 %) is counted and reported; 3 (critical, the robot cut the stiffness) is a fault
// naming the joint.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sketchbot/core/result.hpp"
#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/nao/arm_gravity.hpp"
#include "sketchbot/hal/nao/joints.hpp"

namespace sketchbot::hal::nao {

struct NaoArmOptions {
  std::vector<std::string> joint_names;  ///< config order; each a name of kJointNames
  std::array<double, kMaxJoints> min_rad{}, max_rad{};
  /// The stiffness each driven joint ramps to on activate (the controller commands the same).
  std::array<double, kMaxJoints> stiffness{};
  /// Joints not driven, by NAO index: held at their activate-time position with this stiffness;
  /// 0 (the default) leaves them limp.
  std::array<double, kJointCount> other_stiffness{};
  double ramp_s = 1.0;  ///< the stiffness ramp on activate takes this long
  /// Deactivate (and the DCM watchdog): the stiffness drops to at most ramp_down_from at the
  /// held position, then ramps to 0 over ramp_down_s: the arm is set down, not dropped
  /// (safety.stiffness_ramp_down_s, safety.fault_hold_stiffness).
  double ramp_down_s = 2.0;
  double ramp_down_from = 0.4;
  /// Gravity feedforward (backend.gravity_feedforward): NAO's servos close a position loop of
  /// finite gain, so a loaded joint stands off its target by τ_gravity / gain. Each driven arm
  /// joint's target is moved by −τ_gravity(target pose) / servo_gain_nm_rad to cancel it.
  bool gravity_feedforward = false;
  std::array<double, kArmChain> servo_gain_nm_rad{};
  double pen_mass_kg = 0.010;
  std::array<double, 3> tool_m{0.05775, 0.0, 0.0};  ///< pen tip in the wrist frame
  /// The gears' Coulomb friction (gravity_feedforward.friction_nm, sketch-calibrate
  /// identify): a moving joint stands behind its target by friction / gain, so the target is
  /// moved that much ahead in the reference's direction (blended in below
  /// kFrictionBlendRadS). 0: none.
  std::array<double, kArmChain> friction_nm{};
  static constexpr double kFrictionBlendRadS = 0.02;
  /// The command's known latency (backend.command_latency_s): targets are led by
  /// velocity × latency so that they act when they are meant to.
  double command_latency_s = 0.0;
  /// Per-robot joint calibration (backend.joint_offsets_rad, config order): the encoder reads
  /// this much more than the joint's true angle. Subtracted from every measurement and added
  /// to every command, as B-Human keeps its joint calibration.
  std::array<double, kMaxJoints> offset_rad{};
};

/// One body snapshot, in NAO order.
struct BodyState {
  std::array<float, kJointCount> position{};
  std::array<float, kJointCount> stiffness{};
  std::array<std::uint8_t, kJointCount> status{};
  std::array<float, kJointCount> temperature{};  ///< °C
  std::uint8_t buttons = 0;                      ///< hal::button bits down (buttons.hpp)
};

/// One body command, in NAO order.
struct BodyCommand {
  std::array<float, kJointCount> position{};
  std::array<float, kJointCount> stiffness{};
};

class NaoArm {
 public:
  explicit NaoArm(NaoArmOptions options) : opt_(std::move(options)) {}

  /// Maps the names; fails on an unknown or repeated joint.
  Result<> configure();
  [[nodiscard]] std::size_t joint_count() const noexcept { return opt_.joint_names.size(); }
  [[nodiscard]] const NaoArmOptions& options() const noexcept { return opt_; }
  /// NAO index of our joint i.
  [[nodiscard]] int index(std::size_t i) const noexcept { return index_[i]; }

  /// How many ticks of `cycle_ns` a ramp of `seconds` takes (at least 1).
  [[nodiscard]] static long steps(double seconds, std::int64_t cycle_ns) noexcept;
  /// The activate ramp's and the deactivate ramp's ticks.
  [[nodiscard]] long ramp_steps(std::int64_t cycle_ns) const noexcept {
    return steps(opt_.ramp_s, cycle_ns);
  }
  [[nodiscard]] long ramp_down_steps(std::int64_t cycle_ns) const noexcept {
    return steps(opt_.ramp_down_s, cycle_ns);
  }
  /// `c` with every stiffness at most ramp_down_from: where the deactivate ramp starts.
  void cap_for_ramp_down(BodyCommand& c) const noexcept;

  /// Records where the body stands: the hold positions of the joints `other_stiffness` keeps.
  void capture_hold(const BodyState& body) noexcept;

  /// Our joints' positions from a body snapshot. Velocity comes from the previous snapshot
  /// `dt_s` earlier (0 when dt_s <= 0).
  void measure(const BodyState& body, double dt_s, JointState& out) noexcept;

  /// Checks the driven joints' temperature status: fault on 3 (the first such joint in
  /// `fault_joint`), degraded counted on 2 (the call still says ok).
  Status check_temperature(const BodyState& body) noexcept;

  /// The command for the body: our joints from `cmd` (position clamped, stiffness × scale),
  /// the others held or limp. Returns false (and holds our joints at their measured position
  /// at ramp_down_from, where the deactivate ramp takes over) when the command holds a NaN or
  /// infinity.
  bool compose(const JointCommand& cmd, double scale, const BodyState& body,
               BodyCommand& out) const noexcept;
  /// The command that holds our joints at `hold` (NAO order, e.g. the last sent) with its
  /// stiffness × scale, the others as in compose(). The ramps use it.
  void compose_hold(const BodyCommand& hold, double scale, const BodyState& body,
                    BodyCommand& out) const noexcept;
  /// Our joints where the body stands (within their limits) at their target stiffness: what
  /// the activate ramp scales from 0 to 1.
  void hold_here(const BodyState& body, BodyCommand& out) const noexcept;
  /// Everything limp: each joint at its measured position, stiffness 0.
  static void compose_limp(const BodyState& body, BodyCommand& out) noexcept;

  [[nodiscard]] int fault_joint() const noexcept { return fault_joint_; }
  [[nodiscard]] int very_hot_joint() const noexcept { return very_hot_joint_; }
  [[nodiscard]] std::uint64_t very_hot_ticks() const noexcept { return very_hot_ticks_; }
  /// One line about the temperature (start-up code).
  [[nodiscard]] std::string temperature_line() const;

 private:
  void others(double scale, const BodyState& body, BodyCommand& out) const noexcept;

  NaoArmOptions opt_;
  std::array<int, kMaxJoints> index_{};
  std::array<int, kArmChain> chain_{};  ///< NAO index of each right-arm chain joint
  std::array<bool, kJointCount> driven_{};
  std::array<float, kJointCount> hold_{};
  std::array<float, kMaxJoints> previous_{};
  bool have_previous_ = false;
  int fault_joint_ = -1, very_hot_joint_ = -1;
  std::uint64_t very_hot_ticks_ = 0;
};

}  // namespace sketchbot::hal::nao
