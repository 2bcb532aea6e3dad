// Umeyama alignment and the absolute pose error (common/trajectory_metrics.h): exact
// recovery of known similarity and rigid transforms, the hand-computed RMSE of a trajectory
// with known per-pose offsets behind a known Sim(3), proper rotations for reflected and
// planar point sets, AlignPose's geometry, and the errors for too few points.

#include "common/trajectory_metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "common/check.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

std::vector<Eigen::Vector3d> RandomPoints(std::mt19937& rng, int count, const Eigen::Vector3d& spread) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < count; ++i) points.emplace_back(u(rng) * spread.x(), u(rng) * spread.y(), u(rng) * spread.z());
  return points;
}

// T_cam_world of a camera with centre `c` and rotation R_cam_world.
Pose CameraAt(const Eigen::Vector3d& c, const Eigen::Matrix3d& R_cam_world) {
  return Pose(Eigen::Quaterniond(R_cam_world), -(R_cam_world * c));
}

Eigen::Vector3d Centre(const Pose& T) { return -(T.R().transpose() * T.translation()); }

TEST(UmeyamaTest, RecoversSimilarityAndRigidTransformsExactly) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 5; ++trial) {
    const std::vector<Eigen::Vector3d> src = RandomPoints(rng, 12, Eigen::Vector3d(2.0, 1.0, 0.5));
    Similarity truth;
    truth.R = RandomRotation(rng);
    truth.t = Eigen::Vector3d(0.3, -1.2, 2.0) * (trial + 1);
    truth.scale = 0.4 + 0.7 * trial;
    std::vector<Eigen::Vector3d> dst;
    for (const auto& x : src) dst.push_back(truth * x);
    const Similarity fit = Umeyama(src, dst, /*with_scale=*/true);
    EXPECT_NEAR((fit.R - truth.R).norm(), 0.0, 1e-9) << trial;
    EXPECT_NEAR((fit.t - truth.t).norm(), 0.0, 1e-9) << trial;
    EXPECT_NEAR(fit.scale, truth.scale, 1e-9) << trial;

    // Rigid: the same with scale 1.
    std::vector<Eigen::Vector3d> rigid_dst;
    for (const auto& x : src) rigid_dst.push_back(truth.R * x + truth.t);
    const Similarity rigid = Umeyama(src, rigid_dst, /*with_scale=*/false);
    EXPECT_NEAR((rigid.R - truth.R).norm(), 0.0, 1e-9) << trial;
    EXPECT_NEAR((rigid.t - truth.t).norm(), 0.0, 1e-9) << trial;
    EXPECT_EQ(rigid.scale, 1.0);
    // A rigid fit of scaled data keeps scale 1 (and so cannot reach the points).
    const Similarity no_scale = Umeyama(src, dst, /*with_scale=*/false);
    EXPECT_EQ(no_scale.scale, 1.0);
    if (std::abs(truth.scale - 1.0) > 0.1) {
      EXPECT_GT((no_scale * src[0] - dst[0]).norm(), 1e-3);
    }
  }
}

TEST(UmeyamaTest, PlanarPointsStillGiveTheExactRotation) {
  // A rank-2 cross-covariance: the SVD's third axis has a free sign, which the determinant
  // correction must fix.
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<Eigen::Vector3d> src = RandomPoints(rng, 8, Eigen::Vector3d(1.0, 1.0, 0.0));
    const Eigen::Matrix3d R = RandomRotation(rng);
    std::vector<Eigen::Vector3d> dst;
    for (const auto& x : src) dst.push_back(R * x + Eigen::Vector3d(1, 2, 3));
    const Similarity fit = Umeyama(src, dst, true);
    EXPECT_NEAR((fit.R - R).norm(), 0.0, 1e-8) << trial;
    EXPECT_NEAR(fit.R.determinant(), 1.0, 1e-9);
    EXPECT_NEAR(fit.scale, 1.0, 1e-9);
  }
}

