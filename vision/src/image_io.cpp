#include "sketchbot/vision/image_io.hpp"

#include <array>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <new>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <vector>

#include "codecs.hpp"

namespace sketchbot::vision {

namespace {

std::uint32_t be16(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) << 8 | p[1];
}
std::uint32_t be32(const unsigned char* p) {
  return be16(p) << 16 | be16(p + 2);
}
std::int64_t le32s(const unsigned char* p) {
  const std::uint32_t u = static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
                          static_cast<std::uint32_t>(p[2]) << 16 |
                          static_cast<std::uint32_t>(p[3]) << 24;
  return static_cast<std::int32_t>(u);
}

// The sniffing below picks the decoder (codecs.hpp): the PNG signature, JPEG FF D8, BMP "BM",
// PNM "P1".."P6" then whitespace. Nothing else is decoded at all.

// PNM: "P1".."P6", then width and height as decimal tokens, comments (#...) allowed between.
std::optional<ImageHeader> pnm_header(std::span<const unsigned char> b) {
  std::size_t i = 2;
  std::array<std::int64_t, 2> v{};
  for (std::int64_t& out : v)
    if (!codecs::pnm_number(b, i, out, 999'999'999)) return std::nullopt;
  return ImageHeader{"PNM", v[0], v[1]};
}

// JPEG: the first start-of-frame marker holds the size.
std::optional<ImageHeader> jpeg_header(std::span<const unsigned char> b) {
  std::size_t i = 2;
  while (i + 4 <= b.size()) {
    if (b[i] != 0xFF) return std::nullopt;
    const unsigned char m = b[i + 1];
    if (m == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    if (m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {  // no length
      i += 2;
      continue;
    }
    const std::uint32_t len = be16(&b[i + 2]);
    if (len < 2) return std::nullopt;
    const bool sof = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (sof) {
      if (i + 9 > b.size()) return std::nullopt;
      return ImageHeader{"JPEG", be16(&b[i + 7]), be16(&b[i + 5])};
    }
    if (m == 0xD9 || m == 0xDA) return std::nullopt;  // end, or scan data before any frame
    i += 2 + len;
  }
  return std::nullopt;
}

}  // namespace

std::optional<ImageHeader> read_image_header(std::span<const unsigned char> b) {
  static constexpr unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (b.size() >= 24 && std::memcmp(b.data(), kPng, 8) == 0 && std::memcmp(&b[12], "IHDR", 4) == 0)
    return ImageHeader{"PNG", be32(&b[16]), be32(&b[20])};
  if (b.size() >= 4 && b[0] == 0xFF && b[1] == 0xD8) return jpeg_header(b);
  if (b.size() >= 26 && b[0] == 'B' && b[1] == 'M') {
    const std::int64_t dib = le32s(&b[14]);
    if (dib == 12) {  // OS/2 core header: 16-bit sizes
      return ImageHeader{"BMP", static_cast<std::int64_t>(b[18] | b[19] << 8),
                         static_cast<std::int64_t>(b[20] | b[21] << 8)};
    }
    const std::int64_t h = le32s(&b[22]);
    return ImageHeader{"BMP", le32s(&b[18]), h < 0 ? -h : h};
  }
  // Whitespace after the magic, as the format says. (When OpenCV's imdecode still decoded,
  // a looser sniff let it hand "P533..." to its DICOM decoder, which aborted; the file is kept
  // as a regression input.)
  if (b.size() >= 3 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6' && std::isspace(b[2]) != 0)
    return pnm_header(b);
  return std::nullopt;
}

namespace {
Result<LoadedImage> decode(const std::string& path, std::span<const unsigned char> bytes,
                           const ImageHeader& header, int max_side_px);
}  // namespace

Result<LoadedImage> load_grayscale(const std::string& path, int max_side_px) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return fail(path + ": cannot open: " + std::strerror(errno));
  }
  // In one read of the file's size (a stream iterator goes byte by byte).
  std::vector<unsigned char> bytes;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size > 0) {
    bytes.resize(static_cast<std::size_t>(size));
    in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
    bytes.resize(static_cast<std::size_t>(std::max<std::streamsize>(0, in.gcount())));
  }
  return decode_grayscale(bytes, path, max_side_px);
}

