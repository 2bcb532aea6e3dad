#pragma once

// The three training losses (paper Eq. (1)–(3), (8); docs/design.md, "The least-squares fit and the losses"):
//   L_d = ‖D_gt − D_pred‖ over valid ground truth (gt > 1e-4),
//   L_c = ‖(D_gt − D_pred) ∘ C‖₁ + w0 ‖1/(C + 1)‖₁,
//   L_b = log λmax(BᵀB) − log λmin(BᵀB) with eigenvalue gradients,
//   L   = L_d + w_c L_c + w_b L_b (+ w_s L_s, the span loss below; 0 by default).

#include <torch/torch.h>

#include "losses/loss_options.h"

namespace bbc {

// (B, 1, H, W) tensors; reduction per LossOptions. Returns a scalar.
torch::Tensor DepthLoss(const torch::Tensor& pred, const torch::Tensor& gt, const LossOptions& options);
torch::Tensor ConfidenceLoss(const torch::Tensor& pred, const torch::Tensor& gt,
                             const torch::Tensor& confidence, const LossOptions& options);
// gram: BᵀB (B, N, N) float64. Mean over the batch of log λmax − log λmin.
torch::Tensor BalanceLoss(const torch::Tensor& gram, const LossOptions& options);
// log(λmax / λmin) per sample, detached (the logged "log condition number").
torch::Tensor LogCondition(const torch::Tensor& gram, const LossOptions& options);

// The span loss L_s (docs/design.md, "The span loss"): the L_d of the best fit of the bases
// to the ground truth itself, w* = argmin Σ_p (Σᵢ wᵢ Bᵢ(p) − D_gt(p))² over the valid pixels
// (ridge λ as the fit's, float64, gradients into the bases through w*). It trains bases whose
// span holds the true depth away from the input points, the room multi-view optimization of
// the weights can use (paper Eq. (14)–(16)). bases (B, N, H, W), gt (B, 1, H, W).
torch::Tensor SpanLoss(const torch::Tensor& bases, const torch::Tensor& gt, const LossOptions& options);

struct LossTerms {
  torch::Tensor total, depth, confidence, balance, span;
};

// The weighted sum L_d + w_c L_c + w_b L_b + w_s L_s; confidence may be undefined (baseline
// without confidence head), balance_weight 0 skips the eigen-decomposition, and span_weight 0
// (or undefined bases) skips L_s.
LossTerms ComputeLosses(const torch::Tensor& pred, const torch::Tensor& gt,
                        const torch::Tensor& confidence, const torch::Tensor& gram,
                        const LossOptions& options, const torch::Tensor& bases = {});

}  // namespace bbc
