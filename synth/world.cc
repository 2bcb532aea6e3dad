#include "synth/world.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/check.h"
#include "common/random.h"
#include "synth/sensor.h"

namespace bbc::synth {


void SynthOptions::Visit(OptionsVisitor& v) {
  v.Field("scenes", scenes);
  v.Field("frames", frames);
  v.Field("width", width);
  v.Field("height", height);
  v.Field("seed", seed);
  v.Field("focal_scale", focal_scale);
  v.Field("fps", fps);
  v.Field("speed", speed);
  v.Field("fast_motion_share", fast_motion_share);
  v.Field("fast_motion_factor", fast_motion_factor);
  v.Field("shake_deg", shake_deg);
  v.Field("image_noise", image_noise);
  v.Field("depth_scale", depth_scale);
  v.Field("mesh_tolerance", mesh_tolerance);
  v.Field("preview_frames", preview_frames);
  v.Field("min_objects", min_objects);
  v.Field("max_objects", max_objects);
  v.Field("format_scale", format_scale);
  v.Field("val_every", val_every);
  v.Field("stream_test_frames", stream_test_frames);
  v.Field("stream_views_per_room", stream_views_per_room);
  v.Field("stream_reuse", stream_reuse);
  v.Field("stream_pool", stream_pool);
  v.Section("domain", domain);
}

std::string SynthOptions::Validate() const {
  return Validator("")
      .InRange("scenes", scenes, 1, 100000)
      .InRange("frames", frames, 1, 1000000)
      .InRange("width", width, 16, 8192)
      .InRange("height", height, 16, 8192)
      .AtLeast("seed", seed, 0)
      .InRange("focal_scale", focal_scale, 0.1, 10.0)
      .Positive("fps", fps)
      .Positive("speed", speed)
      .InRange("fast_motion_share", fast_motion_share, 0.0, 0.5)
      .AtLeast("fast_motion_factor", fast_motion_factor, 1.0)
      .InRange("shake_deg", shake_deg, 0.0, 10.0)
      .InRange("image_noise", image_noise, 0.0, 50.0)
      .InRange("depth_scale", depth_scale, 1.0, 65535.0)
      .InRange("mesh_tolerance", mesh_tolerance, 1e-5, 0.05)
      .InRange("preview_frames", preview_frames, 0, 64)
      .InRange("min_objects", min_objects, 0, 30)
      .Require(max_objects >= min_objects && max_objects <= 30, "max_objects", max_objects,
               "must be in [min_objects, 30]")
      .InRange("format_scale", format_scale, 0.02, 4.0)
      .InRange("val_every", val_every, 0, 1000)
      .InRange("stream_test_frames", stream_test_frames, 1, 100000)
      .InRange("stream_views_per_room", stream_views_per_room, 1, 1000)
      .InRange("stream_reuse", stream_reuse, 1, 64)
      .InRange("stream_pool", stream_pool, 1, 4096)
      .Section("domain", domain.Validate())
      .message();
}

PinholeCamera SynthOptions::Camera() const {
  const double f = focal_scale * width;
  return PinholeCamera(f, f, (width - 1) / 2.0, (height - 1) / 2.0, width, height);
}

SceneOptions SynthOptions::Scenes() const {
  SceneOptions s;
  s.min_objects = min_objects;
  s.max_objects = max_objects;
  s.domain = domain;
  return s;
}

uint64_t SceneSeed(int seed, int index) {
  return HashCombine(static_cast<uint64_t>(seed), static_cast<uint64_t>(index) + 1);
}

std::string SceneName(int index) {
  char name[32];
  std::snprintf(name, sizeof(name), "scene_%04d", index);
  return name;
}

Scene MakeScene(const SynthOptions& options, int index) {
  Scene scene = GenerateScene(SceneSeed(options.seed, index), options.Scenes());
  scene.name = SceneName(index);
  return scene;
}

SynthSequence::SynthSequence(const SynthOptions& options, int index, double fps)
    : SynthSequence(options, MakeScene(options, index), fps) {}

SynthSequence::SynthSequence(const SynthOptions& options, Scene scene, double fps)
    : options_(options), scene_(std::move(scene)) {
  TrajectoryOptions trajectory;
  trajectory.frames = options.frames;
  trajectory.fps = fps;
  trajectory.speed = options.speed;
  trajectory.fast_share = options.fast_motion_share;
  trajectory.fast_factor = options.fast_motion_factor;
  trajectory.shake_deg = options.shake_deg;
  path_ = std::make_unique<CameraPath>(scene_, trajectory, scene_.seed);
}

RenderedFrame SynthSequence::Render(const PinholeCamera& camera, double time,
                                    uint64_t noise_key) const {
  return RenderRays(
      camera.width(), camera.height(),
      [&camera](int u, int v) { return camera.Ray(Eigen::Vector2d(u, v)); }, time, noise_key);
}

RenderedFrame SynthSequence::RenderRays(int width, int height, const RayFunction& ray_in_cam,
                                        double time, uint64_t noise_key) const {
  RenderOptions render;
  render.image_noise = options_.image_noise;
  render.noise_seed = HashCombine(scene_.seed, noise_key);
  if (!options_.domain.enabled) return synth::RenderRays(scene_, width, height, ray_in_cam, path_->PoseAt(time), render);
  // The randomized camera and sensor: the focal length the sensor model quantizes with is
  // the ray spacing at the image centre.
  const FrameEffects effects = DrawFrameEffects(options_.domain, render.noise_seed);
  render.image_noise = effects.image_noise;
  render.exposure = effects.exposure;
  render.surface_buffers = true;
  RenderedFrame frame = synth::RenderRays(scene_, width, height, ray_in_cam, path_->PoseAt(time), render);
  const Eigen::Vector3d r0 = ray_in_cam(width / 2, height / 2), r1 = ray_in_cam(width / 2 + 1, height / 2);
  const double fx = 1.0 / std::max(1e-9, (r1 / r1.z() - r0 / r0.z()).x());
  ApplyCameraEffects(effects, &frame.bgr);
  frame.depth = ApplyDepthSensor(effects, options_.domain, frame, fx, HashCombine(render.noise_seed, 0x5e75));
  frame.albedo.release();
  frame.incidence.release();
  return frame;
}

PinholeCamera ScaledCamera(const PinholeCamera& native, double scale) {
  if (scale == 1.0) return native;
  return native.Resized(std::max(8, static_cast<int>(std::lround(native.width() * scale))),
                        std::max(8, static_cast<int>(std::lround(native.height() * scale))));
}

bool IsValScene(const SynthOptions& options, int index) {
  if (options.val_every <= 0 || options.scenes < 2) return false;
  if (options.scenes < options.val_every) return index == options.scenes - 1;
  return index % options.val_every == options.val_every - 1;
}

Json SceneToJson(const Scene& scene) {
  const auto vec = [](const auto& v) {
    Json a = Json::array();
    for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
    return a;
  };
  Json j;
  j["name"] = scene.name;
  j["seed"] = scene.seed;
  j["room_size"] = vec(scene.room_size);
  j["ambient"] = scene.ambient;
  for (const Material& m : scene.materials) {
    j["materials"].push_back({{"kind", TextureKindName(m.kind)},
                              {"color_a", vec(m.color_a)},
                              {"color_b", vec(m.color_b)},
                              {"scale", m.scale},
                              {"seed", m.seed}});
  }
  for (const Shape& s : scene.shapes) {
    Json T = Json::array();
    const Eigen::Matrix4d m = s.T_world_shape.matrix();
    for (int r = 0; r < 3; ++r) T.push_back(vec(Eigen::Vector4d(m.row(r).transpose())));
    j["shapes"].push_back({{"name", s.name},
                           {"kind", ShapeKindName(s.kind)},
                           {"T_world_shape", T},
                           {"half_extent", vec(s.half_extent)},
                           {"material", s.material}});
  }
  for (const PointLight& l : scene.lights) {
    j["lights"].push_back({{"position", vec(l.position)}, {"intensity", vec(l.intensity)}});
  }
  for (const Footprint& f : scene.footprints) {
    j["footprints"].push_back({{"center", vec(f.center)}, {"radius", f.radius}, {"top", f.top}});
  }
  return j;
}

// Top view: room outline, furniture footprints, the camera path (blue → red over time).
cv::Mat DrawTrajectory(const Scene& scene, const std::vector<StampedPose>& poses) {
  const double ppm = 480.0 / std::max(scene.room_size.x(), scene.room_size.y());
  const int w = static_cast<int>(scene.room_size.x() * ppm) + 20;
  const int h = static_cast<int>(scene.room_size.y() * ppm) + 20;
  cv::Mat image(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto px = [&](double x, double y) {
    return cv::Point(static_cast<int>(10 + x * ppm), static_cast<int>(h - 10 - y * ppm));
  };
  cv::rectangle(image, px(0, 0), px(scene.room_size.x(), scene.room_size.y()), cv::Scalar(0, 0, 0), 2);
  for (const Footprint& f : scene.footprints) {
    cv::circle(image, px(f.center.x(), f.center.y()), static_cast<int>(f.radius * ppm),
               cv::Scalar(160, 160, 160), cv::FILLED);
  }
  for (size_t i = 0; i < poses.size(); ++i) {
    const Pose T_world_cam = poses[i].T_cam_world.Inverse();
    const Eigen::Vector3d c = T_world_cam.translation();
    const double a = poses.size() > 1 ? static_cast<double>(i) / (poses.size() - 1) : 0.0;
    const cv::Scalar color(255 * (1 - a), 0, 255 * a);
    cv::circle(image, px(c.x(), c.y()), 2, color, cv::FILLED);
    if (i % std::max<size_t>(1, poses.size() / 12) == 0) {
      const Eigen::Vector3d forward = c + 0.3 * (T_world_cam.R() * Eigen::Vector3d::UnitZ());
      cv::arrowedLine(image, px(c.x(), c.y()), px(forward.x(), forward.y()), color, 1);
    }
  }
  return image;
}

// Bird's-eye view from a top corner of the room.
cv::Mat RenderOverview(const Scene& scene) {
  const Eigen::Vector3d& size = scene.room_size;
  const Eigen::Vector3d eye(0.15 * size.x(), 0.15 * size.y(), size.z() - 0.15);
  const Eigen::Vector3d target(0.6 * size.x(), 0.6 * size.y(), 0.0);
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Matrix3d R_world_cam;
  R_world_cam << x, z.cross(x), z;
  const PinholeCamera camera(0.45 * 640, 0.45 * 640, 319.5, 239.5, 640, 480);
  RenderOptions render;
  render.image_noise = 0;
  return Render(scene, camera, Pose(Eigen::Quaterniond(R_world_cam), eye).Inverse(), render).bgr;
}

}  // namespace bbc::synth
