// The DCM backend (NAO V4/V5): position and stiffness ("hardness") for the arm through the
// DCM, paced by the DCM's 10 ms cycle (Pacing::hardware). docs/nao.md has the details.
//
// Two threads meet in two lock-free mailboxes:
//   DCM thread, postProcess: copies every joint's position, hardness and temperature status
//     from ALMemory into the sensor mailbox, with the DCM time, and wakes the loop (a POSIX
//     semaphore).
//   DCM thread, preProcess: sends the newest command from the command mailbox as one
//     setAlias(ClearAll, time-separate) on the position alias, stamped getTime(0), and one on
//     the hardness alias only when the hardness changed. A loop that has sent nothing new for
//     missed_cycles_fault cycles is treated as gone: preProcess itself holds every joint where
//     it stands and sends one timed hardness command, min(sent, ramp_down_from) now and 0
//     ramp_down_s later, which the DCM interpolates on its own: the arm is set down even if
//     the process is gone.
//   loop thread: read() waits for the wake-up (1.5 cycles at most; later is a missed cycle,
//     degraded; missed_cycles_fault in a row is a fault) and takes the newest sensors;
//     write() publishes the command.
// On a link that is stepped (the DCM fake on a virtual clock) read() runs the DCM cycle itself
// and no thread is involved. activate() ramps the stiffness up over ramp_s, deactivate() down from
// at most ramp_down_from over ramp_down_s, as the LoLA backend does. read()/write() and both hooks
// are real-time safe.
#pragma once

#include "sketchbot/core/rt_annotations.hpp"

#include <semaphore.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/nao/arm.hpp"
#include "sketchbot/hal/nao/dcm_link.hpp"
#include "sketchbot/hal/nao/mailbox.hpp"

namespace sketchbot::hal::nao {

struct DcmOptions {
  NaoArmOptions arm;
  int missed_cycles_fault = 3;
};

/// The DCM keys of joint `name` (short form, e.g. "RShoulderPitch/Position/Actuator/Value").
std::string dcm_key(std::string_view joint, std::string_view what);

class DcmBackend final : public Backend {
 public:
  /// `link` and `clock` must outlive the backend.
  DcmBackend(DcmOptions options, DcmLink& link, Clock& clock);
  /// The same, owning its link (the DCM fake).
  DcmBackend(DcmOptions options, std::unique_ptr<DcmLink> link, Clock& clock);
  ~DcmBackend() override;

  [[nodiscard]] std::string_view name() const noexcept override { return "dcm"; }
  [[nodiscard]] std::size_t joint_count() const noexcept override { return arm_.joint_count(); }
  [[nodiscard]] CommandInterface command_interface() const noexcept override {
    return CommandInterface::position;
  }
  [[nodiscard]] Pacing pacing() const noexcept override { return Pacing::hardware; }

  Result<> configure() override;
  Result<> activate() override;
  Status read(JointState& state) noexcept SKETCHBOT_NONBLOCKING override;
  Status write(const JointCommand& command) noexcept SKETCHBOT_NONBLOCKING override;
  Result<> deactivate() override;
  void close() noexcept override;
  [[nodiscard]] BackendReport report() const override;

  // The hooks (DCM thread); public for the NAOqi binding's tests.
  void pre_process() noexcept;
  void post_process() noexcept;

 private:
  struct Sensors {
    BodyState body;
    std::int32_t dcm_time_ms = 0;
    std::uint64_t cycle = 0;
    bool watchdog = false;  ///< preProcess has sent the body limp
  };
  struct Command {
    BodyCommand body;
    std::uint64_t serial = 0;
  };
  enum class Fault : std::uint8_t { none, missed, temperature, command, watchdog };

  Status next_cycle() noexcept;
  void publish(const BodyCommand& c) noexcept;
  void send(const BodyCommand& c) noexcept;  // DCM thread
  /// DCM thread: the watchdog's set-down, as timed commands the DCM carries out on its own.
  void send_ramp_down() noexcept;
  Result<> ramp(const BodyCommand& hold, double from, double to, const char* what, long steps);

  DcmOptions opt_;
  std::unique_ptr<DcmLink> owned_;
  DcmLink& link_;
  Clock& clock_;
  NaoArm arm_;
  int position_alias_ = -1, hardness_alias_ = -1;
  std::vector<const float*> position_ptr_, hardness_ptr_, status_ptr_, temperature_ptr_;
  std::vector<const float*> button_ptr_;  ///< kNaoButtons' keys, in that order
  // DCM thread state.
  Mailbox<Sensors> sensors_;
  Mailbox<Command> commands_;
  std::array<float, kJointCount> sent_hardness_{};
  std::array<float, 2 * kJointCount> ramp_values_{};  ///< the watchdog's [from, 0] per joint
  bool hardness_sent_ = false;
  std::uint64_t last_serial_ = 0, post_cycles_ = 0, stale_cycles_ = 0;
  std::atomic<std::uint64_t> pre_cycles_{0}, hardness_sends_{0}, watchdog_limp_{0},
      failed_sends_{0};
  std::atomic<bool> watchdog_fired_{false};
  bool wrote_since_read_ = false;
  std::uint64_t last_cycle_ = 0;
  // Loop thread state.
  sem_t wake_{};
  bool sem_ok_ = false;
  BodyState body_{};
  JointState measured_{};  ///< our joints at the last sensors (what a missed cycle gives)
  BodyCommand last_{}, out_{};
  std::uint64_t serial_ = 0;
  std::int64_t last_ns_ = 0, previous_ns_ = 0;
  std::int32_t last_dcm_ms_ = 0;
  bool have_body_ = false, connected_ = false, configured_ = false;
  int missed_in_row_ = 0;
  Fault fault_ = Fault::none;
  std::uint64_t cycles_ = 0, missed_ = 0, max_missed_in_row_ = 0, skipped_ = 0;
};

}  // namespace sketchbot::hal::nao
