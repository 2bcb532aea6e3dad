#pragma once

// The network as one value for the SLAM side (docs/design.md, "The plug-in"): what runs it
// and every rule that comes with it — the input size for a camera (the training scale), the
// stride, the single-frame fit rule (paper Eq. (4)–(6); common/fit_rule.h) and the input it
// takes (an 8-bit grey image and the sparse depth) — read from the exported model's own
// metadata, so that a host copies nothing by hand. No LibTorch.
//
//   const bbc::Model model = bbc::Model::Open("model.onnx");
//   bbc::DenseMapper mapper(options, camera, model);   // plugin/dense_mapper.h

#include <cstdint>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "common/fit_rule.h"
#include "runtime/basis_depth.h"
#include "runtime/predictor.h"

namespace bbc {

// What a model is besides its function.
struct ModelSpec {
  // Shown in reports and errors (the model's path and engine).
  std::string name;
  // The training scale: the network's input is the camera image resized to this many rows,
  // the aspect kept (common/network_input.h; 0: the image's own size).
  int resize_height = 0;
  // A fixed input size instead (a host's own network, tests); wins when not empty.
  cv::Size input_size;
  // Input sizes are padded to a multiple of this inside the prediction; the input must be at
  // least this large.
  int stride = 1;
  // Bases it returns (0: not known until the first prediction).
  int num_bases = 0;
  // How its weights are fitted (ModelInfo::fit: the model's training rule).
  FitRule fit;
};

class Model {
 public:
  // Bases and confidence of keyframe `id` from its grey image (CV_8UC1) and sparse depth
  // (CV_32F metres, 0 = none), both of the input size. Runs on the mapper's worker thread.
  using PredictFunction = std::function<BasisDepth(int64_t id, const cv::Mat& gray, const cv::Mat& sparse)>;

  // An exported BBC-Net (model.onnx; model.pt where runtime/torchscript.h is enabled) on the
  // runtime's `engine` (Predictor::Open), its spec from its metadata: augment.resize_height,
  // bbc.stride, bbc.num_bases and the fit section of the config it carries. Throws bbc::Error
  // naming the file, as Predictor::Open does.
  static Model Open(const std::string& path, const std::string& engine = "auto");
  // A network given as a function with its spec. Throws bbc::Error without a function or
  // with an invalid spec (a negative size, stride < 1, an invalid fit rule).
  Model(PredictFunction predict, ModelSpec spec);

  // The input size for images of `image` size; throws bbc::Error naming the model when it is
  // empty or smaller than the stride.
  cv::Size InputSize(cv::Size image) const;
  const ModelSpec& spec() const { return spec_; }
  const PredictFunction& predict() const { return predict_; }
  // The opened file's information; nullptr for a model given as a function.
  const ModelInfo* info() const { return predictor_ ? &predictor_->info() : nullptr; }

 private:
  PredictFunction predict_;
  ModelSpec spec_;
  // Shared by the copies of an opened model (and kept alive by the predict function).
  std::shared_ptr<Predictor> predictor_;
};

}  // namespace bbc
