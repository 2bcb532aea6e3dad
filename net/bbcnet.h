#pragma once

// BBC-Net (paper §III, docs/design.md, "The network"): grey image + sparse depth → N depth bases and a
// non-negative confidence map, at the input resolution.

#include <torch/torch.h>

#include <cstdint>

#include "net/net_options.h"

namespace bbc {

// Counts multiply-adds ×2 of every convolution run while a FlopScope is alive (this thread).
class FlopScope {
 public:
  FlopScope();
  ~FlopScope();
  int64_t flops() const;
  static void Add(int64_t flops);
};

// Conv k×k (padding k/2) + batch norm or group norm (+ ReLU).
struct ConvBnImpl : torch::nn::Module {
  ConvBnImpl(int in, int out, int kernel, int stride, bool relu, const std::string& norm = "batch");
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::Conv2d conv{nullptr};
  torch::nn::BatchNorm2d bn{nullptr};  // norm = "batch"
  torch::nn::GroupNorm gn{nullptr};    // norm = "group"
  bool relu;
};
TORCH_MODULE(ConvBn);

// ResNet basic block: two 3×3 conv-BN, identity or 1×1 projection shortcut.
struct BasicBlockImpl : torch::nn::Module {
  BasicBlockImpl(int in, int out, int stride, const std::string& norm);
  torch::Tensor forward(const torch::Tensor& x);
  ConvBn conv1{nullptr}, conv2{nullptr}, shortcut{nullptr};
};
TORCH_MODULE(BasicBlock);

// 2× bilinear up-sampling, concatenation with the skip, two 3×3 conv-BN-ReLU.
struct DecoderStageImpl : torch::nn::Module {
  DecoderStageImpl(int in, int skip, int out, const std::string& norm);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& skip);
  ConvBn conv1{nullptr}, conv2{nullptr};
};
TORCH_MODULE(DecoderStage);

struct BBCNetOutput {
  // (B, N, H, W).
  torch::Tensor bases;
  // (B, 1, H, W), ≥ 0; undefined without the confidence head.
  torch::Tensor confidence;
};

struct BBCNetImpl : torch::nn::Module {
  explicit BBCNetImpl(const NetOptions& options);
  // gray: (B, 1, H, W) grey levels 0–255; sparse: (B, 1, H, W) metres, 0 = none. Any H, W:
  // inputs are padded to a multiple of the stride and the outputs cropped back. With
  // net.input_fill the densified input is computed here (InputFill) before the padding.
  BBCNetOutput forward(const torch::Tensor& gray, const torch::Tensor& sparse);
  // The network proper on stride-aligned inputs (what export writes out); `fill` is the
  // padded InputFill (undefined with input_fill = none).
  BBCNetOutput ForwardAligned(const torch::Tensor& gray, const torch::Tensor& sparse, const torch::Tensor& fill);
  const NetOptions& options() const { return options_; }
  int64_t NumParameters() const;

  NetOptions options_;
  ConvBn image_stem{nullptr}, depth_stem{nullptr};
  torch::nn::ModuleList encoder{nullptr};
  torch::nn::ModuleList decoder{nullptr};
  ConvBn bases_hidden{nullptr}, confidence_hidden{nullptr};
  torch::nn::Conv2d bases_out{nullptr}, confidence_out{nullptr};
};
TORCH_MODULE(BBCNet);

// The densified input of net.input_fill for sparse (B, 1, H, W): FillSparseDepth of each
// map, zeros for a map without points. On the CPU, in float; returned on sparse's device.
torch::Tensor InputFill(const torch::Tensor& sparse, const std::string& kind);

}  // namespace bbc
