#pragma once

// Triangle meshes of the dense back end (docs/design.md, "SLAM integration"): the fused
// TSDF surface, the ground-truth mesh it is compared with, and a headless shaded picture of
// either. Open3D stays inside the .cc files. No LibTorch.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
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

// PLY (ASCII or binary) through Open3D. Throws bbc::Error naming the path when the file is
// missing, unreadable or holds no triangle.
Mesh ReadMesh(const std::string& path);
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
  // How a keyframe's final depth is fused (mapping/dense_mapper.h; docs/design.md, "Fusion"):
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
  // Marching cubes of the volume (empty when nothing was integrated).
  Mesh ExtractMesh() const;
  int integrated() const { return integrated_; }
  // Memory of the voxels so far.
  size_t bytes() const;

 private:
  struct Volume;
  FusionOptions options_;
  Volume* volume_ = nullptr;
  int integrated_ = 0;
};

struct MeshMetrics {
  // Mean distance (metres) from points sampled on the estimate to the ground-truth samples
  // (accuracy), and from the ground-truth samples to the estimate's (completion).
  double accuracy = 0.0, completion = 0.0;
  // Shares within `threshold`: estimate samples near the ground truth (precision), ground
  // truth samples near the estimate (recall); F-score 2PR / (P + R) (0 when both are 0).
  double precision = 0.0, recall = 0.0, fscore = 0.0;
  double threshold = 0.05;
  int estimate_samples = 0, ground_truth_samples = 0;
};

// NICE-SLAM's mesh protocol on `samples` points drawn uniformly (area-weighted, seeded) on
// each mesh; nearest neighbours by a k-d tree. Ground-truth samples for which
// `ground_truth_visible` returns false are left out of completion and recall (the part of
// the scene no keyframe saw); accuracy and precision measure against all ground-truth
// samples, since an estimated surface is right wherever the true one is.
// ground_truth_samples counts the visible ones.
// Throws bbc::Error when either mesh is empty or no ground-truth sample is visible.
MeshMetrics CompareMeshes(const Mesh& estimate, const Mesh& ground_truth, double threshold = 0.05,
                          int samples = 200000, uint64_t seed = 0,
                          const std::function<bool(const Eigen::Vector3d&)>& ground_truth_visible = nullptr);

// A shaded picture of the mesh seen by `camera` at T_cam_world: z-buffered triangles,
// Lambert shading of the face normal from a light at the camera (two-sided, ambient 0.25),
// times the vertex colour (grey 0.8 without colours), on a white background. CV_8UC3 (BGR).
// Triangles with a vertex nearer than 5 cm (or behind the camera) are not drawn; with
// `cull_back_faces`, neither are those whose winding's normal faces away from the camera (a
// room's walls seen from outside: the near walls and the ceiling go, the inside shows).
cv::Mat RenderMesh(const Mesh& mesh, const PinholeCamera& camera, const Pose& T_cam_world, bool cull_back_faces = false);
// A three-quarter view from above that frames the whole mesh (z up or y down, whichever
// the mesh's extent suggests, is not guessed: `up` is the world's up direction). Looks at the
// bounding box's centre from 35° above the horizon, with world up pointing up in the image,
// far enough for the bounding sphere to fit; `azimuth_deg` turns the view about `up` (45: the
// default corner; 225: the opposite one). Throws bbc::Error for a mesh without vertices.
Pose OverviewPose(const Mesh& mesh, const PinholeCamera& camera, const Eigen::Vector3d& up, double azimuth_deg = 45.0);

}  // namespace bbc