Result<LoadedImage> decode_grayscale(std::span<const unsigned char> bytes, const std::string& path,
                                     int max_side_px) {
  if (bytes.empty()) {
    return fail(path + ": the file is empty");
  }
  // The size from the header, before anything is decoded: a few hundred bytes of PNG can
  // declare an image that decodes to tens of GB.
  const std::optional<ImageHeader> header = read_image_header(bytes);
  if (!header) {
    return fail(
        path +
        ": not an image this build reads (PNG, JPEG, BMP, PGM/PPM), or its header is cut short");
  }
  if (header->width <= 0 || header->height <= 0 || header->width > kMaxImageSidePx ||
      header->height > kMaxImageSidePx || header->width * header->height > kMaxImagePixels) {
    return fail(path + ": the " + header->format + " header declares " +
                std::to_string(header->width) + " x " + std::to_string(header->height) +
                " pixels; at most " + std::to_string(kMaxImageSidePx) + " per side and " +
                std::to_string(kMaxImagePixels / 1'000'000) + " megapixels are read");
  }
  // OpenCV reports through exceptions, allocation failures too: none leaves the loader.
  try {
    return decode(path, bytes, *header, max_side_px);
  } catch (const cv::Exception& e) {
    return fail(path + ": cannot decode the " + header->format + " image: " + e.msg);
  } catch (const std::bad_alloc&) {
    return fail(path + ": out of memory decoding the " + header->format + " image");
  }
}

namespace {

Result<LoadedImage> decode(const std::string& path, std::span<const unsigned char> bytes,
                           const ImageHeader& header, int max_side_px) {
  LoadedImage out;
  const Result<cv::Mat> decoded = header.format == "PNG"    ? codecs::decode_png(bytes)
                                  : header.format == "JPEG" ? codecs::decode_jpeg(bytes)
                                  : header.format == "BMP"  ? codecs::decode_bmp(bytes)
                                                            : codecs::decode_pnm(bytes);
  if (!decoded)
    return fail(path + ": cannot decode the " + header.format + " image: " + decoded.error());
  const cv::Mat& raw = *decoded;
  if (raw.empty() || raw.cols <= 0 || raw.rows <= 0) {
    return fail(path + ": cannot decode the " + header.format + " image (corrupt data)");
  }
  // The decoded size must be the one the header declared (and bounded).
  if (raw.cols != header.width || raw.rows != header.height) {
    return fail(path + ": the " + header.format + " image decodes to " + std::to_string(raw.cols) +
                " x " + std::to_string(raw.rows) + " pixels, not the " +
                std::to_string(header.width) + " x " + std::to_string(header.height) +
                " its header declares");
  }
  out.source_width = raw.cols;
  out.source_height = raw.rows;
  out.source_channels = raw.channels();

  cv::Mat img8;
  if (raw.depth() == CV_8U) {
    img8 = raw;
  } else {
    // 16-bit PNG/PGM: scale to 8 bits.
    double scale = raw.depth() == CV_16U ? 1.0 / 257.0 : 255.0;
    raw.convertTo(img8, CV_8U, scale);
  }
  cv::Mat gray;
  switch (img8.channels()) {
    case 1:
      gray = img8;
      break;
    case 3:
      cv::cvtColor(img8, gray, cv::COLOR_BGR2GRAY);
      break;
    case 4: {
      cv::Mat bgr, alpha, white(img8.size(), CV_8UC3, cv::Scalar(255, 255, 255));
      cv::cvtColor(img8, bgr, cv::COLOR_BGRA2BGR);
      cv::extractChannel(img8, alpha, 3);
      cv::Mat a3, af;
      cv::cvtColor(alpha, a3, cv::COLOR_GRAY2BGR);
      a3.convertTo(af, CV_32FC3, 1.0 / 255.0);
      cv::Mat fg, bg, blended;
      bgr.convertTo(fg, CV_32FC3);
      white.convertTo(bg, CV_32FC3);
      blended = fg.mul(af) + bg.mul(cv::Scalar(1, 1, 1) - af);
      blended.convertTo(bgr, CV_8UC3);
      cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
      break;
    }
    default:
      return fail(path + ": unsupported channel count " + std::to_string(img8.channels()));
  }
  out.source = gray;
  if (max_side_px > 0) {
    const int longer = std::max(gray.cols, gray.rows);
    const double s = static_cast<double>(max_side_px) / longer;
    const int w = std::max(1, static_cast<int>(std::lround(gray.cols * s)));
    const int h = std::max(1, static_cast<int>(std::lround(gray.rows * s)));
    cv::Mat resized;
    cv::resize(gray, resized, cv::Size(w, h), 0, 0, s < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
    gray = resized;
  }
  out.gray = gray.clone();
  return out;
}

}  // namespace

}  // namespace sketchbot::vision
