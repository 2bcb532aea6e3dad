#include "mesh/mesh.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>

#include "common/check.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ErrorOf;
using testing_support::ThrowsErrorWith;

namespace fs = std::filesystem;
using testing_support::CountEntries;
using testing_support::FreshDir;

// An n × n grid of quads (two triangles each) over [x0, x1] × [y0, y1] at height z.
Mesh Grid(double x0, double x1, double y0, double y1, double z, int n) {
  Mesh mesh;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      mesh.vertices.emplace_back(x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * j / n, z);
    }
  }
  auto id = [n](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      mesh.triangles.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      mesh.triangles.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  }
  return mesh;
}

// A square of side `side` centred at `center`, facing the camera (normal along z).
Mesh Quad(const Eigen::Vector3d& center, double side, const Eigen::Vector3d& rgb) {
  Mesh mesh = Grid(-side / 2, side / 2, -side / 2, side / 2, 0.0, 1);
  for (Eigen::Vector3d& v : mesh.vertices) v += center;
  mesh.colors.assign(mesh.vertices.size(), rgb);
  return mesh;
}

// Appends b to a.
Mesh Merge(Mesh a, const Mesh& b) {
  const int offset = static_cast<int>(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  a.colors.insert(a.colors.end(), b.colors.begin(), b.colors.end());
  for (const Eigen::Vector3i& t : b.triangles) a.triangles.push_back(t + Eigen::Vector3i::Constant(offset));
  return a;
}

const PinholeCamera kCamera(60.0, 60.0, 39.5, 29.5, 80, 60);

// ---------------------------------------------------------------------------------- PLY I/O

TEST(MeshIoTest, WriteReadRoundTrip) {
  const std::string dir = FreshDir("mesh_io_round_trip");
  Mesh mesh;
  mesh.vertices = {{0.125, -1.5, 2.0}, {1.0, 0.0, 3.25}, {0.0, 1.0, -0.5}, {1.0, 1.0, 1e-3}};
  mesh.colors = {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}, {0.2, 0.4, 0.6}};
  mesh.triangles = {{0, 1, 2}, {1, 3, 2}};
  const std::string path = dir + "/mesh.ply";
  WriteMesh(path, mesh);
  EXPECT_EQ(CountEntries(dir), 1u) << "the temporary file must be gone";

  const Mesh read = ReadMesh(path);
  ASSERT_EQ(read.vertices.size(), mesh.vertices.size());
  ASSERT_EQ(read.colors.size(), mesh.colors.size());
  ASSERT_EQ(read.triangles.size(), mesh.triangles.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    EXPECT_LT((read.vertices[i] - mesh.vertices[i]).norm(), 1e-12) << "vertex " << i;  // doubles
    // Colours are stored as 8 bits.
    EXPECT_LT((read.colors[i] - mesh.colors[i]).cwiseAbs().maxCoeff(), 0.5 / 255 + 1e-9)
        << "colour " << i;
  }
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    EXPECT_EQ(read.triangles[i], mesh.triangles[i]) << "triangle " << i;
  }

  // Without colours: none come back.
  mesh.colors.clear();
  WriteMesh(path, mesh);
  EXPECT_TRUE(ReadMesh(path).colors.empty());
}

