#pragma once

// The differentiable least-squares layer (paper Eq. (4)–(6), docs/design.md, "The least-squares fit and the losses"): the weights w of
// the N bases that best explain K sparse depths, w = argmin ‖S − B w‖² + λ‖w‖², solved in
// float64 by Cholesky on BᵀB + λI, batched with masks for varying K, with gradients into
// the bases; D_pred = Σᵢ wᵢ Bᵢ. With fit.robust_iterations > 0 the problem is re-solved with
// Huber row weights (IRLS, weights held constant for the gradient).

#include <torch/torch.h>

#include "net/net_options.h"

namespace bbc {

// Fit points of a batch: flat pixel indices y·W + x, depths, and a validity mask (samples
// with fewer points are padded with mask 0).
struct FitPoints {
  torch::Tensor indices;  // (B, K) int64
  torch::Tensor depths;   // (B, K) float
  torch::Tensor mask;     // (B, K) float, 1 = valid
};

struct FitResult {
  // (B, N), float64.
  torch::Tensor weights;
  // BᵀB over the valid points, (B, N, N) float64, without the ridge term (for L_b).
  torch::Tensor gram;
  // Samples solved by the fallback ridge.
  int64_t fallbacks = 0;
};

// Bases at the points: (B, N, H, W) × (B, K) → (B, K, N).
torch::Tensor GatherBases(const torch::Tensor& bases, const torch::Tensor& indices);

// Solves for the weights by the rule of common/fit_rule.h (the runtime's FitWeights in
// runtime/basis_depth.h gives the same weights). `bases_at_points` (B, K, N) any float type.
// With options.underdetermined == "error", a sample with fewer valid points than bases throws
// bbc::Error naming it. Fallback: when Cholesky fails or the system is numerically singular
// (e.g. ridge = 0 with K < N), that sample is solved again with the fallback ridge — close to
// the minimum-norm solution, and unlike a pseudo-inverse its gradient stays finite for
// repeated eigenvalues.
FitResult FitWeights(const torch::Tensor& bases_at_points, const FitPoints& points,
                     const FitOptions& options);

// D = Σᵢ wᵢ Bᵢ: (B, N, H, W), (B, N) → (B, 1, H, W) in the bases' dtype.
torch::Tensor CombineBases(const torch::Tensor& bases, const torch::Tensor& weights);

}  // namespace bbc
