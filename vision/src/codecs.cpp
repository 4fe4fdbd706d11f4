#include "codecs.hpp"

#include "sketchbot/vision/image_io.hpp"

#include <jpeglib.h>
#include <png.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <csetjmp>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

namespace sketchbot::vision::codecs {

namespace {

// Every decoder checks the size it is about to allocate against the loader's bound itself, not
// only the header the loader sniffed (the fuzzer found the two reading a PNM header apart).
bool too_big(std::int64_t w, std::int64_t h) {
  return w <= 0 || h <= 0 || w > kMaxImageSidePx || h > kMaxImageSidePx || w * h > kMaxImagePixels;
}

// ---- PNG (libpng) ----------------------------------------------------------------------------

struct PngSource {
  std::span<const unsigned char> bytes;
  std::size_t at = 0;
};

struct PngError {
  char msg[200] = "";
};

void png_read_from(png_structp png, png_bytep out, png_size_t n) {
  auto* src = static_cast<PngSource*>(png_get_io_ptr(png));
  if (n > src->bytes.size() - src->at) png_error(png, "the data ends early");
  std::memcpy(out, src->bytes.data() + src->at, n);
  src->at += n;
}

void png_on_error(png_structp png, png_const_charp msg) {
  auto* e = static_cast<PngError*>(png_get_error_ptr(png));
  std::snprintf(e->msg, sizeof e->msg, "%s", msg);
  png_longjmp(png, 1);
}
void png_on_warning(png_structp, png_const_charp) {}

// The setjmp frame holds nothing with a destructor: a longjmp out of libpng skips no C++
// clean-up. The image and the row pointers into it belong to the caller.
struct PngShape {
  png_uint_32 width = 0, height = 0;
  int channels = 0, depth = 0;
};
bool png_run(png_structp png, png_infop info, PngShape& shape, cv::Mat& out,
             std::vector<png_bytep>& rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_info(png, info);
  const int color = png_get_color_type(png, info);
  const int depth = png_get_bit_depth(png, info);
  // As imdecode(IMREAD_UNCHANGED): palette and low-bit grey expanded, tRNS to alpha, grey with
  // alpha to colour, colour to BGR order, 16 bits kept (in the host's byte order).
  if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  if (color == PNG_COLOR_TYPE_GRAY_ALPHA ||
      (color == PNG_COLOR_TYPE_GRAY && png_get_valid(png, info, PNG_INFO_tRNS)))
    png_set_gray_to_rgb(png);
  png_set_bgr(png);
  if (depth == 16 && std::endian::native == std::endian::little) png_set_swap(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  shape.width = png_get_image_width(png, info);
  shape.height = png_get_image_height(png, info);
  shape.channels = png_get_channels(png, info);
  shape.depth = png_get_bit_depth(png, info);
  if ((shape.depth != 8 && shape.depth != 16) || shape.channels < 1 || shape.channels > 4 ||
      too_big(shape.width, shape.height))
    return false;
  // Straight into the image: no second buffer to fault in and copy.
  out.create(static_cast<int>(shape.height), static_cast<int>(shape.width),
             CV_MAKETYPE(shape.depth == 16 ? CV_16U : CV_8U, shape.channels));
  if (png_get_rowbytes(png, info) != out.cols * out.elemSize()) return false;
  rows.resize(shape.height);
  for (png_uint_32 r = 0; r < shape.height; ++r) rows[r] = out.ptr(static_cast<int>(r));
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  return true;
}

// ---- JPEG (libjpeg-turbo) --------------------------------------------------------------------

struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char msg[JMSG_LENGTH_MAX] = "";
};

void jpeg_on_error(j_common_ptr c) {
  auto* e = reinterpret_cast<JpegError*>(c->err);
  (*c->err->format_message)(c, e->msg);
  std::longjmp(e->jump, 1);
}
void jpeg_on_message(j_common_ptr) {}

struct JpegShape {
  unsigned width = 0, height = 0;
  int channels = 0;
  bool cmyk = false;
};
bool jpeg_run(jpeg_decompress_struct& d, JpegError& err, std::span<const unsigned char> bytes,
              JpegShape& shape, cv::Mat& out, bool& started) {
  if (setjmp(err.jump)) return false;
  jpeg_create_decompress(&d);
  started = true;
  jpeg_mem_src(&d, bytes.data(), static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&d, TRUE);
  if (d.jpeg_color_space == JCS_CMYK || d.jpeg_color_space == JCS_YCCK) {
    shape.cmyk = true;
    return false;
  }
  // As OpenCV asks: grey stays grey, anything else becomes BGR; the default (accurate) DCT.
  d.out_color_space = d.num_components == 1 ? JCS_GRAYSCALE : JCS_EXT_BGR;
  if (too_big(d.image_width, d.image_height)) {
    std::snprintf(err.msg, sizeof err.msg, "a frame of too many pixels");
    return false;
  }
  jpeg_start_decompress(&d);
  shape.width = d.output_width;
  shape.height = d.output_height;
  shape.channels = d.output_components;
  // Straight into the image: no second buffer to fault in and copy.
  out.create(static_cast<int>(shape.height), static_cast<int>(shape.width),
             CV_MAKETYPE(CV_8U, shape.channels));
  while (d.output_scanline < d.output_height) {
    JSAMPROW row = out.ptr(static_cast<int>(d.output_scanline));
    jpeg_read_scanlines(&d, &row, 1);
  }
  jpeg_finish_decompress(&d);
  return true;
}

// ---- PNM -------------------------------------------------------------------------------------

struct Reader {
  std::span<const unsigned char> b;
  std::size_t i = 0;
  bool number(std::int64_t& out, std::int64_t max) { return pnm_number(b, i, out, max); }
};

// ---- BMP -------------------------------------------------------------------------------------

std::uint32_t le16(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8;
}
std::uint32_t le32(const unsigned char* p) {
  return le16(p) | le16(p + 2) << 16;
}
// A channel from a bit-field mask, scaled to 8 bits.
struct Field {
  int shift = 0, bits = 0;
  explicit Field(std::uint32_t mask) {
    if (mask == 0) return;
    while (!(mask & 1u)) {
      mask >>= 1;
      ++shift;
    }
    while (mask & 1u) {
      mask >>= 1;
      ++bits;
    }
  }
  [[nodiscard]] unsigned char get(std::uint32_t px) const {
    if (bits == 0) return 255;
    const std::uint64_t full = (std::uint64_t{1} << bits) - 1;  // bits may be 32
    const std::uint64_t v = (std::uint64_t{px} >> shift) & full;
    return static_cast<unsigned char>((v * 255 + full / 2) / full);
  }
};

}  // namespace

bool pnm_number(std::span<const unsigned char> b, std::size_t& i, std::int64_t& out,
                std::int64_t max) {
  for (;;) {
    while (i < b.size() && std::isspace(b[i]) != 0) ++i;
    if (i < b.size() && b[i] == '#') {  // to the end of the line, CR or LF
      while (i < b.size() && b[i] != '\n' && b[i] != '\r') ++i;
      continue;
    }
    break;
  }
  std::size_t digits = 0;
  out = 0;
  while (i < b.size() && b[i] >= '0' && b[i] <= '9') {
    out = out * 10 + (b[i++] - '0');
    if (++digits > 9 || out > max) return false;
  }
  return digits > 0;
}

Result<cv::Mat> decode_png(std::span<const unsigned char> bytes) {
  PngError err;
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, png_on_error, png_on_warning);
  if (!png) return fail("libpng cannot start");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return fail("libpng cannot start");
  }
  PngSource src{bytes, 0};
  png_set_read_fn(png, &src, png_read_from);
  // The header already passed our size bound; libpng's own limits stay as a second guard.
  png_set_user_limits(png, 30000, 30000);
  PngShape shape;
  cv::Mat m;
  std::vector<png_bytep> rows;
  const bool ok = png_run(png, info, shape, m, rows);
  png_destroy_read_struct(&png, &info, nullptr);
  if (!ok)
    return fail(err.msg[0] ? std::string("corrupt PNG data (") + err.msg + ")"
                           : std::string("an unsupported PNG layout"));
  return m;
}

