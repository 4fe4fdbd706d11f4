// sketchd --view PORT: a small page on 127.0.0.1 that shows the drawing as it happens — the
// plan, the pen's path so far, progress and the estimated time left, the state and any fault.
//
// It stays out of the hard loop: the log writer's thread hands it every record it already
// takes from the loop's ring (LogWriter::set_observer); the page's requests are served by the
// server's own threads from a copy under a mutex the loop never sees. Every client gets the
// same state. Start-up code and non-real-time threads only.
#pragma once

#include <array>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sketchbot/core/result.hpp"
#include "sketchbot/motion/log_format.hpp"
#include "sketchbot/motion/plan.hpp"

namespace httplib {
class Server;
}

namespace sketchbot::tools {

/// The view's state: what the page shows, and what a test reads.
struct ViewState {
  double t_s = 0, total_s = 0;
  double left_s = 0;  ///< motion::TimeLeft: pauses and pen changes do not count down
  std::string phase = "starting";
  std::string pen;  ///< the pen drawing, or at a pen change the one wanted ("": one pen)
  int stroke = -1, strokes = 0;
  std::string link = "ok";
  std::string state = "drawing";  ///< "drawing", then how it ended
  bool ended = false;
  /// The measured pen tip in the draw phase (table frame, m), every 0.3 mm or at a pen change;
  /// the third value is 1 with the pen down.
  std::vector<std::array<double, 3>> path;
  bool truncated = false;  ///< the path reached kMaxPathPoints: later points are not kept
};
/// The live page's path is bounded (8 bytes × 3 a point: 4.8 MB).
inline constexpr std::size_t kMaxPathPoints = 200'000;

class LiveView {
 public:
  /// Serves on 127.0.0.1:`port` (0: a free port, see port()). `plan` is the whole drawing
  /// (a resumed run shows the original's strokes).
  static Result<std::unique_ptr<LiveView>> start(int port, const motion::Plan& plan,
                                                 double total_s);
  ~LiveView();
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  [[nodiscard]] int port() const noexcept { return port_; }
  /// The drawing's estimated length, once the controller knows it (for the time left).
  void set_total(double total_s);
  /// The log writer's thread: one record.
  void observe(const motion::LogRecord& r);
  /// After the run: how it ended (the page shows it; the server keeps answering until the
  /// view is destroyed).
  void finish(const std::string& how);

  /// The page's requests, without HTTP (the tests' reference).
  [[nodiscard]] std::string plan_json() const;
  [[nodiscard]] std::string state_json(std::size_t since) const;
  static const char* page_html();

 private:
  LiveView() = default;
  mutable std::mutex m_;
  ViewState s_;
  motion::TimeLeft left_;
  std::vector<std::string> stroke_pens_;  ///< each stroke's pen, for people (empty: one pen)
  std::string plan_json_;
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  int port_ = 0;
};

}  // namespace sketchbot::tools
