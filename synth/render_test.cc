#include "synth/render.h"

#include <gtest/gtest.h>

namespace bbc::synth {
namespace {

// A hand-made scene with one material and no room: rays that miss have depth 0.
Scene EmptyScene() {
  Scene scene;
  scene.materials.push_back(Material());
  scene.lights.push_back(PointLight());
  return scene;
}

Shape MakeShape(ShapeKind kind, const Eigen::Isometry3d& T, const Eigen::Vector3d& half) {
  Shape s;
  s.kind = kind;
  s.T_world_shape = T;
  s.half_extent = half;
  return s;
}

const PinholeCamera kCamera(80.0, 80.0, 39.5, 29.5, 80, 60);

TEST(Render, FrontoParallelPlaneHasConstantDepth) {
  Scene scene = EmptyScene();
  scene.shapes.push_back(MakeShape(ShapeKind::kQuad,
                                   Eigen::Isometry3d(Eigen::Translation3d(0, 0, 3)), {10, 10, 0}));
  const RenderedFrame frame = Render(scene, kCamera, Pose::Identity());
  double max_error = 0;
  for (int v = 0; v < kCamera.height(); ++v) {
    for (int u = 0; u < kCamera.width(); ++u) {
      max_error = std::max(max_error, std::abs(frame.depth.at<float>(v, u) - 3.0));
    }
  }
  EXPECT_LT(max_error, 1e-4);
}

TEST(Render, BoxFrontFaceAndBackgroundAtKnownPixels) {
  Scene scene = EmptyScene();
  scene.shapes.push_back(MakeShape(ShapeKind::kBox,
                                   Eigen::Isometry3d(Eigen::Translation3d(0.2, -0.1, 4.0)),
                                   {0.5, 0.5, 0.5}));
  const RenderedFrame frame = Render(scene, kCamera, Pose::Identity());
  // The front face z = 3.5 spans x in [-0.3, 0.7], y in [-0.6, 0.4].
  int checked = 0;
  for (int v = 0; v < kCamera.height(); ++v) {
    for (int u = 0; u < kCamera.width(); ++u) {
      const Eigen::Vector3d on_face = kCamera.Unproject(Eigen::Vector2d(u, v), 3.5);
      const float depth = frame.depth.at<float>(v, u);
      if (on_face.x() > -0.29 && on_face.x() < 0.69 && on_face.y() > -0.59 && on_face.y() < 0.39) {
        EXPECT_NEAR(depth, 3.5, 1e-4) << u << ", " << v;
        ++checked;
      } else if (on_face.x() < -0.31 || on_face.x() > 0.71 || on_face.y() < -0.61 || on_face.y() > 0.41) {
        // Rays that miss the front face also miss the box (it lies behind the face).
        const Eigen::Vector3d far = kCamera.Unproject(Eigen::Vector2d(u, v), 4.5);
        if (far.x() < -0.3 || far.x() > 0.7 || far.y() < -0.6 || far.y() > 0.4) {
          EXPECT_EQ(depth, 0.0f) << u << ", " << v;
        }
      }
    }
  }
  EXPECT_GT(checked, 300);
  // The pixel of the face centre, exactly.
  const Eigen::Vector2d centre = kCamera.Project({0.2, -0.1, 3.5});
  EXPECT_NEAR(frame.depth.at<float>(std::lround(centre.y()), std::lround(centre.x())), 3.5, 1e-4);
}

TEST(Render, SlantedPlaneMatchesTheAnalyticDepth) {
  Scene scene = EmptyScene();
  const Eigen::Isometry3d T = Eigen::Translation3d(0.3, 0.1, 5.0) *
                              Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 0.4, 0).normalized());
  scene.shapes.push_back(MakeShape(ShapeKind::kQuad, T, {50, 50, 0}));
  const RenderedFrame frame = Render(scene, kCamera, Pose::Identity());
  const Eigen::Vector3d n = T.linear().col(2);
  const double offset = n.dot(T.translation());
  for (int v = 0; v < kCamera.height(); v += 3) {
    for (int u = 0; u < kCamera.width(); u += 3) {
      const Eigen::Vector3d ray = kCamera.Ray(Eigen::Vector2d(u, v));
      EXPECT_NEAR(frame.depth.at<float>(v, u), offset / n.dot(ray), 1e-4) << u << ", " << v;
    }
  }
}

