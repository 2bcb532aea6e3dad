bbc_add_library(NAME bbc_train
  SRCS batch.cc checkpoint.cc distributed.cc eval_suite.cc evaluator.cc trainer.cc train_options.cc
  HDRS batch.h checkpoint.h distributed.h eval_suite.h evaluator.h project_config.h trainer.h train_options.h
  DEPS bbc_data bbc_losses bbc_net bbc_imageio bbc_common
  PRIVATE_DEPS bbc_runtime opencv_imgproc)
# bbc eval opens TorchScript exports too (evaluator.cc).
if(BBC_RUNTIME_TORCHSCRIPT)
  target_link_libraries(bbc_train PRIVATE bbc_runtime_torchscript)
  target_compile_definitions(bbc_train PRIVATE BBC_RUNTIME_TORCHSCRIPT)
endif()

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  bbc_add_test(NAME train/trainer_test SRCS trainer_test.cc DEPS bbc_train bbc_data bbc_net bbc_common)
  bbc_add_test(NAME train/eval_suite_test SRCS eval_suite_test.cc DEPS bbc_train bbc_unseen bbc_data bbc_net bbc_common)
  bbc_add_test(NAME train/distributed_test SRCS distributed_test.cc DEPS bbc_train bbc_data bbc_net bbc_common)
  target_compile_definitions(train_distributed_test PRIVATE BBC_TOOL_PATH="$<TARGET_FILE:bbc>")
  add_dependencies(train_distributed_test bbc)
endif()
