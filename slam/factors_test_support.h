#pragma once

// Test-only: the helpers several slam/*_test.cc share (a 64×48 camera and bases, random poses and weights, checks).

#include <ceres/cost_function.h>
#include <ceres/numeric_diff_options.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/pose.h"
#include "runtime/basis_depth.h"
#include "slam/pose_manifold.h"
#include "tests/support/bases.h"
#include "tests/support/jacobians.h"

namespace bbc::factors_test_support {

inline constexpr int kWidth = 64, kHeight = 48;

// Bases 1, x/W, y/H and a smooth bump centred at (cx, cy); the left quarter is unconfident.
inline BasisDepth MakeBases(double bump_x = 0.5, double bump_y = 0.5, bool confidence = false) {
  return testing_support::BumpBases(kWidth, kHeight, bump_x, bump_y, confidence ? 0.25 : 0.0);
}

inline PinholeCamera MakeCamera() { return PinholeCamera(50.0, 52.0, 31.7, 23.4, kWidth, kHeight); }

inline double Uniform(std::mt19937_64& rng, double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }

inline Eigen::VectorXd RandomVector(std::mt19937_64& rng, int n, double scale) {
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = Uniform(rng, -scale, scale);
  return v;
}

inline Pose RandomPose(std::mt19937_64& rng, double angle, double translation) {
  const Eigen::Vector3d axis = RandomVector(rng, 3, 1.0).normalized();
  return Pose(Eigen::Quaterniond(Eigen::AngleAxisd(Uniform(rng, -angle, angle), axis)), RandomVector(rng, 3, translation));
}

inline Eigen::VectorXd PoseBlock(const Pose& T) {
  Eigen::VectorXd block(kPoseSize);
  PoseToBlock(T, block.data());
  return block;
}

// Weights whose depth is about 2 m over the image.
inline Eigen::VectorXd RandomWeights(std::mt19937_64& rng) {
  Eigen::VectorXd w(4);
  w << Uniform(rng, 1.8, 2.2), Uniform(rng, -0.5, 0.5), Uniform(rng, -0.5, 0.5), Uniform(rng, -0.4, 0.4);
  return w;
}

// Whether a pixel coordinate is away from the bilinear kinks (integers) and the border.
inline bool AwayFromKinks(double u, double v) {
  const double fu = u - std::floor(u), fv = v - std::floor(v);
  return u > 1 && v > 1 && u < kWidth - 2 && v < kHeight - 2 && fu > 0.05 && fu < 0.95 && fv > 0.05 && fv < 0.95;
}

// Residual 0, every Jacobian 0 and all finite.
inline void ExpectSwitchedOff(const ceres::CostFunction& f, const testing_support::Blocks& blocks, const std::string& name) {
  std::vector<Eigen::MatrixXd> J;
  const Eigen::VectorXd r = testing_support::Evaluate(f, blocks, &J);
  EXPECT_TRUE(r.allFinite()) << name;
  EXPECT_EQ(r.cwiseAbs().maxCoeff(), 0.0) << name;
  for (const Eigen::MatrixXd& m : J) {
    EXPECT_TRUE(m.allFinite()) << name;
    EXPECT_EQ(m.cwiseAbs().maxCoeff(), 0.0) << name;
  }
}

inline std::vector<const double*> Pointers(const testing_support::Blocks& blocks) {
  std::vector<const double*> p;
  for (const Eigen::VectorXd& b : blocks) p.push_back(b.data());
  return p;
}

// Ceres's GradientChecker differentiates with Ridders' method, whose first step (1e-2 of
// the parameter by default) spans many pixels and so many bilinear kinks: start it small.
inline ceres::NumericDiffOptions RiddersWithinOnePixel() {
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-5;
  return options;
}

}  // namespace bbc::factors_test_support
