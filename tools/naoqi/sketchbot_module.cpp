// The sketchbot NAOqi module (NAO V4/V5): sketchd inside NAOqi, on the real DCM.
//
// NOT compiled or tested without the NAOqi C++ SDK (cmake -DSKETCHBOT_WITH_NAOQI=ON; docs/nao.md).
// NAOqi loads libsketchbot_naoqi.so from the [user] section of
// /home/nao/naoqi/preferences/autoload.ini. The module registers its DcmLink (the real DCM)
// for this process, then offers three bound methods, callable with qicli or an ALProxy:
//   draw(config, plan, log, stats)  starts sketchd's run in its own thread; a config with
//                                   backend nao / dcm / link naoqi draws on the robot
//   stop()                          a controlled stop, as SIGTERM to sketchd
//   status()                        -1 while drawing, else the last run's sketchd exit code
// sketchd's output goes to NAOqi's stdout/stderr (the NAOqi log).
#include <alcommon/albroker.h>
#include <alcommon/albrokermanager.h>
#include <alcommon/almodule.h>

#include <atomic>
#include <boost/shared_ptr.hpp>
#include <memory>
#include <string>
#include <thread>

#include "sketchbot/hal/nao/naoqi/naoqi_dcm_link.hpp"
#include "sketchd/sketchd_cli.hpp"

namespace {

class SketchbotModule : public AL::ALModule {
 public:
  SketchbotModule(boost::shared_ptr<AL::ALBroker> broker, const std::string& name)
      : AL::ALModule(broker, name), link_(new sketchbot::hal::nao::naoqi::NaoqiDcmLink(broker)) {
    setModuleDescription("sketchbot: draws a stroke plan with the right arm through the DCM");
    functionName("draw", getName(), "Start drawing a plan (sketchd --config --plan --log --stats)");
    addParam("config", "robot set-up (backend nao, interface dcm, link naoqi)");
    addParam("plan", "stroke plan");
    addParam("log", "execution log CSV, or empty");
    addParam("stats", "stats JSON, or empty");
    setReturn("started", "false when a drawing is already running");
    BIND_METHOD(SketchbotModule::draw);
    functionName("stop", getName(), "Controlled stop of the drawing");
    BIND_METHOD(SketchbotModule::stop);
    functionName("status", getName(), "-1 while drawing, else the last exit code");
    setReturn("status", "sketchd's exit code");
    BIND_METHOD(SketchbotModule::status);
    sketchbot::hal::nao::register_process_dcm_link(link_.get());
  }
  ~SketchbotModule() override {
    stop();
    if (thread_.joinable()) thread_.join();
    sketchbot::hal::nao::register_process_dcm_link(nullptr);
  }

  bool draw(const std::string& config, const std::string& plan, const std::string& log,
            const std::string& stats) {
    if (status_.load() == -1) return false;
    if (thread_.joinable()) thread_.join();
    sketchbot::tools::SketchdOptions o;
    o.config_path = config;
    o.plan_path = plan;
    o.log_path = log;
    o.stats_path = stats;
    status_.store(-1);
    thread_ = std::thread([this, o] { status_.store(sketchbot::tools::run_sketchd(o)); });
    return true;
  }
  void stop() { sketchbot::tools::request_stop(); }
  int status() { return status_.load(); }

 private:
  std::unique_ptr<sketchbot::hal::nao::naoqi::NaoqiDcmLink> link_;
  std::thread thread_;
  std::atomic<int> status_{0};
};

}  // namespace

extern "C" {
int _createModule(boost::shared_ptr<AL::ALBroker> broker) {
  AL::ALBrokerManager::setInstance(broker->fBrokerManager.lock());
  AL::ALBrokerManager::getInstance()->addBroker(broker);
  AL::ALModule::createModule<SketchbotModule>(broker, "SketchbotModule");
  return 0;
}
int _closeModule() {
  return 0;
}
}
