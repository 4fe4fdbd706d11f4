// The LoLA backend (NAO V6): position and stiffness for the arm over LoLA's Unix socket,
// paced by LoLA's 12 ms sensor packets (Pacing::hardware; the loop takes each tick's measured
// dt). docs/nao.md has the protocol and the behaviour in full.
//
//   configure()  checks the joints and the clock (LoLA ticks in real time: a virtual clock is
//                refused) and allocates
//   activate()   connects (retrying until connect_timeout), waits for the first packet, then
//                ramps the arm's stiffness from 0 to its target over ramp_s while holding the
//                measured position; a joint at temperature status 3 fails it
//   read()       waits for the next packet (always draining the socket; the newest wins),
//                parses it by key and gives our joints' positions. No packet within 1.5 cycles
//                is a missed packet: degraded, the old state stands; missed_packets_fault in a
//                row is a fault. A closed socket is reconnected at once, its packets missed
//                meanwhile. A packet that does not parse counts as missed.
//   write()      answers the packet read this tick with Position and Stiffness for all 25
//                joints (the full 786-byte map). A tick that went by without write() is still
//                answered, at the start of the next read(), with the last command.
//   deactivate() holds the last position at the last command's stiffness capped at
//                ramp_down_from (0.4), ramps it to 0 over ramp_down_s, then sends every joint
//                limp at its measured position (by then the controller has set the arm at its
//                rest pose, or it could not move it: a fault it cannot act through) until
//                LoLA's packets report every joint at stiffness 0, waiting out missed packets
//                for up to a second; a body that stays stiff fails it, naming the joint
// read()/write() are real-time safe: no allocation, no locks, no printing.
#pragma once

#include "sketchbot/core/rt_annotations.hpp"

#include <array>
#include <cstdint>
#include <string>

#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/nao/arm.hpp"
#include "sketchbot/hal/nao/lola_codec.hpp"
#include "sketchbot/hal/nao/lola_transport.hpp"

namespace sketchbot::hal::nao {

struct LolaOptions {
  std::string socket_path = "/tmp/robocup";
  NaoArmOptions arm;
  int missed_packets_fault = 5;  ///< missed packets in a row that make a fault
  double connect_timeout_s = 5.0;
};

/// Reply latencies (receipt of a packet → its reply sent), 10 µs bins up to 24 ms.
class LatencyHistogram {
 public:
  void add(std::int64_t ns) noexcept;
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  /// The q-quantile (0..1) in ns, from the bins (upper edge); the max is exact.
  [[nodiscard]] std::int64_t quantile_ns(double q) const noexcept;
  [[nodiscard]] std::int64_t max_ns() const noexcept { return max_; }

 private:
  static constexpr std::int64_t kBinNs = 10'000;
  std::array<std::uint32_t, 2400> bins_{};
  std::uint64_t count_ = 0;
  std::int64_t max_ = 0;
};

class LolaBackend final : public Backend {
 public:
  /// `clock` must outlive the backend and be the real (monotonic) clock.
  LolaBackend(LolaOptions options, Clock& clock);

  [[nodiscard]] std::string_view name() const noexcept override { return "lola"; }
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

 private:
  enum class Fault : std::uint8_t { none, missed, temperature, command };
  /// Waits for the next packet and parses it; keeps body_ and the counters. Missed packets
  /// (timeouts, parse errors, a closed socket) count; returns the tick's status.
  Status next_packet() noexcept;
  /// Sends a reply; `covering`: for a tick without write() (its latency is kept apart).
  bool reply(const BodyCommand& c, bool covering = false) noexcept;
  Result<> exchange_ramp(const BodyCommand& hold, double from, double to, const char* what,
                         long steps);

  LolaOptions opt_;
  Clock& clock_;
  NaoArm arm_;
  LolaSocket socket_;
  LolaSensors sensors_{};
  BodyState body_{};
  JointState measured_{};  ///< our joints at the last packet (what a missed tick gives)
  BodyCommand last_{};     ///< the last command sent (what a tick without write() repeats)
  BodyCommand out_{};
  std::array<std::uint8_t, kLolaActuatorPacketSize + 16> tx_{};
  std::int64_t last_packet_ns_ = 0, previous_packet_ns_ = 0;
  bool reply_owed_ = false, have_body_ = false, configured_ = false;
  int missed_in_row_ = 0;
  Fault fault_ = Fault::none;
  ParseError first_parse_error_{};
  std::uint64_t first_parse_error_packet_ = 0;
  std::uint64_t missed_ = 0, max_missed_in_row_ = 0, bad_packets_ = 0, reconnects_ = 0,
                disconnects_ = 0, covered_ticks_ = 0, replies_ = 0, failed_replies_ = 0;
  std::uint64_t limp_packets_ = 0;  ///< deactivate: packets until LoLA reported the body limp
  LatencyHistogram latency_;
  std::int64_t max_covering_ns_ = 0;
};

}  // namespace sketchbot::hal::nao
