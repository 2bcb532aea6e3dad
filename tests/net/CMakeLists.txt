foreach(name bbcnet least_squares_fit)
  bbc_add_test(NAME net/${name}_test SRCS ${name}_test.cc DEPS bbc_net bbc_losses bbc_train bbc_data bbc_runtime bbc_test_support bbc_common)
endforeach()
