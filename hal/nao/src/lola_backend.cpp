#include "sketchbot/hal/nao/lola_backend.hpp"

#include "sketchbot/hal/nao/buttons.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace sketchbot::hal::nao {
namespace {

constexpr std::int64_t kLateNs = kLolaCycleNs * 3 / 2;  // a packet this late is missed

std::string us(std::int64_t ns) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0f", static_cast<double>(ns) / 1e3);
  return b;
}

}  // namespace

void LatencyHistogram::add(std::int64_t ns) noexcept {
  if (ns < 0) ns = 0;
  const auto bin = std::min<std::size_t>(static_cast<std::size_t>(ns / kBinNs), bins_.size() - 1);
  ++bins_[bin];
  ++count_;
  max_ = std::max(max_, ns);
}

std::int64_t LatencyHistogram::quantile_ns(double q) const noexcept {
  if (count_ == 0) return 0;
  const auto target = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < bins_.size(); ++i) {
    seen += bins_[i];
    if (seen >= std::max<std::uint64_t>(target, 1)) {
      return std::min(static_cast<std::int64_t>(i + 1) * kBinNs, max_);
    }
  }
  return max_;
}

LolaBackend::LolaBackend(LolaOptions options, Clock& clock)
    : opt_(std::move(options)), clock_(clock), arm_(opt_.arm), socket_(opt_.socket_path) {}

Result<> LolaBackend::configure() {
  if (clock_.is_virtual()) {
    return fail("lola: LoLA ticks in real time; run with the real clock (loop.clock: real)");
  }
  if (opt_.missed_packets_fault < 1) return fail("lola: missed_packets_fault must be >= 1");
  if (auto r = arm_.configure(); !r) return r;
  configured_ = true;
  return ok();
}

Status LolaBackend::next_packet() noexcept {
  const std::int64_t now = clock_.now_ns();
  // Due 1.5 cycles after the last packet; a caller that comes later than that still waits
  // half a cycle, since the next packet is then about to arrive.
  const std::int64_t deadline =
      have_body_ ? std::max(last_packet_ns_ + kLateNs, now + kLolaCycleNs / 2) : now + kLateNs;
  auto missed = [&]() noexcept {
    ++missed_;
    ++missed_in_row_;
    max_missed_in_row_ =
        std::max<std::uint64_t>(max_missed_in_row_, static_cast<std::uint64_t>(missed_in_row_));
    // The missed packet was due a cycle after the last one.
    last_packet_ns_ = have_body_ ? last_packet_ns_ + kLolaCycleNs : clock_.now_ns();
    if (missed_in_row_ >= opt_.missed_packets_fault) {
      if (fault_ == Fault::none) fault_ = Fault::missed;
      return Status::fault;
    }
    return Status::degraded;
  };
  for (;;) {
    if (!socket_.connected()) {
      if (socket_.connect()) {
        ++reconnects_;
      } else {
        const std::int64_t t = clock_.now_ns();
        if (t >= deadline) return missed();
        clock_.sleep_until_ns(std::min(deadline, t + 2'000'000));
        continue;
      }
    }
    const LolaSocket::Wait w = socket_.wait_packet(clock_, deadline);
    if (w == LolaSocket::Wait::timeout) return missed();
    if (w == LolaSocket::Wait::disconnected) {
      ++disconnects_;
      reply_owed_ = false;  // that packet's reader is gone
      continue;
    }
    break;
  }
  const std::int64_t t = clock_.now_ns();
  const ParseError e = parse_sensors(socket_.packet(), kLolaSensorPacketSize, sensors_);
  if (e) {
    ++bad_packets_;
    if (first_parse_error_.error == msgpack::Error::none) {
      first_parse_error_ = e;
      first_parse_error_packet_ = socket_.packets();
    }
    const Status s = missed();
    last_packet_ns_ = t;
    reply_owed_ = have_body_;  // keep LoLA fed with the last command
    return s;
  }
  body_.position = sensors_.position;
  body_.stiffness = sensors_.stiffness;
  body_.status = sensors_.status;
  body_.temperature = sensors_.temperature;
  body_.buttons = 0;
  for (const NaoButton& b : kNaoButtons)
    if (sensors_.touch[b.touch] > kPressedAbove)
      body_.buttons = static_cast<std::uint8_t>(body_.buttons | b.bit);
  previous_packet_ns_ = have_body_ ? last_packet_ns_ : t;
  last_packet_ns_ = t;
  have_body_ = true;
  missed_in_row_ = 0;
  reply_owed_ = true;
  if (arm_.check_temperature(body_) == Status::fault) {
    if (fault_ == Fault::none) fault_ = Fault::temperature;
    return Status::fault;
  }
  return Status::ok;
}

