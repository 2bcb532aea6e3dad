# The app `bbc slam` is (docs/design.md, "SLAM integration"): our front end driving the
# plug-in (plugin/dense_mapper.h) as a host would → per-stage metrics, outputs and report,
# the ablation, the set-up from a config and a model. No LibTorch.
bbc_add_library(NAME bbc_slam_app
  SRCS ablation.cc pipeline.cc report.cc slam_setup.cc span_room.cc
  HDRS ablation.h pipeline.h report.h slam_setup.h span_room.h
  DEPS bbc_plugin bbc_frontend bbc_mesh bbc_slam bbc_runtime bbc_synth bbc_common
  # The sequence readers (data/dataset.h): the pipeline takes any Dataset.
  PRIVATE_DEPS bbc_data bbc_imageio opencv_imgproc opencv_imgcodecs)

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  bbc_add_test(NAME slam_app/span_room_test SRCS span_room_test.cc DEPS bbc_slam_app bbc_common)
  bbc_add_test(NAME slam_app/pipeline_test SRCS pipeline_test.cc DEPS bbc_slam_app bbc_data bbc_imageio bbc_common opencv_imgproc opencv_imgcodecs)
endif()
