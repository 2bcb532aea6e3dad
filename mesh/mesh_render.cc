#include <algorithm>
#include <cmath>
#include <limits>

#include "common/check.h"
#include "mesh/mesh.h"

namespace bbc {
namespace {

// Triangles with a vertex nearer than this (metres along the camera's z) are not drawn.
constexpr double kNearPlane = 0.05;
constexpr double kAmbient = 0.25;
constexpr double kGrey = 0.8;

}  // namespace

cv::Mat RenderMesh(const Mesh& mesh, const PinholeCamera& camera, const Pose& T_cam_world, bool cull_back_faces) {
  const int width = camera.width(), height = camera.height();
  if (width <= 0 || height <= 0) BBC_THROW() << "RenderMesh: camera has no pixels";
  const bool colored = !mesh.colors.empty();
  if (colored && mesh.colors.size() != mesh.vertices.size()) {
    BBC_THROW() << "RenderMesh: " << mesh.colors.size() << " colours for "
                << mesh.vertices.size() << " vertices";
  }
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat zbuffer(height, width, CV_32F, cv::Scalar(std::numeric_limits<float>::infinity()));

  std::vector<Eigen::Vector3d> point_in_cam(mesh.vertices.size());
  std::vector<Eigen::Vector2d> uv(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    point_in_cam[i] = T_cam_world * mesh.vertices[i];
    if (point_in_cam[i].z() >= kNearPlane) uv[i] = camera.Project(point_in_cam[i]);
  }
  const int n = static_cast<int>(mesh.vertices.size());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    if (t.minCoeff() < 0 || t.maxCoeff() >= n) {
      BBC_THROW() << "RenderMesh: triangle (" << t.transpose() << ") indexes past " << n
                  << " vertices";
    }
    const Eigen::Vector3d& p0 = point_in_cam[t[0]];
    const Eigen::Vector3d& p1 = point_in_cam[t[1]];
    const Eigen::Vector3d& p2 = point_in_cam[t[2]];
    if (p0.z() < kNearPlane || p1.z() < kNearPlane || p2.z() < kNearPlane) continue;
    const Eigen::Vector3d normal = (p1 - p0).cross(p2 - p0);
    const double normal_norm = normal.norm();
    if (!(normal_norm > 0.0)) continue;
    const Eigen::Vector3d unit_normal = normal / normal_norm;
    if (cull_back_faces && unit_normal.dot(p0) > 0) continue;  // facing away from the camera

    const Eigen::Vector2d& a = uv[t[0]];
    const Eigen::Vector2d& b = uv[t[1]];
    const Eigen::Vector2d& c = uv[t[2]];
    // Twice the signed screen area; its sign fixes the edge functions' orientation.
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (std::abs(area) < 1e-12) continue;
    // Pixel centres at integer coordinates.
    const int u_min = std::max(0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}))));
    const int u_max =
        std::min(width - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}))));
    const int v_min = std::max(0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}))));
    const int v_max =
        std::min(height - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
    if (u_min > u_max || v_min > v_max) continue;

    const double inv_z0 = 1.0 / p0.z(), inv_z1 = 1.0 / p1.z(), inv_z2 = 1.0 / p2.z();
    Eigen::Vector3d c0 = Eigen::Vector3d::Constant(kGrey), c1 = c0, c2 = c0;
    if (colored) {
      c0 = mesh.colors[t[0]];
      c1 = mesh.colors[t[1]];
      c2 = mesh.colors[t[2]];
    }
    for (int v = v_min; v <= v_max; ++v) {
      float* z_row = zbuffer.ptr<float>(v);
      cv::Vec3b* row = image.ptr<cv::Vec3b>(v);
      for (int u = u_min; u <= u_max; ++u) {
        const Eigen::Vector2d p(u, v);
        // Screen-space barycentric coordinates of a, b, c.
        const double w0 = ((b - p).x() * (c - p).y() - (b - p).y() * (c - p).x()) / area;
        const double w1 = ((c - p).x() * (a - p).y() - (c - p).y() * (a - p).x()) / area;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < 0.0 || w1 < 0.0 || w2 < 0.0) continue;
        // 1/z is affine in screen space; perspective-correct weights follow from it.
        const double inv_z = w0 * inv_z0 + w1 * inv_z1 + w2 * inv_z2;
        const double z = 1.0 / inv_z;
        if (!(z < z_row[u])) continue;
        z_row[u] = static_cast<float>(z);
        const double q0 = w0 * inv_z0 * z, q1 = w1 * inv_z1 * z, q2 = w2 * inv_z2 * z;
        // Point light at the camera centre, two-sided Lambert.
        const Eigen::Vector3d point = q0 * p0 + q1 * p1 + q2 * p2;
        const double lambert = std::abs(unit_normal.dot(point.normalized()));
        const double shade = kAmbient + (1.0 - kAmbient) * lambert;
        const Eigen::Vector3d rgb = (shade * (q0 * c0 + q1 * c1 + q2 * c2)).cwiseMax(0.0).cwiseMin(1.0);
        row[u] = cv::Vec3b(static_cast<uint8_t>(std::lround(255.0 * rgb.z())),
                           static_cast<uint8_t>(std::lround(255.0 * rgb.y())),
                           static_cast<uint8_t>(std::lround(255.0 * rgb.x())));
      }
    }
  }
  return image;
}

