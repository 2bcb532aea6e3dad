# The SLAM side's optimization (docs/design.md, "The SLAM maths"): Ceres factors with analytic Jacobians, one
# header per family (slam/factors.h lists them), and the marginalization. No LibTorch; Ceres is public (the factors derive from ceres::CostFunction).
find_package(Ceres 2.1 REQUIRED)
# The headers in SRCS are internal to the library (built with it, not installed).
bbc_add_library(NAME bbc_slam
  SRCS depth_factor_options.cc sparse_depth_factors.cc relative_depth_factors.cc prior_weight_factor.cc robust_rows.cc
       marginalization.cc optimizer.cc point_factors.cc factor_collection.cc dense_lm_solver.cc marginalizer.cc
       pose_manifold.cc body_pose.cc pixel_selection.cc depth_sampling.h factor_collection.h dense_lm_solver.h optimizer_state.h
  HDRS factors.h depth_factor_options.h sparse_depth_factors.h relative_depth_factors.h prior_weight_factor.h robust_rows.h
       marginalization.h optimizer.h point_factors.h pose_manifold.h body_pose.h pixel_selection.h
  DEPS bbc_runtime bbc_common Ceres::ceres)

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  bbc_add_test(NAME slam/body_pose_test SRCS body_pose_test.cc DEPS bbc_slam bbc_runtime bbc_common bbc_test_support)
  bbc_add_test(NAME slam/pose_manifold_test SRCS pose_manifold_test.cc DEPS bbc_slam bbc_runtime bbc_common bbc_test_support)
  bbc_add_test(NAME slam/sparse_depth_factors_test SRCS sparse_depth_factors_test.cc DEPS bbc_slam bbc_runtime bbc_common bbc_test_support)
  bbc_add_test(NAME slam/relative_depth_factors_test SRCS relative_depth_factors_test.cc DEPS bbc_slam bbc_runtime bbc_common bbc_test_support)
  bbc_add_test(NAME slam/prior_weight_factor_test SRCS prior_weight_factor_test.cc DEPS bbc_slam bbc_runtime bbc_common bbc_test_support)
  bbc_add_test(NAME slam/marginalization_test SRCS marginalization_test.cc DEPS bbc_slam bbc_runtime bbc_common bbc_test_support)
  bbc_add_test(NAME slam/pixel_selection_test SRCS pixel_selection_test.cc DEPS bbc_slam bbc_common)
  bbc_add_test(NAME slam/optimizer_test SRCS optimizer_test.cc DEPS bbc_slam bbc_synth bbc_runtime bbc_common bbc_test_support)
  bbc_add_test(NAME slam/dense_lm_solver_test SRCS dense_lm_solver_test.cc DEPS bbc_slam bbc_runtime bbc_common)
endif()
