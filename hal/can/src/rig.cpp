#include "sketchbot/hal/can/rig.hpp"

#include <utility>

namespace sketchbot::hal::can {

Rig::Rig(RigOptions options, const Clock& clock) : opt_(std::move(options)), clock_(clock) {}

Rig::~Rig() {
  close();
}

const Clock& Rig::peer_clock() const noexcept {
  return inprocess() ? clock_ : static_cast<const Clock&>(monotonic_);
}

Result<> Rig::open(const std::vector<Filter>& host_filters, SimulatedPeer* peer) {
  close();
  if (inprocess() && peer == nullptr) {
    return fail(opt_.owner + ": the in-process bus has no devices on it but simulated ones");
  }
  peer_ = peer;
  if (inprocess()) {
    bus_ = std::make_unique<InProcessBus>(clock_, "inprocess");
    const std::vector<Filter> listen = peer->listen_filters();
    peer->connect(bus_->attach(listen, false, peer));
    host_ = &bus_->attach(host_filters, true);
  } else {
    if (peer != nullptr) {
      if (Result<> r = peer_socket_.open(opt_.bus, peer->listen_filters(), 0); !r.ok()) return r;
      peer->connect(peer_socket_);
    }
    if (Result<> r = host_socket_.open(opt_.bus, host_filters); !r.ok()) return r;
    host_ = &host_socket_;
  }
  if (!opt_.record_candump.empty()) {
    recorder_ = std::make_unique<CandumpRecorder>();
    if (Result<> r = recorder_->open(opt_.record_candump, host_->name()); !r.ok()) return r;
    recording_ = std::make_unique<RecordingTransport>(*host_, *recorder_, clock_);
    host_ = recording_.get();
  }
  if (peer != nullptr) peer->power_on();
  if (peer != nullptr && !inprocess()) {
    stop_ = false;
    peer_thread_ = std::thread([this] {
      RxFrame rx;
      while (!stop_.load(std::memory_order_acquire)) {
        if (peer_socket_.receive(rx, opt_.peer_wait_ns) == RxStatus::frame) peer_->on_frame(rx);
        peer_->poll();
      }
    });
  }
  return ok();
}

std::function<void()> Rig::idle() const {
  if (!inprocess() || peer_ == nullptr) return {};
  SimulatedPeer* p = peer_;
  return [p] { p->poll(); };
}

void Rig::close() noexcept {
  stop_.store(true, std::memory_order_release);
  if (peer_thread_.joinable()) peer_thread_.join();
  if (recorder_) recorder_->close();
  recording_.reset();
  recorder_.reset();
  host_socket_.close();
  peer_socket_.close();
  bus_.reset();
  host_ = nullptr;
  peer_ = nullptr;
}

}  // namespace sketchbot::hal::can
