#include "synth/render.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core/utility.hpp>

#include "synth/texture.h"

namespace bbc::synth {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Texture coordinates on a face of a box whose normal is along `axis`.
inline void FaceCoordinates(const Eigen::Vector3d& p, int axis, double* s, double* u) {
  switch (axis) {
    case 0: *s = p.y(); *u = p.z(); break;
    case 1: *s = p.x(); *u = p.z(); break;
    default: *s = p.x(); *u = p.y(); break;
  }
}

// Slab test. For a box seen from outside the entry; for the room (inside) the exit.
bool IntersectBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& h,
                  bool from_inside, double t_min, double* t, int* axis, int* face) {
  double t_near = -kInf, t_far = kInf;
  int near_axis = 0, far_axis = 0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-300) {
      if (std::abs(o[a]) > h[a]) return false;
      continue;
    }
    double t1 = (-h[a] - o[a]) / d[a], t2 = (h[a] - o[a]) / d[a];
    if (t1 > t2) std::swap(t1, t2);
    if (t1 > t_near) { t_near = t1; near_axis = a; }
    if (t2 < t_far) { t_far = t2; far_axis = a; }
  }
  if (t_near > t_far) return false;
  if (from_inside) {
    if (t_far <= t_min) return false;
    *t = t_far;
    *axis = far_axis;
    *face = 2 * far_axis + (d[far_axis] > 0 ? 1 : 0);
  } else {
    if (t_near <= t_min) return false;
    *t = t_near;
    *axis = near_axis;
    *face = 2 * near_axis + (d[near_axis] < 0 ? 1 : 0);
  }
  return true;
}

}  // namespace

RayCaster::RayCaster(const Scene& scene) : scene_(scene) {
  prepared_.reserve(scene.shapes.size());
  for (const Shape& shape : scene.shapes) {
    Prepared p;
    p.R_shape_world = shape.T_world_shape.linear().transpose();
    p.t_shape_world = -(p.R_shape_world * shape.T_world_shape.translation());
    p.bound_center = shape.BoundCenter();
    p.bound_radius = shape.BoundRadius();
    prepared_.push_back(p);
  }
}

bool RayCaster::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                          Hit* hit, double t_min) const {
  double best = kInf;
  const double dd = direction.squaredNorm();
  Hit candidate;
  for (size_t i = 0; i < scene_.shapes.size(); ++i) {
    const Prepared& p = prepared_[i];
    if (scene_.shapes[i].kind != ShapeKind::kRoom) {
      // Reject by the bounding sphere: too far from the ray, or behind the best hit.
      const Eigen::Vector3d oc = p.bound_center - origin;
      const double tc = oc.dot(direction) / dd;
      const double dist2 = oc.squaredNorm() - tc * tc * dd;
      if (dist2 > p.bound_radius * p.bound_radius) continue;
      if (tc - p.bound_radius / std::sqrt(dd) > best) continue;
    }
    if (IntersectShape(i, origin, direction, t_min, &candidate) && candidate.t < best) {
      best = candidate.t;
      *hit = candidate;
    }
  }
  if (best == kInf) return false;
  // Face the normal towards the viewer (curved surfaces seen from inside, two-sided quads).
  if (hit->normal.dot(direction) > 0) hit->normal = -hit->normal;
  return true;
}

