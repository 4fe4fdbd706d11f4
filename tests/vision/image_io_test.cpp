// Loading images: formats, channels, resizing, and every way a file can be bad.
#include <CppUTest/TestHarness.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sketchbot/vision/image_io.hpp"
#include "support/process.hpp"

using sketchbot::vision::load_grayscale;

TEST_GROUP(ImageIo) {
  std::string dir;
  void setup() override {
    dir = sketchbot::test::temp_dir("imgio");
  }
  void teardown() override {
    std::filesystem::remove_all(dir);
  }
  // A 40x30 colour test card: white, with a black line and a mid-grey square.
  cv::Mat card() {
    cv::Mat m(30, 40, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::line(m, {2, 2}, {37, 2}, cv::Scalar(0, 0, 0), 1);
    cv::rectangle(m, {10, 10}, {19, 19}, cv::Scalar(128, 128, 128), cv::FILLED);
    return m;
  }
};

TEST(ImageIo, EveryFormatDecodesToTheSameGray) {
  for (const char* ext : {".png", ".pgm", ".bmp"}) {
    const std::string path = dir + "/card" + ext;
    cv::Mat src = card();
    if (std::string(ext) == ".pgm") cv::cvtColor(src, src, cv::COLOR_BGR2GRAY);
    CHECK_TRUE(cv::imwrite(path, src));
    auto img = load_grayscale(path);
    STRCMP_EQUAL("", img.error().c_str());
    LONGS_EQUAL(CV_8UC1, img->gray.type());
    LONGS_EQUAL(40, img->gray.cols);
    LONGS_EQUAL(30, img->gray.rows);
    LONGS_EQUAL(0, img->gray.at<unsigned char>(2, 20));
    LONGS_EQUAL(255, img->gray.at<unsigned char>(25, 30));
    LONGS_EQUAL(128, img->gray.at<unsigned char>(15, 15));
  }
}

TEST(ImageIo, JpegIsLossyButClose) {
  const std::string path = dir + "/card.jpg";
  CHECK_TRUE(cv::imwrite(path, card()));
  auto img = load_grayscale(path);
  STRCMP_EQUAL("", img.error().c_str());
  CHECK(std::abs(img->gray.at<unsigned char>(15, 15) - 128) < 8);
}

TEST(ImageIo, TransparentPixelsBecomePaper) {
  cv::Mat m(10, 10, CV_8UC4, cv::Scalar(0, 0, 0, 0));        // transparent black
  m(cv::Rect(0, 0, 5, 10)).setTo(cv::Scalar(0, 0, 0, 255));  // left half opaque black
  const std::string path = dir + "/alpha.png";
  CHECK_TRUE(cv::imwrite(path, m));
  auto img = load_grayscale(path);
  LONGS_EQUAL(0, img->gray.at<unsigned char>(5, 2));
  LONGS_EQUAL(255, img->gray.at<unsigned char>(5, 8));
  LONGS_EQUAL(4, img->source_channels);
}

TEST(ImageIo, SixteenBitIsScaled) {
  cv::Mat m(4, 4, CV_16UC1, cv::Scalar(65535));
  m.at<unsigned short>(0, 0) = 0;
  const std::string path = dir + "/deep.png";
  CHECK_TRUE(cv::imwrite(path, m));
  auto img = load_grayscale(path);
  LONGS_EQUAL(0, img->gray.at<unsigned char>(0, 0));
  LONGS_EQUAL(255, img->gray.at<unsigned char>(3, 3));
}

TEST(ImageIo, ResizeKeepsAspect) {
  const std::string path = dir + "/card.png";
  CHECK_TRUE(cv::imwrite(path, card()));
  auto img = load_grayscale(path, 300);
  LONGS_EQUAL(300, img->gray.cols);
  LONGS_EQUAL(225, img->gray.rows);
  LONGS_EQUAL(40, img->source_width);
}

TEST(ImageIo, MissingFile) {
  auto img = load_grayscale(dir + "/none.png");
  CHECK_FALSE(img.ok());
  STRCMP_EQUAL((dir + "/none.png: cannot open: No such file or directory").c_str(),
               img.error().c_str());
}

TEST(ImageIo, EmptyFile) {
  const std::string path = dir + "/empty.png";
  std::ofstream(path).close();
  auto img = load_grayscale(path);
  STRCMP_EQUAL((path + ": the file is empty").c_str(), img.error().c_str());
}

TEST(ImageIo, CorruptFile) {
  const std::string path = dir + "/corrupt.png";
  std::ofstream(path) << "\x89PNG\r\n\x1a\nthis is not really a png";
  auto img = load_grayscale(path);
  CHECK_FALSE(img.ok());
  STRCMP_CONTAINS("not an image this build reads", img.error().c_str());
}

namespace {
std::string bytes_of(std::initializer_list<int> b) {
  std::string s;
  for (int c : b) s += static_cast<char>(c);
  return s;
}
}  // namespace

TEST(ImageIo, AHeaderDeclaringAHugeImageIsRefusedBeforeDecoding) {
  // Each is a few dozen bytes whose header declares 100000 x 100000 pixels (40 GB as RGBA).
  const std::string png =
      bytes_of({0x89, 'P',  'N',  'G', '\r', '\n', 0x1A, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R', 0,
                1,    0x86, 0xA0, 0,   1,    0x86, 0xA0, 8,    6, 0, 0, 0,  0,   0,   0,   0});
  const std::string jpeg = bytes_of({0xFF, 0xD8, 0xFF, 0xE0, 0,    4,    0, 0, 0xFF, 0xC0, 0,
                                     11,   8,    0xFF, 0xFF, 0xFF, 0xFF, 1, 1, 0x11, 0});
  std::string bmp = bytes_of({'B', 'M', 0, 0,    0,    0, 0, 0,    0,    0,    54,   0, 0, 0,  40,
                              0,   0,   0, 0xA0, 0x86, 1, 0, 0x60, 0x79, 0xFE, 0xFF, 1, 0, 24, 0});
  const std::string pgm = "P5\n# a comment\n100000 100000\n255\n";
  struct Case {
    const char* name;
    const std::string& bytes;
    const char* says;
  };
  for (const Case& c : {Case{"huge.png", png, "the PNG header declares 100000 x 100000 pixels"},
                        Case{"huge.jpg", jpeg, "the JPEG header declares 65535 x 65535 pixels"},
                        Case{"huge.bmp", bmp, "the BMP header declares 100000 x 100000 pixels"},
                        Case{"huge.pgm", pgm, "the PNM header declares 100000 x 100000 pixels"}}) {
    const std::string path = dir + "/" + c.name;
    std::ofstream(path, std::ios::binary) << c.bytes;
    auto img = load_grayscale(path);
    CHECK_FALSE(img.ok());
    STRCMP_CONTAINS(c.says, img.error().c_str());
    STRCMP_CONTAINS("at most 30000 per side and 50 megapixels are read", img.error().c_str());
  }
}

TEST(ImageIo, APnmMagicWithoutWhitespaceIsNotHandedToAnotherDecoder) {
  // libFuzzer's find (tests/fuzz/regressions/fuzz_image/): "P533..." with "DICM" at byte 128.
  // Taken for PNM, OpenCV gave it to its DICOM decoder, which aborted on an assertion.
  const std::string path = dir + "/p533.pgm";
  std::ofstream(path, std::ios::binary) << sketchbot::test::read_file(sketchbot::test::source(
      "tests/fuzz/regressions/fuzz_image/pnm-magic-without-space-went-to-gdcm"));
  auto img = load_grayscale(path);
  CHECK_FALSE(img.ok());
  STRCMP_CONTAINS("not an image this build reads", img.error().c_str());
}

TEST(ImageIo, HeadersOfEveryFormatGiveTheirSize) {
  for (const char* ext : {".png", ".jpg", ".bmp", ".pgm", ".ppm"}) {
    std::vector<unsigned char> buf;
    cv::Mat m = card();
    if (std::string(ext) == ".pgm") cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);
    CHECK(cv::imencode(ext, m, buf));
    const auto h = sketchbot::vision::read_image_header(buf);
    CHECK_TEXT(h.has_value(), ext);
    LONGS_EQUAL(40, h->width);
    LONGS_EQUAL(30, h->height);
  }
  // Every prefix of a real PNG or JPEG either gives the true size or nothing; never a crash.
  for (const char* ext : {".png", ".jpg"}) {
    std::vector<unsigned char> buf;
    CHECK(cv::imencode(ext, card(), buf));
    for (std::size_t n = 0; n < std::min<std::size_t>(buf.size(), 400); ++n) {
      const auto h = sketchbot::vision::read_image_header(std::span(buf.data(), n));
      if (h) CHECK(h->width == 40 && h->height == 30);
    }
  }
}

