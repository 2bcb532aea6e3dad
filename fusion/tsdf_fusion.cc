// TSDF fusion (fusion/fusion.h; docs/design.md, "Fusion"): a projective truncated signed distance
// in voxel blocks allocated around the fused depths, 7 bytes a voxel (distance and weight as
// 16-bit fixed point, colour RGB8), with a weight per pixel; the mesh by marching cubes with Open3D's
// tables.
//
// Why not Open3D's own volumes: its legacy ScalableTSDFVolume keeps 48 bytes a voxel (colour
// as three doubles), which made the TSDF most of a SLAM run's memory (BENCHMARKS.md), and
// neither it nor the tensor VoxelBlockGrid's Integrate takes a weight per pixel (every
// observation counts 1). The update is theirs: sdf = d(π(x)) − z, skipped below −truncation,
// clipped at +truncation and divided by it, averaged with the weights.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <open3d/pipelines/integration/MarchingCubesConst.h>
#include <opencv2/core.hpp>
#include <unordered_map>
#include <vector>

#include "common/check.h"
#include "fusion/fusion.h"

namespace bbc {

namespace {

struct BlockKey {
  int x, y, z;
  bool operator==(const BlockKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct BlockKeyHash {
  size_t operator()(const BlockKey& k) const {
    return (static_cast<size_t>(k.x) * 73856093u) ^ (static_cast<size_t>(k.y) * 19349669u) ^ (static_cast<size_t>(k.z) * 83492791u);
  }
};

}  // namespace

struct TsdfFusion::Volume {
  // One block of res³ voxels, x fastest (Open3D's layout: index x + res (y + res z)).
  // tsdf × kTsdfScale (int16), weight × kWeightScale (uint16: up to 255.99, then the
  // average keeps moving with that weight), colour RGB8: 7 bytes a voxel.
  struct Block {
    BlockKey key;
    std::vector<int16_t> tsdf;
    std::vector<uint16_t> weight;
    std::vector<uint8_t> color;
    float Tsdf(size_t i) const { return tsdf[i] / kTsdfScale; }
    float Weight(size_t i) const { return weight[i] / kWeightScale; }
  };
  static constexpr float kTsdfScale = 32767.f, kWeightScale = 256.f;
  std::unordered_map<BlockKey, int, BlockKeyHash> index;
  std::vector<std::unique_ptr<Block>> blocks;
};

TsdfFusion::TsdfFusion(const FusionOptions& options) : options_(options) {
  const std::string message = options.Validate();
  if (!message.empty()) BBC_THROW() << "FusionOptions: " << message;
  volume_ = new Volume();
}

TsdfFusion::~TsdfFusion() { delete volume_; }

void TsdfFusion::Integrate(const cv::Mat& image, const cv::Mat& depth, const PinholeCamera& camera, const Pose& T_cam_world,
                           const cv::Mat& weight) {
  Update(image, depth, camera, T_cam_world, weight, /*sign=*/1);
  ++integrated_;
}

void TsdfFusion::Deintegrate(const cv::Mat& image, const cv::Mat& depth, const PinholeCamera& camera, const Pose& T_cam_world,
                             const cv::Mat& weight) {
  Update(image, depth, camera, T_cam_world, weight, /*sign=*/-1);
  --integrated_;
}

// Integrate (sign +1) or take the same observation back out (sign −1): the running averages
// with weight w_old ± w; a voxel whose weight falls to zero is unobserved again. Blocks are
// allocated only when integrating.
void TsdfFusion::Update(const cv::Mat& image, const cv::Mat& depth, const PinholeCamera& camera, const Pose& T_cam_world,
                        const cv::Mat& weight, int sign) {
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
  if (!weight.empty() && (weight.type() != CV_32FC1 || weight.size() != depth.size())) {
    BBC_THROW() << "TsdfFusion::Integrate: the weight must be a CV_32F image of the depth's size";
  }
  if (camera.width() != depth.cols || camera.height() != depth.rows) {
    BBC_THROW() << "TsdfFusion::Integrate: camera " << camera.width() << "x" << camera.height()
                << " but depth " << depth.cols << "x" << depth.rows;
  }
  const int res = options_.block_voxels;
  const double voxel = options_.voxel_size, trunc = options_.truncation, block_side = res * voxel;
  const auto usable = [&](int u, int v, float* d, float* w) {
    *d = depth.at<float>(v, u);
    *w = weight.empty() ? 1.f : weight.at<float>(v, u);
    return std::isfinite(*d) && *d > 0 && *d <= options_.max_depth && std::isfinite(*w) && *w > 0;
  };

  // The blocks the truncation band of every fused pixel passes through.
  const Pose T_world_cam = T_cam_world.Inverse();
  // Taking observations back out leaves the weights' 16-bit rounding (±1/512 each time): a
  // voxel below half the least weight a pixel is fused with (FusionOptions::min_weight, or a
  // rounding step) has no observation left.
  const float reset_below = std::max(0.5f * static_cast<float>(options_.min_weight), 1.0f / Volume::kWeightScale);
  std::vector<int> touched;
  const double step = std::min(trunc, block_side / 2);
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      float d, w;
      if (!usable(u, v, &d, &w)) continue;
      const Eigen::Vector3d ray = camera.Ray(Eigen::Vector2d(u, v));  // z = 1
      for (double s = d - trunc;; s += step) {
        s = std::min(s, d + trunc);
        if (s > 0) {
          const Eigen::Vector3d x = T_world_cam * (s * ray);
          const BlockKey key{static_cast<int>(std::floor(x.x() / block_side)), static_cast<int>(std::floor(x.y() / block_side)),
                             static_cast<int>(std::floor(x.z() / block_side))};
          if (sign < 0) {
            const auto found = volume_->index.find(key);
            if (found != volume_->index.end() && (touched.empty() || touched.back() != found->second)) touched.push_back(found->second);
            if (s >= d + trunc) break;
            continue;
          }
          const auto [it, inserted] = volume_->index.emplace(key, static_cast<int>(volume_->blocks.size()));
          if (inserted) {
            auto block = std::make_unique<Volume::Block>();
            block->key = key;
            block->tsdf.assign(static_cast<size_t>(res * res * res), 0);
            block->weight.assign(static_cast<size_t>(res * res * res), 0);
            block->color.assign(static_cast<size_t>(3 * res * res * res), 0);
            volume_->blocks.push_back(std::move(block));
          }
          if (touched.empty() || touched.back() != it->second) touched.push_back(it->second);
        }
        if (s >= d + trunc) break;
      }
    }
  }
  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());

