#include "common/network_input.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/check.h"

namespace bbc {

cv::Mat ToGray(const cv::Mat& image) {
  if (!(image.depth() == CV_8U && (image.channels() == 1 || image.channels() == 3)))
    BBC_THROW() << "expected an 8-bit grey or BGR image, got type " << image.type();
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

cv::Size BaseResizeSize(cv::Size image, int resize_height) {
  const double base = resize_height > 0 ? static_cast<double>(resize_height) / image.height : 1.0;
  return cv::Size(static_cast<int>(std::lround(image.width * base)), static_cast<int>(std::lround(image.height * base)));
}

}  // namespace bbc
