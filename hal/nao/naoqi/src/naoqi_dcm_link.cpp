// NOT compiled without the NAOqi C++ SDK (see the header). The calls follow the NAOqi 2.1 DCM
// and ALMemory APIs as documented (docs/nao.md, sources there).
#include "sketchbot/hal/nao/naoqi/naoqi_dcm_link.hpp"

#include <alcommon/albroker.h>
#include <alcommon/alproxy.h>
#include <alerror/alerror.h>
#include <alproxies/almemoryproxy.h>
#include <alproxies/dcmproxy.h>
#include <alvalue/alvalue.h>

#include <boost/bind.hpp>
#include <boost/shared_ptr.hpp>

#include <array>
#include <atomic>
#include <chrono>
#include <thread>

namespace sketchbot::hal::nao::naoqi {

struct NaoqiDcmLink::Impl {
  boost::shared_ptr<AL::ALBroker> broker;
  boost::shared_ptr<AL::DCMProxy> dcm;
  boost::shared_ptr<AL::ALMemoryProxy> memory;
  std::vector<std::string> alias_names;
  // Every setAlias the backend sends, laid out at start-up: per alias, per update type, with
  // one or two times ([alias][update][times - 1]). The hooks only overwrite numbers in place:
  // assigning a string (the update type's name) would allocate inside the DCM's cycle.
  std::vector<std::array<std::array<AL::ALValue, 2>, 4>> alias_commands;
  std::vector<std::size_t> alias_sizes;
  std::function<void()> pre, post;
  ProcessSignalConnection pre_connection, post_connection;
  bool connected = false;
  // disconnect() must not return while a hook runs: boost::signals2 does not promise that a
  // callback already under way has finished when its connection is removed. Each hook counts
  // itself in and out; once `closing` is set, a hook that starts does nothing.
  std::atomic<bool> closing{false};
  std::atomic<int> running{0};

  void on_pre() {
    running.fetch_add(1);
    if (!closing.load()) pre();
    running.fetch_sub(1);
  }
  void on_post() {
    running.fetch_add(1);
    if (!closing.load()) post();
    running.fetch_sub(1);
  }
};

NaoqiDcmLink::NaoqiDcmLink(boost::shared_ptr<AL::ALBroker> broker) : impl_(new Impl) {
  impl_->broker = broker;
  impl_->dcm = broker->getDcmProxy();
  impl_->memory = boost::shared_ptr<AL::ALMemoryProxy>(new AL::ALMemoryProxy(broker));
}

NaoqiDcmLink::~NaoqiDcmLink() {
  disconnect();
}

Result<int> NaoqiDcmLink::create_alias(const std::string& name,
                                       const std::vector<std::string>& keys) {
  try {
    AL::ALValue alias;
    alias.arraySetSize(2);
    alias[0] = name;
    alias[1].arraySetSize(static_cast<int>(keys.size()));
    for (std::size_t i = 0; i < keys.size(); ++i) alias[1][static_cast<int>(i)] = keys[i];
    const AL::ALValue back = impl_->dcm->createAlias(alias);
    std::string unknown;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (static_cast<std::string>(back[1][static_cast<int>(i)]).empty()) {
        unknown += (unknown.empty() ? "" : ", ") + keys[i];
      }
    }
    if (!unknown.empty()) return fail("alias " + name + ": the DCM does not know " + unknown);
    // The setAlias commands, laid out once: [name, update, "time-separate", 0, [t...],
    // [[v...] per actuator]], for each update type and for one or two times (the watchdog's
    // ramp sends two). set_alias() only overwrites their numbers.
    std::array<std::array<AL::ALValue, 2>, 4> cmds;
    for (int u = 0; u < 4; ++u) {
      for (int times = 1; times <= 2; ++times) {
        AL::ALValue& cmd = cmds[static_cast<std::size_t>(u)][static_cast<std::size_t>(times - 1)];
        cmd.arraySetSize(6);
        cmd[0] = name;
        cmd[1] = std::string(to_string(static_cast<UpdateType>(u)));
        cmd[2] = std::string("time-separate");
        cmd[3] = 0;
        cmd[4].arraySetSize(times);
        for (int t = 0; t < times; ++t) cmd[4][t] = 0;
        cmd[5].arraySetSize(static_cast<int>(keys.size()));
        for (std::size_t i = 0; i < keys.size(); ++i) {
          cmd[5][static_cast<int>(i)].arraySetSize(times);
          for (int t = 0; t < times; ++t) cmd[5][static_cast<int>(i)][t] = 0.0f;
        }
      }
    }
    impl_->alias_names.push_back(name);
    impl_->alias_commands.push_back(cmds);
    impl_->alias_sizes.push_back(keys.size());
    return static_cast<int>(impl_->alias_names.size() - 1);
  } catch (const AL::ALError& e) {
    return fail("createAlias " + name + ": " + e.what());
  }
}