bool LolaBackend::reply(const BodyCommand& c, bool covering) noexcept {
  LolaActuators a{};
  a.position = c.position;
  a.stiffness = c.stiffness;
  const std::size_t n = pack_actuators(a, tx_.data(), tx_.size());
  reply_owed_ = false;
  last_ = c;
  if (n == 0 || !socket_.send(tx_.data(), n)) {
    ++failed_replies_;
    return false;
  }
  ++replies_;
  const std::int64_t late = clock_.now_ns() - last_packet_ns_;
  if (covering) {
    max_covering_ns_ = std::max(max_covering_ns_, late);
  } else {
    latency_.add(late);
  }
  return true;
}

Status LolaBackend::read(JointState& state) noexcept SKETCHBOT_NONBLOCKING {
  if (!configured_ || !have_body_) return Status::fault;
  if (reply_owed_) {
    ++covered_ticks_;  // a tick went by without write(): answer it with the last command
    reply(last_, true);
  }
  const Status s = next_packet();
  if (missed_in_row_ == 0 && s != Status::degraded) {
    const double dt = static_cast<double>(last_packet_ns_ - previous_packet_ns_) * 1e-9;
    arm_.measure(body_, dt, measured_);
    measured_.stamp_ns = static_cast<std::uint64_t>(last_packet_ns_);
  }
  // A missed packet gives the last measurement again (never the caller's untouched state).
  state = measured_;
  return s;
}

Status LolaBackend::write(const JointCommand& command) noexcept SKETCHBOT_NONBLOCKING {
  if (!configured_) return Status::fault;
  if (!reply_owed_) return Status::ok;  // this tick's packet was missed: nothing to answer
  const bool finite = arm_.compose(command, 1.0, body_, out_);
  const bool sent = reply(out_);
  if (!finite) {
    if (fault_ == Fault::none) fault_ = Fault::command;
    return Status::fault;
  }
  return sent ? Status::ok : Status::degraded;
}

Result<> LolaBackend::exchange_ramp(const BodyCommand& hold, double from, double to,
                                    const char* what, long n) {
  for (long k = 1; k <= n; ++k) {
    const double scale = from + (to - from) * static_cast<double>(k) / static_cast<double>(n);
    if (reply_owed_) {
      arm_.compose_hold(hold, scale, body_, out_);
      reply(out_);
    }
    const Status s = next_packet();
    if (s == Status::fault && fault_ == Fault::missed) {
      return fail(std::string("lola: ") + what + ": " + std::to_string(missed_in_row_) +
                  " packets missed in a row while ramping the stiffness");
    }
  }
  return ok();
}

