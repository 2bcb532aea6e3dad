#pragma once

// The main job of the README's quick start (`bbc demo`): renders the bundled synthetic
// dataset (sparse-to-dense NYUv2 layout) with preview pictures, trains the tiny BBC-Net on it,
// prints the evaluation table on the held-out scenes, exports the model, renders a synthetic
// TUM sequence of a room never seen in training and runs `bbc slam` on it with the exported
// ONNX model (report.html).

#include <string>

#include "train/project_config.h"

namespace bbc {

struct DemoOptions {
  // Output folder; replaced as a whole when the demo completes.
  std::string out = "out/demo";
  // The SLAM part: its config and the frames of the sequence (30 fps).
  std::string slam_config = "configs/slam.yaml";
  int sequence_frames = 90;
};

// Runs the demo; prints what it wrote. Throws bbc::Error on failure.
void RunDemo(const ProjectConfig& config, const DemoOptions& options);

}  // namespace bbc