TEST(MeshIoTest, ReadMissingOrCorruptThrowsNamingThePath) {
  const std::string dir = FreshDir("mesh_io_bad");
  const std::string missing = dir + "/missing.ply";
  EXPECT_NE(ErrorOf([&] { ReadMesh(missing); }).find(missing), std::string::npos);

  const std::string corrupt = dir + "/corrupt.ply";
  {
    std::ofstream out(corrupt, std::ios::binary);
    for (int i = 0; i < 4096; ++i) out.put(static_cast<char>((i * 7919 + 13) & 0xff));
  }
  const std::string corrupt_error = ErrorOf([&] { ReadMesh(corrupt); });
  EXPECT_NE(corrupt_error.find(corrupt), std::string::npos) << corrupt_error;

  // A PLY header promising more than the file holds.
  const std::string truncated = dir + "/truncated.ply";
  {
    std::ofstream out(truncated, std::ios::binary);
    out << "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty double x\n"
           "property double y\nproperty double z\nelement face 50\n"
           "property list uchar uint vertex_indices\nend_header\n";
    for (int i = 0; i < 100; ++i) out.put('\x01');
  }
  const std::string truncated_error = ErrorOf([&] { ReadMesh(truncated); });
  EXPECT_NE(truncated_error.find(truncated), std::string::npos) << truncated_error;

  // A valid PLY without faces (a point cloud) is no triangle mesh.
  const std::string points = dir + "/points.ply";
  {
    std::ofstream out(points);
    out << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
           "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  }
  const std::string points_error = ErrorOf([&] { ReadMesh(points); });
  EXPECT_NE(points_error.find(points), std::string::npos) << points_error;
}

TEST(MeshIoTest, WriteToMissingFolderThrowsAndLeavesNothing) {
  const std::string dir = FreshDir("mesh_io_missing_folder");
  const std::string path = dir + "/no_such_folder/mesh.ply";
  const std::string error = ErrorOf([&] { WriteMesh(path, Grid(0, 1, 0, 1, 0, 1)); });
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_FALSE(fs::exists(dir + "/no_such_folder"));
  EXPECT_EQ(CountEntries(dir), 0u);
}

TEST(MeshIoTest, WriteRejectsBadMeshes) {
  const std::string dir = FreshDir("mesh_io_bad_mesh");
  EXPECT_TRUE(ThrowsErrorWith([&] { WriteMesh(dir + "/empty.ply", Mesh{}); },
                              "empty.ply: refusing to write a mesh without triangles"));
  Mesh bad = Grid(0, 1, 0, 1, 0, 1);
  bad.triangles.emplace_back(0, 1, 99);
  EXPECT_TRUE(ThrowsErrorWith([&] { WriteMesh(dir + "/bad.ply", bad); },
                              "bad.ply: triangle ( 0  1 99) indexes past 4 vertices"));
  EXPECT_EQ(CountEntries(dir), 0u);
}

TEST(MeshTest, TransformMeshMapsEveryVertex) {
  Mesh mesh = Grid(0, 1, 0, 1, 0, 1);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d t(1, 2, 3);
  const Mesh moved = TransformMesh(mesh, R, t, 2.0);
  ASSERT_EQ(moved.vertices.size(), mesh.vertices.size());
  EXPECT_EQ(moved.triangles, mesh.triangles);
  // (1, 0, 0) → 2·(0, 1, 0) + t.
  EXPECT_LT((moved.vertices[1] - Eigen::Vector3d(1, 4, 3)).norm(), 1e-12);
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    EXPECT_LT((moved.vertices[i] - (2.0 * R * mesh.vertices[i] + t)).norm(), 1e-12);
  }
}

// ---------------------------------------------------------------------------------- metrics

TEST(CompareMeshesTest, SquareShiftedAlongItsNormal) {
  const Mesh truth = Grid(0, 1, 0, 1, 0.0, 1);
  const Mesh estimate = Grid(0, 1, 0, 1, 0.03, 1);
  const MeshMetrics m = CompareMeshes(estimate, truth, 0.05, 20000, 7);
  EXPECT_EQ(m.estimate_samples, 20000);
  EXPECT_EQ(m.ground_truth_samples, 20000);
  EXPECT_NEAR(m.accuracy, 0.03, 0.003);
  EXPECT_NEAR(m.completion, 0.03, 0.003);
  EXPECT_GE(m.accuracy, 0.03 - 1e-9);  // no point is nearer than the shift
  EXPECT_DOUBLE_EQ(m.precision, 1.0);
  EXPECT_DOUBLE_EQ(m.recall, 1.0);
  EXPECT_DOUBLE_EQ(m.fscore, 1.0);
  EXPECT_DOUBLE_EQ(m.threshold, 0.05);

  const MeshMetrics tight = CompareMeshes(estimate, truth, 0.02, 20000, 7);
  EXPECT_DOUBLE_EQ(tight.precision, 0.0);
  EXPECT_DOUBLE_EQ(tight.recall, 0.0);
  EXPECT_DOUBLE_EQ(tight.fscore, 0.0);
}