TEST(ImageIo, TruncatedPng) {
  const std::string good = dir + "/card.png";
  CHECK_TRUE(cv::imwrite(good, card()));
  std::string bytes = sketchbot::test::read_file(good);
  const std::string path = dir + "/cut.png";
  std::ofstream(path, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  auto img = load_grayscale(path);
  CHECK_FALSE(img.ok());
  CHECK_FALSE(img.ok());
}

// Our decoders (libpng, libjpeg-turbo, PNM and BMP readers) against OpenCV's imdecode as the
// independent reference: the same pixels, format by format and variant by variant.
namespace {

cv::Mat photo_like(int w, int h, int channels) {
  cv::Mat m(h, w, CV_8UC3);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c)
      m.at<cv::Vec3b>(r, c) = cv::Vec3b(static_cast<unsigned char>((r * 7 + c * 3) % 256),
                                        static_cast<unsigned char>((r * c) % 256),
                                        static_cast<unsigned char>((255 - c * 5) % 256));
  cv::circle(m, {w / 2, h / 2}, std::min(w, h) / 3, cv::Scalar(20, 200, 90), 3, cv::LINE_AA);
  if (channels == 1) cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);
  return m;
}

// Decoded by us, and by OpenCV's imdecode as it is, then to gray the way the loader did when it
// used imdecode (16 bits / 257, BGR to gray with cvtColor): the same gray, pixel for pixel.
void same_as_opencv(const std::vector<unsigned char>& bytes, const char* what, int tol = 0) {
  const auto ours = sketchbot::vision::decode_grayscale(bytes, what);
  if (!ours) FAIL((std::string(what) + ": " + ours.error()).c_str());
  cv::Mat ref = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  CHECK_FALSE(ref.empty());
  if (ref.depth() == CV_16U) ref.convertTo(ref, CV_8U, 1.0 / 257.0);
  if (ref.channels() == 3) cv::cvtColor(ref, ref, cv::COLOR_BGR2GRAY);
  LONGS_EQUAL(ref.cols, ours->gray.cols);
  LONGS_EQUAL(ref.rows, ours->gray.rows);
  cv::Mat diff;
  cv::absdiff(ref, ours->gray, diff);
  double worst = 0;
  cv::minMaxLoc(diff, nullptr, &worst);
  if (worst > tol) FAIL((std::string(what) + ": differs by " + std::to_string(worst)).c_str());
}

