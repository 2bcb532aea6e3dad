#pragma once

// Rigid transform T_a_b: maps points from frame b to frame a, x_a = R x_b + t.
// The project's camera pose is T_cam_world (docs/design.md, "Architecture"); name every variable
// T_<to>_<from> so compositions read left to right: T_c_w = T_c_b * T_b_w.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace bbc {

class Pose {
 public:
  Pose() = default;
  // `rotation` is normalized; it must not be zero.
  Pose(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation);
  static Pose Identity() { return Pose(); }
  // From a 4×4 [R t; 0 1]; throws bbc::Error unless R is a rotation (1e-6) and the last row
  // is (0 0 0 1).
  static Pose FromMatrix(const Eigen::Matrix4d& matrix);
  // T_cam_world of a camera at `position` (world) looking at `target`, with the camera's y
  // axis pointing down against world z (z-up worlds: x right, y down, z forward).
  static Pose LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target);

  const Eigen::Quaterniond& rotation() const { return rotation_; }
  const Eigen::Vector3d& translation() const { return translation_; }
  Eigen::Matrix3d R() const { return rotation_.toRotationMatrix(); }
  Eigen::Matrix4d ToMatrix() const;

  Pose Inverse() const;
  // Composition: (T_a_b * T_b_c) = T_a_c.
  Pose operator*(const Pose& other) const;
  // x_a = R x_b + t.
  Eigen::Vector3d operator*(const Eigen::Vector3d& point) const;

  bool IsApprox(const Pose& other, double tolerance = 1e-9) const;
  // Every number of the rotation and translation finite.
  bool IsFinite() const { return rotation_.coeffs().allFinite() && translation_.allFinite(); }

 private:
  Eigen::Quaterniond rotation_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation_ = Eigen::Vector3d::Zero();
};

// A pose with its time in seconds.
struct StampedPose {
  double timestamp = 0.0;
  Pose T_cam_world;
};

// A pose sampled at a time (seconds), e.g. ground truth T_world_cam or T_world_body.
struct TimedPose {
  double time = 0.0;
  Pose pose;
};

// The pose at `time` from `samples` sorted by time: interpolated (linear translation,
// slerp rotation) between the two neighbours when both lie within `tolerance` seconds,
// else the nearest sample within it, else nullopt. Interpolate camera-to-world (or
// body-to-world) poses, so that the translation is the moving centre.
std::optional<Pose> InterpolatePose(const std::vector<TimedPose>& samples, double time,
                                    double tolerance);

// TUM RGB-D trajectory lines "timestamp tx ty tz qx qy qz qw" hold the camera-to-world
// transform T_world_cam (TUM's groundtruth.txt convention). These convert to and from
// our T_cam_world.
std::string ToTumLine(const StampedPose& pose);
// Throws bbc::Error naming `source` (e.g. "groundtruth.txt:12") on a malformed line.
StampedPose FromTumLine(const std::string& line, const std::string& source);

// Whole files, '#' comments and blank lines skipped on reading; writing is atomic.
std::vector<StampedPose> ReadTumTrajectory(const std::string& path);
void WriteTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses,
                        const std::string& header_comment = "");

}  // namespace bbc
