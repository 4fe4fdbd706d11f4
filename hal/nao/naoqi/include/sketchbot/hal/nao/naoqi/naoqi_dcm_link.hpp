// The real DCM behind DcmLink, from inside NAOqi (NAO V4/V5, NAOqi 2.1). Built only with the
// NAOqi C++ SDK (cmake -DSKETCHBOT_WITH_NAOQI=ON -DNAOQI_SDK=...; docs/nao.md): it is NOT
// compiled or tested in our CI, which has no SDK. Everything it does is the thin part:
//   create_alias     DCMProxy::createAlias, checking the returned keys (an unknown one comes
//                    back as "")
//   sensor_pointers  ALMemoryProxy::getDataPtr on "Device/SubDeviceList/<key>"
//   connect          atPreProcess / atPostProcess on the DCM's module; disconnect() sets a
//                    closing flag the hooks check, removes the connections, then waits until
//                    no hook is still running (boost::signals2's disconnect does not wait)
//   set_alias        DCMProxy::setAlias with ALValues laid out at start-up, per alias, update
//                    type and one or two times ("time-separate", importance 0), whose numbers
//                    are overwritten in place: no allocation inside the hooks
//   time_ms          DCMProxy::getTime(offset)
// The DCM semantics it relies on are the ones the DCM fake (hal/nao/sim/) reproduces.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "sketchbot/hal/nao/dcm_link.hpp"

namespace AL {
class ALBroker;
}
namespace boost {
template <class T>
class shared_ptr;
}

namespace sketchbot::hal::nao::naoqi {

class NaoqiDcmLink final : public DcmLink {
 public:
  explicit NaoqiDcmLink(boost::shared_ptr<AL::ALBroker> broker);
  ~NaoqiDcmLink() override;

  Result<int> create_alias(const std::string& name, const std::vector<std::string>& keys) override;
  Result<std::vector<const float*>> sensor_pointers(const std::vector<std::string>& keys) override;
  Result<> connect(std::function<void()> pre, std::function<void()> post) override;
  void disconnect() noexcept override;
  std::int32_t time_ms(std::int32_t offset_ms) noexcept override;
  bool set_alias(const AliasCommand& c) noexcept override;
  [[nodiscard]] std::int64_t cycle_ns() const noexcept override { return 10'000'000; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sketchbot::hal::nao::naoqi
