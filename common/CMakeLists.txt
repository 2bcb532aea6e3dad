bbc_add_library(NAME bbc_common
  SRCS benchmark.cc camera.cc check.cc depth_fill.cc depth_metrics.cc fit_rule.cc plot.cc process.cc config.cc file_util.cc image_io.cc json_io.cc logging.cc
       options.cc pose.cc progress.cc random.cc table.cc trajectory_metrics.cc zip_check.cc
  HDRS benchmark.h camera.h check.h depth_fill.h depth_metrics.h fit_rule.h plot.h process.h config.h file_util.h image_io.h json_io.h logging.h options.h
       pose.h prefetcher.h progress.h random.h table.h timer.h trajectory_metrics.h zip_check.h
  DEPS Eigen3::Eigen opencv_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs spdlog::spdlog yaml-cpp ZLIB::ZLIB)
