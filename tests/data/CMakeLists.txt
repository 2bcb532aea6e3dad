foreach(name synth_dataset synth_stream scannet tum euroc nyu native sparse
        augment fast_cache concurrency)
  bbc_add_test(NAME data/${name}_test SRCS ${name}_test.cc
    DEPS bbc_data bbc_common opencv_imgcodecs opencv_imgproc opencv_features2d ${HDF5_C_LIBRARIES}
         PkgConfig::MATIO ZLIB::ZLIB yaml-cpp)
  target_include_directories(data_${name}_test PRIVATE ${HDF5_C_INCLUDE_DIRS})
endforeach()