TEST(Render, SphereAndCylinderOnTheOpticalAxis) {
  // A camera at (0, 0, -1) looking along +z (T_cam_world translates by +1).
  const Pose T_cam_world(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 1));
  const PinholeCamera camera(80.0, 80.0, 40.0, 30.0, 81, 61);  // pixel (40, 30) is the axis
  {
    Scene scene = EmptyScene();
    scene.shapes.push_back(MakeShape(ShapeKind::kSphere,
                                     Eigen::Isometry3d(Eigen::Translation3d(0, 0, 3)), {1, 1, 1}));
    const RenderedFrame frame = Render(scene, camera, T_cam_world);
    EXPECT_NEAR(frame.depth.at<float>(30, 40), 3.0, 1e-4);  // 4 − 1
    // Off-axis pixel: solve |t·ray − c|² = r² in camera coordinates.
    const Eigen::Vector3d ray = camera.Ray(Eigen::Vector2d(50, 35));
    const Eigen::Vector3d c(0, 0, 4);
    const double b = ray.dot(c), a = ray.squaredNorm();
    const double t = (b - std::sqrt(b * b - a * (c.squaredNorm() - 1.0))) / a;
    EXPECT_NEAR(frame.depth.at<float>(35, 50), t, 1e-4);
  }
  {
    Scene scene = EmptyScene();
    // Axis along world y, radius 0.5.
    const Eigen::Isometry3d T = Eigen::Translation3d(0, 0, 3) *
                                Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX());
    scene.shapes.push_back(MakeShape(ShapeKind::kCylinder, T, {0.5, 0.5, 2}));
    const RenderedFrame frame = Render(scene, camera, T_cam_world);
    EXPECT_NEAR(frame.depth.at<float>(30, 40), 3.5, 1e-4);  // 4 − 0.5
    EXPECT_NEAR(frame.depth.at<float>(20, 40), 3.5, 1e-4);  // along the axis: same depth
  }
}

TEST(Render, RoomSeenFromInsideWithARotatedCamera) {
  Scene scene = EmptyScene();
  scene.shapes.push_back(MakeShape(ShapeKind::kRoom, Eigen::Isometry3d::Identity(), {2, 2, 2}));
  // Camera at the room centre looking along world +x (camera z = world x).
  Eigen::Matrix3d R_world_cam;
  R_world_cam << Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 0, 0);
  const Pose T_cam_world = Pose(Eigen::Quaterniond(R_world_cam), Eigen::Vector3d::Zero()).Inverse();
  const RenderedFrame frame = Render(scene, kCamera, T_cam_world);
  for (int v = 5; v < kCamera.height(); v += 11) {
    for (int u = 5; u < kCamera.width(); u += 11) {
      // Narrow field of view: every ray here hits the wall x = 2, at depth 2.
      EXPECT_NEAR(frame.depth.at<float>(v, u), 2.0, 1e-4);
    }
  }
  EXPECT_GT(cv::mean(frame.bgr)[0], 1.0) << "the lit wall must not be black";
}

TEST(Render, NearestOfOverlappingShapesWins) {
  Scene scene = EmptyScene();
  scene.shapes.push_back(MakeShape(ShapeKind::kQuad, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 5)), {10, 10, 0}));
  scene.shapes.push_back(MakeShape(ShapeKind::kSphere, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 3)), {0.5, 0.5, 0.5}));
  const RenderedFrame frame = Render(scene, kCamera, Pose::Identity());
  EXPECT_NEAR(frame.depth.at<float>(29, 39), 2.5, 2e-3);  // near the axis: sphere front
  EXPECT_NEAR(frame.depth.at<float>(2, 2), 5.0, 1e-4);    // corner: the plane
}

}  // namespace
}  // namespace bbc::synth