Result<cv::Mat> decode_jpeg(std::span<const unsigned char> bytes) {
  jpeg_decompress_struct d{};
  JpegError err{};
  d.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = jpeg_on_error;
  err.mgr.output_message = jpeg_on_message;
  JpegShape shape;
  cv::Mat m;
  bool started = false;
  const bool ok = jpeg_run(d, err, bytes, shape, m, started);
  if (started) jpeg_destroy_decompress(&d);
  if (shape.cmyk) return fail("CMYK JPEG images are not read; convert it to RGB or grey");
  if (!ok) return fail(std::string("corrupt JPEG data (") + err.msg + ")");
  return m;
}

Result<cv::Mat> decode_pnm(std::span<const unsigned char> bytes) {
  Reader rd{bytes, 2};
  const char kind = static_cast<char>(bytes[1]);
  std::int64_t w = 0, h = 0, maxval = 1;
  if (!rd.number(w, 1 << 30) || !rd.number(h, 1 << 30) || w <= 0 || h <= 0)
    return fail("a PNM header without a valid size");
  if (too_big(w, h)) return fail("a PNM header declaring too many pixels");
  const bool bitmap = kind == '1' || kind == '4';
  if (!bitmap && (!rd.number(maxval, 65535) || maxval < 1))
    return fail("a PNM header without a maxval in [1, 65535]");
  const int channels = kind == '3' || kind == '6' ? 3 : 1;
  const bool wide = maxval > 255;
  cv::Mat m(static_cast<int>(h), static_cast<int>(w), CV_MAKETYPE(wide ? CV_16U : CV_8U, channels));
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * channels;
  // Samples in file order (RGB for colour), scaled from maxval to the full 8 or 16 bits.
  const std::int64_t full = wide ? 65535 : 255;
  auto put = [&](std::size_t k, std::int64_t v) {
    const std::size_t px = k / channels, c = k % channels;
    const int r = static_cast<int>(px / static_cast<std::size_t>(w));
    const int col = static_cast<int>(px % static_cast<std::size_t>(w));
    const int ch = channels == 3 ? static_cast<int>(2 - c) : 0;  // RGB → BGR
    const std::int64_t s =
        bitmap ? (v ? 0 : full) : (std::min(v, maxval) * full + maxval / 2) / maxval;
    if (wide)
      m.ptr<std::uint16_t>(r)[col * channels + ch] = static_cast<std::uint16_t>(s);
    else
      m.ptr<std::uint8_t>(r)[col * channels + ch] = static_cast<std::uint8_t>(s);
  };
  if (kind <= '3') {  // plain (ASCII)
    for (std::size_t k = 0; k < n; ++k) {
      std::int64_t v = 0;
      if (bitmap) {  // P1: digits need no separator
        while (rd.i < bytes.size() && (std::isspace(bytes[rd.i]) != 0 || bytes[rd.i] == '#')) {
          if (bytes[rd.i] == '#')
            while (rd.i < bytes.size() && bytes[rd.i] != '\n') ++rd.i;
          else
            ++rd.i;
        }
        if (rd.i >= bytes.size() || (bytes[rd.i] != '0' && bytes[rd.i] != '1'))
          return fail("the PNM data ends early or holds something other than 0 and 1");
        v = bytes[rd.i++] - '0';
      } else if (!rd.number(v, 65535)) {
        return fail("the PNM data ends early or holds something other than numbers");
      }
      put(k, v);
    }
    return m;
  }
  // Raw: exactly one whitespace byte after the header.
  if (rd.i >= bytes.size() || std::isspace(bytes[rd.i]) == 0)
    return fail("the PNM header does not end in whitespace");
  ++rd.i;
  const std::size_t avail = bytes.size() - rd.i;
  const unsigned char* p = bytes.data() + rd.i;
  if (bitmap) {  // P4: rows of packed bits, most significant first
    const std::size_t row_bytes = (static_cast<std::size_t>(w) + 7) / 8;
    if (avail < row_bytes * static_cast<std::size_t>(h)) return fail("the PNM data ends early");
    for (std::int64_t r = 0; r < h; ++r)
      for (std::int64_t c = 0; c < w; ++c)
        put(static_cast<std::size_t>(r * w + c),
            (p[static_cast<std::size_t>(r) * row_bytes + static_cast<std::size_t>(c / 8)] >>
             (7 - c % 8)) &
                1);
    return m;
  }
  const std::size_t bps = wide ? 2 : 1;
  if (avail < n * bps) return fail("the PNM data ends early");
  for (std::size_t k = 0; k < n; ++k)
    put(k, wide ? (static_cast<std::int64_t>(p[2 * k]) << 8 | p[2 * k + 1]) : p[k]);
  return m;
}

