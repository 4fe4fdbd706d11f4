// A NAO body as the simulators (sketch-lola-sim, the DCM fake) model it (docs/nao.md, "The
// simulated body").
//
// The right arm (RShoulderPitch … RWristYaw) is a chain of rigid bodies under gravity, with the
// link masses and centres of mass of the NAO H25 V5 URDF and a pen of `pen_mass_kg` at the tool
// point. Each of its servos is a position loop (PD on the error, with the target's rate) whose
// torque is at most stiffness × its stall torque × the temperature's factor, falling with speed
// to 0 at the no-load speed: stiffness is a torque limit, so at 0 the joint is free and gravity
// moves it, and a loaded joint at partial stiffness sags. Joints have gear friction (Coulomb,
// with stiction, and viscous) through which they are back-driven, and mechanical stops at their
// limits. Each joint moves with its own effective inertia: its rotor's reflected inertia plus
// the links outboard of it about its axis (the mass matrix's diagonal; the coupling between
// joints is left out). A table, where given, is a plane the pen tip cannot pass: a stiff
// spring-damper with friction on the paper.
//
// Heat: each arm motor's temperature follows its current (copper loss, a first-order thermal
// model); the status is 0 below hot_c, 1 (the factor falls from 1 to 0.7) up to very_hot_c, 2
// (falls from 0.7 to 0) up to critical_c, 3 (no torque) above. An injected status (`status`)
// overrides when higher, with the robot's factors 1, 1, 0.7, 0.
//
// The other 20 joints keep a simple servo model: a first-order response of `time_constant_s`
// scaled by stiffness, limited to their speed; stiffness 0 leaves them where they are (they are
// not on the pen's chain).
//
// Every command acts `delay_ticks` ticks after the tick it was given in. Encoders are 12-bit.
// Real-time safe: fixed-size state, no allocation. The masses and geometry are the URDF's; the
// stall torques are its effort limits; the servo gains, rotor inertias, friction and the thermal
// constants are estimates, marked so in PlantOptions::nao(), until measured on a robot.
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include "sketchbot/core/hand_guide.hpp"

#include "sketchbot/hal/nao/joints.hpp"

namespace sketchbot::hal::nao::sim {

inline constexpr std::size_t kArmJoints =
    5;  ///< RShoulderPitch, RShoulderRoll, RElbowYaw, RElbowRoll, RWristYaw

/// The right arm's rigid-body and motor model.
struct ArmModel {
  bool enabled = true;  ///< false: the arm joints use the simple servo model too
  double gravity_m_s2 = 9.81;
  double pen_mass_kg = 0.010;                        ///< at the tool point
  std::array<double, 3> tool_m{0.05775, 0.0, 0.0};   ///< tool point in the wrist frame
  std::array<double, kArmJoints> stall_nm{};         ///< peak output torque at stiffness 1
  std::array<double, kArmJoints> rotor_kgm2{};       ///< rotor inertia reflected through the gear
  std::array<double, kArmJoints> coulomb_nm{};       ///< gear friction (and stiction)
  std::array<double, kArmJoints> viscous_nms{};      ///< viscous friction
  std::array<double, kArmJoints> kp_nm_rad{};        ///< the servo's position gain
  std::array<double, kArmJoints> kd_nms_rad{};       ///< the servo's damping on the error's rate
  std::array<double, kArmJoints> stall_current_a{};  ///< current at the stall torque
  /// What a servo draws holding position at stiffness 1 with no load (its loop working against
  /// friction and backlash), scaled by the stiffness.
  double holding_current_a = 0.15;
  // Heat.
  double ambient_c = 35.0;
  double winding_ohm = 4.0;
  double thermal_resistance_k_w = 30.0;  ///< motor to ambient
  double thermal_time_constant_s = 300.0;
  double hot_c = 50.0, very_hot_c = 60.0, critical_c = 70.0;
  std::array<double, kArmJoints> initial_c{35.0, 35.0, 35.0, 35.0, 35.0};
};

/// A table the pen tip rests on: the plane z = z_m (torso frame) wherever x >= edge_x_m.
struct Table {
  bool present = false;
  double z_m = 0.0;
  double edge_x_m = 0.0;
  double stiffness_n_m = 3000.0;
  double damping_ns_m = 30.0;
  double friction = 0.3;  ///< pen on paper
};

struct PlantOptions {
  double time_constant_s = 0.025;  ///< the simple servo model (joints off the arm)
  int delay_ticks = 1;             ///< 0..7
  std::array<double, kJointCount> min_rad{}, max_rad{}, max_speed_rad_s{};
  std::array<double, kJointCount> initial_rad{};
  ArmModel arm;
  Table table;
  /// A hand-guide script (core/hand_guide.hpp) per joint (empty: none): a guided joint is where
  /// the script says, plus white noise of guide_noise_rad, whatever its servo does.
  std::array<core::GuideTrack, kJointCount> guide{};
  double guide_noise_rad = 0;
  /// The official limits and speeds (the arm's from the V5 URDF, the others' rounded), the V5
  /// URDF's masses, and a seated NAO's right arm bent in front of the body as the start.
  static PlantOptions nao();
};

class Plant {
 public:
  explicit Plant(const PlantOptions& o) noexcept;
  /// The newest command (position, stiffness per joint); the last one given before a tick is
  /// the tick's, and it acts delay_ticks ticks later.
  void command(const std::array<float, kJointCount>& position,
               const std::array<float, kJointCount>& stiffness) noexcept;
  /// Advances one tick of dt_s.
  void step(double dt_s) noexcept;
  /// Whether a hand-guide script moves any joint.
  [[nodiscard]] bool guided() const noexcept { return guided_; }

