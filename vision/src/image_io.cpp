#include "sketchbot/vision/image_io.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace sketchbot::vision {

Result<LoadedImage> load_grayscale(const std::string& path, int max_side_px) {
  LoadedImage out;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return fail(path + ": cannot open: " + std::strerror(errno));
  }
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
  if (bytes.empty()) {
    return fail(path + ": the file is empty");
  }
  cv::Mat raw;
  try {
    raw = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {  // undecodable: reported below
    raw.release();
  }
  if (raw.empty() || raw.cols <= 0 || raw.rows <= 0) {
    return fail(path + ": not an image this build can decode (PNG, JPEG, PGM, BMP, ...)");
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

}  // namespace sketchbot::vision
