// Loading images: formats, channels, resizing, and every way a file can be bad.
#include <CppUTest/TestHarness.h>

#include <filesystem>
#include <fstream>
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
