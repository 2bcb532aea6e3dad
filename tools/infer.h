#pragma once

// `bbc infer`: one image through an exported model with the runtime (no LibTorch).

#include <functional>
#include <string>

#include "data/sparse.h"
#include "runtime/basis_depth.h"

namespace CLI {
class App;
}

namespace bbc {

struct InferOptions {
  std::string model, image, out;
  // The runtime's engine for ONNX models: auto, xnnpack or opencv-dnn (Predictor::Open).
  std::string engine = "auto";
  // Sparse points: a text file of "u v depth" lines ('#' comments) …
  std::string sparse_txt;
  // … or sampled from a depth PNG with the sparse protocol (depth = value / depth_scale).
  std::string depth_png;
  double depth_scale = 1000.0;
  SparseOptions sparse;
  uint64_t seed = 0;
  // The fit: the model's rule (ModelInfo::fit), points below this confidence left out, and
  // this many Huber re-solves instead of the model's (-1: the model's).
  double min_confidence = 0.0;
  int robust_iterations = -1;
  // Pixels with confidence below this are masked in depth_masked.png.
  double confidence_threshold = 0.0;
  bool overwrite = false;
};

// Writes depth.png (uint16 mm), depth_color.png, depth_masked.png, confidence.png,
// bases.png (all N, signed colour map), result.json; prints result.json. With a depth PNG
// the metrics against it are part of result.json.
void RunInfer(const InferOptions& options);

// Registers `infer` on `app` (bbc and bbc-slam); its callback sets `run`.
void AddInferCommand(CLI::App& app, std::function<void()>& run);

}  // namespace bbc
