#include "common/pose.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "common/check.h"
#include "common/file_util.h"

namespace bbc {

Pose::Pose(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation)
    : rotation_(rotation), translation_(translation) {
  const double norm = rotation.norm();
  if (!(std::isfinite(norm) && norm > 1e-12)) BBC_THROW() << "pose: quaternion of norm " << norm << " (not a rotation)";
  if (!translation.allFinite()) BBC_THROW() << "pose: translation " << translation.transpose() << " (not finite)";
  rotation_.normalize();
}

Pose Pose::LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target) {
  const Eigen::Vector3d forward = (target - position).normalized();
  Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ());
  if (right.norm() < 1e-9) right = Eigen::Vector3d::UnitX();  // looking straight up or down
  right.normalize();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix3d R_world_cam;
  R_world_cam << right, down, forward;
  return Pose(Eigen::Quaterniond(R_world_cam.transpose()), -R_world_cam.transpose() * position);
}

Pose Pose::FromMatrix(const Eigen::Matrix4d& m) {
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double orthogonality = (r * r.transpose() - Eigen::Matrix3d::Identity()).norm();
  if (!m.allFinite() || orthogonality > 1e-6 || r.determinant() < 0 ||
      (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
    std::ostringstream s;
    s << m.format(Eigen::IOFormat(Eigen::StreamPrecision, 0, " ", "; "));
    BBC_THROW() << "not a rigid transform: [" << s.str() << "]";
  }
  return Pose(Eigen::Quaterniond(r), m.topRightCorner<3, 1>());
}

Eigen::Matrix4d Pose::ToMatrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = R();
  m.topRightCorner<3, 1>() = translation_;
  return m;
}

Pose Pose::Inverse() const {
  const Eigen::Quaterniond inv = rotation_.conjugate();
  return Pose(inv, -(inv * translation_));
}

Pose Pose::operator*(const Pose& other) const {
  return Pose(rotation_ * other.rotation_, rotation_ * other.translation_ + translation_);
}

Eigen::Vector3d Pose::operator*(const Eigen::Vector3d& point) const {
  return rotation_ * point + translation_;
}

bool Pose::IsApprox(const Pose& other, double tolerance) const {
  // q and −q are the same rotation.
  return rotation_.angularDistance(other.rotation_) <= tolerance &&
         (translation_ - other.translation_).norm() <= tolerance;
}

std::optional<Pose> InterpolatePose(const std::vector<TimedPose>& samples, double time,
                                    double tolerance) {
  const auto after = std::lower_bound(samples.begin(), samples.end(), time,
                                      [](const TimedPose& p, double t) { return p.time < t; });
  const TimedPose* b = after == samples.end() ? nullptr : &*after;
  const TimedPose* a = after == samples.begin() ? nullptr : &*(after - 1);
  if (a != nullptr && time - a->time > tolerance) a = nullptr;
  if (b != nullptr && b->time - time > tolerance) b = nullptr;
  if (a == nullptr && b == nullptr) return std::nullopt;
  if (a == nullptr || b == nullptr || b->time <= a->time) {
    if (a != nullptr && b != nullptr && b->time - time < time - a->time) return b->pose;
    return (a == nullptr ? b : a)->pose;
  }
  const double f = (time - a->time) / (b->time - a->time);
  return Pose(a->pose.rotation().slerp(f, b->pose.rotation()),
              (1 - f) * a->pose.translation() + f * b->pose.translation());
}

std::string ToTumLine(const StampedPose& pose) {
  const Pose T_world_cam = pose.T_cam_world.Inverse();
  const Eigen::Vector3d& t = T_world_cam.translation();
  const Eigen::Quaterniond& q = T_world_cam.rotation();
  std::ostringstream s;
  s << std::fixed << std::setprecision(6) << pose.timestamp << std::setprecision(9) << " "
    << t.x() << " " << t.y() << " " << t.z() << " " << q.x() << " " << q.y() << " " << q.z()
    << " " << q.w();
  return s.str();
}

StampedPose FromTumLine(const std::string& line, const std::string& source) {
  std::istringstream s(line);
  double v[8];
  for (double& x : v) {
    if (!(s >> x) || !std::isfinite(x)) {
      BBC_THROW() << source << ": expected 'timestamp tx ty tz qx qy qz qw', got '" << line
                  << "'";
    }
  }
  const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
  if (std::abs(q.norm() - 1.0) > 1e-3) {
    BBC_THROW() << source << ": quaternion norm " << q.norm() << " is not 1";
  }
  StampedPose out;
  out.timestamp = v[0];
  out.T_cam_world = Pose(q, Eigen::Vector3d(v[1], v[2], v[3])).Inverse();
  return out;
}

std::vector<StampedPose> ReadTumTrajectory(const std::string& path) {
  std::ifstream in(path);
  if (!in) BBC_THROW() << path << ": cannot open trajectory file";
  std::vector<StampedPose> poses;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    poses.push_back(FromTumLine(line, path + ":" + std::to_string(number)));
  }
  return poses;
}

void WriteTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses,
                        const std::string& header_comment) {
  std::ostringstream s;
  if (!header_comment.empty()) s << "# " << header_comment << "\n";
  s << "# timestamp tx ty tz qx qy qz qw (camera-to-world)\n";
  for (const StampedPose& p : poses) s << ToTumLine(p) << "\n";
  WriteFileAtomic(path, s.str());
}

}  // namespace bbc
