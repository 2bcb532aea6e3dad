#pragma once

// BBC-Net's configuration (config section `net`) and the least-squares fit's (`fit`).
// Torch-free, so the CLI and the SLAM side can read configs without LibTorch.

#include <string>
#include <vector>

#include "common/fit_rule.h"
#include "common/options.h"

namespace bbc {

struct NetOptions {
  // Number of depth bases N.
  int num_bases = 4;
  // Early fusion: the grey image and the sparse depth get their own 3×3 stem, then are
  // concatenated (image_stem + depth_stem channels at full resolution).
  int image_stem = 48;
  int depth_stem = 16;
  // Add the validity mask (sparse depth > 0) as a second depth-stem channel.
  bool mask_channel = true;
  // A densified copy of the sparse input as one more depth-stem channel (docs/design.md,
  // "Baselines and the densified input"; not in the paper): "none" (the paper's input),
  // "nearest" or "linear" (common/depth_fill.h). Computed from the sparse map, outside the
  // exported graph: the runtime computes it the same way and passes it as `fill_depth`.
  std::string input_fill = "none";
  // How the fill enters the bases (needs input_fill; docs/design.md): "none" (the heads'
  // output, the paper), "add" (B_1 = fill + h_1: the first basis is the fill plus a learned
  // correction, so the network need not re-create the fill through its layers) or "scale"
  // (B_i = fill · h_i: every basis is the fill times a learned factor map).
  std::string fill_basis = "none";
  // ResNet-34-style encoder: basic blocks per stage and their widths; every stage halves
  // the resolution, so the network stride is 2^stages.
  std::vector<int> encoder_blocks = {3, 4, 6, 3};
  std::vector<int> encoder_channels = {64, 128, 256, 512};
  // U-Net decoder widths, one per encoder stage (deepest first), each 2× up + skip + two
  // 3×3 convolutions, back to full resolution.
  std::vector<int> decoder_channels = {448, 224, 112, 64};
  // Hidden width of the two heads (3×3 conv + ReLU, then 1×1).
  int head_channels = 64;
  // The confidence head (softplus, non-negative); off for the Qu et al.-R baseline.
  bool confidence_head = true;
  // Normalization after every convolution: "batch" (BatchNorm; folded into the convolutions
  // on export) or "group" (GroupNorm, 8 groups or fewer: independent of the batch, so
  // multi-process training equals one process with the combined batch exactly; LibTorch's
  // C++ API has no synchronized batch norm).
  std::string norm = "batch";
  // Input normalization: grey (0–255) → (grey / 255 − mean) / std; depth → depth / depth_norm.
  double image_mean = 0.45;
  double image_std = 0.225;
  double depth_norm = 10.0;

  void Visit(OptionsVisitor& v);
  std::string Validate() const;
  // 2^(number of encoder stages).
  int Stride() const;
  // Channels of the depth stem's input: sparse depth, the mask, the fill.
  int DepthChannels() const { return 1 + (mask_channel ? 1 : 0) + (input_fill != "none" ? 1 : 0); }
};

// The config section `fit`: the fit rule both sides share (common/fit_rule.h).
using FitOptions = FitRule;

}  // namespace bbc
