// TSDF fusion and its options (fusion/fusion.h): surfaces, weights, colours, bad input, and an
// observation taken back out (the loop closure's re-fusion).

#include "fusion/fusion.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "common/check.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ErrorOf;
using testing_support::ThrowsErrorWith;

const PinholeCamera kCamera(60.0, 60.0, 39.5, 29.5, 80, 60);

// ---------------------------------------------------------------------------------- fusion

// Depth of the plane z_world = plane_z seen by `camera` at T_cam_world, per pixel.
cv::Mat PlaneDepth(const PinholeCamera& camera, const Pose& T_cam_world, double plane_z) {
  const Pose T_world_cam = T_cam_world.Inverse();
  const Eigen::Vector3d center = T_world_cam.translation();
  const Eigen::Matrix3d R_world_cam = T_world_cam.R();
  cv::Mat depth(camera.height(), camera.width(), CV_32F);
  for (int v = 0; v < camera.height(); ++v) {
    for (int u = 0; u < camera.width(); ++u) {
      const Eigen::Vector3d ray_in_world = R_world_cam * camera.Ray(Eigen::Vector2d(u, v));
      // The ray has z = 1 in the camera, so its parameter at the hit is the depth.
      depth.at<float>(v, u) = static_cast<float>((plane_z - center.z()) / ray_in_world.z());
    }
  }
  return depth;
}

TEST(TsdfFusionTest, PlaneFromThreeViews) {
  FusionOptions options;
  options.voxel_size = 0.02;
  options.truncation = 0.08;
  TsdfFusion fusion(options);
  const double plane_z = 1.5;
  // T_world_cam: cameras near the origin looking along +z at the plane.
  const std::vector<Pose> T_world_cams = {
      Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0)),
      Pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.04, Eigen::Vector3d::UnitY())),
           Eigen::Vector3d(0.05, 0, 0)),
      Pose(Eigen::Quaterniond(Eigen::AngleAxisd(-0.03, Eigen::Vector3d::UnitX())),
           Eigen::Vector3d(0, 0.04, 0.1))};
  // Blue in BGR: the mesh must come back (0, 0, 1) in RGB.
  const cv::Mat image(kCamera.height(), kCamera.width(), CV_8UC3, cv::Scalar(255, 0, 0));
  for (const Pose& T_world_cam : T_world_cams) {
    const Pose T_cam_world = T_world_cam.Inverse();
    cv::Mat depth = PlaneDepth(kCamera, T_cam_world, plane_z);
    depth.row(10).setTo(std::numeric_limits<float>::quiet_NaN());  // missing depths
    depth.row(11).setTo(0.0f);
    fusion.Integrate(image, depth, kCamera, T_cam_world);
  }
  EXPECT_EQ(fusion.integrated(), 3);
  const Mesh mesh = fusion.ExtractMesh();
  ASSERT_FALSE(mesh.empty());
  ASSERT_EQ(mesh.colors.size(), mesh.vertices.size());
  double x_min = 1e9, x_max = -1e9, worst = 0.0;
  Eigen::Vector3d mean_color = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d& v = mesh.vertices[i];
    ASSERT_TRUE(v.allFinite());
    worst = std::max(worst, std::abs(v.z() - plane_z));
    x_min = std::min(x_min, v.x());
    x_max = std::max(x_max, v.x());
    mean_color += mesh.colors[i];
  }
  mean_color /= static_cast<double>(mesh.vertices.size());
  EXPECT_LT(worst, 0.02) << "every vertex within a voxel of the plane";
  // The first view alone spans x ∈ ±1.5·40/60 = ±1 m.
  EXPECT_GT(x_max - x_min, 1.6);
  EXPECT_LT(x_max - x_min, 2.4);
  EXPECT_LT((mean_color - Eigen::Vector3d(0, 0, 1)).norm(), 0.02) << mean_color.transpose();

  // The plane's far half lies beyond max_depth = 1 m: nothing to mesh.
  FusionOptions near = options;
  near.max_depth = 1.0;
  TsdfFusion near_fusion(near);
  near_fusion.Integrate(image, PlaneDepth(kCamera, Pose(), plane_z), kCamera, Pose());
  EXPECT_TRUE(near_fusion.ExtractMesh().empty());
}

