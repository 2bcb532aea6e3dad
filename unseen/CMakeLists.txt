# The unseen world (docs/design.md, "The unseen world"): a second synthetic indoor world,
# written independently of synth/'s generator and renderer, that no training sees. Only the
# PLY writer is shared with synth/ (a file format, not the world).
bbc_add_library(NAME bbc_unseen
  SRCS triangle_scene.cc unseen_world.cc
  HDRS triangle_scene.h unseen_world.h
  DEPS bbc_common opencv_core
  PRIVATE_DEPS bbc_synth opencv_imgproc)
