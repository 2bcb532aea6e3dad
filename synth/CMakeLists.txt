# The synthetic world (docs/design.md, "Synthetic world"): scenes, textures, the ray-cast
# renderer, camera paths, the ground-truth mesh, and the dataset-level options and sequences.
# Depends on common/ only; data/ writes it in every dataset format.
bbc_add_library(NAME bbc_synth
  SRCS domain.cc gt_bases.cc mesh.cc render.cc scene.cc scene_domain.cc sensor.cc texture.cc trajectory.cc world.cc
  HDRS domain.h gt_bases.h mesh.h render.h scene.h sensor.h texture.h trajectory.h world.h
  DEPS bbc_common opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)

# Tests, beside the code (x_test.cc tests x.h; tests/support holds what they share).
if(BBC_BUILD_TESTS)
  # The synthetic world alone: these tests link bbc_synth and common (no dataset formats, no HDF5).
  foreach(name render mesh scene domain)
    bbc_add_test(NAME synth/${name}_test SRCS ${name}_test.cc DEPS bbc_synth bbc_common opencv_imgproc)
  endforeach()
endif()
