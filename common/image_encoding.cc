#include "common/image_encoding.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>

#include "common/check.h"

namespace bbc {
namespace {

// The block as a matrix of `type` (no copy), after the layout checks.
cv::Mat View(const EncodedPixels& p, int type, const std::string& source) {
  const size_t pixel = CV_ELEM_SIZE(type);
  if (p.big_endian && pixel > 1) BBC_THROW() << source << ": big-endian " << p.encoding << " is not read";
  if (p.width <= 0 || p.height <= 0 || p.width > 16384 || p.height > 16384 || p.step < static_cast<size_t>(p.width) * pixel ||
      p.bytes < p.step * static_cast<size_t>(p.height)) {
    BBC_THROW() << source << ": " << p.width << "x" << p.height << " " << p.encoding << " with step " << p.step << " needs "
                << p.step * static_cast<size_t>(std::max(p.height, 0)) << " bytes, the message has " << p.bytes;
  }
  return cv::Mat(p.height, p.width, type, const_cast<uint8_t*>(p.data), p.step);
}

}  // namespace

void CheckImageEncoding(const std::string& e, const std::string& source) {
  if (e != "rgb8" && e != "bgr8" && e != "mono8") {
    BBC_THROW() << source << ": encoding '" << e << "' is not read (images: rgb8, bgr8, mono8)";
  }
}

void CheckDepthEncoding(const std::string& e, const std::string& source) {
  if (e != "32FC1" && e != "16UC1") {
    BBC_THROW() << source << ": encoding '" << e << "' is not read (depth: 32FC1 (metres), 16UC1 (millimetres))";
  }
}

cv::Mat ImageFromEncoding(const EncodedPixels& p, const std::string& source) {
  CheckImageEncoding(p.encoding, source);
  cv::Mat out;
  if (p.encoding == "rgb8") {
    cv::cvtColor(View(p, CV_8UC3, source), out, cv::COLOR_RGB2BGR);
  } else if (p.encoding == "bgr8") {
    out = View(p, CV_8UC3, source).clone();
  } else {  // mono8
    out = View(p, CV_8UC1, source).clone();
  }
  return out;
}

cv::Mat DepthFromEncoding(const EncodedPixels& p, const std::string& source) {
  CheckDepthEncoding(p.encoding, source);
  cv::Mat out;
  if (p.encoding == "32FC1") {
    out = View(p, CV_32FC1, source).clone();
    out.forEach<float>([](float& d, const int*) {
      if (!(d > 0.0f && d < 1e30f)) d = 0.0f;
    });
  } else {  // 16UC1 millimetres
    View(p, CV_16UC1, source).convertTo(out, CV_32F, 1.0 / 1000.0);
  }
  return out;
}

}  // namespace bbc
