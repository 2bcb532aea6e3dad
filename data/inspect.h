#pragma once

// `bbc data show` and `bbc data stats`.

#include <string>

#include "common/json_io.h"
#include "common/progress.h"
#include "data/dataset.h"
#include "data/sparse.h"

namespace bbc {

// Writes image.png (as stored, 8-bit), depth_mm.png (uint16 millimetres), depth_color.png,
// sparse.png (the sampled points drawn on the image) into `out` through a staging folder
// (whole or not at all; an existing `out` is replaced only with `overwrite`) and returns
// size, intrinsics, pose and point count. A frame the sampler cannot draw enough points
// from is still shown: "points" 0 and "sparse_error" say why.
Json ShowFrame(const Dataset& dataset, size_t index, const SparseOptions& sparse, uint64_t seed,
               const std::string& out, bool overwrite = false);

// Frame count, skipped frames, image size(s), depth range and valid-depth ratio over
// every `stride`-th frame.
Json DatasetStats(const Dataset& dataset, int stride, ProgressBar* progress);

}  // namespace bbc
