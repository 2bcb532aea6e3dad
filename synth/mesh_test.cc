#include "synth/mesh.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "common/file_util.h"
#include "synth/world.h"
#include "synth/render.h"
#include "synth/trajectory.h"

namespace bbc::synth {
namespace {

// Largest distance from back-projected rendered pixels to the mesh.
double MaxDistanceToMesh(const Scene& scene, const TriangleMesh& mesh, int frames) {
  TrajectoryOptions trajectory;
  trajectory.frames = frames;
  const std::vector<StampedPose> poses = GenerateTrajectory(scene, trajectory, scene.seed);
  const PinholeCamera camera(130.0, 130.0, 79.5, 59.5, 160, 120);
  // Triangle bounding boxes, for a quick rejection.
  std::vector<Eigen::AlignedBox3d> boxes;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    Eigen::AlignedBox3d box;
    for (int k = 0; k < 3; ++k) box.extend(mesh.vertices[t[k]].cast<double>());
    boxes.push_back(box);
  }
  double worst = 0.0;
  int sampled = 0;
  for (int f = 0; f < frames; f += std::max(1, frames / 3)) {
    const RenderedFrame frame = Render(scene, camera, poses[f].T_cam_world);
    const Pose T_world_cam = poses[f].T_cam_world.Inverse();
    for (int v = 1; v < camera.height(); v += 6) {
      for (int u = 2; u < camera.width(); u += 6) {
        const float depth = frame.depth.at<float>(v, u);
        if (depth <= 0) continue;
        const Eigen::Vector3d point = T_world_cam * camera.Unproject(Eigen::Vector2d(u, v), depth);
        double best = 1e9;
        for (size_t i = 0; i < mesh.triangles.size(); ++i) {
          if (boxes[i].exteriorDistance(point) > std::min(best, 0.05)) continue;
          const Eigen::Vector3i& t = mesh.triangles[i];
          best = std::min(best, PointTriangleDistance(point, mesh.vertices[t[0]].cast<double>(),
                                                      mesh.vertices[t[1]].cast<double>(),
                                                      mesh.vertices[t[2]].cast<double>()));
        }
        worst = std::max(worst, best);
        ++sampled;
      }
    }
  }
  EXPECT_GT(sampled, 1000);
  std::printf("%s: %zu triangles, %d points, largest distance %.3g mm\n", scene.name.c_str(),
              mesh.triangles.size(), sampled, 1e3 * worst);
  return worst;
}

TEST(SynthMesh, RenderedDepthLiesOnTheGroundTruthMesh) {
  SynthOptions options;
  for (int index = 0; index < 2; ++index) {
    const Scene scene = MakeScene(options, index);
    const TriangleMesh mesh = TessellateScene(scene, options.mesh_tolerance);
    EXPECT_LT(MaxDistanceToMesh(scene, mesh, 30), 1e-3) << scene.name;
  }
}

TEST(SynthMesh, CoarseTessellationIsDetected) {
  // The same check fails for a mesh with 5 cm chords: the test above can fail.
  SynthOptions options;
  Scene scene = MakeScene(options, 0);
  Shape sphere;
  sphere.kind = ShapeKind::kSphere;
  sphere.half_extent = {0.4, 0.4, 0.4};
  const Eigen::Vector3d centre = scene.room_size / 2 + Eigen::Vector3d(0, 0, -0.6);
  sphere.T_world_shape = Eigen::Translation3d(centre) * Eigen::Isometry3d::Identity();
  scene.shapes.push_back(sphere);
  scene.footprints.push_back({centre.head<2>(), 0.4, centre.z() + 0.4});
  EXPECT_GT(MaxDistanceToMesh(scene, TessellateScene(scene, 0.05), 30), 1e-3);
}

TEST(PointTriangleDistance, RegionsOfTheTriangle) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_NEAR(PointTriangleDistance({0.2, 0.2, 0.5}, a, b, c), 0.5, 1e-12);   // face
  EXPECT_NEAR(PointTriangleDistance({-1, -1, 0}, a, b, c), std::sqrt(2.0), 1e-12);  // vertex a
  EXPECT_NEAR(PointTriangleDistance({0.5, -2, 0}, a, b, c), 2.0, 1e-12);     // edge ab
  EXPECT_NEAR(PointTriangleDistance({1, 1, 0}, a, b, c), std::sqrt(0.5), 1e-12);  // edge bc
}

TEST(WritePly, BinaryLayoutMatchesTheHeader) {
  const Scene scene = MakeScene(SynthOptions(), 3);
  const TriangleMesh mesh = TessellateScene(scene);
  const std::string path = testing::TempDir() + "/mesh.ply";
  WritePly(path, mesh);
  const std::string bytes = ReadFile(path);
  const size_t end = bytes.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  const std::string header = bytes.substr(0, end);
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("element vertex " + std::to_string(mesh.vertices.size()) + "\n"), std::string::npos);
  EXPECT_NE(header.find("element face " + std::to_string(mesh.triangles.size()) + "\n"), std::string::npos);
  const size_t body = end + std::strlen("end_header\n");
  EXPECT_EQ(bytes.size(), body + 15 * mesh.vertices.size() + 13 * mesh.triangles.size());
  float first[3];
  std::memcpy(first, bytes.data() + body, 12);
  EXPECT_EQ(first[0], mesh.vertices[0].x());
  EXPECT_EQ(first[2], mesh.vertices[0].z());
  const char* face = bytes.data() + body + 15 * mesh.vertices.size();
  EXPECT_EQ(face[0], 3);
  int ids[3];
  std::memcpy(ids, face + 1, 12);
  EXPECT_EQ(ids[1], mesh.triangles[0][1]);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    ASSERT_TRUE((t.array() >= 0).all() && (t.array() < static_cast<int>(mesh.vertices.size())).all());
  }
}

}  // namespace
}  // namespace bbc::synth
