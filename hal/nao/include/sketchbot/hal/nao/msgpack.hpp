// The subset of MessagePack that LoLA speaks (the *old* specification: no str8/bin types on the
// wire from LoLA, float32 values, fixint Status), read from and written into caller-owned
// buffers. No allocation, no exceptions: the can-utils way of packing a frame.
//
// Writer: fixmap/map16, fixstr/str8/str16 (keys and strings), fixarray/array16, float32,
// positive fixint/uint8/uint16/uint32, bool, nil. Each put returns false once the buffer is full
// (and writes nothing more).
// Reader: every type of the specification is recognised so that unknown keys can be skipped;
// the values we read are numbers (float32/float64, any int), booleans and strings.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace sketchbot::hal::nao::msgpack {

enum class Error : std::uint8_t {
  none,
  truncated,       ///< the input ends inside an object
  bad_type,        ///< a type byte that is not allowed here (e.g. a map where a number goes)
  reserved_type,   ///< 0xc1, the one byte MessagePack never uses
  too_deep,        ///< nesting beyond the reader's bound while skipping
  bad_length,      ///< an array of the wrong length for its key
  trailing_bytes,  ///< bytes after the top-level object
  missing_key,     ///< a required key is absent
  not_finite,      ///< a NaN or infinite number where a value is required
};
const char* to_string(Error e) noexcept;

class Writer {
 public:
  Writer(std::uint8_t* buffer, std::size_t capacity) noexcept : buf_(buffer), cap_(capacity) {}
  bool map(std::uint32_t n) noexcept;
  bool array(std::uint32_t n) noexcept;
  bool str(std::string_view s) noexcept;
  bool f32(float v) noexcept;
  bool uint(std::uint32_t v) noexcept;
  bool boolean(bool v) noexcept;
  bool nil() noexcept;
  /// A key and a float32 array in one call.
  bool float_array(std::string_view key, const float* values, std::size_t n) noexcept;
  [[nodiscard]] std::size_t size() const noexcept { return len_; }
  [[nodiscard]] bool ok() const noexcept { return ok_; }

 private:
  bool put(std::uint8_t b) noexcept;
  bool put_be(std::uint64_t v, int bytes) noexcept;
  std::uint8_t* buf_;
  std::size_t cap_;
  std::size_t len_ = 0;
  bool ok_ = true;
};

class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) noexcept : p_(data), size_(size) {}
  bool map(std::uint32_t& n) noexcept;
  bool array(std::uint32_t& n) noexcept;
  /// A string (fixstr, str8/16/32, or old-spec raw): a view into the input.
  bool str(std::string_view& s) noexcept;
  /// Any number (float32/64, positive/negative fixint, int/uint 8..64) as a double.
  bool number(double& v) noexcept;
  bool boolean(bool& v) noexcept;
  /// Skips one object of any type, nested up to `depth` levels.
  bool skip(int depth = 8) noexcept;

  [[nodiscard]] std::size_t offset() const noexcept { return off_; }
  [[nodiscard]] bool at_end() const noexcept { return off_ == size_; }
  [[nodiscard]] Error error() const noexcept { return err_; }
  /// Sets an error found by the caller (e.g. a wrong length) at the current offset.
  bool fail(Error e) noexcept;

 private:
  bool need(std::size_t n) noexcept;
  std::uint64_t be(std::size_t at, int bytes) const noexcept;
  const std::uint8_t* p_;
  std::size_t size_;
  std::size_t off_ = 0;
  Error err_ = Error::none;
};

}  // namespace sketchbot::hal::nao::msgpack
