#include "sketchbot/hal/canopen/sdo_client.hpp"

#include <cstdio>

namespace sketchbot::hal::canopen {

SdoClient::SdoClient(can::Transport& t, const Clock& clock, std::int64_t timeout_ns,
                     FrameSink other)
    : tx_(t), clock_(clock), timeout_ns_(timeout_ns), other_(std::move(other)) {}

std::string SdoClient::where(std::uint8_t node, ObjectAddress o, std::string_view what,
                             const char* verb) const {
  char b[64];
  std::snprintf(b, sizeof b, "node %u: SDO %s 0x%04X:%02X", node, verb, o.index, o.sub);
  std::string s = b;
  if (!what.empty()) s += " (" + std::string(what) + ")";
  return s;
}

SdoClient::Reply SdoClient::exchange(std::uint8_t node, const can::Frame& request) {
  Reply r;
  if (tx_.send(request) != can::TxStatus::ok) return r;
  const std::int64_t deadline = clock_.now_ns() + timeout_ns_;
  can::RxFrame rx;
  while (true) {
    const std::int64_t left = deadline - clock_.now_ns();
    if (tx_.receive(rx, left > 0 ? left : 0) != can::RxStatus::frame) break;
    if (!can::is_error(rx.frame) && can::frame_id(rx.frame) == sdo_response_id(node)) {
      r.msg = decode_sdo_response(rx.frame);
      r.ok = true;
      return r;
    }
    if (other_) other_(rx);
    if (left <= 0) break;
  }
  ++stats_.timeouts;
  // Tell the server the transfer is over, so it does not wait for the rest.
  (void)tx_.send(sdo_abort(node, current_, abort_code::timeout, false));
  return r;
}

Error SdoClient::failed(const std::string& at, const Reply& r) {
  if (!r.ok) {
    char b[48];
    std::snprintf(b, sizeof b, ": no answer within %lld ms",
                  static_cast<long long>(timeout_ns_ / 1'000'000));
    return fail(at + b);
  }
  if (r.msg.kind == SdoKind::abort) {
    ++stats_.aborts_received;
    last_abort_ = r.msg.abort_code;
    return fail(at + ": aborted by the drive: " + abort_text(r.msg.abort_code));
  }
  (void)tx_.send(sdo_abort(current_node_, current_, abort_code::bad_command, false));
  return fail(at + ": unexpected SDO answer (command byte not the expected response)");
}

Result<> SdoClient::download(std::uint8_t node, ObjectAddress o, std::span<const std::uint8_t> data,
                             std::string_view what) {
  if (data.size() > 4 || data.empty()) return download_segmented(node, o, data, what);
  ++stats_.transfers;
  current_ = o;
  current_node_ = node;
  last_abort_ = 0;
  const std::string at = where(node, o, what, "write");
  const Reply r = exchange(node, sdo_download_expedited(node, o, data));
  if (!r.ok || r.msg.kind != SdoKind::download_initiate_ack) {
    return failed(at, r);
  }
  if (r.msg.object.index != o.index || r.msg.object.sub != o.sub) {
    return fail(at + ": the drive acknowledged another object");
  }
  return ok();
}

Result<> SdoClient::download_segmented(std::uint8_t node, ObjectAddress o,
                                       std::span<const std::uint8_t> data, std::string_view what) {
  ++stats_.transfers;
  current_ = o;
  current_node_ = node;
  last_abort_ = 0;
  const std::string at = where(node, o, what, "write");
  Reply r = exchange(node, sdo_download_initiate(node, o, static_cast<std::uint32_t>(data.size())));
  if (!r.ok || r.msg.kind != SdoKind::download_initiate_ack) {
    return failed(at, r);
  }
  bool toggle = false;
  std::size_t pos = 0;
  do {
    const std::size_t n = data.size() - pos < 7 ? data.size() - pos : 7;
    const bool last = pos + n == data.size();
    r = exchange(node, sdo_download_segment(node, toggle, data.subspan(pos, n), last));
    ++stats_.segments;
    if (!r.ok || r.msg.kind != SdoKind::download_segment_ack) {
      return failed(at, r);
    }
    if (r.msg.toggle != toggle) {
      (void)tx_.send(sdo_abort(node, o, abort_code::toggle_bit, false));
      return fail(at + ": the drive's toggle bit did not alternate");
    }
    toggle = !toggle;
    pos += n;
  } while (pos < data.size());
  return ok();
}

Result<std::vector<std::uint8_t>> SdoClient::upload(std::uint8_t node, ObjectAddress o,
                                                    std::string_view what) {
  ++stats_.transfers;
  current_ = o;
  current_node_ = node;
  last_abort_ = 0;
  const std::string at = where(node, o, what, "read");
  Reply r = exchange(node, sdo_upload_initiate(node, o));
  if (!r.ok || r.msg.kind != SdoKind::upload_initiate_response) {
    return failed(at, r);
  }
  if (r.msg.object.index != o.index || r.msg.object.sub != o.sub) {
    // A reply for another object (a drive's bug, or a stale answer) is not this value.
    (void)tx_.send(sdo_abort(node, o, abort_code::bad_command, false));
    char b[64];
    std::snprintf(b, sizeof b, ": the drive answered for 0x%04X:%02X", r.msg.object.index,
                  r.msg.object.sub);
    return fail(at + b);
  }
  if (r.msg.expedited) {
    return std::vector<std::uint8_t>(r.msg.data, r.msg.data + r.msg.length);
  }
  const bool announced = r.msg.size_indicated;
  const std::uint32_t size = r.msg.size;
  constexpr std::uint32_t kMaxUpload = 4096;  // our objects are small; a runaway is refused
  if (announced && size > kMaxUpload) {
    (void)tx_.send(sdo_abort(node, o, abort_code::out_of_memory, false));
    return fail(at + ": the drive announces " + std::to_string(size) + " bytes, more than the " +
                std::to_string(kMaxUpload) + " we read");
  }
  std::vector<std::uint8_t> out;
  bool toggle = false;
  while (true) {
    r = exchange(node, sdo_upload_segment_request(node, toggle));
    ++stats_.segments;
    if (!r.ok || r.msg.kind != SdoKind::upload_segment) {
      return failed(at, r);
    }
    if (r.msg.toggle != toggle) {
      (void)tx_.send(sdo_abort(node, o, abort_code::toggle_bit, false));
      return fail(at + ": the drive's toggle bit did not alternate");
    }
    out.insert(out.end(), r.msg.data, r.msg.data + r.msg.length);
    if (out.size() > kMaxUpload) {
      (void)tx_.send(sdo_abort(node, o, abort_code::out_of_memory, false));
      return fail(at + ": more than " + std::to_string(kMaxUpload) + " bytes");
    }
    if (r.msg.last) break;
    toggle = !toggle;
  }
  if (announced && out.size() != size) {
    return fail(at + ": the drive announced " + std::to_string(size) + " bytes and sent " +
                std::to_string(out.size()));
  }
  return out;
}

Result<> SdoClient::write(std::uint8_t node, ObjectAddress o, std::uint32_t value,
                          std::size_t bytes, std::string_view what) {
  std::uint8_t b[4];
  put_le(b, value, bytes);
  return download(node, o, std::span<const std::uint8_t>(b, bytes), what);
}

Result<std::uint32_t> SdoClient::read(std::uint8_t node, ObjectAddress o, std::size_t bytes,
                                      std::string_view what) {
  auto r = upload(node, o, what);
  if (!r.ok()) return Error{r.error()};
  if (r->size() != bytes) {
    return fail(where(node, o, what, "read") + ": " + std::to_string(r->size()) +
                " bytes where the object has " + std::to_string(bytes));
  }
  return get_le(r->data(), bytes);
}

Result<> SdoClient::write_checked(std::uint8_t node, ObjectAddress o, std::uint32_t value,
                                  std::size_t bytes, std::string_view what) {
  if (Result<> w = write(node, o, value, bytes, what); !w.ok()) return w;
  auto r = read(node, o, bytes, what);
  if (!r.ok()) return Error{r.error()};
  if (*r != value) {
    char b[96];
    std::snprintf(b, sizeof b, ": wrote 0x%X, the drive kept 0x%X", value, *r);
    return fail(where(node, o, what, "write") + b);
  }
  return ok();
}

}  // namespace sketchbot::hal::canopen
