// Meshes and their PLY writer (fusion/fusion.h), and the fusion options.

#include "fusion/fusion.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "common/check.h"
#include "common/enum_names.h"

namespace fs = std::filesystem;

namespace bbc {

void CheckMesh(const Mesh& mesh, const std::string& what) {
  const int n = static_cast<int>(mesh.vertices.size());
  if (!mesh.colors.empty() && mesh.colors.size() != mesh.vertices.size()) {
    BBC_THROW() << what << ": " << mesh.colors.size() << " colours for " << n << " vertices";
  }
  for (const Eigen::Vector3i& t : mesh.triangles) {
    if (t.minCoeff() < 0 || t.maxCoeff() >= n) {
      BBC_THROW() << what << ": triangle (" << t.transpose() << ") indexes past " << n
                  << " vertices";
    }
  }
}


void WriteMesh(const std::string& path, const Mesh& mesh) {
  CheckMesh(mesh, path);
  if (mesh.empty()) BBC_THROW() << path << ": refusing to write a mesh without triangles";
  const fs::path target(path);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    BBC_THROW() << path << ": cannot write: folder '" << folder.string() << "' does not exist";
  }
  // Binary little-endian PLY as Open3D writes it (double x y z, uchar red green blue, faces as
  // a uchar-counted list of uint), written here from the mesh itself: Open3D's writer needs a
  // copy of the mesh in its own type, a SLAM run's largest object at its end.
  const std::string temp = path + ".tmp.ply";
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    const bool colors = !mesh.colors.empty();
    out << "ply\nformat binary_little_endian 1.0\ncomment bbc\nelement vertex " << mesh.vertices.size()
        << "\nproperty double x\nproperty double y\nproperty double z\n";
    if (colors) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    out << "element face " << mesh.triangles.size() << "\nproperty list uchar uint vertex_indices\nend_header\n";
    static_assert(sizeof(double) == 8 && sizeof(uint32_t) == 4, "PLY sizes");
    std::vector<char> row;
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
      row.clear();
      const double xyz[3] = {mesh.vertices[i].x(), mesh.vertices[i].y(), mesh.vertices[i].z()};
      row.insert(row.end(), reinterpret_cast<const char*>(xyz), reinterpret_cast<const char*>(xyz) + sizeof(xyz));
      if (colors) {
        for (int k = 0; k < 3; ++k) {
          row.push_back(static_cast<char>(static_cast<uint8_t>(std::lround(std::clamp(mesh.colors[i][k], 0.0, 1.0) * 255.0))));
        }
      }
      out.write(row.data(), static_cast<std::streamsize>(row.size()));
    }
    for (const Eigen::Vector3i& t : mesh.triangles) {
      char face[13];
      face[0] = 3;
      const uint32_t index[3] = {static_cast<uint32_t>(t[0]), static_cast<uint32_t>(t[1]), static_cast<uint32_t>(t[2])};
      std::memcpy(face + 1, index, sizeof(index));
      out.write(face, sizeof(face));
    }
    out.close();
    if (!out) {
      fs::remove(temp, ec);
      BBC_THROW() << path << ": cannot write the PLY";
    }
  }
  fs::rename(temp, target, ec);
  if (ec) {
    fs::remove(temp, ec);
    BBC_THROW() << path << ": cannot rename into place: " << ec.message();
  }
}

Mesh TransformMesh(Mesh out, const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double scale) {
  const Eigen::Matrix3d sR = scale * R;
  for (Eigen::Vector3d& v : out.vertices) v = sR * v + t;
  return out;
}

void FusionOptions::Visit(OptionsVisitor& v) {
  v.Field("voxel_size", voxel_size);
  v.Field("truncation", truncation);
  v.Field("max_depth", max_depth);
  v.Field("block_voxels", block_voxels);
  v.Field("weighting", weighting);
  v.Field("min_weight", min_weight);
  v.Field("support_px", support_px);
}

namespace {

constexpr EnumName<FusionOptions::Weighting> kWeightingNames[] = {{FusionOptions::Weighting::kThreshold, "threshold"},
                                                                  {FusionOptions::Weighting::kConfidence, "confidence"},
                                                                  {FusionOptions::Weighting::kSupport, "support"}};

}  // namespace

const char* FusionOptions::WeightingName(Weighting weighting) { return NameOf(kWeightingNames, weighting); }

FusionOptions::Weighting FusionOptions::WeightingMode() const {
  if (const EnumName<Weighting>* w = FindName(kWeightingNames, weighting)) return w->value;
  BBC_THROW() << "FusionOptions: weighting = '" << weighting << "': must be one of " << NameList(kWeightingNames);
  return Weighting::kSupport;  // not reached
}

std::string FusionOptions::Validate() const {
  return Validator("")
      .InRange("voxel_size", voxel_size, 1e-3, 1.0)
      .Require(truncation >= voxel_size && truncation <= 32 * voxel_size, "truncation", truncation,
               "must be in [voxel_size, 32 voxel_size]")
      .InRange("max_depth", max_depth, 1e-3, 1e3)
      .Require(block_voxels == 4 || block_voxels == 8 || block_voxels == 16 || block_voxels == 32, "block_voxels",
               block_voxels, "must be 4, 8, 16 or 32")
      .Require(FindName(kWeightingNames, weighting) != nullptr, "weighting", "'" + weighting + "'",
               "must be one of " + NameList(kWeightingNames))
      .InRange("support_px", support_px, 1e-3, 1e4)
      .Require(min_weight > 0 && min_weight <= 1, "min_weight", min_weight, "must be in (0, 1]")
      .message();
}

}  // namespace bbc