  // Every voxel of those blocks: projected into the image, updated with the pixel's weight.
  const Eigen::Matrix3d R = T_cam_world.R();
  const Eigen::Vector3d t = T_cam_world.translation();
  cv::parallel_for_(cv::Range(0, static_cast<int>(touched.size())), [&](const cv::Range& range) {
    for (int b = range.start; b < range.end; ++b) {
      Volume::Block& block = *volume_->blocks[static_cast<size_t>(touched[static_cast<size_t>(b)])];
      for (int z = 0; z < res; ++z) {
        for (int y = 0; y < res; ++y) {
          for (int x = 0; x < res; ++x) {
            const Eigen::Vector3d world(voxel * (block.key.x * res + x), voxel * (block.key.y * res + y), voxel * (block.key.z * res + z));
            const Eigen::Vector3d c = R * world + t;
            if (c.z() <= 0) continue;
            const int u = static_cast<int>(std::lround(camera.fx() * c.x() / c.z() + camera.cx()));
            const int v = static_cast<int>(std::lround(camera.fy() * c.y() / c.z() + camera.cy()));
            if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) continue;
            float d, w;
            if (!usable(u, v, &d, &w)) continue;
            const double sdf = d - c.z();
            if (sdf < -trunc) continue;
            const float tsdf = static_cast<float>(std::min(sdf, trunc) / trunc);
            const size_t i = static_cast<size_t>(x + res * (y + res * z));
            const float w_old = block.Weight(i), w_new = w_old + sign * w;
            if (sign < 0 && w_new < reset_below) {  // no observation left
              block.tsdf[i] = 0;
              block.weight[i] = 0;
              for (int k = 0; k < 3; ++k) block.color[3 * i + static_cast<size_t>(k)] = 0;
              continue;
            }
            block.tsdf[i] = static_cast<int16_t>(std::lround(
                std::clamp((block.Tsdf(i) * w_old + sign * tsdf * w) / w_new, -1.f, 1.f) * Volume::kTsdfScale));
            block.weight[i] = static_cast<uint16_t>(std::min(65535L, std::lround(w_new * Volume::kWeightScale)));
            uint8_t bgr[3];
            if (image.channels() == 3) {
              const cv::Vec3b p = image.at<cv::Vec3b>(v, u);
              bgr[0] = p[0], bgr[1] = p[1], bgr[2] = p[2];
            } else {
              bgr[0] = bgr[1] = bgr[2] = image.at<uint8_t>(v, u);
            }
            for (int k = 0; k < 3; ++k) {
              uint8_t& value = block.color[3 * i + static_cast<size_t>(k)];
              value = static_cast<uint8_t>(std::lround(std::clamp((value * w_old + sign * bgr[2 - k] * w) / w_new, 0.f, 255.f)));
            }
          }
        }
      }
    }
  });
}

size_t TsdfFusion::bytes() const {
  const size_t voxels = volume_->blocks.size() * static_cast<size_t>(options_.block_voxels * options_.block_voxels * options_.block_voxels);
  return voxels * (sizeof(int16_t) + sizeof(uint16_t) + 3);
}

