# What the test binaries share beyond tests/test_support.h: numeric Jacobian checks of Ceres
# cost functions (jacobians.h).
find_package(Ceres REQUIRED)
add_library(bbc_test_support STATIC jacobians.cc jacobians.h ../test_support.h)
target_link_libraries(bbc_test_support PUBLIC Ceres::ceres Eigen3::Eigen GTest::gtest)
target_include_directories(bbc_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(bbc_test_support PRIVATE -Wall -Wextra)
