# The unit tests sit beside the code they test (<library>/x_test.cc, registered in the
# library's CMakeLists.txt); here: what they share (support/) and the package tests.
add_subdirectory(support)

# A separate CMake project that does find_package(BBCNet) against a temporary install of
# this build and links BBCNet::common (tests/consumer/).
add_test(NAME package/consumer_test
  COMMAND ${CMAKE_COMMAND}
    -DBBC_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(package/consumer_test PROPERTIES TIMEOUT 600)

# The SLAM side: a project that links only BBCNet::runtime (no LibTorch on its include path)
# runs a prediction with a freshly exported ONNX model.
set(runtime_work ${CMAKE_CURRENT_BINARY_DIR}/consumer_runtime_work)
add_test(NAME package/runtime_consumer_test
  COMMAND ${CMAKE_COMMAND}
    -DBBC_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer_runtime
    -DWORK_DIR=${runtime_work}
    "-DPREPARE=$<TARGET_FILE:bbc>;export;--config;${PROJECT_SOURCE_DIR}/configs/tiny.yaml;--format;onnx;--out;${runtime_work}/model"
    "-DRUN=runtime_consumer;${runtime_work}/model/model.onnx"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(package/runtime_consumer_test PROPERTIES TIMEOUT 600)

# The example host SLAM (examples/host_slam/): built against the installed package (linking
# BBCNet::plugin only), it plays a synthetic TUM sequence with its own poses and map points
# through bbc::DenseMapper, adds the weight factors to its own Ceres problem and writes depths
# and mesh; it loads no LibTorch, Open3D, VTK or GDAL, at most 60 shared libraries and 40 MB
# before its first call; a second run into the same folder refuses and keeps what the first
# wrote; and its --check-failures run holds the mapper's failure contract.
set(host_work ${CMAKE_CURRENT_BINARY_DIR}/example_host_work)
add_test(NAME package/example_host_test
  COMMAND ${CMAKE_COMMAND}
    -DBBC_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${PROJECT_SOURCE_DIR}/examples/host_slam
    -DWORK_DIR=${host_work}
    "-DPREPARE=$<TARGET_FILE:bbc>;--quiet;export;--config;${PROJECT_SOURCE_DIR}/configs/tiny.yaml;--format;onnx;--out;${host_work}/model"
    "-DPREPARE_2=$<TARGET_FILE:bbc>;--quiet;synth;--format;tum;--config;${PROJECT_SOURCE_DIR}/configs/demo.yaml;--set;synth.domain.enabled=false;--set;synth.scenes=1;--set;synth.frames=80;--set;synth.val_every=0;--out;${host_work}/seq"
    "-DRUN=host_slam;${host_work}/seq/rgbd_dataset_freiburg3_synth_0000;${host_work}/model/model.onnx;${host_work}/out"
    "-DRUN_2=host_slam;${host_work}/seq/rgbd_dataset_freiburg3_synth_0000;${host_work}/model/model.onnx;${host_work}/out_failures;--check-failures"
    "-DFORBIDDEN_LIBRARIES=libtorch|libc10|libcaffe2|libOpen3D|libvtk|libgdal|libopencv_imgcodecs"
    -DEXPECT_INSTALLED=share/bbcnet/configs/slam.yaml
    "-DINSTALLED_RUN=bin/bbc-slam;--quiet;slam;--sequence;${host_work}/seq/rgbd_dataset_freiburg3_synth_0000;--model;${host_work}/model/model.onnx;--set;slam.max_frames=32;--set;slam.optimizer.min_confidence=0;--set;slam.pixels.min_confidence=0;--out;${host_work}/installed_slam"
    -DMAX_LIBRARIES=60
    -DMAX_RESIDENT_MB=40
    -DRERUN_KEEPS=${host_work}/out/mesh.ply
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(package/example_host_test PROPERTIES TIMEOUT 900)
