#pragma once

// Every factor of the depth-weight optimizer (docs/design.md, "The SLAM maths"), one header per
// family, for a host that puts them into its own Ceres problem:
//
//   slam/depth_factor_options.h    DepthFactorOptions, kMaxFactorBases
//   slam/sparse_depth_factors.h    SparseDepthWeightFactor, FixedPointsDepthWeightFactor
//   slam/relative_depth_factors.h  RelativeDepthWeightFactor, FixedPoseRelativeDepthFactor,
//                                  RelativeDepthPairFactor (and their RelativeRows)
//   slam/prior_weight_factor.h     PriorWeightFactor
//   slam/robust_rows.h             ApplyRobustLossPerRow
//   slam/marginalization.h         Marginalize, MarginalPrior, MarginalPriorFactor
//   slam/point_factors.h           ReprojectionFactor, ScaleAnchorFactor, PointPriorFactor

#include "slam/depth_factor_options.h"
#include "slam/marginalization.h"
#include "slam/point_factors.h"
#include "slam/prior_weight_factor.h"
#include "slam/relative_depth_factors.h"
#include "slam/robust_rows.h"
#include "slam/sparse_depth_factors.h"