Result<> LolaBackend::activate() {
  if (!configured_) return fail("lola: activate() before configure()");
  fault_ = Fault::none;
  missed_in_row_ = 0;
  have_body_ = false;
  reply_owed_ = false;
  const std::int64_t give_up = clock_.now_ns() + std::llround(opt_.connect_timeout_s * 1e9);
  while (!socket_.connect()) {
    if (clock_.now_ns() >= give_up) {
      return fail("lola: cannot connect to " + opt_.socket_path + ": " +
                  std::strerror(socket_.last_errno()) +
                  " (is LoLA running? On the robot it serves the socket only when "
                  "~/robocup.conf existed at boot)");
    }
    clock_.sleep_until_ns(clock_.now_ns() + 20'000'000);
  }
  // The first packet: a few cycles' grace for a server that has just accepted us.
  for (int i = 0; i < 100 && !have_body_; ++i) {
    missed_in_row_ = 0;
    (void)next_packet();
  }
  if (!have_body_) {
    return fail(
        "lola: connected to " + opt_.socket_path + " but no sensor packet parsed within 1.8 s" +
        (first_parse_error_ ? std::string(" (") + msgpack::to_string(first_parse_error_.error) +
                                  " at byte " + std::to_string(first_parse_error_.offset) + ")"
                            : std::string()));
  }
  missed_ = 0;
  if (fault_ == Fault::temperature) {
    return fail("lola: " + arm_.temperature_line() + "; not energising the arm");
  }
  arm_.capture_hold(body_);
  arm_.measure(body_, 0.0, measured_);
  measured_.stamp_ns = static_cast<std::uint64_t>(last_packet_ns_);
  BodyCommand hold;
  arm_.hold_here(body_, hold);
  if (auto r = exchange_ramp(hold, 0.0, 1.0, "activate", arm_.ramp_steps(kLolaCycleNs)); !r) {
    return r;
  }
  if (fault_ == Fault::temperature) {
    return fail("lola: " + arm_.temperature_line() + " during the stiffness ramp");
  }
  return ok();
}

Result<> LolaBackend::deactivate() {
  if (!configured_ || !have_body_) return ok();  // nothing was energised
  // A packet to answer first. The socket may be coming back (next_packet() reconnects), so
  // this waits up to a second, longer than a fault's missed count.
  const std::int64_t give_up = clock_.now_ns() + 1'000'000'000;
  while (!reply_owed_ && clock_.now_ns() < give_up) {
    missed_in_row_ = 0;
    (void)next_packet();
  }
  if (!reply_owed_) {
    return fail("lola: deactivate: no sensor packet from " + opt_.socket_path + " for 1 s" +
                (socket_.last_errno() != 0
                     ? std::string(" (") + std::strerror(socket_.last_errno()) + ")"
                     : std::string()) +
                "; the stiffness could not be ramped down: the robot keeps whatever LoLA does "
                "without a client");
  }
  missed_in_row_ = 0;
  // Set down, not dropped: at most ramp_down_from where it stands, then down to 0.
  BodyCommand hold = last_;
  arm_.cap_for_ramp_down(hold);
  if (auto r = exchange_ramp(hold, 1.0, 0.0, "deactivate", arm_.ramp_down_steps(kLolaCycleNs));
      !r) {
    return r;
  }
  // Limp: every joint at its measured position, stiffness 0, answering each packet until at
  // least kLimpReplies were sent and LoLA's packet reports every joint's stiffness at 0 (what
  // it applies, after the servos' delay): sent is not done. A stall (missed packets: under
  // load, a CPU the scheduler gave to other work for 50 ms) is waited out, up to a second.
  constexpr int kLimpReplies = 3;
  constexpr float kLimp = 1e-3f;
  int sent = 0;
  limp_packets_ = 0;
  const std::int64_t limp_until = clock_.now_ns() + 1'000'000'000;
  for (;;) {
    if (reply_owed_) {
      NaoArm::compose_limp(body_, out_);
      if (reply(out_)) ++sent;
    }
    std::size_t stiff = 0;  // the stiffest joint of the newest packet
    for (std::size_t i = 1; i < kJointCount; ++i) {
      if (body_.stiffness[i] > body_.stiffness[stiff]) stiff = i;
    }
    if (sent >= kLimpReplies && body_.stiffness[stiff] <= kLimp) return ok();
    if (clock_.now_ns() >= limp_until) {
      return fail("lola: deactivate: after " + std::to_string(sent) +
                  " limp commands in 1 s, LoLA still reports " + std::string(kJointNames[stiff]) +
                  " at stiffness " + std::to_string(body_.stiffness[stiff]) + " (" +
                  std::to_string(missed_in_row_) + " packets missed in a row)");
    }
    missed_in_row_ = 0;
    (void)next_packet();
    ++limp_packets_;
  }
}

