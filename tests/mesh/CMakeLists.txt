bbc_add_test(NAME mesh/mesh_test SRCS mesh_test.cc DEPS bbc_mesh bbc_common)
