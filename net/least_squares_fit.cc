#include "net/least_squares_fit.h"

#include <tuple>

#include "common/check.h"
#include "net/bbcnet.h"
#include "net/tensor_check.h"

namespace bbc {

torch::Tensor GatherBases(const torch::Tensor& bases, const torch::Tensor& indices) {
  CheckShape(bases, {-1, -1, -1, -1}, "GatherBases bases");
  CheckShape(indices, {bases.size(0), -1}, "GatherBases indices");
  const int64_t b = bases.size(0), n = bases.size(1), k = indices.size(1);
  const torch::Tensor flat = bases.reshape({b, n, -1});
  BBC_CHECK(indices.numel() == 0 ||
            (indices.min().item<int64_t>() >= 0 && indices.max().item<int64_t>() < flat.size(2)))
      << "fit point index outside the image";
  return flat.gather(2, indices.unsqueeze(1).expand({b, n, k})).transpose(1, 2);
}

FitResult FitWeights(const torch::Tensor& bases_at_points, const FitPoints& points,
                     const FitOptions& options) {
  CheckShape(bases_at_points, {-1, -1, -1}, "FitWeights bases");
  const int64_t b = bases_at_points.size(0), k = bases_at_points.size(1), n = bases_at_points.size(2);
  CheckShape(points.depths, {b, k}, "FitWeights depths");
  CheckShape(points.mask, {b, k}, "FitWeights mask");
  const torch::Tensor mask = points.mask.to(torch::kDouble).unsqueeze(2);        // (B, K, 1)
  const torch::Tensor A = bases_at_points.to(torch::kDouble) * mask;             // (B, K, N)
  const torch::Tensor s = points.depths.to(torch::kDouble).unsqueeze(2) * mask;  // (B, K, 1)
  if (options.RefusesUnderdetermined()) {
    const torch::Tensor counts = points.mask.sum(1).to(torch::kLong);
    for (int64_t i = 0; i < b; ++i) {
      const int64_t count = counts[i].item<int64_t>();
      if (count < n) {
        BBC_THROW() << "fit: sample " << i << " has K = " << count << " fit points < N = " << n
                    << " bases (fit.underdetermined = error)";
      }
    }
  }
  FitResult result;
  result.gram = torch::matmul(A.transpose(1, 2), A);  // (B, N, N), unweighted: L_b's BᵀB
  const torch::Tensor eye = torch::eye(n, result.gram.options()).unsqueeze(0);
  // Solves the (row-weighted) ridge problem; falls back per sample as the header says.
  const auto solve_rows = [&](const torch::Tensor& A_w, const torch::Tensor& s_w) {
    const torch::Tensor gram = torch::matmul(A_w.transpose(1, 2), A_w);
    const torch::Tensor rhs = torch::matmul(A_w.transpose(1, 2), s_w);  // (B, N, 1)
    const torch::Tensor trace = gram.diagonal(0, 1, 2).sum(1);         // (B)
    const auto solve = [&](double ridge) {
      const torch::Tensor lambda = ridge * trace / static_cast<double>(n) + FitRule::kLambdaFloor;
      const torch::Tensor system = gram + lambda.view({b, 1, 1}) * eye;
      auto [L, info] = torch::linalg_cholesky_ex(system);
      torch::Tensor singular;
      {
        // Condition number from the eigenvalues (no gradient needed to decide).
        torch::NoGradGuard no_grad;
        const torch::Tensor evals = torch::linalg_eigvalsh(system.detach());
        singular = info.ne(0) | (evals.select(1, 0) <= FitRule::kSingularRatio * evals.select(1, n - 1));
      }
      return std::make_pair(torch::cholesky_solve(rhs, L), singular);
    };
    auto [w, failed] = solve(options.ridge);
    const int64_t fallbacks = failed.sum().item<int64_t>();
    if (fallbacks > 0) {
      const torch::Tensor retry = solve(options.FallbackRidge()).first;
      w = torch::where(failed.view({b, 1, 1}), retry, w);
    }
    return std::make_pair(w, fallbacks);
  };
  auto [w, fallbacks] = solve_rows(A, s);
  result.fallbacks = fallbacks;
  // Iteratively reweighted least squares with the rule's Huber weights (common/fit_rule.h);
  // the weights are constants for the gradient (docs/design.md, "Robust fit"; the paper's
  // Eq. (4) is the plain problem, robust_iterations = 0).
  for (int it = 0; it < options.robust_iterations; ++it) {
    torch::Tensor sqrt_w;
    {
      torch::NoGradGuard no_grad;
      const torch::Tensor r = (s - torch::matmul(A, w)).abs().detach();
      const torch::Tensor delta = options.huber_relative * s.detach() + FitRule::kDeltaFloor;
      sqrt_w = (delta / r.clamp_min(FitRule::kResidualFloor)).clamp_max(1.0).sqrt();
    }
    std::tie(w, fallbacks) = solve_rows(A * sqrt_w, s * sqrt_w);
    result.fallbacks += fallbacks;
  }
  result.weights = w.squeeze(2);
  return result;
}

torch::Tensor CombineBases(const torch::Tensor& bases, const torch::Tensor& weights) {
  CheckShape(bases, {-1, -1, -1, -1}, "CombineBases bases");
  CheckShape(weights, {bases.size(0), bases.size(1)}, "CombineBases weights");
  return (bases * weights.to(bases.dtype()).view({bases.size(0), bases.size(1), 1, 1})).sum(1, true);
}

}  // namespace bbc
