#pragma once

// `bbc slam` / `bbc-slam slam`: the SLAM integration demo on one sequence (slam_app/pipeline.h).
// LibTorch-free: bbc-slam is built from it without LibTorch.

#include <functional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace bbc {

struct SlamCommandOptions {
  std::string sequence;
  // A dataset kind of data/dataset.h that holds a sequence.
  std::string format = "tum";
  std::string model;
  // The runtime's engine for ONNX models: auto, xnnpack or opencv-dnn (Predictor::Open).
  std::string engine = "auto";
  // rgbd, gt-pose or mono (sets slam.frontend.mode).
  std::string mode;
  // YAML with fx, fy, cx, cy, width, height (formats without intrinsics).
  std::string camera;
  std::string config = "configs/slam.yaml";
  std::vector<std::string> overrides;
  std::string out;
  bool overwrite = false;
};

// Runs `bbc slam` and prints the metrics table and the report's path. Throws bbc::Error.
void RunSlamCommand(const SlamCommandOptions& options);

// Registers `slam`; its callback sets `run`.
void AddSlamCommand(CLI::App& app, std::function<void()>& run);

}  // namespace bbc
