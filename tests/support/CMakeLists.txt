# What the test binaries share, in one folder: test_support.h (temporary folders, error checks),
# gradient_check.h (autograd against finite differences), numeric Jacobian checks of Ceres
# cost functions (jacobians.h) and hand-made depth bases (bases.h).
find_package(Ceres REQUIRED)
add_library(bbc_test_support STATIC bases.cc bases.h jacobians.cc jacobians.h test_support.h gradient_check.h)
target_link_libraries(bbc_test_support PUBLIC bbc_runtime Ceres::ceres Eigen3::Eigen GTest::gtest)
target_include_directories(bbc_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(bbc_test_support PRIVATE -Wall -Wextra)