Pose OverviewPose(const Mesh& mesh, const PinholeCamera& camera, const Eigen::Vector3d& up, double azimuth_deg) {
  if (mesh.vertices.empty()) BBC_THROW() << "OverviewPose: the mesh has no vertex";
  if (!(up.norm() > 0.0)) BBC_THROW() << "OverviewPose: the up direction is zero";
  const Eigen::Vector3d world_up = up.normalized();
  Eigen::Vector3d lo = mesh.vertices[0], hi = lo;
  for (const Eigen::Vector3d& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const Eigen::Vector3d center = 0.5 * (lo + hi);
  const double radius = std::max(0.5 * (hi - lo).norm(), 1e-3);

  // Two horizontal axes: the world axis least aligned with `up`, made orthogonal to it.
  Eigen::Index least = 0;
  world_up.cwiseAbs().minCoeff(&least);
  Eigen::Vector3d e1 = Eigen::Vector3d::Unit(least);
  e1 = (e1 - e1.dot(world_up) * world_up).normalized();
  const Eigen::Vector3d e2 = world_up.cross(e1);
  // Three-quarter view: `azimuth_deg` from the first axis (45°: between the axes), 35° above
  // the horizon.
  const double azimuth = azimuth_deg * M_PI / 180.0, elevation = 35.0 * M_PI / 180.0;
  const Eigen::Vector3d to_camera =
      std::cos(elevation) * (std::cos(azimuth) * e1 + std::sin(azimuth) * e2) +
      std::sin(elevation) * world_up;
  // The bounding sphere fits the narrowest half field of view (from the principal point to
  // the nearest image edge), with a 10 % margin.
  const double half_u = std::min(camera.cx() + 0.5, camera.width() - 0.5 - camera.cx());
  const double half_v = std::min(camera.cy() + 0.5, camera.height() - 0.5 - camera.cy());
  if (!(half_u > 0.0 && half_v > 0.0)) BBC_THROW() << "OverviewPose: principal point off the image";
  const double half_fov =
      std::min(std::atan2(half_u, camera.fx()), std::atan2(half_v, camera.fy()));
  const double distance = 1.1 * radius / std::sin(half_fov);
  const Eigen::Vector3d position = center + distance * to_camera;

  // Camera axes in world coordinates: z forward, y down (against `up`), x = y × z.
  const Eigen::Vector3d z_axis = -to_camera;
  const Eigen::Vector3d y_axis = -(world_up - world_up.dot(z_axis) * z_axis).normalized();
  const Eigen::Vector3d x_axis = y_axis.cross(z_axis);
  Eigen::Matrix3d R_cam_world;
  R_cam_world.row(0) = x_axis.transpose();
  R_cam_world.row(1) = y_axis.transpose();
  R_cam_world.row(2) = z_axis.transpose();
  return Pose(Eigen::Quaterniond(R_cam_world), -R_cam_world * position);
}

}  // namespace bbc
