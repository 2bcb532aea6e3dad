# The dense map a host SLAM links (docs/design.md, "Fusion"): meshes, their PLY writer and
# TSDF fusion with per-pixel weights and de-integration. Links no Open3D: the marching-cubes
# tables come from Open3D's header-only MarchingCubesConst.h (libopen3d-dev at build time).
bbc_add_library(NAME bbc_fusion
  SRCS fusion.cc tsdf_fusion.cc
  HDRS fusion.h
  DEPS bbc_common opencv_core)

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  bbc_add_test(NAME fusion/fusion_test SRCS fusion_test.cc DEPS bbc_fusion bbc_common)
endif()
