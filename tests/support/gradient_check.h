#pragma once

// Central finite differences against autograd, for float64 checks of custom gradients.

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <functional>

namespace bbc::testing_support {

// Largest |analytic − numeric| / max(1, |numeric|) over every entry of `x` (float64, no grad
// required), where `f` maps x to a scalar tensor.
inline double MaxGradientError(const torch::Tensor& x, const std::function<torch::Tensor(const torch::Tensor&)>& f,
                               double h = 1e-6) {
  const torch::Tensor input = x.detach().clone().requires_grad_(true);
  f(input).backward();
  const torch::Tensor analytic = input.grad().defined() ? input.grad().clone() : torch::zeros_like(input);
  torch::NoGradGuard no_grad;
  double worst = 0;
  for (int64_t i = 0; i < input.numel(); ++i) {
    torch::Tensor plus = x.detach().clone(), minus = x.detach().clone();
    plus.view({-1})[i] += h;
    minus.view({-1})[i] -= h;
    const double numeric = (f(plus).item<double>() - f(minus).item<double>()) / (2 * h);
    worst = std::max(worst, std::abs(analytic.view({-1})[i].item<double>() - numeric) / std::max(1.0, std::abs(numeric)));
  }
  return worst;
}

}  // namespace bbc::testing_support