std::vector<unsigned char> encoded(const char* ext, const cv::Mat& m,
                                   std::vector<int> params = {}) {
  std::vector<unsigned char> out;
  CHECK_TRUE(cv::imencode(ext, m, out, params));
  return out;
}

void put16(std::vector<unsigned char>& b, std::uint32_t v) {
  b.push_back(static_cast<unsigned char>(v));
  b.push_back(static_cast<unsigned char>(v >> 8));
}
void put32(std::vector<unsigned char>& b, std::uint32_t v) {
  put16(b, v & 0xFFFF);
  put16(b, v >> 16);
}

// A BMP by hand: BITMAPINFOHEADER, bpp 1/4/8 (palette of `colours` greys) or 16/32 (bit fields
// when masks are given), rows bottom-up unless top_down, from `value(r, c)` per pixel.
std::vector<unsigned char> bmp(int w, int h, int bpp, bool top_down,
                               std::vector<std::uint32_t> masks,
                               const std::function<std::uint32_t(int, int)>& value) {
  const std::size_t stride = ((static_cast<std::size_t>(w) * bpp + 31) / 32) * 4;
  const int colours = bpp <= 8 ? 1 << bpp : 0;
  const std::uint32_t data_at =
      14 + 40 + 4 * static_cast<std::uint32_t>(masks.size()) + 4 * colours;
  std::vector<unsigned char> b = {'B', 'M'};
  put32(b, data_at + static_cast<std::uint32_t>(stride * h));
  put32(b, 0);
  put32(b, data_at);
  put32(b, 40);
  put32(b, static_cast<std::uint32_t>(w));
  put32(b, static_cast<std::uint32_t>(top_down ? -h : h));
  put16(b, 1);
  put16(b, static_cast<std::uint32_t>(bpp));
  put32(b, masks.empty() ? 0 : 3);
  put32(b, static_cast<std::uint32_t>(stride * h));
  put32(b, 2835);
  put32(b, 2835);
  put32(b, static_cast<std::uint32_t>(colours));
  put32(b, 0);
  for (std::uint32_t m : masks) put32(b, m);
  for (int k = 0; k < colours; ++k) {
    const auto g = static_cast<unsigned char>(k * 255 / (colours - 1));
    b.insert(b.end(), {g, static_cast<unsigned char>(255 - g), g, 0});
  }
  for (int i = 0; i < h; ++i) {
    const int r = top_down ? i : h - 1 - i;
    std::vector<unsigned char> row(stride, 0);
    for (int c = 0; c < w; ++c) {
      const std::uint32_t v = value(r, c);
      if (bpp <= 8) {
        const std::size_t bit = static_cast<std::size_t>(c) * bpp;
        row[bit / 8] |= static_cast<unsigned char>(v << (8 - bpp - bit % 8));
      } else {
        for (int k = 0; k < bpp / 8; ++k)
          row[static_cast<std::size_t>(c) * bpp / 8 + k] = static_cast<unsigned char>(v >> (8 * k));
      }
    }
    b.insert(b.end(), row.begin(), row.end());
  }
  return b;
}

}  // namespace

