cmake_minimum_required(VERSION 3.18)
project(BBCNet VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the synthetic world and (later) training are far too slow in Debug.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BBC_BUILD_TESTS "Build the GoogleTest suites and register them with CTest" ON)
option(BUILD_SHARED_LIBS "Build the bbc_* libraries as shared libraries" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Sanitizers for the whole build, e.g. -DBBC_SANITIZE="address;undefined" or "thread"
# (docs/reliability.md says which tests run under them). Empty = none.
set(BBC_SANITIZE "" CACHE STRING "Sanitizers (address, undefined, thread), ';'-separated")
if(BBC_SANITIZE)
  list(JOIN BBC_SANITIZE "," BBC_SANITIZE_FLAGS)
  # Under ASan Eigen switches to its own aligned allocator (Eigen/src/Core/util/Memory.h
  # excludes __SANITIZE_ADDRESS__), so Eigen objects that the uninstrumented libceres
  # allocates and our code frees (ceres::GradientChecker's results) look like heap overflows:
  # keep glibc's 16-byte aligned malloc, as in the normal build.
  add_compile_options(-fsanitize=${BBC_SANITIZE_FLAGS} -fno-omit-frame-pointer -fno-sanitize-recover=all
                      -DEIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=${BBC_SANITIZE_FLAGS})
endif()

# The runtime's TorchScript backend, BBCNet::runtime_torchscript (runtime/CMakeLists.txt).
option(BBC_RUNTIME_TORCHSCRIPT "Build the runtime's TorchScript backend (links LibTorch privately)" ON)

# libFuzzer targets (fuzz/, docs/reliability.md): clang only, every library instrumented for
# coverage, ASan and UBSan. scripts/fuzz.sh configures such a build in its own folder.
option(BBC_FUZZ "Build the libFuzzer targets in fuzz/ (clang; instruments the whole build)" OFF)
option(BBC_FUZZ_TORCH "With BBC_FUZZ: also the checkpoint and model targets (builds the LibTorch libraries)" ON)
if(BBC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "BBC_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all -DEIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=address,undefined)
endif()

find_program(BBC_CCACHE ccache)
if(BBC_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${BBC_CCACHE})
endif()

include(GNUInstallDirs)
# Installed binaries find the installed libraries next to them.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(BBCHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d video)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 2 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET GLOBAL matio)
find_package(Torch REQUIRED)
include(BBCRos)

configure_file(common/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/common/version.h @ONLY)

# Each library registers its own tests (beside the code), so testing is set up first.
if(BBC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

add_subdirectory(common)
add_subdirectory(imageio)
add_subdirectory(synth)
add_subdirectory(unseen)
add_subdirectory(data)
add_subdirectory(net)
add_subdirectory(losses)
add_subdirectory(train)
add_subdirectory(export)
add_subdirectory(runtime)
add_subdirectory(slam)
add_subdirectory(frontend)
add_subdirectory(fusion)
add_subdirectory(mesh)
add_subdirectory(plugin)
add_subdirectory(slam_app)
add_subdirectory(ros)
add_subdirectory(bench)
add_subdirectory(tools)

if(BBC_FUZZ)
  enable_testing()
  add_subdirectory(fuzz)
endif()

if(BBC_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# The exported CMake package: find_package(BBCNet) gives BBCNet::common, ...
include(CMakePackageConfigHelpers)
install(EXPORT BBCNetTargets NAMESPACE BBCNet:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/BBCNet)
configure_package_config_file(cmake/BBCNetConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/BBCNetConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/BBCNet)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/BBCNetConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/BBCNetConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/BBCNetConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/BBCNet)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/common/version.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/bbcnet/common)
# The shipped configs (configs/slam.yaml holds the plug-in's defaults: docs/design.md, "The plug-in").
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/bbcnet/configs FILES_MATCHING PATTERN "*.yaml")
# The released model and its card (models/README.md), when the repository has them.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/models)
  install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/bbcnet/models)
endif()