// Marching cubes (Lorensen & Cline) over the blocks, with Open3D's tables and its conventions
// (corner order, a cube only where all eight corners were observed, triangles wound as its
// tensor extraction winds them), each edge's vertex shared by the cubes around it. Done here
// rather than by Open3D's VoxelBlockGrid, whose extraction holds another copy of the volume
// and 16 bytes a voxel of bookkeeping: 2.7× the volume's memory at the end of a run.
Mesh TsdfFusion::ExtractMesh() const {
  Mesh mesh;
  if (integrated_ == 0 || volume_->blocks.empty()) return mesh;
  const int res = options_.block_voxels;
  const double voxel = options_.voxel_size;
  const auto find = [&](const BlockKey& key) -> const Volume::Block* {
    const auto it = volume_->index.find(key);
    return it == volume_->index.end() ? nullptr : volume_->blocks[static_cast<size_t>(it->second)].get();
  };
  // A vertex per (edge start voxel, axis), packed into 64 bits (±2^20 voxels a side).
  std::unordered_map<uint64_t, int> vertex_of_edge;
  const auto edge_key = [](int64_t x, int64_t y, int64_t z, int axis) {
    constexpr int64_t kOffset = int64_t{1} << 20;
    return (static_cast<uint64_t>(x + kOffset) << 42) | (static_cast<uint64_t>(y + kOffset) << 22) |
           (static_cast<uint64_t>(z + kOffset) << 2) | static_cast<uint64_t>(axis);
  };
  for (const auto& block_ptr : volume_->blocks) {
    const Volume::Block& block = *block_ptr;
    // This block and its neighbours towards +x, +y, +z (bit 0, 1, 2 of the index).
    const Volume::Block* near[8];
    for (int n = 0; n < 8; ++n) {
      near[n] = n == 0 ? &block : find({block.key.x + (n & 1), block.key.y + ((n >> 1) & 1), block.key.z + ((n >> 2) & 1)});
    }
    for (int z = 0; z < res; ++z) {
      for (int y = 0; y < res; ++y) {
        for (int x = 0; x < res; ++x) {
          // The cube's corners: block and index of each.
          const Volume::Block* corner_block[8];
          size_t corner_index[8];
          int table_index = 0;
          bool observed = true;
          for (int c = 0; c < 8 && observed; ++c) {
            const int cx = x + shift[c].x(), cy = y + shift[c].y(), cz = z + shift[c].z();
            const int n = (cx >= res) | ((cy >= res) << 1) | ((cz >= res) << 2);
            const Volume::Block* b = near[n];
            if (!b) {
              observed = false;
              break;
            }
            const size_t i = static_cast<size_t>(cx % res + res * (cy % res + res * (cz % res)));
            if (b->weight[i] == 0) observed = false;
            if (b->tsdf[i] < 0) table_index |= 1 << c;
            corner_block[c] = b;
            corner_index[c] = i;
          }
          if (!observed || table_index == 0 || table_index == 255) continue;
          const int64_t gx = int64_t{block.key.x} * res + x, gy = int64_t{block.key.y} * res + y, gz = int64_t{block.key.z} * res + z;
          // The vertex on cube edge e (Open3D's edge_to_vert / edge_shift), made once per edge.
          const auto vertex = [&](int e) {
            const Eigen::Vector4i& es = edge_shift[e];
            const uint64_t key = edge_key(gx + es[0], gy + es[1], gz + es[2], es[3]);
            const auto [it, inserted] = vertex_of_edge.emplace(key, static_cast<int>(mesh.vertices.size()));
            if (!inserted) return it->second;
            const int o = edge_to_vert[e][0], d = edge_to_vert[e][1];
            const float t_o = corner_block[o]->Tsdf(corner_index[o]), t_d = corner_block[d]->Tsdf(corner_index[d]);
            const double ratio = t_o == t_d ? 0.5 : (0.0 - t_o) / (t_d - t_o);
            Eigen::Vector3d p(static_cast<double>(gx + es[0]), static_cast<double>(gy + es[1]), static_cast<double>(gz + es[2]));
            p[es[3]] += ratio;
            mesh.vertices.push_back(voxel * p);
            Eigen::Vector3d rgb;
            for (int k = 0; k < 3; ++k) {
              rgb[k] = ((1 - ratio) * corner_block[o]->color[3 * corner_index[o] + static_cast<size_t>(k)] +
                        ratio * corner_block[d]->color[3 * corner_index[d] + static_cast<size_t>(k)]) / 255.0;
            }
            mesh.colors.push_back(rgb.cwiseMax(0.0).cwiseMin(1.0));
            return it->second;
          };
          for (int tri = 0; tri < 16 && tri_table[table_index][tri] != -1; tri += 3) {
            Eigen::Vector3i triangle;
            for (int k = 0; k < 3; ++k) triangle[2 - k] = vertex(tri_table[table_index][tri + k]);
            mesh.triangles.push_back(triangle);
          }
        }
      }
    }
  }
  return mesh;
}

}  // namespace bbc
