# The SLAM side's optimization (docs/design.md, "The SLAM maths"): Ceres factors with analytic Jacobians and the
# marginalization. No LibTorch; Ceres is public (the factors derive from ceres::CostFunction).
find_package(Ceres 2.1 REQUIRED)
# The headers in SRCS are internal to the library (built with it, not installed).
bbc_add_library(NAME bbc_slam
  SRCS factors.cc optimizer.cc point_factors.cc factor_collection.cc dense_lm_solver.cc marginalizer.cc
       pose_manifold.cc pixel_selection.cc factor_collection.h dense_lm_solver.h optimizer_state.h
  HDRS factors.h optimizer.h point_factors.h pose_manifold.h pixel_selection.h
  DEPS bbc_runtime bbc_common Ceres::ceres)
