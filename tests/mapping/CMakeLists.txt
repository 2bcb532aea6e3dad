bbc_add_test(NAME mapping/pipeline_test SRCS pipeline_test.cc DEPS bbc_mapping bbc_data bbc_common opencv_imgproc opencv_imgcodecs)