bool RayCaster::IntersectShape(size_t i, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                               double t_min, Hit* hit) const {
  const Shape& shape = scene_.shapes[i];
  const Prepared& p = prepared_[i];
  const Eigen::Vector3d o = p.R_shape_world * origin + p.t_shape_world;
  const Eigen::Vector3d d = p.R_shape_world * direction;
  const Eigen::Vector3d& h = shape.half_extent;
  double t = kInf, s = 0, u = 0;
  Eigen::Vector3d n_local = Eigen::Vector3d::UnitZ();
  int face = 0;
  switch (shape.kind) {
    case ShapeKind::kRoom:
    case ShapeKind::kBox: {
      int axis;
      if (!IntersectBox(o, d, h, shape.kind == ShapeKind::kRoom, t_min, &t, &axis, &face)) return false;
      n_local = Eigen::Vector3d::Zero();
      n_local[axis] = d[axis] > 0 ? -1.0 : 1.0;
      FaceCoordinates(o + t * d, axis, &s, &u);
      break;
    }
    case ShapeKind::kCylinder: {
      const double r = h.x();
      // Side: (o + t d)_xy on the circle of radius r.
      const double a = d.x() * d.x() + d.y() * d.y();
      const double b = o.x() * d.x() + o.y() * d.y();
      const double c = o.x() * o.x() + o.y() * o.y() - r * r;
      const double disc = b * b - a * c;
      if (a > 0 && disc >= 0) {
        const double root = std::sqrt(disc);
        for (double candidate : {(-b - root) / a, (-b + root) / a}) {
          if (candidate > t_min && std::abs(o.z() + candidate * d.z()) <= h.z()) {
            t = candidate;
            break;
          }
        }
      }
      if (t < kInf) {
        const Eigen::Vector3d q = o + t * d;
        n_local = Eigen::Vector3d(q.x(), q.y(), 0) / r;
        s = r * std::atan2(q.y(), q.x());
        u = q.z();
        face = 0;
      }
      // Caps.
      if (std::abs(d.z()) > 0) {
        for (double z : {-h.z(), h.z()}) {
          const double tz = (z - o.z()) / d.z();
          if (tz > t_min && tz < t) {
            const Eigen::Vector3d q = o + tz * d;
            if (q.x() * q.x() + q.y() * q.y() <= r * r) {
              t = tz;
              n_local = Eigen::Vector3d(0, 0, z > 0 ? 1.0 : -1.0);
              s = q.x();
              u = q.y();
              face = 1;
            }
          }
        }
      }
      if (t == kInf) return false;
      break;
    }
    case ShapeKind::kSphere: {
      const double r = h.x();
      const double a = d.squaredNorm(), b = o.dot(d), c = o.squaredNorm() - r * r;
      const double disc = b * b - a * c;
      if (disc < 0) return false;
      const double root = std::sqrt(disc);
      t = (-b - root) / a;
      if (t <= t_min) return false;  // the camera is never inside a sphere
      const Eigen::Vector3d q = o + t * d;
      n_local = q / r;
      s = r * std::atan2(q.y(), q.x());
      u = r * std::asin(std::clamp(q.z() / r, -1.0, 1.0));
      break;
    }
    case ShapeKind::kQuad: {
      if (d.z() == 0) return false;
      t = -o.z() / d.z();
      if (t <= t_min) return false;
      const Eigen::Vector3d q = o + t * d;
      if (std::abs(q.x()) > h.x() || std::abs(q.y()) > h.y()) return false;
      n_local = Eigen::Vector3d(0, 0, d.z() > 0 ? -1.0 : 1.0);
      s = q.x();
      u = q.y();
      break;
    }
  }
  hit->t = t;
  hit->shape = static_cast<int>(i);
  hit->material = shape.material[face];
  hit->s = s;
  hit->u = u;
  hit->normal = p.R_shape_world.transpose() * n_local;
  return true;
}

bool RayCaster::Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                         double t_max, double t_min) const {
  Hit hit;
  const double dd = direction.squaredNorm(), inv_norm = 1.0 / std::sqrt(dd);
  for (size_t i = 0; i < scene_.shapes.size(); ++i) {
    if (scene_.shapes[i].kind == ShapeKind::kRoom) continue;
    const Prepared& p = prepared_[i];
    const Eigen::Vector3d oc = p.bound_center - origin;
    const double tc = oc.dot(direction) / dd;
    // The bounding sphere must meet the segment: near the line, and not wholly before the
    // origin or beyond t_max.
    const double reach = p.bound_radius * inv_norm;
    if (tc + reach < t_min || tc - reach > t_max) continue;
    if (oc.squaredNorm() - tc * tc * dd > p.bound_radius * p.bound_radius) continue;
    if (IntersectShape(i, origin, direction, t_min, &hit) && hit.t < t_max) return true;
  }
  return false;
}

Eigen::Vector3f RayCaster::Shade(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                 const Hit& hit, uint64_t jitter, Eigen::Vector3f* albedo_out) const {
  const Eigen::Vector3f albedo =
      EvaluateTexture(scene_.materials[hit.material], hit.s, hit.u);
  if (albedo_out) *albedo_out = albedo;
  const Eigen::Vector3d point = origin + hit.t * direction;
  Eigen::Vector3f irradiance = Eigen::Vector3f::Constant(scene_.ambient);
  for (size_t l = 0; l < scene_.lights.size(); ++l) {
    const PointLight& light = scene_.lights[l];
    const Eigen::Vector3d to_light = light.position - point;
    const double dist2 = to_light.squaredNorm();
    const double cosine = hit.normal.dot(to_light) / std::sqrt(dist2);
    if (cosine <= 0) continue;
    if (scene_.shadows) {
      Eigen::Vector3d target = light.position;
      if (light.radius > 0) {
        // A point of the light's sphere from the pixel's hash (three uniforms in [-1, 1]).
        const uint64_t h = HashCombine(jitter, l + 1);
        const Eigen::Vector3d offset(((h & 0xffff) / 32767.5) - 1.0, (((h >> 16) & 0xffff) / 32767.5) - 1.0,
                                     (((h >> 32) & 0xffff) / 32767.5) - 1.0);
        target += light.radius * offset;
      }
      if (Occluded(point + 1e-4 * hit.normal, target - point, 1.0)) continue;
    }
    irradiance += light.intensity * static_cast<float>(cosine / dist2);
  }
  return albedo.cwiseProduct(irradiance);
}

