#include "mesh/mesh.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/io/TriangleMeshIO.h>
#include <open3d/utility/Logging.h>

#include "common/check.h"
#include "common/enum_names.h"
#include "common/process.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

// Open3D logs its own warnings for every failed read or write; ours are the error messages.
class QuietOpen3d {
 public:
  QuietOpen3d() : level_(open3d::utility::VerbosityLevel::Error) { level_.Enter(); }
  ~QuietOpen3d() { level_.Exit(); }

 private:
  open3d::utility::VerbosityContextManager level_;
};

}  // namespace

Mesh ReadMesh(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) BBC_THROW() << path << ": no such mesh file";
  {
    // RPly reports a bad magic number on stderr itself; catch the common corrupt case first.
    std::ifstream in(path, std::ios::binary);
    char magic[4] = {0, 0, 0, 0};
    in.read(magic, 4);
    if (!in || std::string(magic, 3) != "ply" || (magic[3] != '\n' && magic[3] != '\r')) {
      BBC_THROW() << path << ": cannot read a triangle mesh (not a PLY file)";
    }
  }
  open3d::geometry::TriangleMesh o3d_mesh;
  bool ok = false;
  std::string said;
  {
    // RPly prints its own complaint (a truncated file, a bad element) to stderr: it reaches
    // the user only inside our error line.
    QuietOpen3d quiet;
    StderrCapture capture;
    ok = open3d::io::ReadTriangleMeshFromPLY(path, o3d_mesh, {});
    said = capture.text();
  }
  if (!ok) {
    BBC_THROW() << path << ": cannot read a triangle mesh (missing or corrupt PLY" << (said.empty() ? "" : ": " + said) << ")";
  }
  if (o3d_mesh.triangles_.empty()) BBC_THROW() << path << ": the PLY holds no triangle";
  Mesh mesh;
  mesh.vertices = o3d_mesh.vertices_;
  mesh.triangles = o3d_mesh.triangles_;
  if (o3d_mesh.HasVertexColors()) mesh.colors = o3d_mesh.vertex_colors_;
  CheckMesh(mesh, path);
  return mesh;
}

}  // namespace bbc
