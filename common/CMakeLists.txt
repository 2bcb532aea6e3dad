bbc_add_library(NAME bbc_common
  SRCS benchmark.cc camera.cc image_encoding.cc network_input.cc check.cc depth_fill.cc depth_metrics.cc fit_rule.cc plot.cc process.cc config.cc file_util.cc json_io.cc logging.cc
       options.cc pose.cc progress.cc random.cc table.cc trajectory_metrics.cc zip_check.cc
  HDRS benchmark.h camera.h image_encoding.h network_input.h check.h depth_fill.h depth_metrics.h enum_names.h fit_rule.h plot.h process.h config.h file_util.h json_io.h logging.h options.h
       pose.h prefetcher.h progress.h random.h table.h timer.h trajectory_metrics.h zip_check.h
  DEPS Eigen3::Eigen opencv_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS opencv_imgproc spdlog::spdlog yaml-cpp ZLIB::ZLIB)

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  foreach(name camera check config depth_fill depth_metrics file_util pose prefetcher progress table trajectory_metrics zip_check)
    bbc_add_test(NAME common/${name}_test SRCS ${name}_test.cc DEPS bbc_common)
  endforeach()
  target_link_libraries(common_zip_check_test PRIVATE ZLIB::ZLIB)
endif()
