# The bundled SLAM front end (docs/design.md, "SLAM integration"): feature tracking and the
# visual odometry of `bbc slam` (odometry.cc the keyframe state machine; its parts in files of
# their own over the state in odometry_state.h). No LibTorch, no Ceres in its headers (the local bundle
# adjustment uses bbc_slam's reprojection factor and pose manifold privately; the rgbd dense
# fallback, dense_tracking.cc, Open3D's RGB-D odometry privately).
find_package(Open3D REQUIRED)
bbc_add_library(NAME bbc_frontend
  SRCS dense_tracking.cc feature_tracker.cc local_ba.cc mono_init.cc odometry.cc odometry_state.h pnp_tracking.cc triangulation.cc
       two_view_geometry.cc
  HDRS feature_tracker.h odometry.h
  DEPS bbc_common
  PRIVATE_DEPS bbc_slam Open3D::Open3D opencv_video opencv_calib3d opencv_features2d opencv_imgproc)

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  bbc_add_test(NAME frontend/feature_tracker_test SRCS feature_tracker_test.cc
    DEPS bbc_frontend bbc_common opencv_imgproc opencv_features2d)
  bbc_add_test(NAME frontend/odometry_test SRCS odometry_test.cc DEPS bbc_frontend bbc_synth bbc_common opencv_imgproc)
endif()
