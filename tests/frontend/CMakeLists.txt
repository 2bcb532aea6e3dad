bbc_add_test(NAME frontend/feature_tracker_test SRCS feature_tracker_test.cc
  DEPS bbc_frontend bbc_common opencv_imgproc opencv_features2d)
bbc_add_test(NAME frontend/odometry_test SRCS odometry_test.cc DEPS bbc_frontend bbc_synth bbc_common opencv_imgproc)
