# The SLAM-side runtime: no LibTorch in any header, and none linked: BBCNet::runtime opens ONNX
# exports (OpenCV DNN). The TorchScript backend (model.pt) is its own library,
# BBCNet::runtime_torchscript (links LibTorch privately; runtime/torchscript.h), left out with
# -DBBC_RUNTIME_TORCHSCRIPT=OFF.
find_package(OpenCV 4 REQUIRED COMPONENTS dnn)
find_package(ONNX REQUIRED)
bbc_add_library(NAME bbc_runtime
  SRCS basis_depth.cc basis_room.cc inference_worker.cc model.cc predictor.cc sparse_text.cc backends.h
  HDRS basis_depth.h basis_room.h inference_worker.h model.h predictor.h sparse_text.h
  DEPS bbc_common
  PRIVATE_DEPS opencv_dnn opencv_imgproc onnx nlohmann_json::nlohmann_json)
find_package(Threads REQUIRED)
target_link_libraries(bbc_runtime PUBLIC Threads::Threads)
# The XNNPACK engine (Debian's libxnnpack-dev and libpthreadpool-dev): the default for ONNX
# exports when found; without it the runtime uses OpenCV DNN alone.
find_library(XNNPACK_LIBRARY XNNPACK)
find_library(PTHREADPOOL_LIBRARY NAMES pthreadpool libpthreadpool.so.0)
find_path(XNNPACK_INCLUDE_DIR xnnpack.h)
find_path(PTHREADPOOL_INCLUDE_DIR pthreadpool.h)
if(XNNPACK_LIBRARY AND PTHREADPOOL_LIBRARY AND XNNPACK_INCLUDE_DIR AND PTHREADPOOL_INCLUDE_DIR)
  target_sources(bbc_runtime PRIVATE xnnpack_backend.cc)
  target_compile_definitions(bbc_runtime PRIVATE BBC_HAVE_XNNPACK)
  target_include_directories(bbc_runtime PRIVATE ${XNNPACK_INCLUDE_DIR} ${PTHREADPOOL_INCLUDE_DIR})
  target_link_libraries(bbc_runtime PRIVATE ${XNNPACK_LIBRARY} ${PTHREADPOOL_LIBRARY})
  message(STATUS "BBCNet::runtime: XNNPACK engine (${XNNPACK_LIBRARY})")
else()
  message(STATUS "BBCNet::runtime: no XNNPACK (libxnnpack-dev, libpthreadpool-dev): OpenCV DNN only")
endif()
if(BBC_RUNTIME_TORCHSCRIPT)
  bbc_add_library(NAME bbc_runtime_torchscript
    SRCS torchscript_backend.cc
    HDRS torchscript.h
    DEPS bbc_runtime
    PRIVATE_DEPS ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json)
endif()

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  bbc_add_test(NAME runtime/runtime_test SRCS runtime_test.cc DEPS bbc_runtime bbc_common bbc_test_support)
  bbc_add_test(NAME runtime/basis_room_test SRCS basis_room_test.cc DEPS bbc_runtime bbc_common opencv_imgproc)
endif()
