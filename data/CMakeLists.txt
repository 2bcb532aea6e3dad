bbc_add_library(NAME bbc_data
  SRCS dataset.cc euroc.cc formats.cc frame.cc hdf5_util.cc native.cc nyu.cc scannet.cc sparse.cc augment.cc fast_cache.cc
       inspect.cc parse.h rosbag.cc sample.cc synth_dataset.cc synth_formats.cc synth_stream.cc tum.cc tum_common.cc tum_common.h
  HDRS augment.h dataset.h euroc.h formats.h frame.h native.h nyu.h sample.h scannet.h sparse.h fast_cache.h inspect.h
       rosbag.h synth_dataset.h synth_stream.h tum.h
  # The synthetic world: for the writers (data/synth_dataset.h); no reader header includes it.
  DEPS bbc_synth bbc_imageio bbc_common opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_features2d
               ${HDF5_C_LIBRARIES} ZLIB::ZLIB PkgConfig::MATIO yaml-cpp)
target_include_directories(bbc_data PRIVATE ${HDF5_C_INCLUDE_DIRS})
if(BBC_ROSBAG_FOUND)
  # ROS 1's bag storage (cmake/BBCRos.cmake), private: no installed header includes it.
  set_source_files_properties(rosbag.cc PROPERTIES COMPILE_DEFINITIONS BBC_HAVE_ROSBAG=1)
  target_include_directories(bbc_data SYSTEM PRIVATE ${BBC_ROSBAG_INCLUDE_DIRS})
  target_link_libraries(bbc_data PRIVATE ${BBC_ROSBAG_LIBRARIES})
endif()

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  foreach(name synth_dataset synth_stream scannet tum euroc nyu native sparse
          augment fast_cache concurrency)
    bbc_add_test(NAME data/${name}_test SRCS ${name}_test.cc
      DEPS bbc_data bbc_common opencv_imgcodecs opencv_imgproc opencv_features2d ${HDF5_C_LIBRARIES}
           PkgConfig::MATIO ZLIB::ZLIB yaml-cpp)
    target_include_directories(data_${name}_test PRIVATE ${HDF5_C_INCLUDE_DIRS})
  endforeach()
endif()
if(BBC_BUILD_TESTS AND BBC_ROSBAG_FOUND)
  # Writes its own bags (good and bad) with the rosbag library.
  bbc_add_test(NAME data/rosbag_test SRCS rosbag_test.cc DEPS bbc_data bbc_common opencv_imgproc ${BBC_ROSBAG_LIBRARIES})
  target_include_directories(data_rosbag_test SYSTEM PRIVATE ${BBC_ROSBAG_INCLUDE_DIRS})
endif()