  std::array<std::uint8_t, kJointCount> status{};  ///< injected temperature status (a fault)
  [[nodiscard]] const std::array<double, kJointCount>& position() const noexcept { return q_; }
  /// The measured angle: 12-bit encoder.
  [[nodiscard]] float measured(std::size_t i) const noexcept;
  /// The commanded stiffness as the robot applies it (× the temperature status's factor).
  [[nodiscard]] float applied_stiffness(std::size_t i) const noexcept;
  [[nodiscard]] double velocity(std::size_t i) const noexcept { return v_[i]; }
  /// The temperature status the robot reports: the thermal model's or the injected, the higher.
  [[nodiscard]] std::uint8_t temperature_status(std::size_t i) const noexcept;
  [[nodiscard]] double temperature_c(std::size_t i) const noexcept;
  /// The motor current (A) of the last tick.
  [[nodiscard]] double current_a(std::size_t i) const noexcept;
  /// The gravity torque on an arm joint at the present pose (what the servo must hold).
  [[nodiscard]] double gravity_torque_nm(std::size_t i) const noexcept;
  /// The pen tip in the torso frame.
  [[nodiscard]] std::array<double, 3> tool_point_m() const noexcept;
  /// The table's push on the pen (N), and the fastest the tip has struck it (m/s downwards).
  [[nodiscard]] double contact_force_n() const noexcept { return contact_n_; }
  [[nodiscard]] double max_strike_speed_m_s() const noexcept { return max_strike_; }
  /// How often the pen tip came down onto the table (each touch once, however long it stays).
  [[nodiscard]] std::uint64_t table_contacts() const noexcept { return contacts_; }

  /// The arm joints' NAO indices, in chain order.
  static const std::array<std::size_t, kArmJoints>& arm_index() noexcept;

 private:
  struct Cmd {
    std::array<float, kJointCount> position{}, stiffness{};
  };
  struct Kinematics;  // the chain at a pose (plant.cpp)
  void step_arm(double dt_s, const std::array<double, kArmJoints>& target,
                const std::array<double, kArmJoints>& target_rate) noexcept;
  [[nodiscard]] double heat_factor(std::size_t k) const noexcept;
  /// Joint i's place in the arm's chain, or -1 (off the chain, or the arm model is off).
  [[nodiscard]] int arm_slot(std::size_t i) const noexcept;

  PlantOptions o_;
  std::array<double, kJointCount> q_{}, v_{};
  std::array<Cmd, 8> ring_{};
  std::size_t head_ = 0;
  Cmd pending_{}, active_{};
  std::array<double, kArmJoints> prev_target_{}, temp_c_{}, current_{}, gravity_{};
  bool have_prev_target_ = false;
  bool in_contact_ = false;
  double contact_n_ = 0, max_strike_ = 0;
  std::uint64_t contacts_ = 0;
  void step_physics(double dt_s) noexcept;
  bool guided_ = false;
  double t_s_ = 0;
  std::mt19937 rng_{2024};
};

}  // namespace sketchbot::hal::nao::sim
