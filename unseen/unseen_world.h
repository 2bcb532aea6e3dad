#pragma once

// The unseen world (docs/design.md, "The unseen world"): a second synthetic indoor world,
// written independently of the training world (synth/), that no training ever sees. It
// measures transfer: a network that learned the training world's generator instead of indoor
// geometry loses here. Everything differs from the training world's generator and renderer:
//
//   - rooms: convex polygonal floor plans with angled walls (not boxes), wainscoting, skirting,
//     windows (emissive) and doors, columns and raised platforms;
//   - objects: triangle meshes — surfaces of revolution (vases, stools, pedestal tables,
//     lamps, bowls), tori, pyramids, extruded polygons (desks, rugs), armchairs, bookcases full
//     of books, wavy curtains;
//   - materials: solid (3-D) textures — marble, concentric wood rings, cellular granite,
//     stripes along any direction, polka dots, ridged stucco, rows of glyphs — with glossy
//     Blinn–Phong highlights;
//   - rendering: a BVH ray tracer over triangles (unseen/triangle_scene.h), a sky/ground
//     hemisphere ambient, point lights with hard shadows;
//   - the camera: a sum-of-sinusoids walk looking at a target that sweeps the room; exact depth.
//
// It is written as TUM RGB-D sequences (rgb/, depth/, rgb.txt, depth.txt, groundtruth.txt,
// plus mesh.ply, the ground-truth surface), read by the tum reader.

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/camera.h"
#include "common/options.h"
#include "common/pose.h"
#include "common/progress.h"
#include "unseen/triangle_scene.h"

namespace bbc::unseen {

struct UnseenOptions {
  // Sequences (rooms) to write.
  int sequences = 1;
  // Frames per sequence (30 fps).
  int frames = 90;
  // Seed of the first room; room i uses a seed derived from (seed, i).
  int seed = 1;
  // TUM's 640×480 times this factor.
  double scale = 0.5;

  std::string Validate() const;
};

struct UnseenMaterial {
  int pattern = 0;  // index into the pattern table of unseen_world.cc
  Eigen::Vector3f color_a{0.7f, 0.7f, 0.7f}, color_b{0.3f, 0.3f, 0.3f};
  float scale = 0.2f;  // pattern unit, metres
  Eigen::Vector3f axis{1, 0, 0};  // stripes / rings direction
  float specular = 0.0f, shininess = 16.0f;
  bool emissive = false;  // windows: radiance = color_a
  uint32_t seed = 0;
};

struct UnseenLight {
  Eigen::Vector3f position;
  Eigen::Vector3f intensity;
};

// One room of the unseen world and its camera path.
class UnseenRoom {
 public:
  explicit UnseenRoom(uint64_t seed);
  const TriangleScene& geometry() const { return *geometry_; }
  // T_cam_world at `time` seconds (the path is smooth and never leaves the room's free centre).
  Pose PoseAt(double time) const;
  // Colour (BGR, 8-bit) and exact depth (CV_32F metres, 0 = nothing) of the camera at `time`.
  void Render(const PinholeCamera& camera, double time, cv::Mat* bgr, cv::Mat* depth) const;

 private:
  uint64_t seed_;
  std::unique_ptr<TriangleScene> geometry_;
  std::vector<UnseenMaterial> materials_;
  std::vector<UnseenLight> lights_;
  Eigen::Vector3f sky_{0.3f, 0.3f, 0.3f}, ground_{0.1f, 0.1f, 0.1f};
  // Camera path: centre, radius of the free disc, heights, sinusoid frequencies and phases.
  Eigen::Vector2f center_;
  float free_radius_ = 0.5f;
  float height_ = 1.4f;
  double freq_[6], phase_[6];
  friend class RoomBuilder;
};

// The TUM camera of the sequences: freiburg3's (535.4, 539.2, 320.1, 247.6) at 640×480 × scale.
PinholeCamera UnseenCamera(double scale);
// Writes options.sequences folders "rgbd_dataset_freiburg3_unseen_%04d" into `folder` (an
// existing empty folder), each with a preview.png.
void WriteUnseenTum(const UnseenOptions& options, const std::string& folder, ProgressBar& progress);
// `bbc synth --world unseen`: the same into `out` through a staging folder (nothing is left
// on an error; an existing `out` is replaced only with `overwrite`). Returns the first
// sequence's folder.
std::string WriteUnseenDataset(const UnseenOptions& options, const std::string& out, bool overwrite);

}  // namespace bbc::unseen