TEST(UmeyamaTest, ReflectionGivesTheBestProperRotation) {
  // A thin slab mirrored through its own plane: U Vᵀ is the mirror (det −1); the best proper
  // rotation is the identity, with residuals 2|z|.
  std::mt19937 rng(11);
  const std::vector<Eigen::Vector3d> src = RandomPoints(rng, 30, Eigen::Vector3d(1.0, 1.0, 0.01));
  std::vector<Eigen::Vector3d> dst;
  for (const auto& x : src) dst.emplace_back(x.x(), x.y(), -x.z());
  for (bool with_scale : {false, true}) {
    const Similarity fit = Umeyama(src, dst, with_scale);
    EXPECT_NEAR(fit.R.determinant(), 1.0, 1e-9);
    EXPECT_NEAR((fit.R * fit.R.transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9);
    // Near the identity (the sample's small cross terms tilt it), and at least as good a fit
    // as the identity itself.
    EXPECT_LT((fit.R - Eigen::Matrix3d::Identity()).norm(), 0.02) << with_scale;
    double fit_error = 0.0, identity_error = 0.0;
    for (size_t i = 0; i < src.size(); ++i) {
      fit_error += (dst[i] - fit * src[i]).squaredNorm();
      identity_error += (dst[i] - src[i]).squaredNorm();
    }
    EXPECT_LE(fit_error, identity_error + 1e-12);
  }
}

TEST(UmeyamaTest, TooFewOrMismatchedPointsThrow) {
  const std::vector<Eigen::Vector3d> two = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)};
  EXPECT_TRUE(
      ThrowsErrorWith([&] { Umeyama(two, two, true); }, "trajectory alignment: 2 positions, at least 3 needed"));
  const std::vector<Eigen::Vector3d> three = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0),
                                              Eigen::Vector3d(0, 1, 0)};
  EXPECT_NO_THROW(Umeyama(three, three, true));
  EXPECT_TRUE(ThrowsErrorWith(
      [&] { Umeyama(three, two, false); },
      "trajectory alignment: 3 estimated and 2 ground-truth positions (they must correspond one to one)"));
  const std::vector<Eigen::Vector3d> same(4, Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(ThrowsErrorWith([&] { Umeyama(same, std::vector<Eigen::Vector3d>(4, Eigen::Vector3d::Zero()), true); },
                              "trajectory alignment: the estimated positions all coincide (no motion to align)"));
  const std::vector<Pose> poses(2, Pose::Identity());
  EXPECT_TRUE(ThrowsErrorWith([&] { ComputeApe(poses, poses, false); },
                              "trajectory alignment: 2 positions, at least 3 needed"));
}

// Ground-truth centres on the corners of the cube [−1, 1]³ in Gray-code order (each step 2 m),
// and estimate centres c_gt + d·s_i·e with s_i = ±1 the corner's parity: the offsets have zero
// mean and zero cross-covariance with the corners, so the best alignment of the offset
// centres is the identity rotation and translation, with scale c = 3 / (3 + d²).
struct CubeTrajectory {
  std::vector<Pose> ground_truth;
  std::vector<Eigen::Vector3d> offset_centres;  // in the ground-truth world
  double d = 0.1;
};

CubeTrajectory MakeCube(std::mt19937& rng) {
  CubeTrajectory cube;
  const Eigen::Vector3d e = Eigen::Vector3d(1.0, 2.0, 2.0) / 3.0;
  for (int i = 0; i < 8; ++i) {
    const int g = i ^ (i >> 1);
    const Eigen::Vector3d c((g & 1) ? 1.0 : -1.0, (g & 2) ? 1.0 : -1.0, (g & 4) ? 1.0 : -1.0);
    const double parity = c.x() * c.y() * c.z();
    cube.ground_truth.push_back(CameraAt(c, RandomRotation(rng)));
    cube.offset_centres.push_back(c + cube.d * parity * e);
  }
  return cube;
}

