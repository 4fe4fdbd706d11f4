#include "sketchbot/hal/socketcan/socketcan_backend.hpp"

#include <vector>

namespace sketchbot::hal::socketcan {

SocketCanBackend::SocketCanBackend(std::string iface, mit::MitBackendOptions options,
                                   std::string record_candump, const Clock& clock)
    : iface_(std::move(iface)),
      options_(std::move(options)),
      record_(std::move(record_candump)),
      clock_(clock) {}

Result<> SocketCanBackend::configure() {
  close();
  std::vector<can::Filter> filters;
  for (const mit::MitJointSpec& j : options_.joints)
    filters.push_back(can::exact_standard_id(j.reply_id));
  if (Result<> r = socket_.open(iface_, filters); !r.ok()) return r;
  can::Transport* t = &socket_;
  if (!record_.empty()) {
    recorder_ = std::make_unique<can::CandumpRecorder>();
    if (Result<> r = recorder_->open(record_, iface_); !r.ok()) return r;
    recording_ = std::make_unique<can::RecordingTransport>(socket_, *recorder_, clock_);
    t = recording_.get();
  }
  mit_ = std::make_unique<mit::MitCanBackend>("socketcan", options_, *t, clock_, Pacing::sleep);
  return mit_->configure();
}

void SocketCanBackend::close() noexcept {
  if (recorder_) recorder_->close();
  mit_.reset();
  recording_.reset();
  recorder_.reset();
  socket_.close();
}

}  // namespace sketchbot::hal::socketcan
