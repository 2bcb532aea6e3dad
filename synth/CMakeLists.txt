# The synthetic world (docs/design.md, "Synthetic world"): scenes, textures, the ray-cast
# renderer, camera paths, the ground-truth mesh, and the dataset-level options and sequences.
# Depends on common/ only; data/ writes it in every dataset format.
bbc_add_library(NAME bbc_synth
  SRCS domain.cc gt_bases.cc mesh.cc render.cc scene.cc scene_domain.cc sensor.cc texture.cc trajectory.cc world.cc
  HDRS domain.h gt_bases.h mesh.h render.h scene.h sensor.h texture.h trajectory.h world.h
  DEPS bbc_common opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)
