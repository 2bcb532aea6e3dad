foreach(name camera check config depth_fill depth_metrics file_util image_io pose progress)
  bbc_add_test(NAME common/${name}_test SRCS ${name}_test.cc DEPS bbc_common opencv_imgcodecs)
endforeach()
