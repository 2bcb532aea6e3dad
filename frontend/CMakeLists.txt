# The bundled SLAM front end (docs/design.md, "SLAM integration"): feature tracking and the
# visual odometry of `bbc slam` (odometry.cc the keyframe state machine; its parts in files of
# their own over the state in odometry_state.h). No LibTorch, no Ceres in its headers (the local bundle
# adjustment uses bbc_slam's reprojection factor and pose manifold privately).
bbc_add_library(NAME bbc_frontend
  SRCS feature_tracker.cc local_ba.cc mono_init.cc odometry.cc odometry_state.h pnp_tracking.cc triangulation.cc two_view_geometry.cc
  HDRS feature_tracker.h odometry.h
  DEPS bbc_common
  PRIVATE_DEPS bbc_slam opencv_video opencv_calib3d opencv_features2d opencv_imgproc)