TEST(ApeTest, KnownOffsetsBehindAKnownSimilarityGiveTheHandComputedRmse) {
  std::mt19937 rng(7);
  const CubeTrajectory cube = MakeCube(rng);
  Similarity world;  // estimate world → ground-truth world
  world.R = RandomRotation(rng);
  world.t = Eigen::Vector3d(4.0, -2.0, 1.0);
  world.scale = 2.5;
  std::vector<Pose> estimate;
  for (const Eigen::Vector3d& c : cube.offset_centres) {
    const Eigen::Vector3d c_est = world.R.transpose() * (c - world.t) / world.scale;
    estimate.push_back(CameraAt(c_est, RandomRotation(rng)));
  }
  const double d = cube.d, c = 3.0 / (3.0 + d * d);

  const ApeResult sim3 = ComputeApe(estimate, cube.ground_truth, /*with_scale=*/true);
  // |r_i|² = 3(1 − c)² + c²d² − 2c(1 − c)·d s_i (g_i·e); the last term sums to zero.
  EXPECT_NEAR(sim3.rmse, std::sqrt(3.0 * (1 - c) * (1 - c) + c * c * d * d), 1e-9);
  EXPECT_NEAR(sim3.alignment.scale, c * world.scale, 1e-9);
  EXPECT_NEAR((sim3.alignment.R - world.R).norm(), 0.0, 1e-9);
  EXPECT_EQ(sim3.poses, 8);
  EXPECT_NEAR(sim3.path_length, 14.0, 1e-12);
  EXPECT_GE(sim3.max, sim3.rmse);
  EXPECT_LE(sim3.mean, sim3.rmse + 1e-12);

  // The same offsets behind a rigid motion: SE(3) alignment leaves exactly the offsets.
  std::vector<Pose> rigid_estimate;
  for (const Eigen::Vector3d& x : cube.offset_centres) {
    rigid_estimate.push_back(CameraAt(world.R.transpose() * (x - world.t), RandomRotation(rng)));
  }
  const ApeResult se3 = ComputeApe(rigid_estimate, cube.ground_truth, /*with_scale=*/false);
  EXPECT_NEAR(se3.rmse, d, 1e-9);
  EXPECT_NEAR(se3.mean, d, 1e-9);
  EXPECT_NEAR(se3.max, d, 1e-9);
  EXPECT_EQ(se3.alignment.scale, 1.0);
  EXPECT_NEAR((se3.alignment.t - world.t).norm(), 0.0, 1e-9);

  // The scaled estimate under SE(3) cannot be aligned: its error is far above the offsets.
  EXPECT_GT(ComputeApe(estimate, cube.ground_truth, false).rmse, 0.5);
}

TEST(ApeTest, AlignPoseMovesTheCentreAndKeepsTheView) {
  std::mt19937 rng(13);
  Similarity S;
  S.R = RandomRotation(rng);
  S.t = Eigen::Vector3d(0.5, 1.5, -2.0);
  S.scale = 1.7;
  const Pose T = CameraAt(Eigen::Vector3d(1.0, -0.5, 2.0), RandomRotation(rng));
  const Pose aligned = AlignPose(S, T);
  EXPECT_NEAR((Centre(aligned) - S * Centre(T)).norm(), 0.0, 1e-9);
  // A world point x seen from the camera appears at S x in the aligned world, in the same
  // direction (the camera frame scales by s).
  for (const Eigen::Vector3d& x : RandomPoints(rng, 5, Eigen::Vector3d(3, 3, 3))) {
    EXPECT_NEAR((aligned * (S * x) - S.scale * (T * x)).norm(), 0.0, 1e-9);
  }
  // Aligning an estimate with ComputeApe's alignment lands it on the ground truth.
  const std::vector<Pose> gt = {CameraAt({0, 0, 0}, RandomRotation(rng)), CameraAt({1, 0, 0}, RandomRotation(rng)),
                                CameraAt({0, 1, 0}, RandomRotation(rng)), CameraAt({0, 0, 1}, RandomRotation(rng))};
  std::vector<Pose> est;
  for (const Pose& g : gt) est.push_back(AlignPose(S, g));
  const ApeResult ape = ComputeApe(est, gt, true);
  EXPECT_NEAR(ape.rmse, 0.0, 1e-9);
  for (size_t i = 0; i < gt.size(); ++i) EXPECT_TRUE(AlignPose(ape.alignment, est[i]).IsApprox(gt[i], 1e-9)) << i;
}

}  // namespace
}  // namespace bbc
