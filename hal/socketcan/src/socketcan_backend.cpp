#include "sketchbot/hal/socketcan/socketcan_backend.hpp"

#include <vector>

namespace sketchbot::hal::socketcan {

SocketCanBackend::SocketCanBackend(std::string iface, mit::MitBackendOptions options,
                                   std::string record_candump, const Clock& clock)
    : options_(std::move(options)),
      clock_(clock),
      rig_({"socketcan", std::move(iface), std::move(record_candump)}, clock) {}

Result<> SocketCanBackend::configure() {
  close();
  std::vector<can::Filter> filters;
  for (const mit::MitJointSpec& j : options_.joints)
    filters.push_back(can::exact_standard_id(j.reply_id));
  if (Result<> r = rig_.open(filters, nullptr); !r.ok()) return r;
  mit_ = std::make_unique<mit::MitCanBackend>("socketcan", options_, rig_.host(), clock_,
                                              Pacing::sleep);
  return mit_->configure();
}

void SocketCanBackend::close() noexcept {
  mit_.reset();
  rig_.close();
}

}  // namespace sketchbot::hal::socketcan
