find_package(ONNX REQUIRED)
bbc_add_test(NAME export/export_test SRCS export_test.cc DEPS bbc_export bbc_runtime bbc_runtime_torchscript bbc_train bbc_net bbc_common onnx)
