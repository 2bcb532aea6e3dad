#pragma once

// Internal to bbc_slam (not installed): the definition of DepthWeightOptimizer's private
// per-keyframe state, shared by the optimizer core (slam/optimizer.cc), the marginalization
// (slam/marginalizer.cc) and, through their StatePtr templates, the factor collection
// (slam/factor_collection.h). See docs/design.md, "SLAM side".

#include <Eigen/Core>
#include <memory>

#include "runtime/basis_depth.h"
#include "slam/optimizer.h"
#include "slam/pose_manifold.h"

namespace bbc {

struct DepthWeightOptimizer::State {
  Keyframe keyframe;
  // The pose parameter block [t, q] (pose_manifold.h); keyframe.weights is the weight block.
  double pose[kPoseSize];
  int index = 0;
  // For LBA's relative factors (FixedPoseRelativeDepthFactor), fixed for the keyframe's life:
  // its bases interleaved, and at its usable samples (inside, finite bases, confident) the
  // bases as rows and the rays π⁻¹(p).
  std::shared_ptr<const InterleavedBases> interleaved;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> sample_bases;
  Eigen::Matrix3Xd sample_rays;
  // Per sample row: confident enough (min_confidence) for the factors that move poses; LBA
  // takes every row (OptimizerOptions::lba_min_confidence).
  std::vector<uint8_t> sample_strict;
};

}  // namespace bbc
