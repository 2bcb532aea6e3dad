#pragma once

// Ray casting of a synthetic Scene: exact per-pixel depth and a Lambertian colour image.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>
#include <vector>

#include "common/camera.h"
#include "common/pose.h"
#include "synth/scene.h"

namespace bbc::synth {

struct Hit {
  // Ray parameter: the hit point is origin + t · direction.
  double t = 0.0;
  // Unit surface normal in world coordinates, facing the ray's origin.
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  int shape = -1;
  int material = 0;
  // Surface coordinates (metres) for the texture.
  double s = 0.0, u = 0.0;
};

// A Scene prepared for fast ray queries. Holds a reference: the scene must outlive it.
class RayCaster {
 public:
  explicit RayCaster(const Scene& scene);
  // Nearest hit with t > t_min; false when the ray leaves the scene.
  bool Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, Hit* hit,
                 double t_min = 1e-6) const;
  // Whether a shape other than the room lies on the segment origin + t · direction,
  // t_min < t < t_max (a shadow ray: lights are inside the room).
  bool Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_max,
                double t_min = 1e-6) const;
  // Lambertian radiance (linear RGB) at a hit seen along `direction`; the albedo there too when
  // `albedo` is given. With Scene::shadows every light is tested by a shadow ray aimed at a
  // point of the light's sphere chosen by `jitter` (a per-pixel hash: soft shadows).
  Eigen::Vector3f Shade(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                        const Hit& hit, uint64_t jitter = 0, Eigen::Vector3f* albedo = nullptr) const;

 private:
  // The nearest hit of shape i with t > t_min (normal not yet turned to the viewer).
  bool IntersectShape(size_t i, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                      double t_min, Hit* hit) const;
  struct Prepared {
    Eigen::Matrix3d R_shape_world;
    Eigen::Vector3d t_shape_world;
    Eigen::Vector3d bound_center;
    double bound_radius;
  };
  const Scene& scene_;
  std::vector<Prepared> prepared_;
};

struct RenderOptions {
  // Standard deviation of the sensor noise added to the 8-bit image, in grey levels.
  double image_noise = 1.0;
  // Seeds the sensor noise (a frame index, say).
  uint64_t noise_seed = 0;
  // Multiplies the radiance before the sRGB curve.
  double exposure = 1.0;
  // Also fill RenderedFrame::albedo and ::incidence (what a depth sensor model needs).
  bool surface_buffers = false;
};

struct RenderedFrame {
  // CV_8UC3 in OpenCV's BGR channel order.
  cv::Mat bgr;
  // CV_32F metres along the optical axis; 0 where the ray hits nothing.
  cv::Mat depth;
  // With RenderOptions::surface_buffers: CV_32F albedo luminance and |cos| of the angle between
  // the surface normal and the ray (0 where nothing is hit).
  cv::Mat albedo, incidence;
};

// Renders the scene from the camera at T_cam_world, rows in parallel (cv::parallel_for_).
RenderedFrame Render(const Scene& scene, const PinholeCamera& camera, const Pose& T_cam_world,
                     const RenderOptions& options = RenderOptions());

// The camera ray (z = 1, so the hit's ray parameter is its depth) of pixel (u, v).
using RayFunction = std::function<Eigen::Vector3d(int u, int v)>;
// Renders a width × height image whose pixel rays come from `ray_in_cam`, e.g. a camera
// with lens distortion.
RenderedFrame RenderRays(const Scene& scene, int width, int height, const RayFunction& ray_in_cam,
                         const Pose& T_cam_world, const RenderOptions& options = RenderOptions());

}  // namespace bbc::synth
