bbc_add_library(NAME bbc_train
  SRCS batch.cc checkpoint.cc distributed.cc eval_suite.cc evaluator.cc trainer.cc train_options.cc
  HDRS batch.h checkpoint.h distributed.h eval_suite.h evaluator.h project_config.h trainer.h train_options.h
  DEPS bbc_data bbc_losses bbc_net bbc_common
  PRIVATE_DEPS bbc_runtime opencv_imgproc)
# bbc eval opens TorchScript exports too (evaluator.cc).
if(BBC_RUNTIME_TORCHSCRIPT)
  target_link_libraries(bbc_train PRIVATE bbc_runtime_torchscript)
  target_compile_definitions(bbc_train PRIVATE BBC_RUNTIME_TORCHSCRIPT)
endif()