TEST(CompareMeshesTest, LargerGroundTruthLowersRecallNotPrecision) {
  // Estimate [0, 1]², ground truth [0, 2] × [0, 1]: the extra half lies up to 1 m away.
  const Mesh estimate = Grid(0, 1, 0, 1, 0.0, 4);
  const Mesh truth = Grid(0, 2, 0, 1, 0.0, 4);
  const MeshMetrics m = CompareMeshes(estimate, truth, 0.05, 20000, 3);
  EXPECT_DOUBLE_EQ(m.precision, 1.0);
  // GT samples within 5 cm of the estimate: x < 1.05 of x ∈ [0, 2].
  EXPECT_NEAR(m.recall, 1.05 / 2.0, 0.015);
  // Completion: half the GT at ~0, half at distance x − 1 ∈ [0, 1] (mean 0.5): 0.25.
  EXPECT_NEAR(m.completion, 0.25, 0.01);
  EXPECT_LT(m.accuracy, 0.01);
  EXPECT_GT(m.completion, 10 * m.accuracy);
  EXPECT_NEAR(m.fscore, 2 * m.precision * m.recall / (m.precision + m.recall), 1e-12);

  // Only the part with x < 0.5 was seen: everything seen is reconstructed.
  const MeshMetrics seen = CompareMeshes(estimate, truth, 0.05, 20000, 3,
                                         [](const Eigen::Vector3d& p) { return p.x() < 0.5; });
  EXPECT_DOUBLE_EQ(seen.recall, 1.0);
  EXPECT_LT(seen.completion, 0.01);
  EXPECT_NEAR(seen.ground_truth_samples, 20000 / 4, 300);
  EXPECT_DOUBLE_EQ(seen.precision, 1.0);

  // Seeded: the same seed gives the same numbers, another seed other samples.
  const MeshMetrics again = CompareMeshes(estimate, truth, 0.05, 20000, 3);
  EXPECT_EQ(again.accuracy, m.accuracy);
  EXPECT_EQ(again.completion, m.completion);
  EXPECT_NE(CompareMeshes(estimate, truth, 0.05, 20000, 4).completion, m.completion);
}

TEST(CompareMeshesTest, EmptyOrInvisibleThrows) {
  const Mesh square = Grid(0, 1, 0, 1, 0.0, 1);
  EXPECT_TRUE(ThrowsErrorWith([&] { CompareMeshes(Mesh{}, square); }, "CompareMeshes: the estimated mesh is empty"));
  EXPECT_TRUE(ThrowsErrorWith([&] { CompareMeshes(square, Mesh{}); }, "CompareMeshes: the ground-truth mesh is empty"));
  EXPECT_TRUE(ThrowsErrorWith(
      [&] { CompareMeshes(square, square, 0.05, 1000, 0, [](const Eigen::Vector3d&) { return false; }); },
      "CompareMeshes: no ground-truth sample is visible"));
}

// ---------------------------------------------------------------------------------- render

bool IsWhite(const cv::Vec3b& p) { return p == cv::Vec3b(255, 255, 255); }

TEST(RenderMeshTest, QuadCoversItsProjection) {
  // Side 1 m at 2 m: ±0.25·60 = ±15 px around the principal point (39.5, 29.5).
  const Mesh quad = Quad({0, 0, 2}, 1.0, {1.0, 0.0, 0.0});
  const cv::Mat image = RenderMesh(quad, kCamera, Pose());
  ASSERT_EQ(image.type(), CV_8UC3);
  ASSERT_EQ(image.rows, 60);
  ASSERT_EQ(image.cols, 80);
  const cv::Vec3b center = image.at<cv::Vec3b>(30, 40);
  EXPECT_FALSE(IsWhite(center));
  EXPECT_GT(center[2], 200) << "red (BGR)";
  EXPECT_LT(center[0], 10);
  EXPECT_LT(center[1], 10);
  EXPECT_TRUE(IsWhite(image.at<cv::Vec3b>(0, 0)));
  EXPECT_TRUE(IsWhite(image.at<cv::Vec3b>(59, 79)));
  EXPECT_TRUE(IsWhite(image.at<cv::Vec3b>(30, 23)));   // left of u = 24.5
  EXPECT_FALSE(IsWhite(image.at<cv::Vec3b>(30, 26)));  // just inside
  EXPECT_TRUE(IsWhite(image.at<cv::Vec3b>(30, 56)));   // right of u = 54.5
  int covered = 0;
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < image.cols; ++u) covered += !IsWhite(image.at<cv::Vec3b>(v, u));
  }
  EXPECT_EQ(covered, 30 * 30);  // pixel centres 25 … 54 by 15 … 44
}

