#pragma once

// The rule of the basis-weight fit, written once for both sides (paper Eq. (4)–(6);
// docs/design.md, "The least-squares fit and the losses" and "Robust fit"): the training
// layer (net/least_squares_fit.h, batched in LibTorch) and the runtime (runtime/basis_depth.h,
// Eigen, what the SLAM side and `bbc infer` call) fit the same weights to the same bases and
// points. An exported model carries its rule (the `fit` section of bbc.config; ModelInfo::fit)
// so that it is fitted at run time as it was trained. No LibTorch.
//
//   w = argmin Σ_k ρ_k (s_k − B_k w)² + λ‖w‖²,   λ = ridge · trace(BᵀB) / N + 1e-12
//
// solved once unweighted and then `robust_iterations` times with the Huber weights
// ρ_k = min(1, δ_k / |r_k|) of the previous solution's residuals r_k, δ_k = huber_relative ·
// s_k (IRLS; the paper's plain problem is robust_iterations = 0). A system that is singular
// (λ_min ≤ 1e-10 λ_max of BᵀB + λI, or a failed factorization) is solved again with the
// fallback ridge. Fewer points than bases (K < N): solved as the ridge problem, or refused
// with underdetermined = "error".

#include <algorithm>
#include <cmath>
#include <string>

#include "common/options.h"

namespace bbc {

struct FitRule {
  // Ridge term λ = ridge · trace(BᵀB) / N (relative, so it does not depend on the bases'
  // scale), plus an absolute floor of 1e-12. 0 = plain least squares. λ is part of the
  // differentiated function in training.
  double ridge = 1e-6;
  // Fewer fit points than bases (K < N): "ridge" solves the ridge problem, "error" throws.
  std::string underdetermined = "ridge";
  // Robust fit (not in the paper, whose Eq. (4) is plain least squares = 0): this many
  // iteratively reweighted solves with Huber weights min(1, δ_k / |r_k|), δ_k =
  // huber_relative × the point's depth, so that outlying sparse depths pull less.
  int robust_iterations = 0;
  double huber_relative = 0.05;

  // The config section `fit`.
  void Visit(OptionsVisitor& v);
  // "" when valid, else "<key> = value: must be …" (keys bare, the holder adds "fit.":
  // common/options.h).
  std::string Validate() const;

  // The constants of the rule (the torch side applies them to whole tensors).
  static constexpr double kLambdaFloor = 1e-12;
  static constexpr double kSingularRatio = 1e-10;  // λ_min ≤ this · λ_max: singular
  static constexpr double kFallbackRidgeFloor = 1e-6;
  static constexpr double kDeltaFloor = 1e-9;      // δ_k floor (a zero depth)
  static constexpr double kResidualFloor = 1e-12;  // |r_k| floor in δ_k / |r_k|

  bool RefusesUnderdetermined() const { return underdetermined == "error"; }
  // λ for a system of N bases whose BᵀB has this trace.
  static double Lambda(double ridge, double trace, int n) { return ridge * trace / n + kLambdaFloor; }
  // The ridge of the re-solve of a singular system.
  double FallbackRidge() const { return std::max(ridge, kFallbackRidgeFloor); }
  static bool Singular(double min_eigenvalue, double max_eigenvalue) {
    return min_eigenvalue <= kSingularRatio * max_eigenvalue;
  }
  // δ_k of a point of depth s_k.
  double HuberDelta(double depth) const { return huber_relative * depth + kDeltaFloor; }
  // The IRLS row weight ρ_k of a residual (the row is scaled by √ρ_k).
  static double HuberWeight(double residual, double delta) {
    return std::min(delta / std::max(std::abs(residual), kResidualFloor), 1.0);
  }
};

}  // namespace bbc
