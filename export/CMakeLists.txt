find_package(ONNX REQUIRED)
bbc_add_library(NAME bbc_export
  SRCS export_model.cc onnx_writer.cc
  HDRS export_model.h graph.h
  DEPS bbc_net bbc_common
  PRIVATE_DEPS onnx nlohmann_json::nlohmann_json)

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  find_package(ONNX REQUIRED)
  bbc_add_test(NAME export/export_test SRCS export_test.cc DEPS bbc_export bbc_runtime bbc_train bbc_net bbc_common onnx)
  # The TorchScript rows need the runtime's TorchScript backend.
  if(BBC_RUNTIME_TORCHSCRIPT)
    target_link_libraries(export_export_test PRIVATE bbc_runtime_torchscript)
    target_compile_definitions(export_export_test PRIVATE BBC_RUNTIME_TORCHSCRIPT)
  endif()
endif()