TEST(RenderMeshTest, TiltedQuadIsDarker) {
  Mesh facing = Quad({0, 0, 0}, 1.0, {0, 0, 0});
  facing.colors.clear();  // grey
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(M_PI / 3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d at(0, 0, 2);
  const cv::Mat lit = RenderMesh(TransformMesh(facing, Eigen::Matrix3d::Identity(), at), kCamera, Pose());
  const cv::Mat dim = RenderMesh(TransformMesh(facing, tilt, at), kCamera, Pose());
  const int lit_value = lit.at<cv::Vec3b>(30, 40)[1];
  const int dim_value = dim.at<cv::Vec3b>(30, 40)[1];
  // Grey 0.8 × (0.25 + 0.75·|n·l|): ~204 facing, ~128 at 60°.
  EXPECT_NEAR(lit_value, 204, 3);
  EXPECT_NEAR(dim_value, 128, 6);
  EXPECT_GT(lit_value, dim_value + 50);
}

// cull_back_faces drops a triangle whose winding faces away from the camera: the same quad
// is drawn one way round and not the other (turned by 180° about y).
TEST(RenderMeshTest, BackFacesAreCulledOnRequest) {
  const Mesh quad = Quad({0, 0, 0}, 1.0, {1, 0, 0});
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Mesh one = TransformMesh(quad, Eigen::Matrix3d::Identity(), {0, 0, 2}), other = TransformMesh(quad, turn, {0, 0, 2});
  EXPECT_FALSE(IsWhite(RenderMesh(one, kCamera, Pose()).at<cv::Vec3b>(30, 40)));
  EXPECT_FALSE(IsWhite(RenderMesh(other, kCamera, Pose()).at<cv::Vec3b>(30, 40)));
  const bool one_culled = IsWhite(RenderMesh(one, kCamera, Pose(), true).at<cv::Vec3b>(30, 40));
  const bool other_culled = IsWhite(RenderMesh(other, kCamera, Pose(), true).at<cv::Vec3b>(30, 40));
  EXPECT_NE(one_culled, other_culled) << "exactly one side faces the camera";
}

TEST(RenderMeshTest, NearerQuadOccludesFartherInEitherOrder) {
  const Mesh red = Quad({0, 0, 2}, 0.5, {1, 0, 0});
  const Mesh blue = Quad({0, 0, 3}, 2.0, {0, 0, 1});
  for (const Mesh& scene : {Merge(red, blue), Merge(blue, red)}) {
    const cv::Mat image = RenderMesh(scene, kCamera, Pose());
    const cv::Vec3b center = image.at<cv::Vec3b>(30, 40);
    EXPECT_GT(center[2], 200);
    EXPECT_LT(center[0], 10);
    const cv::Vec3b side = image.at<cv::Vec3b>(30, 55);  // red spans u 32…47, blue 20…59
    EXPECT_GT(side[0], 200);
    EXPECT_LT(side[2], 10);
  }
}

TEST(RenderMeshTest, TrianglesThroughTheNearPlaneAreCulled) {
  // A wall from z = −1 to 1 m straddles the camera.
  Mesh wall = Grid(-1, 1, -1, 1, 0.0, 1);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  wall = TransformMesh(wall, R, Eigen::Vector3d(0, 0.2, 0));
  const cv::Mat image = RenderMesh(wall, kCamera, Pose());
  EXPECT_EQ(cv::countNonZero(image.reshape(1) != 255), 0);
}

TEST(OverviewPoseTest, FramesTheWholeMeshFromAbove) {
  // A z-up room: floor [0, 4] × [0, 3] and a 1 m block on it.
  const Mesh floor = Grid(0, 4, 0, 3, 0.0, 4);
  const Mesh room = Merge(floor, Quad({1, 1, 1}, 0.5, {0.5, 0.5, 0.5}));
  Mesh grey_room = room;
  grey_room.colors.clear();
  for (const Eigen::Vector3d& up : {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0)}) {
    // For the y-down world, rotate the room so that its up (z) becomes −y.
    const Eigen::Matrix3d R = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), up)
                                  .toRotationMatrix();
    const Mesh mesh = TransformMesh(grey_room, R, Eigen::Vector3d::Zero());
    const Pose T_cam_world = OverviewPose(mesh, kCamera, up);
    Eigen::Vector3d lo = mesh.vertices[0], hi = lo;
    for (const Eigen::Vector3d& v : mesh.vertices) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
      const Eigen::Vector3d p = T_cam_world * v;
      ASSERT_GT(p.z(), 0.05);
      EXPECT_TRUE(kCamera.Contains(kCamera.Project(p))) << v.transpose();
    }
    const Eigen::Vector3d center = 0.5 * (lo + hi);
    const Eigen::Vector3d camera_center = T_cam_world.Inverse().translation();
    EXPECT_GT((camera_center - center).dot(up), 0.5) << "above the mesh";
    // World up points up in the image.
    const Eigen::Vector2d c = kCamera.Project(T_cam_world * center);
    const Eigen::Vector2d above = kCamera.Project(T_cam_world * (center + 0.1 * up));
    EXPECT_LT(above.y(), c.y() - 0.5);
    EXPECT_NEAR(above.x(), c.x(), 0.5);
    // The picture shows it.
    const cv::Mat image = RenderMesh(mesh, kCamera, T_cam_world);
    EXPECT_GT(cv::countNonZero(image.reshape(1) != 255), 500);
  }
  EXPECT_TRUE(ThrowsErrorWith([&] { OverviewPose(Mesh{}, kCamera, Eigen::Vector3d::UnitZ()); },
                              "OverviewPose: the mesh has no vertex"));
}

}  // namespace
}  // namespace bbc
