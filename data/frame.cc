#include "data/frame.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/check.h"

namespace bbc {

void ValidateFrame(const Frame& frame, const std::string& source) {
  if (frame.image.empty()) BBC_THROW() << source << ": empty image";
  if (frame.image.depth() != CV_8U || (frame.image.channels() != 1 && frame.image.channels() != 3)) {
    BBC_THROW() << source << ": image must be 8-bit grey or colour";
  }
  if (frame.image.cols != frame.camera.width() || frame.image.rows != frame.camera.height()) {
    BBC_THROW() << source << ": image is " << frame.image.cols << "×" << frame.image.rows
                << " but the intrinsics are for " << frame.camera.width() << "×"
                << frame.camera.height();
  }
  if (frame.depth.empty()) return;
  if (frame.depth.type() != CV_32FC1) BBC_THROW() << source << ": depth must be float metres";
  if (frame.depth.size() != frame.image.size()) {
    BBC_THROW() << source << ": depth is " << frame.depth.cols << "×" << frame.depth.rows
                << " but the image is " << frame.image.cols << "×" << frame.image.rows;
  }
  for (int y = 0; y < frame.depth.rows; ++y) {
    const float* row = frame.depth.ptr<float>(y);
    for (int x = 0; x < frame.depth.cols; ++x) {
      if (!std::isfinite(row[x]) || row[x] < 0) {
        BBC_THROW() << source << ": invalid depth " << row[x] << " at pixel (" << x << ", " << y
                    << ")";
      }
    }
  }
}

}  // namespace bbc
