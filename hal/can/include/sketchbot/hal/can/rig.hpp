// One CAN rig: everything a CAN backend stands on besides its protocol. The transport (the
// in-process bus, or a SocketCAN interface such as can0 or vcan0), the optional simulated
// peers on it (the MIT actuators, the CiA 402 drives) with their own thread on an interface,
// and a candump recording of the host's traffic. The MIT and CiA 402 backends plug their
// protocol into its host() transport; a new CAN protocol brings a codec, a backend, a settings
// reader and its registry row, and reuses the rig.
//
//   bus "inprocess": the peer is attached to an InProcessBus and answers within the host's
//                    send, on the loop's clock (lock-step under a virtual clock);
//   bus <iface>:     the host on a socket of its own; the peer, when there is one, on another,
//                    served by a thread of the rig, on the monotonic clock: real kernel CAN in
//                    one process.
// Start-up and shutdown code (allocates, starts and joins threads); host() is what the hard
// loop uses.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "sketchbot/core/result.hpp"
#include "sketchbot/hal/can/inprocess_bus.hpp"
#include "sketchbot/hal/can/peer.hpp"
#include "sketchbot/hal/can/recorder.hpp"
#include "sketchbot/hal/can/socketcan_transport.hpp"
#include "sketchbot/hal/clock.hpp"

namespace sketchbot::hal::can {

struct RigOptions {
  std::string owner = "can";      ///< the backend's name, for messages
  std::string bus = "inprocess";  ///< the in-process bus, or a CAN interface
  std::string record_candump;     ///< "" = no traffic log
  /// The peer thread's receive timeout on an interface: its timers run at least this often.
  std::int64_t peer_wait_ns = 1'000'000;
};

class Rig {
 public:
  /// `clock` is the loop's: it stamps the recording and, on the in-process bus, is the peer's
  /// time. It must outlive the rig.
  Rig(RigOptions options, const Clock& clock);
  ~Rig();
  Rig(const Rig&) = delete;
  Rig& operator=(const Rig&) = delete;

  [[nodiscard]] bool inprocess() const noexcept { return opt_.bus == "inprocess"; }
  /// The clock a simulated peer runs on (build it with this before open()): the loop's on
  /// the in-process bus, the monotonic clock on an interface.
  [[nodiscard]] const Clock& peer_clock() const noexcept;

  /// Opens the host's transport, which receives `host_filters` and error frames, with `peer`
  /// (optional; it must outlive the rig) on the bus, then the recording, then powers the peer
  /// on and, on an interface, starts its thread. The in-process bus needs a peer: nothing else
  /// is on it.
  Result<> open(const std::vector<Filter>& host_filters, SimulatedPeer* peer);
  /// After open(): what the backend sends and receives on.
  [[nodiscard]] Transport& host() noexcept { return *host_; }
  /// What a backend waiting for an answer calls while it waits: the peer's timers on the
  /// in-process bus (nothing else runs them), empty elsewhere.
  [[nodiscard]] std::function<void()> idle() const;
  /// Stops the peer's thread, writes the recording, closes the sockets. Safe to call twice.
  void close() noexcept;

 private:
  RigOptions opt_;
  const Clock& clock_;
  MonotonicClock monotonic_;
  SimulatedPeer* peer_ = nullptr;
  std::unique_ptr<InProcessBus> bus_;
  SocketCanTransport host_socket_, peer_socket_;
  std::unique_ptr<CandumpRecorder> recorder_;
  std::unique_ptr<RecordingTransport> recording_;
  Transport* host_ = nullptr;
  std::thread peer_thread_;
  std::atomic<bool> stop_{false};
};

}  // namespace sketchbot::hal::can
