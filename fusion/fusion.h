#pragma once

// The dense map of the plug-in (docs/design.md, "Fusion"): triangle meshes, their PLY writer,
// and projective TSDF fusion with a weight per pixel, that also takes an observation back out
// (a loop closure re-fuses a keyframe at its corrected pose). No Open3D library is linked (the
// marching-cubes tables are Open3D's header-only constants), no image files, no LibTorch: the
// light part a host SLAM links (mesh/mesh.h adds reading, metrics and rendering).

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/options.h"
#include "common/pose.h"

namespace bbc {

struct Mesh {
  std::vector<Eigen::Vector3d> vertices;
  // sRGB vertex colours (red, green, blue), empty or one per vertex.
  std::vector<Eigen::Vector3d> colors;  // each component in [0, 1]
  std::vector<Eigen::Vector3i> triangles;
  bool empty() const { return triangles.empty(); }
};

// Throws bbc::Error naming `what` unless every triangle indexes an existing vertex and the
// colours are absent or one per vertex.
void CheckMesh(const Mesh& mesh, const std::string& what);
// Binary PLY (double coordinates, 8-bit colours), written atomically (temporary file +
// rename). Throws bbc::Error naming the path, also for a mesh without triangles (ReadMesh
// would refuse the file) or with out-of-range indices.
void WriteMesh(const std::string& path, const Mesh& mesh);
// The same mesh with every vertex mapped by x → scale · R x + t (pass an rvalue to map in place).
Mesh TransformMesh(Mesh mesh, const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double scale = 1.0);

struct FusionOptions {
  // TSDF voxel side and truncation distance (at least one voxel), metres.
  double voxel_size = 0.02;
  double truncation = 0.08;
  // Depths beyond this (metres) are not integrated.
  double max_depth = 6.0;
  // Voxels per side of the volume's blocks. A block is allocated whole where the truncation
  // band of a fused depth passes, at 7 bytes a voxel.
  int block_voxels = 8;
  // How a keyframe's final depth is fused (plugin/dense_mapper.h; docs/design.md, "Fusion"):
  // "threshold" — only confident pixels (C ≥ slam.optimizer.min_confidence), weight 1;
  // "confidence" — every pixel with a positive depth, weighted by min(C, 1), those below
  // min_weight left out (the whole view contributes, the unsure parts less);
  // "support" — the confident pixels with weight 1 (as "threshold"), every other pixel with
  // min(C, 1) · exp(−d² / 2 support_px²), d the distance in network pixels to the nearest
  // map point the keyframe's fit used: the fit of paper Eq. (4)–(6) pins the depth near its
  // points and extrapolates away from them.
  // "support" by default: on the measured sequences the same mean F-score as "threshold"
  // with a smaller completion distance on every one (docs/design.md, "Fusion").
  std::string weighting = "support";
  double min_weight = 0.05;
  double support_px = 8.0;
  void Visit(OptionsVisitor& v);
  // "" when valid, else "<key> = value: must be …" (keys bare, the holder adds the section:
  // common/options.h).
  std::string Validate() const;
  enum class Weighting { kThreshold, kConfidence, kSupport };
  static const char* WeightingName(Weighting weighting);
  // `weighting` as the enum; throws bbc::Error naming slam.fusion.weighting when it is none.
  Weighting WeightingMode() const;
};

// Projective TSDF fusion with a weight per pixel, in blocks allocated where depths are fused;
// the mesh by Open3D 0.16's marching cubes (mesh/tsdf_fusion.cc; docs/design.md, "Fusion").
class TsdfFusion {
 public:
  // Throws bbc::Error with "FusionOptions: " and Validate()'s message.
  explicit TsdfFusion(const FusionOptions& options);
  ~TsdfFusion();
  TsdfFusion(const TsdfFusion&) = delete;
  TsdfFusion& operator=(const TsdfFusion&) = delete;
  // image: CV_8UC3 (BGR) or CV_8UC1 of the depth's size; depth: CV_32F metres, 0 or NaN =
  // none (such pixels are skipped); weight: CV_32F of the depth's size, each pixel's weight in
  // the running averages (≤ 0 = skipped; empty: 1 everywhere). Throws bbc::Error on mismatched
  // sizes or types.
  void Integrate(const cv::Mat& image, const cv::Mat& depth, const PinholeCamera& camera,
                 const Pose& T_cam_world, const cv::Mat& weight = cv::Mat());
  // Takes an observation Integrate fused back out (the same image, depth, camera, pose and
  // weight): each voxel's running averages lose its weight, and a voxel left with less than
  // half of min_weight (the least a pixel is fused with) is unobserved again, so Deintegrate after Integrate gives the volume before it up to the
  // 16-bit rounding of the averages (docs/design.md, "Fusion"; exact while no voxel's weight
  // reached its cap of 255.99). For re-fusing a keyframe at a corrected pose (a loop closure)
  // and removing a culled one. Throws as Integrate.
  void Deintegrate(const cv::Mat& image, const cv::Mat& depth, const PinholeCamera& camera, const Pose& T_cam_world,
                   const cv::Mat& weight = cv::Mat());
  // Marching cubes of the volume (empty when nothing was integrated).
  Mesh ExtractMesh() const;
  // Observations in the volume (Integrate minus Deintegrate calls).
  int integrated() const { return integrated_; }
  // Memory of the voxels so far.
  size_t bytes() const;

 private:
  struct Volume;
  void Update(const cv::Mat& image, const cv::Mat& depth, const PinholeCamera& camera, const Pose& T_cam_world,
              const cv::Mat& weight, int sign);
  FusionOptions options_;
  Volume* volume_ = nullptr;
  int integrated_ = 0;
};

}  // namespace bbc
