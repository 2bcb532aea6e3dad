#pragma once

// The training loss's configuration (config section `loss`), torch-free.

#include <string>

#include "common/options.h"

namespace bbc {

struct LossOptions {
  // L_d norm: "l1" (default) or "l2".
  std::string depth_norm = "l1";
  // How L_d and L_c reduce over valid pixels: "mean" (per valid pixel, then over the
  // batch), "sum" (over all valid pixels of a sample, then mean over the batch) or "norm"
  // (the vector norm ‖e‖ of the sample's residuals: Σ|e| for l1, √Σe² for l2). The paper
  // leaves it open; it sets how w_b compares with L_d (RESULTS.md).
  std::string reduction = "mean";
  // w_c, weight of the confidence loss L_c (paper: 2).
  double confidence_weight = 2.0;
  // w0 of L_c = ‖e ∘ C‖₁ + w0 ‖1/(C + 1)‖₁ (paper: 0.1), in the unit of confidence_scale.
  double confidence_w0 = 0.1;
  // What w0 is relative to: "absolute" (metres, the paper), "depth" (w0 × D_gt per pixel: C >
  // 0.5 where the relative error is below about w0 / 2.25) or "batch" (w0 × the batch's median
  // |e|, detached: the confident share is fixed by w0 and C ranks the pixels; docs/design.md,
  // "Confidence"). L_c stays in metres either way.
  std::string confidence_scale = "absolute";
  // Detach the depth error e inside L_c, so L_c only trains the confidence head and L_d
  // alone drives the depth (otherwise L_c adds a confidence-weighted depth loss that
  // rewards the network for raising C where it is already right).
  bool confidence_detach_error = true;
  // w_b, weight of the bases-balance loss L_b (paper: 0.1).
  double balance_weight = 0.1;
  // λmin of BᵀB is clamped to max(λmin, balance_eps · λmax, 1e-12) before the log.
  double balance_eps = 1e-9;
  // w_s, weight of the span loss L_s (losses.h; docs/design.md, "The span loss"): the L_d of
  // the bases' best fit to the ground truth. 0 = the paper's three losses.
  double span_weight = 0.0;
  // The ridge of that fit, relative to trace(BᵀB) / N as fit.ridge.
  double span_ridge = 1e-6;

  void Visit(OptionsVisitor& v);
  std::string Validate() const;
};

}  // namespace bbc