Result<cv::Mat> decode_bmp(std::span<const unsigned char> b) {
  if (b.size() < 26) return fail("a BMP header cut short");
  const std::uint32_t data_at = le32(&b[10]);
  const std::uint32_t dib = le32(&b[14]);
  std::int64_t w = 0, h = 0;
  std::uint32_t bpp = 0, compression = 0, colours = 0;
  std::uint32_t masks[4] = {0, 0, 0, 0};
  std::size_t palette_at = 0, palette_entry = 4;
  if (dib == 12) {  // OS/2 core header
    w = le16(&b[18]);
    h = le16(&b[20]);
    bpp = le16(&b[24]);
    palette_at = 14 + 12;
    palette_entry = 3;
  } else if (dib >= 40 && b.size() >= 14 + 40) {
    w = static_cast<std::int32_t>(le32(&b[18]));
    h = static_cast<std::int32_t>(le32(&b[22]));
    bpp = le16(&b[28]);
    compression = le32(&b[30]);
    colours = le32(&b[46]);
    palette_at = 14 + dib;
    if (compression == 3 || compression == 6) {  // bit fields: after the header, or in it
      const std::size_t at = 14 + 40;            // after a 40-byte header, or inside a longer one
      const int count = compression == 6 || dib >= 56 ? 4 : 3;
      if (b.size() < at + 4 * count) return fail("a BMP header cut short");
      for (int k = 0; k < count; ++k) masks[k] = le32(&b[at + 4 * k]);
      if (dib == 40) palette_at += 4 * count;
    }
  } else {
    return fail("an unknown BMP header");
  }
  if (compression == 1 || compression == 2) return fail("RLE-compressed BMP images are not read");
  if (compression != 0 && compression != 3 && compression != 6)
    return fail("a BMP compression this build does not read (" + std::to_string(compression) + ")");
  const bool top_down = h < 0;
  if (h < 0) h = -h;
  if (w <= 0 || h <= 0) return fail("a BMP with no pixels");
  if (too_big(w, h)) return fail("a BMP header declaring too many pixels");
  if (bpp != 1 && bpp != 4 && bpp != 8 && bpp != 16 && bpp != 24 && bpp != 32)
    return fail("a BMP bit depth this build does not read (" + std::to_string(bpp) + ")");
  // The palette.
  std::vector<std::array<unsigned char, 3>> palette;
  if (bpp <= 8) {
    const std::size_t n = colours ? std::min<std::size_t>(colours, 256) : std::size_t{1} << bpp;
    if (palette_at + n * palette_entry > b.size()) return fail("a BMP palette cut short");
    for (std::size_t k = 0; k < n; ++k) {
      const unsigned char* e = &b[palette_at + k * palette_entry];
      palette.push_back({e[0], e[1], e[2]});  // B, G, R
    }
  }
  if (bpp == 16 && compression == 0) {  // 5-5-5
    masks[0] = 0x7C00;
    masks[1] = 0x03E0;
    masks[2] = 0x001F;
  }
  if (bpp == 32 && compression == 0) {
    masks[0] = 0x00FF0000;
    masks[1] = 0x0000FF00;
    masks[2] = 0x000000FF;
  }
  const bool alpha = bpp == 32 && masks[3] != 0;
  const std::size_t stride = ((static_cast<std::size_t>(w) * bpp + 31) / 32) * 4;
  if (data_at > b.size() || b.size() - data_at < stride * static_cast<std::size_t>(h))
    return fail("the BMP pixel data ends early");
  cv::Mat m(static_cast<int>(h), static_cast<int>(w), alpha ? CV_8UC4 : CV_8UC3);
  const Field fr(masks[0]), fg(masks[1]), fb(masks[2]), fa(masks[3]);
  for (std::int64_t r = 0; r < h; ++r) {
    const unsigned char* row =
        &b[data_at + stride * static_cast<std::size_t>(top_down ? r : h - 1 - r)];
    unsigned char* out = m.ptr<unsigned char>(static_cast<int>(r));
    for (std::int64_t c = 0; c < w; ++c) {
      unsigned char* px = out + c * m.channels();
      if (bpp <= 8) {
        const std::size_t bit = static_cast<std::size_t>(c) * bpp;
        const unsigned v = (row[bit / 8] >> (8 - bpp - bit % 8)) & ((1u << bpp) - 1u);
        if (v >= palette.size()) return fail("a BMP pixel outside its palette");
        std::memcpy(px, palette[v].data(), 3);
      } else if (bpp == 24) {
        std::memcpy(px, row + 3 * c, 3);
      } else {
        const std::uint32_t v = bpp == 16 ? le16(row + 2 * c) : le32(row + 4 * c);
        px[0] = fb.get(v);
        px[1] = fg.get(v);
        px[2] = fr.get(v);
        if (alpha) px[3] = fa.get(v);
      }
    }
  }
  return m;
}

std::string encode_png(const cv::Mat& bgr) {
  if (bgr.empty() || bgr.type() != CV_8UC3) return {};
  png_image img{};
  img.version = PNG_IMAGE_VERSION;
  img.width = static_cast<png_uint_32>(bgr.cols);
  img.height = static_cast<png_uint_32>(bgr.rows);
  img.format = PNG_FORMAT_BGR;
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&img, nullptr, &size, 0, bgr.data,
                                 static_cast<png_int_32>(bgr.step), nullptr))
    return {};
  std::string out(size, '\0');
  if (!png_image_write_to_memory(&img, out.data(), &size, 0, bgr.data,
                                 static_cast<png_int_32>(bgr.step), nullptr))
    return {};
  out.resize(size);
  return out;
}

}  // namespace sketchbot::vision::codecs
