# The SLAM-side runtime: no LibTorch in any header, and none linked: BBCNet::runtime opens ONNX
# exports (OpenCV DNN). The TorchScript backend (model.pt) is its own library,
# BBCNet::runtime_torchscript (links LibTorch privately; runtime/torchscript.h), left out with
# -DBBC_RUNTIME_TORCHSCRIPT=OFF.
find_package(OpenCV 4 REQUIRED COMPONENTS dnn)
find_package(ONNX REQUIRED)
bbc_add_library(NAME bbc_runtime
  SRCS basis_depth.cc inference_worker.cc predictor.cc sparse_text.cc backends.h
  HDRS basis_depth.h inference_worker.h predictor.h sparse_text.h
  DEPS bbc_common
  PRIVATE_DEPS opencv_dnn opencv_imgproc onnx nlohmann_json::nlohmann_json)
find_package(Threads REQUIRED)
target_link_libraries(bbc_runtime PUBLIC Threads::Threads)
if(BBC_RUNTIME_TORCHSCRIPT)
  bbc_add_library(NAME bbc_runtime_torchscript
    SRCS torchscript_backend.cc
    HDRS torchscript.h
    DEPS bbc_runtime
    PRIVATE_DEPS ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json)
endif()
