#pragma once

// Non-learned depth completion of sparse points (docs/design.md, "Baselines and the
// densified input"): the simplest things that could work, which every evaluation table
// prints next to the network, and the densified network input `net.input_fill`.
//
// Both work on a rasterized sparse map (CV_32F metres, 0 = no point, one point per pixel),
// so they see exactly the points the network sees.

#include <opencv2/core.hpp>
#include <string>

namespace bbc {

enum class FillKind {
  kNearest,  // the depth of the closest point (Euclidean distance between pixel centres)
  kLinear,   // barycentric interpolation in the Delaunay triangulation of the points
             // (scipy's griddata 'linear'); nearest outside their convex hull
};

// "nearest" / "linear" → the kind; throws bbc::Error naming `what` otherwise.
FillKind ParseFillKind(const std::string& name, const std::string& what = "fill");
const char* FillKindName(FillKind kind);

// A dense CV_32F map of the same size with every pixel filled. Throws bbc::Error when the
// map has no point or is not CV_32FC1.
cv::Mat FillSparseDepth(const cv::Mat& sparse, FillKind kind);

// Distance in pixels from every pixel to the closest point (CV_32F), the exact Euclidean
// distance between pixel centres.
cv::Mat DistanceToPoints(const cv::Mat& sparse);

}  // namespace bbc
