#pragma once

// Shape checks of tensors at the entry of every LibTorch function of ours (the network, the
// fit, the losses), in the spirit of Open3D's TensorCheck.h. Here rather than in common/,
// which stays free of LibTorch (docs/design.md, "Build"); net/ is the lowest library that
// links it.

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace bbc {

// Throws bbc::Error "<what>: expected shape [*, 1, *, *], got [...]"; -1 matches any size.
void CheckShape(const torch::Tensor& t, std::vector<int64_t> expected, const char* what);

}  // namespace bbc
