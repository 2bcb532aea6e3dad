// The randomized world (synth/domain.h): each randomization is visible in what is generated
// or rendered, every draw is deterministic, and a malformed range is one clear message.

#include "synth/domain.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <set>

#include "common/check.h"

#include "synth/render.h"
#include "synth/scene.h"
#include "synth/sensor.h"
#include "synth/world.h"

namespace bbc::synth {
namespace {

SceneOptions Randomized() {
  SceneOptions o;
  o.domain.enabled = true;
  return o;
}

bool HasPrefix(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }
bool Contains(const std::string& s, const std::string& p) { return s.find(p) != std::string::npos; }

TEST(Domain, MalformedRangesAreOneMessageNamingTheKey) {
  DomainOptions o;
  EXPECT_EQ(o.Validate(), "");
  o.focal_scale = {0.9, 0.7};
  EXPECT_EQ(o.Validate(), "focal_scale = [0.9, 0.7]: must be [min, max] with 0.2 <= min <= max <= 3");
  o = DomainOptions();
  o.lights = {2};
  EXPECT_TRUE(HasPrefix(o.Validate(), "lights = [2]: must be [min, max]")) << o.Validate();
  o = DomainOptions();
  o.image_noise = {0.5, std::nan("")};
  EXPECT_TRUE(HasPrefix(o.Validate(), "image_noise = [0.5, nan]")) << o.Validate();
  o = DomainOptions();
  o.doorway_share = 1.5;
  EXPECT_EQ(o.Validate(), "doorway_share = 1.5: must be in [0, 1]");
  o = DomainOptions();
  o.min_depth = {0.3, 5.0};
  o.max_depth = {4.0, 9.0};
  EXPECT_TRUE(HasPrefix(o.Validate(), "max_depth = 4: must start above min_depth")) << o.Validate();
  // The world's options report the nested section.
  SynthOptions world;
  world.domain.jpeg_quality = {95, 45};
  EXPECT_TRUE(HasPrefix(world.Validate(), "domain.jpeg_quality = [95, 45]")) << world.Validate();
}

TEST(Domain, EveryRoomShapeAndFurnitureFamilyAppears) {
  std::set<std::string> seen;
  std::set<TextureKind> textures;
  double thinnest_leg = 1.0;
  int shadowed = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    const Scene scene = GenerateScene(seed, Randomized());
    ASSERT_EQ(scene.shapes.at(0).kind, ShapeKind::kRoom);
    shadowed += scene.shadows;
    for (const Material& m : scene.materials) textures.insert(m.kind);
    for (const Shape& s : scene.shapes) {
      for (const char* family : {"corner_block", "alcove_pier", "partition", "sloped_ceiling", "beam", "shelf", "table",
                                 "desk", "chair", "sofa", "lamp", "bed", "plant", "cabinet", "clutter", "door"}) {
        if (Contains(s.name, family)) seen.insert(family);
      }
      if (s.kind == ShapeKind::kCylinder && Contains(s.name, "_leg")) thinnest_leg = std::min(thinnest_leg, s.half_extent.x());
    }
    // The camera's room is free at its centre height, whatever the grammar put in it.
    EXPECT_LE(scene.room_size.z(), scene.shapes[0].half_extent.z() * 2 + 1e-9);
  }
  for (const char* family : {"corner_block", "alcove_pier", "partition", "sloped_ceiling", "beam", "shelf", "table", "desk",
                             "chair", "sofa", "lamp", "bed", "plant", "cabinet", "clutter", "door"}) {
    EXPECT_TRUE(seen.count(family)) << family << " never generated in 40 rooms";
  }
  // Thin legs (chairs and tables): a few centimetres at most.
  EXPECT_LE(thinnest_leg, 0.015);
  EXPECT_EQ(shadowed, 40);
  for (TextureKind k : {TextureKind::kFabric, TextureKind::kPlaster, TextureKind::kCarpet, TextureKind::kPhoto,
                        TextureKind::kBrick, TextureKind::kLowTexture}) {
    EXPECT_TRUE(textures.count(k)) << TextureKindName(k);
  }
  // Off, the classic world: boxes only, no solids, no shadows.
  const Scene classic = GenerateScene(3);
  EXPECT_FALSE(classic.shadows);
  EXPECT_TRUE(classic.solids.empty());
}

TEST(Domain, ScenesAreDeterministicAndCamerasStayFree) {
  const SynthOptions world = [] {
    SynthOptions o;
    o.domain.enabled = true;
    o.frames = 30;
    return o;
  }();
  EXPECT_EQ(SceneToJson(GenerateScene(11, world.Scenes())), SceneToJson(GenerateScene(11, world.Scenes())));
  EXPECT_NE(SceneToJson(GenerateScene(11, world.Scenes())), SceneToJson(GenerateScene(12, world.Scenes())));
  int paths = 0;
  for (int index = 0; index < 12; ++index) {
    try {
      const SynthSequence sequence(world, index, 30.0);
      ++paths;
      for (double t = 0; t < sequence.duration(); t += 0.1) {
        const Eigen::Vector3d eye = sequence.path().PoseAt(t).Inverse().translation();
        EXPECT_TRUE(sequence.scene().IsFree(eye, 0.3)) << "room " << index << " t " << t;
      }
    } catch (const Error&) {
      // A room without a free path is the stream's to replace (data/synth_stream.h).
    }
  }
  EXPECT_GE(paths, 10);
}

// A wall at 3 m with a box at 1.5 m in front of it, seen head-on.
RenderedFrame BoxBeforeWall(bool surface_buffers, float box_albedo = 0.7f) {
  Scene scene;
  scene.room_size = {6, 6, 3};
  Material wall;
  wall.color_a = {0.7f, 0.7f, 0.7f};
  Material box_material;
  box_material.color_a = Eigen::Vector3f::Constant(box_albedo);
  scene.materials = {wall, box_material};
  Shape room;
  room.kind = ShapeKind::kRoom;
  room.T_world_shape = Eigen::Translation3d(3, 3, 1.5) * Eigen::Isometry3d::Identity();
  room.half_extent = {3, 3, 1.5};
  scene.shapes.push_back(room);
  Shape box;
  box.kind = ShapeKind::kBox;
  box.T_world_shape = Eigen::Translation3d(3, 4.5, 1.5) * Eigen::Isometry3d::Identity();
  box.half_extent = {0.3, 0.05, 0.3};
  box.material.fill(1);
  scene.shapes.push_back(box);
  scene.lights.push_back({{3, 2, 2.5}, {3, 3, 3}});
  // Camera at y = 3 looking along +y (world z up, camera y down).
  Eigen::Matrix3d R_world_cam;
  R_world_cam << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  const Pose T_cam_world = Pose(Eigen::Quaterniond(R_world_cam), Eigen::Vector3d(3, 3, 1.5)).Inverse();
  RenderOptions options;
  options.image_noise = 0;
  options.surface_buffers = surface_buffers;
  return Render(scene, PinholeCamera(80, 80, 39.5, 29.5, 80, 60), T_cam_world, options);
}

TEST(Domain, SensorHolesAppearAtDepthEdgesAndDarkSurfaces) {
  const RenderedFrame frame = BoxBeforeWall(true);
  ASSERT_FALSE(frame.albedo.empty());
  FrameEffects effects;
  effects.sensor = true;
  effects.edge_hole_px = 2.0;
  effects.min_depth = 0.3;
  effects.max_depth = 9.0;
  DomainOptions options;
  options.depth_noise = false;
  options.quantization = false;
  const cv::Mat depth = ApplyDepthSensor(effects, options, frame, 80, 7);
  // The wall pixels beside the box's silhouette are holes; the rest of the wall is measured.
  cv::Mat box = (frame.depth < 2.0f) & (frame.depth > 0);
  cv::Mat near_box;
  cv::dilate(box, near_box, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  const cv::Mat edge_wall = near_box & ~box;
  const cv::Mat holes = depth == 0;
  const double edge_hole_share = cv::countNonZero(holes & edge_wall) / static_cast<double>(cv::countNonZero(edge_wall));
  cv::Mat far_wall;
  cv::dilate(box, far_wall, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(15, 15)));
  far_wall = ~far_wall;
  const double far_hole_share = cv::countNonZero(holes & far_wall) / static_cast<double>(cv::countNonZero(far_wall));
  EXPECT_GT(edge_hole_share, 0.6);
  EXPECT_LT(far_hole_share, 0.01);
  // The box itself (the nearer side of the edge) keeps its depth.
  EXPECT_LT(cv::countNonZero(holes & box), 0.1 * cv::countNonZero(box));
  // Without noise or quantization the measured depths are exact.
  cv::Mat difference = cv::abs(depth - frame.depth);
  difference.setTo(0, holes);
  EXPECT_LT(cv::norm(difference, cv::NORM_INF), 1e-6);

  // A black box: no return from it.
  effects.dark_albedo = 0.05;
  const RenderedFrame dark = BoxBeforeWall(true, 0.02f);
  const cv::Mat dark_depth = ApplyDepthSensor(effects, options, dark, 80, 7);
  EXPECT_EQ(cv::countNonZero((dark_depth > 0) & box), 0);
  // Out of range: nothing beyond max_depth.
  effects.dark_albedo = 0.0;
  effects.max_depth = 2.0;
  const cv::Mat near_only = ApplyDepthSensor(effects, options, frame, 80, 7);
  EXPECT_EQ(cv::countNonZero(near_only > 2.0f), 0);
  // Off: the exact depth.
  effects.sensor = false;
  EXPECT_EQ(cv::norm(ApplyDepthSensor(effects, options, frame, 80, 7), frame.depth, cv::NORM_INF), 0.0);
}

TEST(Domain, DisparityQuantizationAndNoiseFollowTheKinect) {
  const RenderedFrame frame = BoxBeforeWall(true);
  FrameEffects effects;
  effects.sensor = true;
  effects.min_depth = 0.3;
  effects.max_depth = 9.0;
  DomainOptions options;
  options.depth_noise = false;
  const cv::Mat depth = ApplyDepthSensor(effects, options, frame, 80, 7);
  // fx = 80 px on an 80 px wide image is 640 px at the Kinect's 640 px, so every measured
  // depth is f·b / (k / 8) for a whole k, within half a step (z² / (8 f b)) of the exact one.
  const double fb = 640.0 * 0.075;
  int measured = 0, changed = 0;
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const float z = depth.at<float>(v, u), exact = frame.depth.at<float>(v, u);
      if (z <= 0) continue;
      const double steps = 8.0 * fb / z;
      EXPECT_NEAR(steps, std::round(steps), 1e-3) << z;
      EXPECT_LE(std::abs(z - exact), 0.5 * exact * exact / (8 * fb) + 1e-4) << exact;
      changed += z != exact;  // the wall at 3 m sits exactly on step 128, the box at 1.45 m does not
      ++measured;
    }
  }
  EXPECT_GT(measured, 1000);
  EXPECT_GT(changed, 500);
  // With noise the depth scatters around the exact one, more at 3 m than at 1.5 m.
  options.quantization = false;
  options.depth_noise = true;
  const cv::Mat noisy = ApplyDepthSensor(effects, options, frame, 80, 7);
  const cv::Mat valid = noisy > 0;
  cv::Mat error = noisy - frame.depth;
  cv::Scalar mean, sigma_near, sigma_far;
  cv::meanStdDev(error, mean, sigma_near, valid & (frame.depth < 2.0f));
  cv::meanStdDev(error, mean, sigma_far, valid & (frame.depth > 2.5f));
  EXPECT_GT(sigma_far[0], 1.5 * sigma_near[0]);
  EXPECT_GT(sigma_near[0], 1e-4);
}

