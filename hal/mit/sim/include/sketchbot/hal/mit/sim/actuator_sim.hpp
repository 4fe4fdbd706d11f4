// Simulated MIT-protocol actuators answering on a CAN bus.
//
// Each joint is an ActuatorModel behind the protocol as Katz's firmware speaks it: it answers
// every frame it receives (commands and special frames) with one reply carrying its state at
// that moment, then applies the new command until the next one arrives, so a command's
// effect shows in the reply to the next command (a one-cycle transport delay). Motor mode is
// entered with 0xFC and left with 0xFD; commands outside motor mode are answered but not
// applied; 0xFE zeroes the position only outside motor mode (as Katz's firmware).
//
// Used two ways: in process, as the FrameListener of an InProcessBus endpoint (the loopback
// backend; lock-step with a virtual clock), and in sketch-sim, fed from a SocketCAN socket.
// Faults are injected explicitly (inject()), never through magic command values.
// on_frame()/poll() are real-time safe; construction and inject() are start-up calls.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <random>

#include "sketchbot/core/hand_guide.hpp"
#include "sketchbot/core/window.hpp"
#include "sketchbot/hal/can/peer.hpp"
#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/mit/mit_codec.hpp"
#include "sketchbot/hal/mit/sim/actuator_model.hpp"

namespace sketchbot::hal::mit::sim {

struct SimJoint {
  std::string name;
  std::uint32_t can_id = 1;    ///< commands arrive on this id; byte 0 of replies
  std::uint32_t reply_id = 0;  ///< replies go out on this id
  mit::MitRanges ranges;
  mit::MitVariant variant = mit::MitVariant::cubemars;
  ActuatorParams params;
  double initial_position_rad = 0;  ///< actuator coordinates
  /// A hand-guide script's track for this joint, in actuator coordinates (empty: none): the
  /// joint goes where it says (core/hand_guide.hpp), plus white noise of guide_noise_rad.
  core::GuideTrack guide;
  double guide_noise_rad = 0;
};

enum class FaultKind : std::uint8_t {
  silent,          ///< the joint neither applies nor answers anything (link lost)
  stuck_encoder,   ///< the reported position freezes, velocity reads 0; the joint still moves
  garbage,         ///< replies are 3 bytes of junk (an unparseable length)
  nan,             ///< the state turns NaN; replies carry what firmware sends for NaN (zeros)
  late,            ///< replies leave delay_ns after the command
  wrong_id,        ///< replies carry another id in byte 0 (the joint's id XOR 0x80)
  bus_off,         ///< an error frame (bus-off) goes out, then nothing answers until delay_ns
                   ///< later (0: never), when a restarted error frame follows
  encoder_offset,  ///< the reported position is offset_rad off the true one (a slipped encoder)
};
const char* to_string(FaultKind k) noexcept;

struct Fault {
  FaultKind kind = FaultKind::silent;
  int joint = -1;  ///< index; bus_off affects the whole bus (joint ignored)
  /// Frames the joint (bus_off: the simulator) has received while the fault is on; the
  /// default is from the first frame on.
  Window active{0, 0};
  std::int64_t delay_ns = 0;  ///< late: reply delay; bus_off: restart after
  double offset_rad = 0;      ///< encoder_offset: at the actuator
};

struct SimCounters {
  std::uint64_t frames = 0;    ///< frames received
  std::uint64_t commands = 0;  ///< MIT commands among them
  std::uint64_t specials = 0;
  std::uint64_t replies = 0;  ///< replies sent
  std::uint64_t ignored = 0;  ///< frames for no simulated joint, or unparseable
  std::uint64_t send_failures = 0;
};

class ActuatorSimulator final : public can::SimulatedPeer {
 public:
  ActuatorSimulator(std::vector<SimJoint> joints, double substep_s, const Clock& clock);

  /// Where replies go (an in-process endpoint, or a SocketCAN transport). Start-up.
  void connect(can::Transport& out) noexcept override { out_ = &out; }
  /// Filters that pass exactly the joints' command ids.
  [[nodiscard]] std::vector<can::Filter> command_filters() const;
  [[nodiscard]] std::vector<can::Filter> listen_filters() const override {
    return command_filters();
  }

  void inject(const Fault& f);
  void clear_faults() noexcept { faults_.clear(); }

  void on_frame(const can::RxFrame& f) noexcept override;
  /// Advances the physics to the clock's now and sends late replies that are due.
  void poll() noexcept override;

  [[nodiscard]] std::size_t joint_count() const noexcept { return joints_.size(); }
  [[nodiscard]] const SimJoint& joint(std::size_t i) const noexcept { return joints_[i].cfg; }
  [[nodiscard]] const ActuatorModel& model(std::size_t i) const noexcept {
    return joints_[i].model;
  }
  [[nodiscard]] bool motor_mode(std::size_t i) const noexcept { return joints_[i].enabled; }
  [[nodiscard]] const MitLaw& law(std::size_t i) const noexcept { return joints_[i].law; }
  [[nodiscard]] const SimCounters& counters() const noexcept { return counters_; }

 private:
  struct Delayed {
    std::int64_t due_ns = 0;
    can::Frame frame{};
  };
  struct Joint {
    SimJoint cfg;
    ActuatorModel model;
    MitLaw law;
    bool enabled = false;
    double zero_offset_rad = 0;  // set by 0xFE
    std::uint64_t frames = 0;
    bool stuck = false;
    double stuck_at_rad = 0;
    std::array<Delayed, 16> delayed{};
    std::size_t delayed_count = 0;
  };

  [[nodiscard]] bool active(FaultKind k, int joint, std::uint64_t frames,
                            const Fault** which = nullptr) const noexcept;
  void advance_to(std::int64_t t_ns) noexcept;
  void reply(Joint& j, std::size_t index, std::int64_t now) noexcept;
  void send(const can::Frame& f) noexcept;
  void flush_delayed(std::int64_t now) noexcept;
  void check_restart(std::int64_t now) noexcept;

  std::vector<Joint> joints_;
  std::vector<Fault> faults_;
  double substep_s_;
  const Clock& clock_;
  can::Transport* out_ = nullptr;
  std::int64_t t_ns_ = 0, start_ns_ = 0;
  std::mt19937 noise_rng_{12345};
  bool started_ = false;
  bool bus_off_sent_ = false;
  bool restart_sent_ = false;
  std::int64_t bus_off_at_ns_ = 0;
  SimCounters counters_;
};

}  // namespace sketchbot::hal::mit::sim