Result<std::vector<const float*>> NaoqiDcmLink::sensor_pointers(
    const std::vector<std::string>& keys) {
  std::vector<const float*> out;
  try {
    for (const std::string& k : keys) {
      void* p = impl_->memory->getDataPtr("Device/SubDeviceList/" + k);
      if (p == nullptr) return fail("ALMemory: no data pointer for Device/SubDeviceList/" + k);
      out.push_back(static_cast<const float*>(p));
    }
  } catch (const AL::ALError& e) {
    return fail(std::string("ALMemory getDataPtr: ") + e.what());
  }
  return out;
}

Result<> NaoqiDcmLink::connect(std::function<void()> pre, std::function<void()> post) {
  if (impl_->connected) return fail("the DCM hooks are already connected");
  impl_->pre = std::move(pre);
  impl_->post = std::move(post);
  impl_->closing.store(false);
  try {
    auto module = impl_->dcm->getGenericProxy()->getModule();
    impl_->pre_connection = module->atPreProcess(boost::bind(&Impl::on_pre, impl_.get()));
    impl_->post_connection = module->atPostProcess(boost::bind(&Impl::on_post, impl_.get()));
  } catch (const AL::ALError& e) {
    return fail(std::string("atPreProcess/atPostProcess: ") + e.what());
  }
  impl_->connected = true;
  return ok();
}

void NaoqiDcmLink::disconnect() noexcept {
  if (!impl_ || !impl_->connected) return;
  // Hooks that start from here do nothing; remove them (the documented removal, as B-Human's
  // close() does before it tears down); then wait for one still under way to leave.
  impl_->closing.store(true);
  try {
    impl_->pre_connection.disconnect();
    impl_->post_connection.disconnect();
  } catch (...) {
  }
  while (impl_->running.load() > 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  impl_->connected = false;
}

std::int32_t NaoqiDcmLink::time_ms(std::int32_t offset_ms) noexcept {
  try {
    return impl_->dcm->getTime(offset_ms);
  } catch (...) {
    return 0;
  }
}

bool NaoqiDcmLink::set_alias(const AliasCommand& c) noexcept {
  if (c.alias < 0 || static_cast<std::size_t>(c.alias) >= impl_->alias_commands.size() ||
      c.time_count < 1 || c.time_count > 2 || static_cast<std::size_t>(c.update) >= 4) {
    return false;  // laid out for one or two times: what the backend sends
  }
  const auto a = static_cast<std::size_t>(c.alias);
  if (impl_->alias_sizes[a] != c.actuator_count) return false;
  AL::ALValue& cmd = impl_->alias_commands[a][static_cast<std::size_t>(c.update)][c.time_count - 1];
  try {
    const int times = static_cast<int>(c.time_count);
    for (int t = 0; t < times; ++t) cmd[4][t] = c.times_ms[t];
    for (std::size_t k = 0; k < c.actuator_count; ++k) {
      for (int t = 0; t < times; ++t) {
        cmd[5][static_cast<int>(k)][t] = c.values[k * c.time_count + static_cast<std::size_t>(t)];
      }
    }
    impl_->dcm->setAlias(cmd);
  } catch (...) {
    return false;
  }
  return true;
}

}  // namespace sketchbot::hal::nao::naoqi
