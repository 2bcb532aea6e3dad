# Mesh reading, metrics and rendering for evaluation and reports (docs/design.md, "SLAM
# integration"), over the meshes of fusion/. Open3D is private: no Open3D header in mesh.h.
# Not part of what a host SLAM links (plugin/).
find_package(Open3D REQUIRED)
bbc_add_library(NAME bbc_mesh
  SRCS mesh.cc mesh_metrics.cc mesh_render.cc
  HDRS mesh.h
  DEPS bbc_fusion bbc_common
  PRIVATE_DEPS Open3D::Open3D opencv_imgproc)

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  bbc_add_test(NAME mesh/mesh_test SRCS mesh_test.cc DEPS bbc_mesh bbc_common)
endif()
