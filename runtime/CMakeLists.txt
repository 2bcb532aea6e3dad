# The SLAM-side runtime: no LibTorch in any header. The TorchScript backend (model.pt) links
# LibTorch privately and can be left out with -DBBC_RUNTIME_TORCHSCRIPT=OFF.
option(BBC_RUNTIME_TORCHSCRIPT "Build the runtime's TorchScript backend (links LibTorch privately)" ON)
find_package(OpenCV 4 REQUIRED COMPONENTS dnn)
find_package(ONNX REQUIRED)
set(srcs basis_depth.cc inference_worker.cc predictor.cc sparse_text.cc)
if(BBC_RUNTIME_TORCHSCRIPT)
  list(APPEND srcs torchscript_backend.cc)
endif()
bbc_add_library(NAME bbc_runtime
  SRCS ${srcs}
  HDRS basis_depth.h inference_worker.h predictor.h sparse_text.h
  DEPS bbc_common
  PRIVATE_DEPS opencv_dnn opencv_imgproc onnx nlohmann_json::nlohmann_json)
if(BBC_RUNTIME_TORCHSCRIPT)
  target_compile_definitions(bbc_runtime PRIVATE BBC_RUNTIME_TORCHSCRIPT)
  target_link_libraries(bbc_runtime PRIVATE ${TORCH_LIBRARIES})
endif()
find_package(Threads REQUIRED)
target_link_libraries(bbc_runtime PUBLIC Threads::Threads)
