#include <cmath>
#include <cstring>
#include <memory>
#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/pipelines/integration/ScalableTSDFVolume.h>

#include "common/check.h"
#include "mesh/mesh.h"

namespace bbc {

namespace integration = open3d::pipelines::integration;

struct TsdfFusion::Volume {
  explicit Volume(const FusionOptions& options)
      : tsdf(options.voxel_size, options.truncation, integration::TSDFVolumeColorType::RGB8, options.block_voxels) {}
  integration::ScalableTSDFVolume tsdf;
};

TsdfFusion::TsdfFusion(const FusionOptions& options) : options_(options) {
  const std::string message = options.Validate();
  if (!message.empty()) BBC_THROW() << message;
  volume_ = new Volume(options_);
}

TsdfFusion::~TsdfFusion() { delete volume_; }

void TsdfFusion::Integrate(const cv::Mat& image, const cv::Mat& depth, const PinholeCamera& camera,
                           const Pose& T_cam_world) {
  if (depth.type() != CV_32FC1 || depth.empty()) {
    BBC_THROW() << "TsdfFusion::Integrate: depth must be a non-empty CV_32F image";
  }
  if (image.type() != CV_8UC3 && image.type() != CV_8UC1) {
    BBC_THROW() << "TsdfFusion::Integrate: image must be CV_8UC3 (BGR) or CV_8UC1";
  }
  if (image.size() != depth.size()) {
    BBC_THROW() << "TsdfFusion::Integrate: image " << image.cols << "x" << image.rows
                << " but depth " << depth.cols << "x" << depth.rows;
  }
  if (camera.width() != depth.cols || camera.height() != depth.rows) {
    BBC_THROW() << "TsdfFusion::Integrate: camera " << camera.width() << "x" << camera.height()
                << " but depth " << depth.cols << "x" << depth.rows;
  }
  const int width = depth.cols, height = depth.rows;

  open3d::geometry::Image color_o3d, depth_o3d;
  color_o3d.Prepare(width, height, 3, 1);
  depth_o3d.Prepare(width, height, 1, 4);
  for (int v = 0; v < height; ++v) {
    uint8_t* color_row = color_o3d.PointerAt<uint8_t>(0, v, 0);
    if (image.type() == CV_8UC3) {
      const cv::Vec3b* bgr = image.ptr<cv::Vec3b>(v);
      for (int u = 0; u < width; ++u) {
        color_row[3 * u + 0] = bgr[u][2];
        color_row[3 * u + 1] = bgr[u][1];
        color_row[3 * u + 2] = bgr[u][0];
      }
    } else {
      const uint8_t* grey = image.ptr<uint8_t>(v);
      for (int u = 0; u < width; ++u) {
        color_row[3 * u + 0] = color_row[3 * u + 1] = color_row[3 * u + 2] = grey[u];
      }
    }
    const float* d = depth.ptr<float>(v);
    float* depth_row = depth_o3d.PointerAt<float>(0, v);
    for (int u = 0; u < width; ++u) depth_row[u] = std::isfinite(d[u]) && d[u] > 0.f ? d[u] : 0.f;
  }
  // Depth already in metres (scale 1); depths at or beyond max_depth become 0 (skipped).
  const auto rgbd = open3d::geometry::RGBDImage::CreateFromColorAndDepth(
      color_o3d, depth_o3d, /*depth_scale=*/1.0, /*depth_trunc=*/options_.max_depth,
      /*convert_rgb_to_intensity=*/false);
  const open3d::camera::PinholeCameraIntrinsic intrinsic(width, height, camera.fx(), camera.fy(),
                                                         camera.cx(), camera.cy());
  // Open3D's extrinsic maps world to camera: T_cam_world.
  volume_->tsdf.Integrate(*rgbd, intrinsic, T_cam_world.ToMatrix());
  ++integrated_;
}

Mesh TsdfFusion::ExtractMesh() const {
  Mesh mesh;
  if (integrated_ == 0) return mesh;
  const std::shared_ptr<open3d::geometry::TriangleMesh> o3d_mesh =
      volume_->tsdf.ExtractTriangleMesh();
  if (!o3d_mesh || o3d_mesh->triangles_.empty()) return mesh;
  mesh.vertices = o3d_mesh->vertices_;
  mesh.triangles = o3d_mesh->triangles_;
  if (o3d_mesh->HasVertexColors()) {
    mesh.colors = o3d_mesh->vertex_colors_;
    for (Eigen::Vector3d& c : mesh.colors) c = c.cwiseMax(0.0).cwiseMin(1.0);
  }
  return mesh;
}

}  // namespace bbc