// Each pixel's weight is its share of the running average: planes at 1.46 m (weight 1) and
// 1.50 m (weight 3), within the truncation of each other, meet at 1.49 m; pixels of weight 0
// are not fused; the volume keeps 7 bytes a voxel and the mesh is welded (each vertex shared
// by the triangles around it).
TEST(TsdfFusionTest, PixelWeightsAverageTheSurfacesAndZeroWeightIsNotFused) {
  FusionOptions options;
  options.voxel_size = 0.02;
  options.truncation = 0.08;
  TsdfFusion fusion(options);
  const cv::Mat image(kCamera.height(), kCamera.width(), CV_8UC3, cv::Scalar(90, 90, 90));
  cv::Mat weight(kCamera.height(), kCamera.width(), CV_32F, cv::Scalar(1.0f));
  weight.colRange(0, kCamera.width() / 2).setTo(0.0f);  // the left half never fused
  fusion.Integrate(image, PlaneDepth(kCamera, Pose(), 1.46), kCamera, Pose(), weight);
  fusion.Integrate(image, PlaneDepth(kCamera, Pose(), 1.50), kCamera, Pose(), weight * 3);
  const Mesh mesh = fusion.ExtractMesh();
  ASSERT_FALSE(mesh.empty());
  double mean_z = 0, x_min = 1e9;
  for (const Eigen::Vector3d& v : mesh.vertices) {
    mean_z += v.z() / mesh.vertices.size();
    x_min = std::min(x_min, v.x());
  }
  EXPECT_NEAR(mean_z, 1.49, 0.004);
  EXPECT_GT(x_min, -0.05) << "pixels of weight 0 were fused";
  const size_t voxels = fusion.bytes() / 7;
  EXPECT_EQ(fusion.bytes(), 7 * voxels);
  EXPECT_EQ(voxels % (8 * 8 * 8), 0u);  // whole blocks
  EXPECT_LT(mesh.vertices.size(), mesh.triangles.size()) << "a welded grid has about twice as many triangles as vertices";
  EXPECT_TRUE(ThrowsErrorWith([&] { fusion.Integrate(image, PlaneDepth(kCamera, Pose(), 1.5), kCamera, Pose(), cv::Mat(3, 3, CV_32F)); },
                              "the weight must be a CV_32F image of the depth's size"));
}

// Deintegrate takes an observation back out: A, then B, then B out again gives A's volume
// (the mesh within the 16-bit rounding of the averages), and taking A out too leaves nothing.
TEST(TsdfFusionTest, DeintegrateTakesAnObservationBackOut) {
  FusionOptions options;
  options.voxel_size = 0.02;
  options.truncation = 0.08;
  const cv::Mat image(kCamera.height(), kCamera.width(), CV_8UC3, cv::Scalar(40, 120, 200));
  const cv::Mat other(kCamera.height(), kCamera.width(), CV_8UC3, cv::Scalar(250, 10, 10));
  const Pose a, b(Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY())), Eigen::Vector3d(0.1, 0.02, 0.05));
  // Off the voxel grid (z = 1.5 is a voxel layer: its distances are 0, and the rounding would
  // decide their sign).
  const cv::Mat depth_a = PlaneDepth(kCamera, a, 1.509), depth_b = PlaneDepth(kCamera, b, 1.563);
  cv::Mat weight(kCamera.height(), kCamera.width(), CV_32F);
  for (int v = 0; v < weight.rows; ++v) {
    for (int u = 0; u < weight.cols; ++u) weight.at<float>(v, u) = 0.1f + 0.9f * u / weight.cols;
  }
  TsdfFusion alone(options), fusion(options);
  alone.Integrate(image, depth_a, kCamera, a);
  fusion.Integrate(image, depth_a, kCamera, a);
  fusion.Integrate(other, depth_b, kCamera, b, weight);
  const Mesh both = fusion.ExtractMesh();
  fusion.Deintegrate(other, depth_b, kCamera, b, weight);
  EXPECT_EQ(fusion.integrated(), 1);
  const Mesh expected = alone.ExtractMesh(), back = fusion.ExtractMesh();
  ASSERT_FALSE(expected.empty());
  EXPECT_NE(both.vertices.size(), expected.vertices.size());
  ASSERT_EQ(back.vertices.size(), expected.vertices.size());
  double worst = 0, worst_color = 0;
  for (size_t i = 0; i < back.vertices.size(); ++i) {
    worst = std::max(worst, (back.vertices[i] - expected.vertices[i]).norm());
    worst_color = std::max(worst_color, (back.colors[i] - expected.colors[i]).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-3) << "vertices move by the rounding only";
  EXPECT_LE(worst_color, 2.0 / 255) << "colours within the 8-bit rounding";
  fusion.Deintegrate(image, depth_a, kCamera, a);
  EXPECT_TRUE(fusion.ExtractMesh().empty());
  EXPECT_EQ(fusion.integrated(), 0);
}