TEST(ImageIo, PngAndJpegDecodeAsOpenCvDoes) {
  for (int ch : {1, 3}) {
    const cv::Mat m = photo_like(61, 37, ch);
    same_as_opencv(encoded(".png", m), "png");
    same_as_opencv(encoded(".jpg", m, {cv::IMWRITE_JPEG_QUALITY, 80}), "jpeg");
    same_as_opencv(encoded(".jpg", m, {cv::IMWRITE_JPEG_PROGRESSIVE, 1}), "progressive jpeg");
    cv::Mat m16;
    m.convertTo(m16, CV_16U, 257.0);
    same_as_opencv(encoded(".png", m16), "16-bit png", 1);
  }
  // Palette PNGs come out of OpenCV's writer only as 1-bit "bilevel" images.
  cv::Mat bw = photo_like(33, 20, 1) > 100;
  same_as_opencv(encoded(".png", bw, {cv::IMWRITE_PNG_BILEVEL, 1}), "1-bit png");
}

TEST(ImageIo, EveryPnmVariantDecodesAsOpenCvDoes) {
  const cv::Mat g = photo_like(29, 17, 1), c = photo_like(29, 17, 3);
  same_as_opencv(encoded(".pgm", g), "P5");
  same_as_opencv(encoded(".pgm", g, {cv::IMWRITE_PXM_BINARY, 0}), "P2");
  same_as_opencv(encoded(".ppm", c), "P6");
  same_as_opencv(encoded(".ppm", c, {cv::IMWRITE_PXM_BINARY, 0}), "P3");
  same_as_opencv(encoded(".pbm", g > 128), "P4");
  same_as_opencv(encoded(".pbm", g > 128, {cv::IMWRITE_PXM_BINARY, 0}), "P1");
  cv::Mat g16;
  g.convertTo(g16, CV_16U, 257.0);
  same_as_opencv(encoded(".pgm", g16), "16-bit P5", 1);
  // A maxval other than 255, comments in the header, P1 digits without separators.
  const std::string odd = "P2\n# a comment\n3 1 # width height\n15\n0 7 15\n";
  const auto img = sketchbot::vision::decode_grayscale(
      std::vector<unsigned char>(odd.begin(), odd.end()), "odd.pgm");
  STRCMP_EQUAL("", img.error().c_str());
  LONGS_EQUAL(0, img->gray.at<unsigned char>(0, 0));
  LONGS_EQUAL(119, img->gray.at<unsigned char>(0, 1));  // 7 / 15 of 255, rounded
  LONGS_EQUAL(255, img->gray.at<unsigned char>(0, 2));
  const std::string tight = "P1\n4 1\n0101";
  const auto bits = sketchbot::vision::decode_grayscale(
      std::vector<unsigned char>(tight.begin(), tight.end()), "tight.pbm");
  STRCMP_EQUAL("", bits.error().c_str());
  LONGS_EQUAL(255, bits->gray.at<unsigned char>(0, 0));  // 0 is white in a bitmap
  LONGS_EQUAL(0, bits->gray.at<unsigned char>(0, 1));
}

