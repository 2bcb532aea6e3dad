bbc_add_library(NAME bbc_common
  SRCS benchmark.cc camera.cc check.cc depth_fill.cc depth_metrics.cc fit_rule.cc plot.cc process.cc config.cc file_util.cc image_io.cc json_io.cc logging.cc
       options.cc pose.cc progress.cc random.cc table.cc trajectory_metrics.cc zip_check.cc
  HDRS benchmark.h camera.h check.h depth_fill.h depth_metrics.h enum_names.h fit_rule.h plot.h process.h config.h file_util.h image_io.h json_io.h logging.h options.h
       pose.h prefetcher.h progress.h random.h table.h timer.h trajectory_metrics.h zip_check.h
  DEPS Eigen3::Eigen opencv_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs spdlog::spdlog yaml-cpp ZLIB::ZLIB)

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  foreach(name camera check config depth_fill depth_metrics file_util image_io pose prefetcher progress table trajectory_metrics zip_check)
    bbc_add_test(NAME common/${name}_test SRCS ${name}_test.cc DEPS bbc_common opencv_imgcodecs)
  endforeach()
  target_link_libraries(common_image_io_test PRIVATE ZLIB::ZLIB)
  target_link_libraries(common_zip_check_test PRIVATE ZLIB::ZLIB)
endif()