TEST(TsdfFusionTest, GreyImageAndEmptyVolume) {
  TsdfFusion fusion(FusionOptions{});
  EXPECT_EQ(fusion.integrated(), 0);
  EXPECT_TRUE(fusion.ExtractMesh().empty());
  const cv::Mat grey(kCamera.height(), kCamera.width(), CV_8UC1, cv::Scalar(128));
  fusion.Integrate(grey, PlaneDepth(kCamera, Pose(), 1.5), kCamera, Pose());
  const Mesh mesh = fusion.ExtractMesh();
  ASSERT_FALSE(mesh.empty());
  ASSERT_FALSE(mesh.colors.empty());
  EXPECT_NEAR(mesh.colors[0].x(), 128.0 / 255, 0.01);
  EXPECT_NEAR(mesh.colors[0].y(), 128.0 / 255, 0.01);
  EXPECT_NEAR(mesh.colors[0].z(), 128.0 / 255, 0.01);
}

TEST(TsdfFusionTest, BadInputsThrow) {
  TsdfFusion fusion(FusionOptions{});
  const cv::Mat image(60, 80, CV_8UC3, cv::Scalar(0, 0, 0));
  const cv::Mat depth(60, 80, CV_32F, cv::Scalar(1.0f));
  EXPECT_TRUE(
      ThrowsErrorWith([&] { fusion.Integrate(image, cv::Mat(30, 40, CV_32F, cv::Scalar(1.0f)), kCamera, Pose()); },
                      "TsdfFusion::Integrate: image 80x60 but depth 40x30"));
  EXPECT_TRUE(ThrowsErrorWith([&] { fusion.Integrate(cv::Mat(60, 80, CV_32FC3), depth, kCamera, Pose()); },
                              "TsdfFusion::Integrate: image must be CV_8UC3 (BGR) or CV_8UC1"));
  EXPECT_TRUE(
      ThrowsErrorWith([&] { fusion.Integrate(image, cv::Mat(60, 80, CV_16U, cv::Scalar(1000)), kCamera, Pose()); },
                      "TsdfFusion::Integrate: depth must be a non-empty CV_32F image"));
  EXPECT_TRUE(ThrowsErrorWith([&] { fusion.Integrate(image, depth, kCamera.Resized(40, 30), Pose()); },
                              "TsdfFusion::Integrate: camera 40x30 but depth 80x60"));
  EXPECT_EQ(fusion.integrated(), 0);

  FusionOptions bad;
  bad.voxel_size = 0.0;
  EXPECT_EQ(ErrorOf([&] { TsdfFusion f(bad); }), "FusionOptions: voxel_size = 0: must be in [0.001, 1]");
}

// ---------------------------------------------------------------------------------- options

class KeyRecorder : public OptionsVisitor {
 public:
  std::set<std::string> keys;
  void Field(const char* key, bool&) override { keys.insert(key); }
  void Field(const char* key, int&) override { keys.insert(key); }
  void Field(const char* key, double&) override { keys.insert(key); }
  void Field(const char* key, std::string&) override { keys.insert(key); }
  void Field(const char* key, std::vector<double>&) override { keys.insert(key); }
  void Field(const char* key, std::vector<int>&) override { keys.insert(key); }

 protected:
  void BeginSection(const char*) override {}
  void EndSection() override {}
};

TEST(FusionOptionsTest, VisitAndValidate) {
  FusionOptions options;
  KeyRecorder recorder;
  options.Visit(recorder);
  EXPECT_EQ(recorder.keys,
            (std::set<std::string>{"voxel_size", "truncation", "max_depth", "block_voxels", "weighting", "min_weight", "support_px"}));
  EXPECT_EQ(options.Validate(), "");

  options.voxel_size = 0.0;
  EXPECT_EQ(options.Validate(), "voxel_size = 0: must be in [0.001, 1]");
  options = FusionOptions{};
  options.max_depth = -1.0;
  EXPECT_EQ(options.Validate(), "max_depth = -1: must be in [0.001, 1000]");
  options = FusionOptions{};
  options.truncation = 0.01;
  EXPECT_NE(options.Validate().find("truncation = 0.01"), std::string::npos)
      << options.Validate();
  options = FusionOptions{};
  options.block_voxels = 12;
  EXPECT_EQ(options.Validate(), "block_voxels = 12: must be 4, 8, 16 or 32");
  options = FusionOptions{};
  options.weighting = "soft";
  EXPECT_NE(options.Validate().find("weighting"), std::string::npos) << options.Validate();
  options = FusionOptions{};
  options.min_weight = 0;
  EXPECT_EQ(options.Validate(), "min_weight = 0: must be in (0, 1]");
  options = FusionOptions{};
  options.support_px = -2;
  EXPECT_EQ(options.Validate(), "support_px = -2: must be in [0.001, 10000]");
}

}  // namespace
}  // namespace bbc
