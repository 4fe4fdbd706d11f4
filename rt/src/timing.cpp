#include "sketchbot/rt/timing.hpp"

#include <cstdio>

#include "sketchbot/rt/run_stats.hpp"

namespace sketchbot::rt {

double Histogram::percentile_us(double p) const noexcept {
  if (count_ == 0) return 0;
  const double target = p * static_cast<double>(count_);
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < bins_.size(); ++i) {
    seen += bins_[i];
    if (static_cast<double>(seen) >= target) {
      if (i == bins_.size() - 1) return static_cast<double>(max_ns_) / 1000.0;
      return static_cast<double>(i + 1);
    }
  }
  return static_cast<double>(max_ns_) / 1000.0;
}

namespace {
std::string line(const char* name, const Histogram& h) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%-13s min %8.1f  avg %8.1f  p50 %6.0f  p99 %6.0f  p99.9 %6.0f  max %8.1f us\n",
                name, static_cast<double>(h.min_ns()) / 1000.0, h.avg_ns() / 1000.0,
                h.percentile_us(0.5), h.percentile_us(0.99), h.percentile_us(0.999),
                static_cast<double>(h.max_ns()) / 1000.0);
  return buf;
}
}  // namespace

const char* LoopTiming::clock_name() const noexcept {
  switch (pacing) {
    case hal::Pacing::hardware:
      return "hardware";
    case hal::Pacing::lockstep:
      return "virtual";
    case hal::Pacing::sleep:
      break;
  }
  return "real";
}

std::string LoopTiming::summary() const {
  char head[200];
  std::snprintf(head, sizeof head,
                "loop: %llu cycles of %.3f ms (%s clock), %llu overruns, %llu missed slots\n",
                static_cast<unsigned long long>(cycles), static_cast<double>(period_ns) / 1e6,
                clock_name(), static_cast<unsigned long long>(overruns),
                static_cast<unsigned long long>(missed_slots));
  std::string s = head;
  if (pacing == hal::Pacing::sleep) s += line("wake latency", wake_latency);
  if (pacing == hal::Pacing::hardware) s += line("tick interval", tick_interval);
  s += line("compute", compute);
  return s;
}

void LoopTiming::write_json(JsonWriter& w) const {
  TimingFigures::of(*this).write_json(w);
}

std::string LoopTiming::json() const {
  JsonWriter w;
  w.begin_object();
  write_json(w);
  w.end_object();
  return w.str() + "\n";
}

}  // namespace sketchbot::rt
