# A host SLAM program that uses BBC-Net's dense mapping as a plug-in (mapping/dense_mapper.h):
# built against an installed BBCNet with find_package, linking no LibTorch.
#
#   cmake -S examples/host_slam -B build-host -DCMAKE_PREFIX_PATH=<BBCNet prefix>
#   cmake --build build-host
#   build-host/host_slam <TUM sequence folder> <model.onnx> <output folder>
cmake_minimum_required(VERSION 3.18)
project(bbcnet_host_slam LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(BBCNet REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
add_executable(host_slam main.cc)
# mapping: DenseMapper and the ONNX network; data: the TUM reader this host plays its sequence with.
target_link_libraries(host_slam PRIVATE BBCNet::mapping BBCNet::data Ceres::ceres opencv_imgproc opencv_imgcodecs)
