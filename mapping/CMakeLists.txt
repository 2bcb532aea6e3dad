# BBC-Net's dense mapping as a plug-in (DenseMapper, docs/design.md "The plug-in") and the
# SLAM pipeline of `bbc slam` driving it (docs/design.md, "SLAM integration"): front end →
# network (runtime) → depth-weight optimizer → fusion → outputs and report. No LibTorch.
bbc_add_library(NAME bbc_mapping
  SRCS ablation.cc dense_mapper.cc pipeline.cc report.cc slam_setup.cc
  HDRS ablation.h dense_mapper.h pipeline.h report.h slam_setup.h
  DEPS bbc_frontend bbc_mesh bbc_slam bbc_runtime bbc_synth bbc_common
  # The sequence readers (data/dataset.h): the pipeline takes any Dataset.
  PRIVATE_DEPS bbc_data opencv_imgproc opencv_imgcodecs)

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  bbc_add_test(NAME mapping/pipeline_test SRCS pipeline_test.cc DEPS bbc_mapping bbc_data bbc_common opencv_imgproc opencv_imgcodecs)
  bbc_add_test(NAME mapping/dense_mapper_test SRCS dense_mapper_test.cc DEPS bbc_mapping bbc_data bbc_synth bbc_common opencv_imgproc)
endif()
