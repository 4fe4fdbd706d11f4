#include "sketchd/live_view.hpp"

#include <arpa/inet.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <chrono>
#include <cmath>
#include <cstdlib>

#include "sketchbot/core/json_writer.hpp"

namespace sketchbot::tools {

namespace {

// The drawing region: the plan's, else its strokes' bounding box with 5 mm around.
std::array<double, 4> region_of(const motion::Plan& plan) {
  if (plan.region_m) return *plan.region_m;
  std::array<double, 4> r{1e300, -1e300, 1e300, -1e300};
  for (const auto& s : plan.strokes) {
    for (const auto& p : s.points_m) {
      r[0] = std::min(r[0], p[0]);
      r[1] = std::max(r[1], p[0]);
      r[2] = std::min(r[2], p[1]);
      r[3] = std::max(r[3], p[1]);
    }
  }
  return {r[0] - 0.005, r[1] + 0.005, r[2] - 0.005, r[3] + 0.005};
}

}  // namespace

const char* LiveView::page_html() {
  return R"HTML(<!doctype html>
<html><head><meta charset="utf-8"><title>sketchbot: drawing</title>
<style>
body { font-family: sans-serif; margin: 16px; background: #f4f4f4; color: #222; }
#info { font-size: 22px; margin-bottom: 10px; }
#state.fault { color: #b00; font-weight: bold; }
svg { background: #fff; border: 1px solid #bbb; width: 100%; max-width: 1000px; height: auto; }
.plan { fill: none; stroke: #9cc9f0; stroke-width: 1.6; stroke-linecap: round; stroke-linejoin: round; }
.ink { fill: none; stroke: #111; stroke-width: 0.6; stroke-linecap: round; stroke-linejoin: round; }
</style></head>
<body>
<div id="info"><span id="progress">connecting to sketchd...</span> &middot; <span id="state"></span></div>
<svg id="paper" xmlns="http://www.w3.org/2000/svg"><g id="plan"></g><g id="ink"></g></svg>
<script>
const NS = 'http://www.w3.org/2000/svg';
let region = null, since = 0, line = null, last = null;
function xy(p) { return ((p[0] - region[0]) * 1000).toFixed(2) + ',' + ((region[3] - p[1]) * 1000).toFixed(2); }
function polyline(cls, parent) {
  const e = document.createElementNS(NS, 'polyline');
  e.setAttribute('class', cls);
  e.setAttribute('points', '');
  parent.appendChild(e);
  return e;
}
function add(e, p) { e.setAttribute('points', e.getAttribute('points') + ' ' + xy(p)); }
async function start() {
  const plan = await (await fetch('/plan.json')).json();
  region = plan.region;
  const svg = document.getElementById('paper');
  svg.setAttribute('viewBox', '0 0 ' + ((region[1] - region[0]) * 1000).toFixed(2) + ' ' +
                   ((region[3] - region[2]) * 1000).toFixed(2));
  const g = document.getElementById('plan');
  for (const s of plan.strokes) { const e = polyline('plan', g); for (const p of s) add(e, p); }
  poll();
}
async function poll() {
  let st;
  try {
    st = await (await fetch('/state.json?since=' + since)).json();
  } catch (e) {
    document.getElementById('state').textContent = 'sketchd has ended: the last state is above';
    return;
  }
  const ink = document.getElementById('ink');
  for (const p of st.path) {
    if (p[2] === 1) {
      if (line === null || last === null || last[2] !== 1) { line = polyline('ink', ink); if (last) add(line, last); }
      add(line, p);
    } else {
      line = null;
    }
    last = p;
  }
  since = st.n;
  const left = st.left_s;
  const pct = st.total_s > 0 ? Math.min(100, Math.max(0, 100 * (1 - left / st.total_s))) : 0;
  document.getElementById('progress').textContent =
      'stroke ' + (st.stroke + 1) + ' of ' + st.strokes + ' \u00b7 ' + pct.toFixed(0) + ' % \u00b7 ' +
      left.toFixed(0) + ' s left \u00b7 ' + (st.phase === 'change' ? 'pen change: put in ' + st.pen +
      ', then go on' : st.phase + (st.pen ? ' \u00b7 ' + st.pen : ''));
  const s = document.getElementById('state');
  s.textContent = st.ended ? st.state : ('link ' + st.link);
  s.className = (st.link !== 'ok' || st.state.startsWith('stopped')) ? 'fault' : '';
  if (!st.ended) setTimeout(poll, 250);
}
start();
</script>
</body></html>
)HTML";
}

Result<std::unique_ptr<LiveView>> LiveView::start(int port, const motion::Plan& plan,
                                                  double total_s) {
  std::unique_ptr<LiveView> v(new LiveView());
  v->s_.total_s = total_s;
  v->s_.strokes = static_cast<int>(plan.strokes.size());
  if (!plan.pens.empty())
    for (const auto& s : plan.strokes) v->stroke_pens_.push_back(plan.pen_label(s.pen));
  {
    JsonWriter j;
    j.begin_object().key("region").begin_array();
    for (double x : region_of(plan)) j.fixed(x, 5);
    j.end_array().key("strokes").begin_array();
    for (const auto& s : plan.strokes) {
      j.begin_array();
      for (const auto& p : s.points_m) j.begin_array().fixed(p[0], 5).fixed(p[1], 5).end_array();
      j.end_array();
    }
    j.end_array().end_object();
    v->plan_json_ = j.str();
  }
  v->server_ = std::make_unique<httplib::Server>();
  LiveView* self = v.get();
  v->server_->Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_content(page_html(), "text/html; charset=utf-8");
  });
  v->server_->Get("/plan.json", [self](const httplib::Request&, httplib::Response& res) {
    res.set_content(self->plan_json(), "application/json");
  });
  v->server_->Get("/state.json", [self](const httplib::Request& req, httplib::Response& res) {
    std::size_t since = 0;
    if (req.has_param("since"))
      since = std::strtoull(req.get_param_value("since").c_str(), nullptr, 10);
    res.set_header("Cache-Control", "no-store");
    res.set_content(self->state_json(since), "application/json");
  });
  // A plain bind first finds a port in use, with the reason (cpp-httplib's own failure says
  // none; with its default SO_REUSEPORT a second sketchd would even have shared the port).
  if (port != 0) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    // SO_REUSEADDR: a port a previous run left in TIME_WAIT is free; one another process
    // listens on is not.
    const int yes = 1;
    if (fd >= 0) (void)::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    const bool free_port =
        fd >= 0 && ::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
    const int e = errno;
    if (fd >= 0) ::close(fd);
    if (!free_port) {
      return fail("--view: cannot listen on 127.0.0.1:" + std::to_string(port) + ": " +
                  std::strerror(e));
    }
  }
  // SO_REUSEADDR alone (cpp-httplib's default is SO_REUSEPORT alone): a port in TIME_WAIT
  // after a previous run binds, one that another process listens on does not.
  v->server_->set_socket_options([](socket_t sock) {
    const int on = 1;
    (void)::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);
  });
  const int bound = port == 0 ? v->server_->bind_to_any_port("127.0.0.1")
                              : (v->server_->bind_to_port("127.0.0.1", port) ? port : -1);
  if (bound <= 0) {
    return fail("--view: cannot listen on 127.0.0.1:" + std::to_string(port) +
                " (in use, or not allowed)");
  }
  v->port_ = bound;
  v->thread_ = std::thread([self] { self->server_->listen_after_bind(); });
  // Until it runs, stop() would not reach it (and the destructor would wait forever).
  for (int i = 0; i < 2000 && !v->server_->is_running(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (!v->server_->is_running()) return fail("--view: the page's server did not start");
  return v;
}

LiveView::~LiveView() {
  if (server_) server_->stop();
  if (thread_.joinable()) thread_.join();
}

void LiveView::observe(const motion::LogRecord& r) {
  std::lock_guard<std::mutex> lock(m_);
  s_.t_s = r.t_s;
  s_.phase = motion::to_string(r.phase);
  if (r.stroke >= 0) s_.stroke = r.stroke;
  left_.observe(r);
  s_.left_s = left_.left_s(s_.total_s, r.t_s);
  const int pen_of = r.phase == motion::Phase::change ? r.stroke + 1 : s_.stroke;
  if (pen_of >= 0 && static_cast<std::size_t>(pen_of) < stroke_pens_.size())
    s_.pen = stroke_pens_[static_cast<std::size_t>(pen_of)];
  s_.link = motion::to_string(r.status);
  if (r.phase != motion::Phase::draw) return;
  const std::array<double, 3> p{r.p_meas_m[0], r.p_meas_m[1], r.pen_down != 0 ? 1.0 : 0.0};
  if (!std::isfinite(p[0]) || !std::isfinite(p[1])) return;
  if (!s_.path.empty()) {
    const auto& q = s_.path.back();
    if (q[2] == p[2] && std::hypot(p[0] - q[0], p[1] - q[1]) < 0.0003) return;
  }
  // Bounded: a day's drawing at 0.3 mm a point is about 60 m; past the bound the page keeps
  // what it has and says so.
  if (s_.path.size() >= kMaxPathPoints) {
    s_.truncated = true;
    return;
  }
  s_.path.push_back(p);
}

void LiveView::set_total(double total_s) {
  std::lock_guard<std::mutex> lock(m_);
  s_.total_s = total_s;
}

void LiveView::finish(const std::string& how) {
  std::lock_guard<std::mutex> lock(m_);
  s_.state = how;
  s_.ended = true;
}

std::string LiveView::plan_json() const {
  return plan_json_;
}

std::string LiveView::state_json(std::size_t since) const {
  // A copy under the lock, the text outside it: the log writer's thread (observe()) never
  // waits for a page's JSON.
  ViewState s;
  std::vector<std::array<double, 3>> path;
  std::size_t n = 0;
  {
    std::lock_guard<std::mutex> lock(m_);
    n = s_.path.size();
    const std::size_t from = std::min(since, n);
    path.assign(s_.path.begin() + static_cast<std::ptrdiff_t>(from), s_.path.end());
    s.t_s = s_.t_s;
    s.total_s = s_.total_s;
    s.left_s = s_.left_s;
    s.pen = s_.pen;
    s.phase = s_.phase;
    s.stroke = s_.stroke;
    s.strokes = s_.strokes;
    s.link = s_.link;
    s.state = s_.state;
    s.ended = s_.ended;
    s.truncated = s_.truncated;
  }
  JsonWriter j;
  j.begin_object();
  j.field_fixed("t_s", s.t_s, 2).field_fixed("total_s", s.total_s, 2);
  j.field_fixed("left_s", s.left_s, 2).field("pen", s.pen);
  j.field("phase", s.phase).field("stroke", s.stroke).field("strokes", s.strokes);
  j.field("link", s.link).field("state", s.state).field("ended", s.ended);
  j.field("truncated", s.truncated);
  j.field("n", n).key("path").begin_array();
  for (const auto& p : path) {
    j.begin_array().fixed(p[0], 5).fixed(p[1], 5);
    j.value(static_cast<int>(p[2])).end_array();
  }
  j.end_array().end_object();
  return j.str();
}

}  // namespace sketchbot::tools
