find_package(ONNX REQUIRED)
bbc_add_test(NAME export/export_test SRCS export_test.cc DEPS bbc_export bbc_runtime bbc_train bbc_net bbc_common onnx)
# The TorchScript rows need the runtime's TorchScript backend.
if(BBC_RUNTIME_TORCHSCRIPT)
  target_link_libraries(export_export_test PRIVATE bbc_runtime_torchscript)
  target_compile_definitions(export_export_test PRIVATE BBC_RUNTIME_TORCHSCRIPT)
endif()