TEST(Domain, CameraEffectsChangeTheImageAsDrawn) {
  const RenderedFrame frame = BoxBeforeWall(false);
  FrameEffects plain;
  cv::Mat same = frame.bgr.clone();
  ApplyCameraEffects(plain, &same);
  EXPECT_EQ(cv::norm(same, frame.bgr, cv::NORM_INF), 0.0);
  FrameEffects vignette = plain;
  vignette.vignetting = 0.4;
  cv::Mat dark_corners = frame.bgr.clone();
  ApplyCameraEffects(vignette, &dark_corners);
  const cv::Vec3b centre = dark_corners.at<cv::Vec3b>(30, 40), corner = dark_corners.at<cv::Vec3b>(0, 0);
  EXPECT_EQ(centre, frame.bgr.at<cv::Vec3b>(30, 40));
  EXPECT_LT(corner[1], 0.7 * frame.bgr.at<cv::Vec3b>(0, 0)[1]);
  FrameEffects jpeg = plain;
  jpeg.jpeg_quality = 30;
  jpeg.blur_sigma = 1.0;
  cv::Mat compressed = frame.bgr.clone();
  ApplyCameraEffects(jpeg, &compressed);
  EXPECT_GT(cv::norm(compressed, frame.bgr, cv::NORM_L1), 100.0);
  // The draws are functions of the seed and stay in their ranges.
  DomainOptions options;
  const FrameEffects a = DrawFrameEffects(options, 5), b = DrawFrameEffects(options, 5);
  EXPECT_EQ(a.exposure, b.exposure);
  EXPECT_EQ(a.jpeg_quality, b.jpeg_quality);
  int blurred = 0, compressed_frames = 0;
  for (uint64_t seed = 0; seed < 200; ++seed) {
    const FrameEffects e = DrawFrameEffects(options, seed);
    EXPECT_GE(e.exposure, options.exposure[0]);
    EXPECT_LE(e.exposure, options.exposure[1]);
    EXPECT_GE(e.image_noise, options.image_noise[0]);
    EXPECT_LE(e.image_noise, options.image_noise[1]);
    blurred += e.blur_sigma > 0;
    if (e.jpeg_quality > 0) {
      ++compressed_frames;
      EXPECT_GE(e.jpeg_quality, options.jpeg_quality[0]);
      EXPECT_LE(e.jpeg_quality, options.jpeg_quality[1]);
    }
  }
  EXPECT_GT(blurred, 60);
  EXPECT_LT(blurred, 140);
  EXPECT_GT(compressed_frames, 60);
}

TEST(Domain, RandomizedSequencesRenderSensorDepthWithHoles) {
  SynthOptions world;
  world.domain.enabled = true;
  world.domain.sensor_share = 1.0;
  world.width = 96;
  world.height = 72;
  int holes = 0, frames = 0;
  for (int index = 0; index < 4; ++index) {
    try {
      const SynthSequence sequence(world, index, 30.0);
      const RenderedFrame a = sequence.Render(world.Camera(), 0.5, 3), b = sequence.Render(world.Camera(), 0.5, 3);
      EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_INF), 0.0);
      EXPECT_EQ(cv::norm(a.bgr, b.bgr, cv::NORM_INF), 0.0);
      EXPECT_TRUE(a.albedo.empty());  // the sensor's buffers are not handed on
      holes += cv::countNonZero(a.depth == 0) > 0;
      ++frames;
    } catch (const Error&) {
    }
  }
  EXPECT_GE(frames, 3);
  EXPECT_EQ(holes, frames);
}

}  // namespace
}  // namespace bbc::synth
