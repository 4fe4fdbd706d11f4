// The LoLA side of the socket, simulated (sketch-lola-sim, and the LoLA backend's tests).
//
// It serves a Unix stream socket as LoLA does: one client at a time, a first sensor packet at
// accept, then an exact 896-byte sensor map on an absolute 12 ms timer (CLOCK_MONOTONIC). It
// reads the client's bytes as a msgpack stream (maps may be split or concatenated; the last
// value of a key wins) and applies what arrived before the next packet to a Plant. A cycle
// without a reply is late; what happens then is unknown for the real LoLA, so it is a policy:
// hold (keep the last command) or limp (stiffness 0 at the measured position). A client that
// stops reading fills its socket and is ignored until it reconnects, as LoLA does: the socket
// stays open and silent.
// Faults (LolaFaults) are explicit and counted by packet number (0 = the first sent).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "sketchbot/core/result.hpp"
#include "sketchbot/core/spsc_ring.hpp"
#include "sketchbot/core/window.hpp"
#include "sketchbot/hal/nao/buttons.hpp"
#include "sketchbot/hal/nao/lola_codec.hpp"
#include "sketchbot/hal/nao/sim/plant.hpp"

namespace sketchbot::hal::nao::sim {

enum class LatePolicy : std::uint8_t { hold, limp };

struct TemperatureFault {
  int joint = -1;  ///< NAO index
  int status = 0;  ///< 0..3
  std::int64_t from_packet = 0;
};

struct LolaFaults {
  Window drop;                      ///< packets not sent (missing)
  Window late;                      ///< packets sent late...
  double late_ms = 0;               ///< ...by this much
  Window lose;                      ///< replies to these packets count as not arrived in time
                                    ///< (the late policy applies)
  std::int64_t disconnect_at = -1;  ///< close the client at this packet...
  double disconnect_down_s = 0;     ///< ...and accept no one for this long
  std::vector<TemperatureFault> temperature;
};

struct LolaServerOptions {
  std::string socket_path = "/tmp/robocup";
  PlantOptions plant = PlantOptions::nao();
  LatePolicy late_policy = LatePolicy::hold;
  LolaFaults faults;
  std::string record_path;               ///< CSV of what was received each cycle ("" = off)
  std::int64_t max_packets = 0;          ///< stop after this many (0: until stopped)
  bool exit_when_client_leaves = false;  ///< stop once a client has come and gone
  /// The buttons' presses (Touch), in seconds from the first client's first packet.
  std::vector<ButtonPress> presses;
};

struct LolaServerStats {
  std::uint64_t packets = 0, replies = 0, late = 0, maps = 0, garbage = 0, clients = 0, dropped = 0,
                delayed = 0, ignored = 0, overruns = 0, lost = 0;
  std::uint64_t record_dropped = 0;  ///< --record rows lost because the writer fell behind
  std::string garbage_message;       ///< the first broken stream, for people
  std::array<float, kJointCount> final_stiffness{};  ///< as applied at the end
  std::array<float, kJointCount> final_position{};
  /// The body: the pen tip's height above the table at the end (NaN without a table), the
  /// fastest it struck the table, the hottest arm motor and its status over the run.
  double final_tip_height_m = 0, max_strike_m_s = 0, max_temperature_c = 0;
  std::uint64_t table_contacts = 0;  ///< touches of the pen tip on the table
  int hottest_joint = -1, max_temperature_status = 0;
};

class LolaServer {
 public:
  explicit LolaServer(LolaServerOptions o);
  ~LolaServer();
  LolaServer(const LolaServer&) = delete;
  LolaServer& operator=(const LolaServer&) = delete;

  /// Binds and listens (replacing a stale socket file); opens the record file.
  Result<> open();
  /// Serves until `stop` is set, max_packets, or the client left (exit_when_client_leaves).
  void run(const std::atomic<bool>& stop);
  [[nodiscard]] const LolaServerStats& stats() const noexcept { return stats_; }
  /// Ticks run so far (read from any thread while run() runs): a test that ends the server
  /// waits for ticks after its last reply, so that the reply is applied, not raced.
  [[nodiscard]] std::int64_t ticks_run() const noexcept {
    return ticks_run_.load(std::memory_order_acquire);
  }
  /// The stats as a JSON object (for --stats).
  [[nodiscard]] std::string stats_json() const;

 private:
  std::atomic<std::int64_t> ticks_run_{0};
  void accept_client(std::int64_t now_ns);
  void drop_client();
  void read_client();
  void send_packet(std::int64_t packet, std::int64_t now_ns);

  LolaServerOptions o_;
  Plant plant_;
  int listen_fd_ = -1, client_fd_ = -1;
  bool ignored_ = false;  // the client stopped reading: its replies are ignored
  bool had_client_ = false;
  std::int64_t down_until_ns_ = 0;
  std::vector<std::uint8_t> rx_;
  std::size_t rx_len_ = 0;
  LolaActuators received_{};  // merged maps since the last packet
  bool replied_ = false;      // a complete map arrived since the last packet
  LolaSensors sensors_{};
  std::array<std::uint8_t, kLolaSensorPacketSize + 64> tx_{};
  // --record: the cycle pushes rows into a ring, a writer thread formats and writes them, so
  // the 12 ms timer never waits for the disk.
  struct Row {
    std::int64_t tick;
    bool client, reply;
    std::uint64_t maps;
    std::array<float, kJointCount> position, stiffness;
  };
  void write_rows();
  std::FILE* record_ = nullptr;
  std::unique_ptr<core::SpscRing<Row>> rows_;
  std::thread writer_;
  std::atomic<bool> writing_{false};
  LolaServerStats stats_;
};

}  // namespace sketchbot::hal::nao::sim
