#include "sketchbot/hal/can/inprocess_bus.hpp"

namespace sketchbot::hal::can {

InProcessBus::InProcessBus(const Clock& clock, std::string name)
    : clock_(clock), name_(std::move(name)) {}

InProcessEndpoint& InProcessBus::attach(std::span<const Filter> filters, bool errors,
                                        FrameListener* listener) {
  endpoints_.push_back(std::unique_ptr<InProcessEndpoint>(new InProcessEndpoint(
      *this, std::vector<Filter>(filters.begin(), filters.end()), errors, listener)));
  return *endpoints_.back();
}

void InProcessBus::broadcast(const InProcessEndpoint& from, const Frame& f) noexcept {
  if (wire_count_ == kWireCapacity) {
    ++wire_overflows_;
    return;
  }
  wire_[(wire_head_ + wire_count_) % kWireCapacity] = Queued{&from, f};
  ++wire_count_;
  if (dispatching_) return;  // delivered after the frame being delivered now
  dispatching_ = true;
  // One send and the answers it causes; listeners answering each other without end (CAN has
  // no such loop) are cut after a bound and the rest counted as dropped.
  std::size_t delivered = 0;
  while (wire_count_ > 0) {
    if (++delivered > kMaxFramesPerSend) {
      wire_overflows_ += wire_count_;
      wire_count_ = 0;
      break;
    }
    const Queued q = wire_[wire_head_];
    wire_head_ = (wire_head_ + 1) % kWireCapacity;
    --wire_count_;
    const RxFrame rx{q.frame, clock_.now_ns()};
    for (auto& ep : endpoints_) {
      if (ep.get() != q.from && ep->accepts(q.frame)) ep->deliver(rx);
    }
  }
  dispatching_ = false;
}

InProcessEndpoint::InProcessEndpoint(InProcessBus& bus, std::vector<Filter> filters, bool errors,
                                     FrameListener* listener)
    : bus_(bus), filters_(std::move(filters)), errors_(errors), listener_(listener) {}

std::string_view InProcessEndpoint::name() const noexcept {
  return bus_.name();
}

bool InProcessEndpoint::accepts(const Frame& f) const noexcept {
  if (is_error(f)) return errors_;
  if (filters_.empty()) return true;
  for (const Filter& flt : filters_) {
    if ((f.can_id & flt.mask) == (flt.id & flt.mask)) return true;
  }
  return false;
}

void InProcessEndpoint::deliver(const RxFrame& f) noexcept {
  if (listener_ != nullptr) {
    ++stats_.rx_frames;
    if (is_error(f.frame)) ++stats_.error_frames;
    listener_->on_frame(f);
    return;
  }
  if (count_ == kQueueCapacity) {
    ++stats_.kernel_drops;
    return;
  }
  queue_[(head_ + count_) % kQueueCapacity] = f;
  ++count_;
}

TxStatus InProcessEndpoint::send(const Frame& f) noexcept {
  if (f.len > CAN_MAX_DLEN) {
    ++stats_.tx_errors;
    return TxStatus::error;
  }
  ++stats_.tx_frames;
  bus_.broadcast(*this, f);
  return TxStatus::ok;
}

RxStatus InProcessEndpoint::receive(RxFrame& out, std::int64_t /*timeout_ns*/) noexcept {
  if (count_ == 0) return RxStatus::timeout;
  out = queue_[head_];
  head_ = (head_ + 1) % kQueueCapacity;
  --count_;
  ++stats_.rx_frames;
  if (is_error(out.frame)) ++stats_.error_frames;
  return RxStatus::frame;
}

}  // namespace sketchbot::hal::can
