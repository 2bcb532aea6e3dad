#pragma once

// What the network takes, as training and every run-time user agree on it (docs/design.md,
// "The network" and "The plug-in"): the grey image, at the training scale.

#include <opencv2/core.hpp>

namespace bbc {

// 8-bit grey (returned as is) or BGR (converted); throws bbc::Error on any other type.
cv::Mat ToGray(const cv::Mat& image);

// The size an image of size `image` has after the base resize to `resize_height` rows, the
// aspect kept (0: unchanged): the scale a network is trained and evaluated at
// (data/augment.h, augment.resize_height) and so the input size a SLAM system gives it
// (runtime/model.h).
cv::Size BaseResizeSize(cv::Size image, int resize_height);

}  // namespace bbc
