// An SDO client (CiA 301 §7.2.4): expedited and segmented download and upload to one server at
// a time, over any CAN transport, each step waiting up to a timeout on the given clock. On a
// timeout it sends the abort 0x05040000 and says which object and node did not answer; an abort
// from the drive is decoded to CiA 301's text. Frames that arrive meanwhile and are not this
// transfer's (heartbeats, EMCY, boot-ups) go to `other`, so nothing is lost while waiting.
// Start-up code: it allocates and blocks; the hard loop never uses it.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sketchbot/core/result.hpp"
#include "sketchbot/hal/can/transport.hpp"
#include "sketchbot/hal/canopen/canopen_codec.hpp"
#include "sketchbot/hal/clock.hpp"

namespace sketchbot::hal::canopen {

struct SdoStats {
  std::uint64_t transfers = 0;
  std::uint64_t segments = 0;
  std::uint64_t aborts_received = 0;
  std::uint64_t timeouts = 0;
};

class SdoClient {
 public:
  using FrameSink = std::function<void(const can::RxFrame&)>;

  /// The transport must pass 0x580+node of every server; `clock` keeps the timeouts.
  SdoClient(can::Transport& t, const Clock& clock, std::int64_t timeout_ns, FrameSink other);

  /// Writes `data`: expedited when it fits in 4 bytes, else segmented.
  Result<> download(std::uint8_t node, ObjectAddress o, std::span<const std::uint8_t> data,
                    std::string_view what = {});
  /// Writes `data` segmented whatever its length (some objects, e.g. domains, need it).
  Result<> download_segmented(std::uint8_t node, ObjectAddress o,
                              std::span<const std::uint8_t> data, std::string_view what = {});
  /// Reads an object, expedited or segmented as the server answers.
  Result<std::vector<std::uint8_t>> upload(std::uint8_t node, ObjectAddress o,
                                           std::string_view what = {});

  /// An unsigned value of `bytes` (1, 2 or 4) bytes.
  Result<> write(std::uint8_t node, ObjectAddress o, std::uint32_t value, std::size_t bytes,
                 std::string_view what = {});
  /// Reads an unsigned value; a reply of another length than `bytes` is refused.
  Result<std::uint32_t> read(std::uint8_t node, ObjectAddress o, std::size_t bytes,
                             std::string_view what = {});
  /// write(), then read() back: the value the drive kept must be the one written.
  Result<> write_checked(std::uint8_t node, ObjectAddress o, std::uint32_t value, std::size_t bytes,
                         std::string_view what = {});

  [[nodiscard]] const SdoStats& stats() const noexcept { return stats_; }
  /// The abort code of the last transfer that the server aborted (0: none).
  [[nodiscard]] std::uint32_t last_abort() const noexcept { return last_abort_; }

 private:
  struct Reply {
    bool ok = false;
    SdoMessage msg;
  };
  Reply exchange(std::uint8_t node, const can::Frame& request);
  std::string where(std::uint8_t node, ObjectAddress o, std::string_view what,
                    const char* verb) const;
  Error failed(const std::string& where, const Reply& r);

  can::Transport& tx_;
  const Clock& clock_;
  std::int64_t timeout_ns_;
  FrameSink other_;
  SdoStats stats_;
  std::uint32_t last_abort_ = 0;
  ObjectAddress current_{};
  std::uint8_t current_node_ = 0;
};

}  // namespace sketchbot::hal::canopen