TEST(ImageIo, EveryBmpVariantDecodesAsOpenCvDoes) {
  const cv::Mat c = photo_like(23, 13, 3);
  same_as_opencv(encoded(".bmp", c), "24-bit bmp");
  same_as_opencv(encoded(".bmp", photo_like(23, 13, 1)), "8-bit bmp");
  auto px = [&](int r, int col) {
    const cv::Vec3b v = c.at<cv::Vec3b>(r, col);
    return std::uint32_t{v[0]} | std::uint32_t{v[1]} << 8 | std::uint32_t{v[2]} << 16;
  };
  for (bool top_down : {false, true}) {
    same_as_opencv(bmp(23, 13, 1, top_down, {}, [](int r, int col) { return (r + col) % 2u; }),
                   "1-bit bmp");
    same_as_opencv(bmp(23, 13, 4, top_down, {}, [](int r, int col) { return (r * col) % 16u; }),
                   "4-bit bmp");
    same_as_opencv(
        bmp(23, 13, 8, top_down, {}, [](int r, int col) { return (r * 9 + col) % 256u; }),
        "8-bit bmp");
    same_as_opencv(bmp(23, 13, 32, top_down, {}, px), "32-bit bmp");
    // 16 bits, 5-6-5 bit fields and 5-5-5 without. OpenCV shifts a 5- or 6-bit channel to 8 bits
    // (31 → 248); we scale it (31 → 255), so 5-6-5 grays differ by a few levels.
    same_as_opencv(bmp(23, 13, 16, top_down, {0xF800, 0x07E0, 0x001F},
                       [](int r, int col) {
                         return static_cast<std::uint32_t>((r * 2000 + col * 37) & 0xFFFF);
                       }),
                   "16-bit 565 bmp", 8);
    same_as_opencv(bmp(23, 13, 16, top_down, {},
                       [](int r, int col) {
                         return static_cast<std::uint32_t>((r * 2000 + col * 37) & 0x7FFF);
                       }),
                   "16-bit 555 bmp", 8);
  }
}

TEST(ImageIo, BadDataInsideAGoodHeaderNamesTheFileAndTheReason) {
  struct Case {
    std::string bytes;
    const char* says;
  };
  const std::vector<unsigned char> jpg = encoded(".jpg", photo_like(40, 30, 3));
  std::string cut_jpeg(jpg.begin(), jpg.begin() + 400);
  std::string rle = std::string(
      reinterpret_cast<const char*>(bmp(4, 4, 8, false, {}, [](int, int) { return 1u; }).data()),
      14 + 40 + 1024 + 16);
  rle[30] = 1;  // BI_RLE8
  const std::vector<Case> cases = {
      {"P5\n4 4\n255\n\x01\x02", "the PNM data ends early"},
      {"P2\n2 1\n255\n1 x", "something other than numbers"},
      {"P5\n4 4\n0\n", "maxval"},
      {cut_jpeg, "corrupt JPEG data"},
      {rle, "RLE-compressed BMP"},
  };
  for (const Case& c : cases) {
    const auto img = sketchbot::vision::decode_grayscale(
        std::vector<unsigned char>(c.bytes.begin(), c.bytes.end()), "bad.img");
    CHECK_FALSE(img.ok());
    STRCMP_CONTAINS("bad.img: ", img.error().c_str());
    if (img.error().find(c.says) == std::string::npos) FAIL(img.error().c_str());
  }
}

TEST(ImageIo, APnmCommentEndsAtCarriageReturnForTheHeaderAndTheDecoderAlike) {
  // The fuzzer found the sniffer (comments to LF) and the decoder (to CR or LF) reading
  // different sizes, so the bound checked one and the decoder allocated the other.
  const std::string ok_cr = "P2\n#c\r2 1\n255\n0 255\n";
  const auto img = sketchbot::vision::decode_grayscale(
      std::vector<unsigned char>(ok_cr.begin(), ok_cr.end()), "cr.pgm");
  STRCMP_EQUAL("", img.error().c_str());
  LONGS_EQUAL(2, img->gray.cols);
  const std::string huge = "P5\n#c\r30000 30000\n255\n";
  const auto big = sketchbot::vision::decode_grayscale(
      std::vector<unsigned char>(huge.begin(), huge.end()), "huge.pgm");
  CHECK_FALSE(big.ok());
  STRCMP_CONTAINS("megapixels are read", big.error().c_str());
}
