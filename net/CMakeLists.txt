bbc_add_library(NAME bbc_net
  SRCS bbcnet.cc least_squares_fit.cc net_options.cc tensor_check.cc
  HDRS bbcnet.h least_squares_fit.h net_options.h tensor_check.h
  DEPS bbc_common ${TORCH_LIBRARIES})
