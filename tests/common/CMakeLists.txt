foreach(name camera check config depth_fill depth_metrics file_util image_io pose prefetcher progress)
  bbc_add_test(NAME common/${name}_test SRCS ${name}_test.cc DEPS bbc_common opencv_imgcodecs)
endforeach()
target_link_libraries(common_image_io_test PRIVATE ZLIB::ZLIB)
