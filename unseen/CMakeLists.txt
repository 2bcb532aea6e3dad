# The unseen world (docs/design.md, "The unseen world"): a second synthetic indoor world,
# written independently of synth/'s generator and renderer, that no training sees. Only the
# PLY writer is shared with synth/ (a file format, not the world).
bbc_add_library(NAME bbc_unseen
  SRCS triangle_scene.cc unseen_world.cc
  HDRS triangle_scene.h unseen_world.h
  DEPS bbc_common opencv_core
  PRIVATE_DEPS bbc_synth bbc_imageio opencv_imgproc)

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  # The unseen world alone (no dataset formats): links bbc_unseen and common; the TUM reading of
  # what it writes is checked with bbc_data.
  bbc_add_test(NAME unseen/unseen_world_test SRCS unseen_world_test.cc DEPS bbc_unseen bbc_data bbc_common opencv_imgproc)
endif()
