#include "sketchbot/hal/nao/sim/lola_server.hpp"
#include "sketchbot/core/json_writer.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>

namespace sketchbot::hal::nao::sim {
namespace {

std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void sleep_until(std::int64_t t) {
  timespec ts{static_cast<time_t>(t / 1'000'000'000), static_cast<long>(t % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

void copy_string(std::array<char, 24>& dst, const char* s) {
  std::strncpy(dst.data(), s, dst.size() - 1);
  dst[dst.size() - 1] = '\0';
}

}  // namespace

LolaServer::LolaServer(LolaServerOptions o) : o_(std::move(o)), plant_(o_.plant), rx_(65536) {
  // What the robot says about itself: 20/5/20/5 characters, as on a V6.
  copy_string(sensors_.robot_config[0], "SKETCHBOT-SIM-BODY-1");
  copy_string(sensors_.robot_config[1], "6.0.0");
  copy_string(sensors_.robot_config[2], "SKETCHBOT-SIM-HEAD-1");
  copy_string(sensors_.robot_config[3], "6.0.0");
  sensors_.battery = {0.9f, 0.0f, -1.2f, 30.0f};
  sensors_.accelerometer = {0.0f, 0.0f, -9.81f};
  for (std::size_t i = 0; i < kJointCount; ++i) {
    received_.position[i] = static_cast<float>(o_.plant.initial_rad[i]);
  }
}

LolaServer::~LolaServer() {
  if (writer_.joinable()) {
    writing_.store(false);
    writer_.join();
  }
  drop_client();
  if (listen_fd_ >= 0) {
    ::close(listen_fd_);
    ::unlink(o_.socket_path.c_str());
  }
  if (record_ != nullptr) std::fclose(record_);
}

Result<> LolaServer::open() {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (o_.socket_path.empty() || o_.socket_path.size() >= sizeof addr.sun_path) {
    return fail("sketch-lola-sim: socket path '" + o_.socket_path + "' is empty or longer than " +
                std::to_string(sizeof addr.sun_path - 1) + " bytes");
  }
  std::memcpy(addr.sun_path, o_.socket_path.c_str(), o_.socket_path.size() + 1);
  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) return fail(std::string("sketch-lola-sim: socket: ") + std::strerror(errno));
  ::unlink(o_.socket_path.c_str());  // a stale file from an earlier run
  if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 ||
      ::listen(listen_fd_, 1) != 0) {
    const int e = errno;
    ::close(listen_fd_);
    listen_fd_ = -1;
    return fail("sketch-lola-sim: " + o_.socket_path + ": " + std::strerror(e));
  }
  if (!o_.record_path.empty()) {
    record_ = std::fopen(o_.record_path.c_str(), "w");
    if (record_ == nullptr) {
      return fail("sketch-lola-sim: " + o_.record_path + ": " + std::strerror(errno));
    }
    std::fputs("tick,t_s,client,reply,maps", record_);
    for (const char* what : {"Position", "Stiffness"}) {
      for (std::string_view n : kJointNames) {
        std::fprintf(record_, ",%s_%.*s", what, static_cast<int>(n.size()), n.data());
      }
    }
    std::fputc('\n', record_);
    rows_ = std::make_unique<core::SpscRing<Row>>(1 << 14);  // about 3 minutes of cycles
    writing_.store(true);
    writer_ = std::thread([this] { write_rows(); });
  }
  return ok();
}

void LolaServer::write_rows() {
  Row r{};
  for (;;) {
    const bool more = writing_.load();
    bool any = false;
    while (rows_->pop(r)) {
      any = true;
      std::fprintf(record_, "%lld,%.3f,%d,%d,%llu", static_cast<long long>(r.tick),
                   static_cast<double>(r.tick) * 0.012, r.client ? 1 : 0, r.reply ? 1 : 0,
                   static_cast<unsigned long long>(r.maps));
      for (float v : r.position) std::fprintf(record_, ",%.6f", static_cast<double>(v));
      for (float v : r.stiffness) std::fprintf(record_, ",%.4f", static_cast<double>(v));
      std::fputc('\n', record_);
    }
    if (!more) break;  // drained after the last push
    if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::fflush(record_);
}

void LolaServer::accept_client(std::int64_t /*now_ns*/) {
  const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
  if (fd < 0) return;
  client_fd_ = fd;
  had_client_ = true;
  ignored_ = false;
  rx_len_ = 0;
  replied_ = false;
  ++stats_.clients;
}

void LolaServer::drop_client() {
  if (client_fd_ >= 0) ::close(client_fd_);
  client_fd_ = -1;
  rx_len_ = 0;
}

void LolaServer::read_client() {
  for (;;) {
    if (rx_len_ == rx_.size()) {
      ++stats_.garbage;
      if (stats_.garbage_message.empty()) {
        stats_.garbage_message = "a map longer than " + std::to_string(rx_.size()) + " bytes";
      }
      drop_client();
      return;
    }
    const ssize_t n = ::recv(client_fd_, rx_.data() + rx_len_, rx_.size() - rx_len_, MSG_DONTWAIT);
    if (n > 0) {
      rx_len_ += static_cast<std::size_t>(n);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      break;
    } else {
      drop_client();  // closed, or failed
      return;
    }
    // Every complete map so far; a map still arriving waits for its rest.
    std::size_t used = 0;
    while (used < rx_len_) {
      std::size_t consumed = 0;
      const ParseError e = parse_actuators(rx_.data() + used, rx_len_ - used, received_, consumed);
      if (e.error == msgpack::Error::truncated) break;
      if (e) {
        ++stats_.garbage;
        if (stats_.garbage_message.empty()) {
          stats_.garbage_message = std::string(msgpack::to_string(e.error)) + " at byte " +
                                   std::to_string(used + e.offset) + " of the stream" +
                                   (e.key ? std::string(" (") + e.key + ")" : std::string());
        }
        drop_client();
        return;
      }
      used += consumed;
      ++stats_.maps;
      if (!ignored_) replied_ = true;
    }
    std::memmove(rx_.data(), rx_.data() + used, rx_len_ - used);
    rx_len_ -= used;
  }
}

void LolaServer::send_packet(std::int64_t packet, std::int64_t /*now_ns*/) {
  if (ignored_) return;  // silent until the client reconnects
  const std::uint8_t down = pressed_at(
      o_.presses, static_cast<double>(packet) * static_cast<double>(kLolaCycleNs) * 1e-9);
  for (const NaoButton& b : kNaoButtons)
    sensors_.touch[b.touch] = (down & b.bit) != 0 ? 1.0f : 0.0f;
  for (std::size_t i = 0; i < kJointCount; ++i) {
    sensors_.position[i] = plant_.measured(i);
    sensors_.stiffness[i] = plant_.applied_stiffness(i);
    sensors_.status[i] = plant_.temperature_status(i);
    sensors_.temperature[i] = static_cast<float>(plant_.temperature_c(i));
    sensors_.current[i] = static_cast<float>(plant_.current_a(i));
  }
  const std::size_t n = pack_sensors(sensors_, tx_.data(), tx_.size());
  if (n != kLolaSensorPacketSize) return;  // cannot happen with our strings; never send a bad one
  const ssize_t k = ::send(client_fd_, tx_.data(), n, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (k == static_cast<ssize_t>(n)) {
    ++stats_.packets;
    return;
  }
  if (k >= 0 || errno == EAGAIN || errno == EWOULDBLOCK) {
    // The client stopped reading and its socket is full (or took part of a packet): from here
    // the stream is broken, and LoLA ignores such a client until it reconnects, leaving the
    // socket open and silent (rUNSWift's LoLAEffector): no EOF tells the client.
    ignored_ = true;
    ++stats_.ignored;
    return;
  }
  drop_client();
}

void LolaServer::run(const std::atomic<bool>& stop) {
  std::int64_t next = mono_ns();
  std::int64_t tick = 0;  // from the first client's accept
  std::int64_t left_at = -1;
  const LolaFaults& f = o_.faults;
  while (!stop.load(std::memory_order_relaxed)) {
    sleep_until(next);
    const std::int64_t now = mono_ns();
    bool fresh = false;
    if (client_fd_ < 0 && now >= down_until_ns_) {
      accept_client(now);
      fresh = client_fd_ >= 0;
    }
    const bool counting = had_client_;
    if (client_fd_ >= 0) read_client();
    // What arrived since the last packet answers it; nothing is a late reply.
    const bool lost = counting && tick > 0 && f.lose.contains(tick - 1);
    if (lost && replied_) ++stats_.lost;
    const bool reply = client_fd_ >= 0 && replied_ && !fresh && !lost;
    if (reply) {
      plant_.command(received_.position, received_.stiffness);
      ++stats_.replies;
    } else if (counting && !fresh) {
      if (client_fd_ >= 0) ++stats_.late;
      // Without a client nobody commands the body: it goes limp whatever the policy.
      if (o_.late_policy == LatePolicy::limp || client_fd_ < 0) {
        std::array<float, kJointCount> q{}, zero{};
        for (std::size_t i = 0; i < kJointCount; ++i) q[i] = plant_.measured(i);
        plant_.command(q, zero);
      }
    }
    if (rows_ && counting) {
      const Row row{tick,        client_fd_ >= 0,    reply,
                    stats_.maps, received_.position, received_.stiffness};
      if (!rows_->push(row)) ++stats_.record_dropped;
    }
    replied_ = false;
    plant_.step(kLolaCycleNs * 1e-9);
    for (std::size_t k : Plant::arm_index()) {
      const double tc = plant_.temperature_c(k);
      if (tc > stats_.max_temperature_c) {
        stats_.max_temperature_c = tc;
        stats_.hottest_joint = static_cast<int>(k);
      }
      stats_.max_temperature_status =
          std::max<int>(stats_.max_temperature_status, plant_.temperature_status(k));
    }
    for (const TemperatureFault& t : f.temperature) {
      if (counting && tick >= t.from_packet && t.joint >= 0) {
        plant_.status[static_cast<std::size_t>(t.joint)] = static_cast<std::uint8_t>(t.status);
      }
    }
    if (client_fd_ >= 0) {
      if (counting && f.drop.contains(tick)) {
        ++stats_.dropped;
      } else {
        if (counting && f.late.contains(tick) && f.late_ms > 0) {
          ++stats_.delayed;
          sleep_until(now + static_cast<std::int64_t>(f.late_ms * 1e6));
        }
        send_packet(tick, now);
      }
      if (counting && tick == f.disconnect_at) {
        drop_client();
        down_until_ns_ = now + static_cast<std::int64_t>(f.disconnect_down_s * 1e9);
      }
    }
    if (counting) ++tick;
    if (o_.max_packets > 0 && tick >= o_.max_packets) break;
    if (had_client_ && client_fd_ < 0) {
      if (left_at < 0) left_at = now;
      // A client gets a second (after any down time) to come back before the server leaves.
      if (o_.exit_when_client_leaves && now >= down_until_ns_ && now - left_at > 1'000'000'000) {
        break;
      }
    } else {
      left_at = -1;
    }
    ticks_run_.fetch_add(1, std::memory_order_release);
    next += kLolaCycleNs;
    const std::int64_t after = mono_ns();
    while (next < after) {  // a tick that passed while we were late is skipped, not sent late
      next += kLolaCycleNs;
      ++stats_.overruns;
    }
  }
  for (std::size_t i = 0; i < kJointCount; ++i) {
    stats_.final_stiffness[i] = plant_.applied_stiffness(i);
    stats_.final_position[i] = plant_.measured(i);
  }
  stats_.final_tip_height_m =
      o_.plant.table.present ? plant_.tool_point_m()[2] - o_.plant.table.z_m : std::nan("");
  stats_.max_strike_m_s = plant_.max_strike_speed_m_s();
  stats_.table_contacts = plant_.table_contacts();
  if (writer_.joinable()) {
    writing_.store(false);
    writer_.join();
  }
}

std::string LolaServer::stats_json() const {
  const LolaServerStats& s = stats_;
  JsonWriter j;
  j.begin_object();
  j.field("packets", s.packets).field("replies", s.replies).field("late_replies", s.late);
  j.field("maps", s.maps).field("garbage", s.garbage).field("clients", s.clients);
  j.field("dropped_packets", s.dropped).field("delayed_packets", s.delayed);
  j.field("ignored", s.ignored).field("overruns", s.overruns).field("lost_replies", s.lost);
  j.field("record_dropped", s.record_dropped);
  j.field("garbage_message", s.garbage_message);
  if (std::isfinite(s.final_tip_height_m)) {
    j.field_fixed("final_tip_height_m", s.final_tip_height_m, 4);
  }
  j.field_fixed("max_strike_m_s", s.max_strike_m_s, 4);
  j.field("table_contacts", s.table_contacts);
  j.field_fixed("max_temperature_c", s.max_temperature_c, 2);
  j.field("hottest_joint", s.hottest_joint >= 0
                               ? std::string(kJointNames[static_cast<std::size_t>(s.hottest_joint)])
                               : std::string("none"));
  j.field("max_temperature_status", s.max_temperature_status);
  // Every joint's final value, by name.
  auto per_joint = [&](std::string_view key, const std::array<float, kJointCount>& v, int digits) {
    j.key(key).begin_object();
    for (std::size_t i = 0; i < kJointCount; ++i) {
      j.field_fixed(kJointNames[i], static_cast<double>(v[i]), digits);
    }
    j.end_object();
  };
  per_joint("final_stiffness", s.final_stiffness, 4);
  per_joint("final_position", s.final_position, 5);
  j.end_object();
  return j.str();
}

}  // namespace sketchbot::hal::nao::sim
