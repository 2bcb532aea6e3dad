bbc_add_library(NAME bbc_train
  SRCS batch.cc checkpoint.cc distributed.cc eval_suite.cc evaluator.cc trainer.cc train_options.cc
  HDRS batch.h checkpoint.h distributed.h eval_suite.h evaluator.h project_config.h trainer.h train_options.h
  DEPS bbc_data bbc_losses bbc_net bbc_common
  PRIVATE_DEPS bbc_runtime opencv_imgproc)