void LolaBackend::close() noexcept {
  socket_.disconnect();
  configured_ = false;
}

BackendReport LolaBackend::report() const {
  BackendReport r;
  switch (fault_) {
    case Fault::none:
      break;
    case Fault::missed:
      r.fault = "lola: " + std::to_string(opt_.missed_packets_fault) +
                " LoLA packets missed in a row (no sensor data for " +
                std::to_string(opt_.missed_packets_fault * 12) + " ms)";
      if (socket_.last_errno() != 0) {
        r.fault += "; the socket: " + std::string(std::strerror(socket_.last_errno()));
      }
      break;
    case Fault::temperature:
      r.fault = "lola: " + arm_.temperature_line();
      break;
    case Fault::command:
      r.fault =
          "lola: a command held a NaN or an infinity; the arm was held where it stood at the "
          "fault-hold stiffness, then ramped down";
      break;
  }
  r.lines.push_back("lola: " + opt_.socket_path + ": " + std::to_string(socket_.packets()) +
                    " packets, " + std::to_string(missed_) + " missed (at most " +
                    std::to_string(max_missed_in_row_) + " in a row), " +
                    std::to_string(socket_.stale()) + " stale, " + std::to_string(bad_packets_) +
                    " unparsable, " + std::to_string(reconnects_) + " reconnects");
  r.lines.push_back("lola: reply latency p50 " + us(latency_.quantile_ns(0.5)) + " us, p99 " +
                    us(latency_.quantile_ns(0.99)) + " us, max " + us(latency_.max_ns()) +
                    " us over " + std::to_string(latency_.count()) +
                    " replies of the loop and the ramps (the cycle is 12 ms); " +
                    std::to_string(covered_ticks_) + " ticks without write() answered with the " +
                    "last command, the latest " + us(max_covering_ns_) + " us after its packet");
  if (first_parse_error_) {
    r.lines.push_back("lola: first unparsable packet (#" +
                      std::to_string(first_parse_error_packet_) +
                      "): " + msgpack::to_string(first_parse_error_.error) + " at byte " +
                      std::to_string(first_parse_error_.offset) +
                      (first_parse_error_.key ? std::string(" (") + first_parse_error_.key + ")"
                                              : std::string()));
  }
  r.lines.push_back("lola: " + arm_.temperature_line());
  auto d = [](auto v) { return static_cast<double>(v); };
  r.counters = {{"packets", d(socket_.packets())},
                {"missed_packets", d(missed_)},
                {"max_missed_in_row", d(max_missed_in_row_)},
                {"stale_packets", d(socket_.stale())},
                {"unparsable_packets", d(bad_packets_)},
                {"reconnects", d(reconnects_)},
                {"disconnects", d(disconnects_)},
                {"replies", d(replies_)},
                {"failed_replies", d(failed_replies_)},
                {"send_blocked", d(socket_.send_blocked())},
                {"covered_ticks", d(covered_ticks_)},
                {"limp_packets", d(limp_packets_)},
                {"very_hot_ticks", d(arm_.very_hot_ticks())},
                {"reply_latency_p50_us", d(latency_.quantile_ns(0.5)) / 1e3},
                {"reply_latency_p99_us", d(latency_.quantile_ns(0.99)) / 1e3},
                {"reply_latency_max_us", d(latency_.max_ns()) / 1e3},
                {"covering_reply_max_us", d(max_covering_ns_) / 1e3}};
  return r;
}

}  // namespace sketchbot::hal::nao
