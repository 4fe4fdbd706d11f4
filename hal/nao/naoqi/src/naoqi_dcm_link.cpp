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

namespace sketchbot::hal::nao::naoqi {

struct NaoqiDcmLink::Impl {
  boost::shared_ptr<AL::ALBroker> broker;
  boost::shared_ptr<AL::DCMProxy> dcm;
  boost::shared_ptr<AL::ALMemoryProxy> memory;
  std::vector<std::string> alias_names;
  std::vector<AL::ALValue> alias_commands;  // one laid-out setAlias per alias
  std::function<void()> pre, post;
  ProcessSignalConnection pre_connection, post_connection;
  bool connected = false;

  void on_pre() { pre(); }
  void on_post() { post(); }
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
    // The setAlias command, laid out once: [name, "ClearAll", "time-separate", 0, [t],
    // [[v] per actuator]]. set_alias() only overwrites its numbers.
    AL::ALValue cmd;
    cmd.arraySetSize(6);
    cmd[0] = name;
    cmd[1] = std::string("ClearAll");
    cmd[2] = std::string("time-separate");
    cmd[3] = 0;
    cmd[4].arraySetSize(1);
    cmd[4][0] = 0;
    cmd[5].arraySetSize(static_cast<int>(keys.size()));
    for (std::size_t i = 0; i < keys.size(); ++i) {
      cmd[5][static_cast<int>(i)].arraySetSize(1);
      cmd[5][static_cast<int>(i)][0] = 0.0f;
    }
    impl_->alias_names.push_back(name);
    impl_->alias_commands.push_back(cmd);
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
  try {
    impl_->pre_connection.disconnect();
    impl_->post_connection.disconnect();
  } catch (...) {
  }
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
      c.time_count != 1) {
    return false;  // the laid-out command has one time: what the backend sends
  }
  AL::ALValue& cmd = impl_->alias_commands[static_cast<std::size_t>(c.alias)];
  if (static_cast<std::size_t>(cmd[5].getSize()) != c.actuator_count) return false;
  try {
    cmd[1] = std::string(to_string(c.update));
    cmd[4][0] = c.times_ms[0];
    for (std::size_t a = 0; a < c.actuator_count; ++a) {
      cmd[5][static_cast<int>(a)][0] = c.values[a];
    }
    impl_->dcm->setAlias(cmd);
  } catch (...) {
    return false;
  }
  return true;
}

}  // namespace sketchbot::hal::nao::naoqi
