# Image and depth-map files (PNG / JPEG through OpenCV's imgcodecs, checked before it) and the
# colour maps of every picture: apart from common/ so that what a host SLAM links (plugin/)
# loads no imgcodecs, which pulls ~140 libraries through GDAL (docs/design.md, "The plug-in").
bbc_add_library(NAME bbc_imageio
  SRCS image_io.cc
  HDRS image_io.h
  DEPS bbc_common opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs ZLIB::ZLIB)

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  bbc_add_test(NAME imageio/image_io_test SRCS image_io_test.cc DEPS bbc_imageio bbc_common opencv_imgcodecs ZLIB::ZLIB)
endif()
