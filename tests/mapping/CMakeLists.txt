bbc_add_test(NAME mapping/pipeline_test SRCS pipeline_test.cc DEPS bbc_mapping bbc_data bbc_common opencv_imgproc opencv_imgcodecs)
bbc_add_test(NAME mapping/dense_mapper_test SRCS dense_mapper_test.cc DEPS bbc_mapping bbc_data bbc_synth bbc_common opencv_imgproc)
