#pragma once

// Torch adapter of the data layer: samples → batched tensors, and a prefetching loader.

#include <torch/torch.h>

#include <vector>

#include "common/prefetcher.h"
#include "data/sample.h"
#include "net/least_squares_fit.h"

namespace bbc {

struct Batch {
  torch::Tensor gray;    // (B, 1, H, W) grey levels
  torch::Tensor sparse;  // (B, 1, H, W) network-input sparse depth, metres
  torch::Tensor gt;      // (B, 1, H, W) ground truth, metres (0 = none)
  FitPoints fit;         // the fit set (disjoint from the input with sparse.split)
  std::vector<Sample> samples;  // kept for pictures
  int64_t size() const { return gray.defined() ? gray.size(0) : 0; }
};

// Collates samples of equal size; the fit sets are padded to the largest K with mask 0.
// Throws bbc::Error naming the frame when sizes differ.
Batch Collate(std::vector<Sample> samples);

// The trainer's loader: batches built ahead on data-loading workers (common/prefetcher.h).
using BatchPrefetcher = Prefetcher<Batch>;

}  // namespace bbc