namespace {

// Approximately Gaussian, zero mean, unit variance, from a hash (Irwin–Hall of 4 uniforms).
inline float HashNormal(uint64_t h) {
  float sum = 0.0f;
  for (int k = 0; k < 4; ++k) {
    sum += static_cast<float>((h >> (16 * k)) & 0xffff) * (1.0f / 65536.0f);
  }
  return (sum - 2.0f) * 1.7320508f;
}

inline uint8_t ToSrgb8(float linear, float noise) {
  const float v = linear <= 0.0f ? 0.0f : std::pow(std::min(linear, 1.0f), 1.0f / 2.2f);
  return cv::saturate_cast<uint8_t>(255.0f * v + noise);
}

}  // namespace

RenderedFrame Render(const Scene& scene, const PinholeCamera& camera, const Pose& T_cam_world,
                     const RenderOptions& options) {
  return RenderRays(
      scene, camera.width(), camera.height(),
      [&camera](int u, int v) { return camera.Ray(Eigen::Vector2d(u, v)); }, T_cam_world, options);
}

RenderedFrame RenderRays(const Scene& scene, int width, int height, const RayFunction& ray_in_cam,
                         const Pose& T_cam_world, const RenderOptions& options) {
  const RayCaster caster(scene);
  const Pose T_world_cam = T_cam_world.Inverse();
  const Eigen::Matrix3d R_world_cam = T_world_cam.R();
  const Eigen::Vector3d origin = T_world_cam.translation();
  RenderedFrame frame;
  frame.bgr.create(height, width, CV_8UC3);
  frame.depth.create(height, width, CV_32FC1);
  if (options.surface_buffers) {
    frame.albedo.create(height, width, CV_32FC1);
    frame.incidence.create(height, width, CV_32FC1);
  }
  const float exposure = static_cast<float>(options.exposure);
  const float sigma = static_cast<float>(options.image_noise);
  cv::parallel_for_(cv::Range(0, height), [&](const cv::Range& rows) {
    Hit hit;
    for (int v = rows.start; v < rows.end; ++v) {
      cv::Vec3b* color_row = frame.bgr.ptr<cv::Vec3b>(v);
      float* depth_row = frame.depth.ptr<float>(v);
      for (int u = 0; u < width; ++u) {
        // Camera ray with z = 1: the ray parameter of a hit is its depth.
        const Eigen::Vector3d direction = R_world_cam * ray_in_cam(u, v);
        Eigen::Vector3f radiance = Eigen::Vector3f::Zero(), albedo = Eigen::Vector3f::Zero();
        float incidence = 0.0f;
        const uint64_t h = HashCombine(options.noise_seed, static_cast<uint64_t>(v) * 100003u + u);
        if (caster.Intersect(origin, direction, &hit)) {
          depth_row[u] = static_cast<float>(hit.t);
          radiance = caster.Shade(origin, direction, hit, h, &albedo) * exposure;
          incidence = static_cast<float>(std::abs(hit.normal.dot(direction)) / direction.norm());
        } else {
          depth_row[u] = 0.0f;
        }
        if (options.surface_buffers) {
          frame.albedo.ptr<float>(v)[u] = 0.2126f * albedo.x() + 0.7152f * albedo.y() + 0.0722f * albedo.z();
          frame.incidence.ptr<float>(v)[u] = incidence;
        }
        const float noise = sigma > 0 ? sigma * HashNormal(h) : 0.0f;
        color_row[u] = cv::Vec3b(ToSrgb8(radiance.z(), noise), ToSrgb8(radiance.y(), noise),
                                 ToSrgb8(radiance.x(), noise));
      }
    }
  });
  return frame;
}

}  // namespace bbc::synth
