// One loop cycle of sketchd — backend read, controller step (path sample, 3 IK, supervisor,
// PID), backend write — on the loopback backend (5 simulated NAO joints, in-process bus), and
// its parts measured in the same run: the controller step alone, and the three IK solves it
// makes. Figures: docs/sketchd.md.
#include <benchmark/benchmark.h>

#include <atomic>
#include <string>

#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/motion/timed_path.hpp"
#include "sketchbot/rt/controller.hpp"

namespace {

using namespace sketchbot;

struct Setup {
  config::RobotConfig cfg;
  std::vector<std::optional<double>> start;  ///< each joint's start angle
  hal::backends::Setup whole;
  motion::PathGeometry g;
  motion::TimedPath path;
  rt::ControllerModel model;
};

Setup& setup() {
  static Setup* s = [] {
    config::Diagnostics d("loopback.yaml");
    auto cfg =
        hal::backends::load_setup(std::string(SKETCHBOT_SOURCE_DIR) + "/config/loopback.yaml", d);
    config::Diagnostics pd("house.yaml");
    auto plan =
        motion::load_plan(std::string(SKETCHBOT_SOURCE_DIR) + "/examples/plans/house.yaml", pd);
    if (!cfg || !plan) std::abort();
    auto g = motion::path_geometry(cfg->robot);
    auto path = motion::TimedPath::build(*plan, cfg->robot.motion, *g);
    auto model = rt::ControllerModel::from(cfg->robot);
    if (!g || !path || !model) std::abort();
    return new Setup{cfg->robot, hal::backends::start_angles(*cfg), *cfg, *g, *path, *model};
  }();
  return *s;
}

void BM_LoopCycleLoopback(benchmark::State& st) {
  Setup& s = setup();
  hal::VirtualClock clock;
  auto be = *hal::backends::make_backend(s.whole, clock);
  if (!be->configure().ok() || !be->activate().ok()) std::abort();
  hal::JointState state;
  (void)be->read(state);
  rt::Controller ctl(s.model, s.g, s.path, be->command_interface());
  if (!ctl.start(state).ok()) std::abort();
  hal::JointCommand cmd;
  motion::LogRecord rec;
  long k = 0;
  for (auto _ : st) {
    const hal::Status status = be->read(state);
    if (!ctl.step({0.01 * static_cast<double>(k), 0.01, 0, status, false, false}, state, cmd,
                  rec)) {
      st.SkipWithError("the drawing ended inside the benchmark");
      break;
    }
    (void)be->write(cmd);
    clock.advance_ns(10'000'000);
    if (++k > 4000) {  // stay inside the drawing: restart it
      st.PauseTiming();
      (void)be->read(state);
      (void)ctl.start(state);
      k = 0;
      st.ResumeTiming();
    }
  }
  benchmark::DoNotOptimize(rec.p_meas_m[0]);
}
BENCHMARK(BM_LoopCycleLoopback);

// Arg 1: the set-up's feed-forward (lead, inertia, friction, gravity); 0: every term off, the
// reference measured in the same run.
void BM_ControllerStep(benchmark::State& st) {
  Setup& s = setup();
  rt::ControllerModel model = s.model;
  if (st.range(0) == 0) model.feedforward = {};
  rt::Controller ctl(model, s.g, s.path, hal::CommandInterface::effort);
  hal::JointState state;
  for (std::size_t i = 0; i < s.cfg.joints.size(); ++i) {
    state.position_rad[i] = s.start[i].value_or(0.0);
  }
  if (!ctl.start(state).ok()) std::abort();
  hal::JointCommand cmd;
  motion::LogRecord rec;
  long k = 0;
  for (auto _ : st) {
    ctl.step({0.01 * static_cast<double>(k), 0.01, 0, hal::Status::ok, false, false}, state, cmd,
             rec);
    state.position_rad = rec.q_ref;  // an ideal arm: no tracking error
    if (++k > 4000) {
      st.PauseTiming();
      (void)ctl.start(state);
      k = 0;
      st.ResumeTiming();
    }
  }
  benchmark::DoNotOptimize(cmd.effort_nm[0]);
}
BENCHMARK(BM_ControllerStep)->Arg(0)->Arg(1);

void BM_ThreeIk(benchmark::State& st) {
  Setup& s = setup();
  kinematics::DrivenJoints q = kinematics::DrivenJoints::Zero();
  double t = 5.0;
  for (auto _ : st) {
    for (int i = 0; i < 3; ++i) {
      motion::table_ik(s.g, s.path.sample(t + 0.005 * i).p_m, q, q);
    }
    t += 0.01;
    if (t > s.path.duration_s() - 1) t = 5.0;
  }
  benchmark::DoNotOptimize(q[0]);
}
BENCHMARK(BM_ThreeIk);

// The timed path's build at start-up (geometry, the 0.5 mm grid with an IK per knot, the two
// passes) for the bundled house and for chelsea.yaml, the largest bundled plan.
void BM_TimedPathBuild(benchmark::State& st) {
  Setup& s = setup();
  const char* name = st.range(0) == 0 ? "house.yaml" : "chelsea.yaml";
  config::Diagnostics pd(name);
  auto plan = motion::load_plan(std::string(SKETCHBOT_SOURCE_DIR) + "/examples/plans/" + name, pd);
  if (!plan) std::abort();
  std::size_t knots = 0;
  for (auto _ : st) {
    auto path = motion::TimedPath::build(*plan, s.cfg.motion, s.g);
    if (!path) std::abort();
    knots = path->knots().size();
    benchmark::DoNotOptimize(path->duration_s());
  }
  st.counters["knots"] = static_cast<double>(knots);
  st.SetLabel(name);
}
BENCHMARK(BM_TimedPathBuild)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// One sample of the path in increasing time (the controller takes three a cycle).
void BM_PathSample(benchmark::State& st) {
  Setup& s = setup();
  double t = 0, sum = 0;
  for (auto _ : st) {
    sum += s.path.sample(t).p_m.x();
    t += 0.005;
    if (t > s.path.duration_s()) t = 0;
  }
  benchmark::DoNotOptimize(sum);
}
BENCHMARK(BM_PathSample);

}  // namespace

BENCHMARK_MAIN();
