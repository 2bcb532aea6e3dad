bbc_add_library(NAME bbc_losses
  SRCS losses.cc loss_options.cc
  HDRS losses.h loss_options.h
  DEPS bbc_net)

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  bbc_add_test(NAME losses/losses_test SRCS losses_test.cc DEPS bbc_losses bbc_net bbc_common)
endif()
