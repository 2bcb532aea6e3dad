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
#include "fusion/fusion.h"

namespace bbc {

// PLY (ASCII or binary) through Open3D. Throws bbc::Error naming the path when the file is
// missing, unreadable or holds no triangle.
Mesh ReadMesh(const std::string& path);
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
