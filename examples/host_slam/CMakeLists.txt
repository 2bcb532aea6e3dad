# A host SLAM program that uses BBC-Net's dense mapping as a plug-in (plugin/dense_mapper.h):
# built against an installed BBCNet with find_package, linking BBCNet::plugin only — no
# LibTorch, Open3D or OpenCV imgcodecs; its own TUM reader uses libpng.
#
#   cmake -S examples/host_slam -B build-host -DCMAKE_PREFIX_PATH=<BBCNet prefix>
#   cmake --build build-host
#   build-host/host_slam <TUM sequence folder> <model.onnx> <output folder> [--check-failures]
cmake_minimum_required(VERSION 3.18)
project(bbcnet_host_slam LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(BBCNet REQUIRED COMPONENTS plugin)
find_package(Ceres 2.1 REQUIRED)
find_package(PNG REQUIRED)
add_executable(host_slam main.cc tum_sequence.cc)
target_link_libraries(host_slam PRIVATE BBCNet::plugin Ceres::ceres opencv_imgproc PNG::PNG)
