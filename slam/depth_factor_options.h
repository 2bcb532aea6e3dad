#pragma once

// The options every depth weight factor takes (slam/sparse_depth_factors.h,
// slam/relative_depth_factors.h; docs/design.md, "The SLAM maths").

#include <string>

namespace bbc {

// Most bases a depth factor supports (the evaluation keeps them on the stack).
inline constexpr int kMaxFactorBases = 64;

struct DepthFactorOptions {
  // Standard deviation of the depth residual, metres: r = (z − D) / sigma.
  double sigma = 0.05;
  // Pixels whose confidence is below this give no residual (0: every pixel).
  double min_confidence = 0.0;
  // Points closer than this along the optical axis (metres), or behind the camera, give no
  // residual; so does a relative factor's back-projected depth below it.
  double min_depth = 1e-3;
  // Relative factors only: a point whose bilinear cell in frame j spans a depth edge — the
  // largest of the cell's four corner depths D_j more than this times the smallest, or a
  // corner depth not positive — gives no residual: interpolating across an occlusion
  // boundary gives a depth of neither surface, which would pull the poses (0: no test).
  double max_cell_depth_ratio = 0.0;
  // Returns "" when valid, else e.g. "sigma = 0: must be > 0".
  std::string Validate() const;
};

}  // namespace bbc
