#pragma once

// Runs an exported BBC-Net (model.onnx through XNNPACK or OpenCV DNN, or model.pt through
// LibTorch's TorchScript when built with BBC_RUNTIME_TORCHSCRIPT) without any LibTorch header.

#include <map>
#include <memory>
#include <string>

#include "common/fit_rule.h"
#include "runtime/basis_depth.h"

namespace bbc {

struct ModelInfo {
  // The file's kind: "onnx" or "torchscript".
  std::string backend;
  // What runs it: "xnnpack" or "opencv-dnn" (ONNX), "libtorch" (TorchScript).
  std::string engine;
  std::string path;
  int num_bases = 0;
  // Input sizes are padded to a multiple of this inside Predict.
  int stride = 1;
  bool has_confidence = false;
  // The densified input the model takes besides the sparse depth (bbc.input_fill): "none",
  // "nearest" or "linear"; Predict computes it (common/depth_fill.h).
  std::string input_fill = "none";
  // Everything the export wrote (bbc.* keys, the resolved config under bbc.config).
  std::map<std::string, std::string> metadata;
  // The training scale: augment.resize_height of bbc.config, the rows the images were resized
  // to before cropping (0: kept at their size, or an export without that key).
  int resize_height = 0;
  // How the model was fitted in training (the `fit` section of bbc.config; the defaults for
  // an export without one): pass it to FitWeights so that the run-time fit is the same.
  FitRule fit;
};

// The largest image side Predict() accepts.
inline constexpr int kMaxPredictSide = 4096;

class Predictor {
 public:
  // Picks the backend from the file's content (a zip archive is TorchScript, anything else
  // is parsed as ONNX). Throws bbc::Error naming the file when it is missing, truncated,
  // corrupt, not a BBC-Net export, or needs a backend this build lacks.
  // TorchScript needs LibTorch, which BBCNet::runtime does not link: a program opens model.pt
  // only after BBCNet::runtime_torchscript's EnableTorchScriptModels() (runtime/torchscript.h).
  // `engine` for ONNX: "auto" (XNNPACK when this build has it and the graph is one it runs,
  // else OpenCV DNN), "xnnpack" or "opencv-dnn" (docs/design.md, "Export and runtime").
  static std::unique_ptr<Predictor> Open(const std::string& path, const std::string& engine = "auto");
  // Whether this build has `engine` ("xnnpack", "opencv-dnn"); "auto" always works.
  static bool HasEngine(const std::string& engine);
  // What Open() calls for a TorchScript file (nullptr: none, an error naming the file).
  using TorchScriptOpener = std::unique_ptr<Predictor> (*)(const std::string& path);
  static void SetTorchScriptOpener(TorchScriptOpener opener);
  virtual ~Predictor() = default;

  const ModelInfo& info() const { return info_; }

  // gray: CV_8UC1 (or CV_32FC1 grey levels 0–255); sparse: CV_32FC1 metres, 0 = none, same
  // size. Pads to the stride (image replicated, sparse depth empty) and crops back; a model
  // with an input fill gets it computed from `sparse` before the padding. Throws
  // bbc::Error on empty or mismatched inputs, non-finite or negative depths, or no point.
  BasisDepth Predict(const cv::Mat& gray, const cv::Mat& sparse);
  BasisDepth Predict(const cv::Mat& gray, const std::vector<SparseDepthPoint>& points);

 protected:
  // image, sparse, fill: CV_32FC1 of a stride-aligned size (fill empty without an input
  // fill). Fills bases (and confidence).
  virtual void Run(const cv::Mat& image, const cv::Mat& sparse, const cv::Mat& fill, BasisDepth* out) = 0;
  ModelInfo info_;
};

}  // namespace bbc
