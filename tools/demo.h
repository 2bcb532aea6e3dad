#pragma once

// The main job of the README's quick start (`bbc demo`): trains the tiny BBC-Net on a stream
// of randomized synthetic rooms (data.kind synth-stream), prints the evaluation on data it
// never saw — held-out rooms of its world, the independently written unseen world, the real
// frames — with the nearest and linear fill of the same points beside it, exports the model
// and runs `bbc slam` with the exported ONNX model on a sequence of the unseen world.

#include <string>

#include "train/project_config.h"

namespace bbc {

struct DemoOptions {
  // Output folder; replaced as a whole when the demo completes.
  std::string out = "out/demo";
  // The SLAM part: its config and the frames of the unseen-world sequence (30 fps).
  std::string slam_config = "configs/slam.yaml";
  int sequence_frames = 90;
  // The unseen world's evaluation sequences (other rooms than the SLAM sequence's).
  int unseen_sequences = 2;
  int unseen_frames = 60;
  // The real frames (tum-desk/, icl-living-room/); rows (iii) are left out, with a note, when
  // the folder is missing.
  std::string real_frames = "../shared/real-frames";
};

// Runs the demo; prints what it wrote. Throws bbc::Error on failure.
void RunDemo(const ProjectConfig& config, const DemoOptions& options);

}  // namespace bbc
