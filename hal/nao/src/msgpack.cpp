#include "sketchbot/hal/nao/msgpack.hpp"

#include <bit>
#include <cstring>

namespace sketchbot::hal::nao::msgpack {

const char* to_string(Error e) noexcept {
  switch (e) {
    case Error::none:
      return "no error";
    case Error::truncated:
      return "truncated";
    case Error::bad_type:
      return "unexpected type";
    case Error::reserved_type:
      return "reserved type byte 0xc1";
    case Error::too_deep:
      return "nested too deep";
    case Error::bad_length:
      return "array of the wrong length";
    case Error::trailing_bytes:
      return "bytes after the map";
    case Error::missing_key:
      return "a required key is missing";
    case Error::not_finite:
      return "a value is NaN or infinite";
  }
  return "?";
}

// ---- Writer ----

bool Writer::put(std::uint8_t b) noexcept {
  if (!ok_ || len_ >= cap_) return ok_ = false;
  buf_[len_++] = b;
  return true;
}

bool Writer::put_be(std::uint64_t v, int bytes) noexcept {
  if (!ok_ || cap_ - len_ < static_cast<std::size_t>(bytes)) return ok_ = false;
  for (int i = bytes - 1; i >= 0; --i) buf_[len_++] = static_cast<std::uint8_t>(v >> (8 * i));
  return true;
}

bool Writer::map(std::uint32_t n) noexcept {
  if (n < 16) return put(static_cast<std::uint8_t>(0x80 | n));
  if (n <= 0xffff) return put(0xde) && put_be(n, 2);
  return put(0xdf) && put_be(n, 4);
}

bool Writer::array(std::uint32_t n) noexcept {
  if (n < 16) return put(static_cast<std::uint8_t>(0x90 | n));
  if (n <= 0xffff) return put(0xdc) && put_be(n, 2);
  return put(0xdd) && put_be(n, 4);
}

bool Writer::str(std::string_view s) noexcept {
  const std::size_t n = s.size();
  bool ok;
  if (n < 32) {
    ok = put(static_cast<std::uint8_t>(0xa0 | n));
  } else if (n <= 0xff) {
    ok = put(0xd9) && put_be(n, 1);
  } else if (n <= 0xffff) {
    ok = put(0xda) && put_be(n, 2);
  } else {
    return ok_ = false;  // nothing of LoLA's is this long
  }
  if (!ok || cap_ - len_ < n) return ok_ = false;
  std::memcpy(buf_ + len_, s.data(), n);
  len_ += n;
  return true;
}

bool Writer::f32(float v) noexcept {
  return put(0xca) && put_be(std::bit_cast<std::uint32_t>(v), 4);
}

bool Writer::uint(std::uint32_t v) noexcept {
  if (v < 0x80) return put(static_cast<std::uint8_t>(v));
  if (v <= 0xff) return put(0xcc) && put_be(v, 1);
  if (v <= 0xffff) return put(0xcd) && put_be(v, 2);
  return put(0xce) && put_be(v, 4);
}

bool Writer::boolean(bool v) noexcept {
  return put(v ? 0xc3 : 0xc2);
}
bool Writer::nil() noexcept {
  return put(0xc0);
}

bool Writer::float_array(std::string_view key, const float* values, std::size_t n) noexcept {
  if (!str(key) || !array(static_cast<std::uint32_t>(n))) return false;
  for (std::size_t i = 0; i < n; ++i) {
    if (!f32(values[i])) return false;
  }
  return true;
}

// ---- Reader ----

bool Reader::fail(Error e) noexcept {
  if (err_ == Error::none) err_ = e;
  return false;
}

bool Reader::need(std::size_t n) noexcept {
  if (err_ != Error::none) return false;
  if (size_ - off_ < n) return fail(Error::truncated);
  return true;
}

std::uint64_t Reader::be(std::size_t at, int bytes) const noexcept {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p_[at + static_cast<std::size_t>(i)];
  return v;
}

bool Reader::map(std::uint32_t& n) noexcept {
  if (!need(1)) return false;
  const std::uint8_t t = p_[off_];
  if ((t & 0xf0) == 0x80) {
    n = t & 0x0f;
    off_ += 1;
    return true;
  }
  const int w = t == 0xde ? 2 : t == 0xdf ? 4 : 0;
  if (w == 0) return fail(Error::bad_type);
  if (!need(1 + static_cast<std::size_t>(w))) return false;
  n = static_cast<std::uint32_t>(be(off_ + 1, w));
  off_ += 1 + static_cast<std::size_t>(w);
  return true;
}

bool Reader::array(std::uint32_t& n) noexcept {
  if (!need(1)) return false;
  const std::uint8_t t = p_[off_];
  if ((t & 0xf0) == 0x90) {
    n = t & 0x0f;
    off_ += 1;
    return true;
  }
  const int w = t == 0xdc ? 2 : t == 0xdd ? 4 : 0;
  if (w == 0) return fail(Error::bad_type);
  if (!need(1 + static_cast<std::size_t>(w))) return false;
  n = static_cast<std::uint32_t>(be(off_ + 1, w));
  off_ += 1 + static_cast<std::size_t>(w);
  return true;
}

bool Reader::str(std::string_view& s) noexcept {
  if (!need(1)) return false;
  const std::uint8_t t = p_[off_];
  std::size_t len = 0, head = 1;
  if ((t & 0xe0) == 0xa0) {
    len = t & 0x1f;
  } else if (t == 0xd9 || t == 0xda || t == 0xdb) {
    const int w = t == 0xd9 ? 1 : t == 0xda ? 2 : 4;
    if (!need(1 + static_cast<std::size_t>(w))) return false;
    len = static_cast<std::size_t>(be(off_ + 1, w));  // w <= 4: fits
    head += static_cast<std::size_t>(w);
  } else {
    return fail(Error::bad_type);
  }
  if (!need(head) || size_ - off_ - head < len) return fail(Error::truncated);
  s = std::string_view(reinterpret_cast<const char*>(p_ + off_ + head), len);
  off_ += head + len;
  return true;
}

bool Reader::number(double& v) noexcept {
  if (!need(1)) return false;
  const std::uint8_t t = p_[off_];
  if (t < 0x80) {
    v = t;
    off_ += 1;
    return true;
  }
  if (t >= 0xe0) {
    v = static_cast<std::int8_t>(t);
    off_ += 1;
    return true;
  }
  int w = 0;
  switch (t) {
    case 0xca:
    case 0xce:
    case 0xd2:
      w = 4;
      break;
    case 0xcb:
    case 0xcf:
    case 0xd3:
      w = 8;
      break;
    case 0xcc:
    case 0xd0:
      w = 1;
      break;
    case 0xcd:
    case 0xd1:
      w = 2;
      break;
    default:
      return fail(t == 0xc1 ? Error::reserved_type : Error::bad_type);
  }
  if (!need(1 + static_cast<std::size_t>(w))) return false;
  const std::uint64_t raw = be(off_ + 1, w);
  switch (t) {
    case 0xca:
      v = std::bit_cast<float>(static_cast<std::uint32_t>(raw));
      break;
    case 0xcb:
      v = std::bit_cast<double>(raw);
      break;
    case 0xcc:
    case 0xcd:
    case 0xce:
    case 0xcf:
      v = static_cast<double>(raw);
      break;
    case 0xd0:
      v = static_cast<std::int8_t>(raw);
      break;
    case 0xd1:
      v = static_cast<std::int16_t>(raw);
      break;
    case 0xd2:
      v = static_cast<std::int32_t>(raw);
      break;
    default:
      v = static_cast<double>(static_cast<std::int64_t>(raw));
      break;
  }
  off_ += 1 + static_cast<std::size_t>(w);
  return true;
}

bool Reader::boolean(bool& v) noexcept {
  if (!need(1)) return false;
  const std::uint8_t t = p_[off_];
  if (t != 0xc2 && t != 0xc3) return fail(Error::bad_type);
  v = t == 0xc3;
  off_ += 1;
  return true;
}

bool Reader::skip(int depth) noexcept {
  if (!need(1)) return false;
  if (depth <= 0) return fail(Error::too_deep);
  const std::uint8_t t = p_[off_];
  std::uint32_t n = 0;
  if ((t & 0xf0) == 0x80 || t == 0xde || t == 0xdf) {
    if (!map(n)) return false;
    for (std::uint32_t i = 0; i < 2 * n; ++i) {
      if (!skip(depth - 1)) return false;
    }
    return true;
  }
  if ((t & 0xf0) == 0x90 || t == 0xdc || t == 0xdd) {
    if (!array(n)) return false;
    for (std::uint32_t i = 0; i < n; ++i) {
      if (!skip(depth - 1)) return false;
    }
    return true;
  }
  if ((t & 0xe0) == 0xa0 || t == 0xd9 || t == 0xda || t == 0xdb) {
    std::string_view s;
    return str(s);
  }
  if (t == 0xc0 || t == 0xc2 || t == 0xc3) {
    off_ += 1;
    return true;
  }
  std::size_t len = 0, head = 1;
  switch (t) {
    case 0xc4:  // bin 8/16/32
    case 0xc5:
    case 0xc6: {
      const int w = t == 0xc4 ? 1 : t == 0xc5 ? 2 : 4;
      if (!need(1 + static_cast<std::size_t>(w))) return false;
      len = static_cast<std::size_t>(be(off_ + 1, w));  // w <= 4: fits
      head += static_cast<std::size_t>(w);
      break;
    }
    case 0xc7:  // ext 8/16/32: length, then a type byte
    case 0xc8:
    case 0xc9: {
      const int w = t == 0xc7 ? 1 : t == 0xc8 ? 2 : 4;
      if (!need(2 + static_cast<std::size_t>(w))) return false;
      len = static_cast<std::size_t>(be(off_ + 1, w));  // w <= 4: fits
      head += static_cast<std::size_t>(w) + 1;
      break;
    }
    case 0xd4:  // fixext 1/2/4/8/16
    case 0xd5:
    case 0xd6:
    case 0xd7:
    case 0xd8:
      len = std::size_t{1} << (t - 0xd4);
      head = 2;
      break;
    default: {
      double v;
      return number(v);
    }
  }
  if (!need(head) || size_ - off_ - head < len) return fail(Error::truncated);
  off_ += head + len;
  return true;
}

}  // namespace sketchbot::hal::nao::msgpack
