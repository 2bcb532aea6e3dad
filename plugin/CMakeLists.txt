# BBC-Net's dense mapping as a plug-in for a host SLAM (docs/design.md, "The plug-in"): the
# network on a worker thread (runtime/), the depth-weight factors (slam/), the TSDF (fusion/).
# No LibTorch, no Open3D, no image files: a host that links BBCNet::plugin loads only these
# and their libraries (examples/host_slam's test counts them).
bbc_add_library(NAME bbc_plugin
  SRCS dense_mapper.cc host_camera.cc
  HDRS dense_mapper.h host_camera.h
  DEPS bbc_fusion bbc_slam bbc_runtime bbc_common
  PRIVATE_DEPS opencv_imgproc)

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  bbc_add_test(NAME plugin/host_camera_test SRCS host_camera_test.cc DEPS bbc_plugin bbc_common opencv_calib3d opencv_imgproc)
  bbc_add_test(NAME plugin/dense_mapper_test SRCS dense_mapper_test.cc DEPS bbc_plugin bbc_mesh bbc_data bbc_synth bbc_common opencv_imgproc)
endif()
