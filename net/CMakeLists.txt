bbc_add_library(NAME bbc_net
  SRCS bbcnet.cc least_squares_fit.cc net_options.cc tensor_check.cc
  HDRS bbcnet.h least_squares_fit.h net_options.h tensor_check.h
  DEPS bbc_common ${TORCH_LIBRARIES})

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  foreach(name bbcnet least_squares_fit)
    bbc_add_test(NAME net/${name}_test SRCS ${name}_test.cc DEPS bbc_net bbc_losses bbc_train bbc_data bbc_runtime bbc_test_support bbc_common)
  endforeach()
endif()
