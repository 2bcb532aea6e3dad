#include "losses/losses.h"

#include "common/check.h"
#include "common/depth_metrics.h"
#include "net/bbcnet.h"
#include "net/least_squares_fit.h"
#include "net/tensor_check.h"

namespace bbc {
namespace {

// Reduces per-pixel values `v` (B, 1, H, W) over the valid mask by options.reduction.
torch::Tensor Reduce(const torch::Tensor& v, const torch::Tensor& valid, const LossOptions& options,
                     bool squared) {
  const torch::Tensor masked = v * valid;
  const torch::Tensor per_sample_sum = masked.flatten(1).sum(1);
  if (options.reduction == "mean") return masked.sum() / valid.sum().clamp_min(1.0);
  if (options.reduction == "sum") return per_sample_sum.mean();
  // "norm": ‖e‖ of each sample's residual vector.
  return (squared ? (per_sample_sum + 1e-12).sqrt() : per_sample_sum).mean();
}

}  // namespace

torch::Tensor DepthLoss(const torch::Tensor& pred, const torch::Tensor& gt, const LossOptions& options) {
  CheckShape(pred, {-1, 1, -1, -1}, "DepthLoss pred");
  CheckShape(gt, {pred.size(0), 1, pred.size(2), pred.size(3)}, "DepthLoss gt");
  const torch::Tensor valid = (gt > kMinValidDepth).to(pred.dtype());
  const torch::Tensor e = gt - pred;
  const bool l2 = options.depth_norm == "l2";
  return Reduce(l2 ? e * e : e.abs(), valid, options, l2);
}

torch::Tensor ConfidenceLoss(const torch::Tensor& pred, const torch::Tensor& gt,
                             const torch::Tensor& confidence, const LossOptions& options) {
  CheckShape(confidence, {pred.size(0), 1, pred.size(2), pred.size(3)}, "ConfidenceLoss confidence");
  const torch::Tensor valid = (gt > kMinValidDepth).to(pred.dtype());
  torch::Tensor e = (gt - pred).abs();
  if (options.confidence_detach_error) e = e.detach();
  // w0 in metres: absolute, or relative to the pixel's depth, or to the batch's median error (a
  // constant of the step). The loss keeps the unit of L_d, so its weight means the same.
  torch::Tensor w0 = torch::full({}, options.confidence_w0, e.options());
  if (options.confidence_scale == "depth") {
    w0 = options.confidence_w0 * gt;
  } else if (options.confidence_scale == "batch") {
    const torch::Tensor valid_e = e.detach().masked_select(valid > 0);
    if (valid_e.numel() > 0) w0 = options.confidence_w0 * valid_e.median().clamp_min(1e-6);
  }
  const torch::Tensor per_pixel = e * confidence + w0 / (confidence + 1.0);
  // L_c is an L1 term by definition; "norm" reduces like "sum".
  LossOptions l1 = options;
  if (l1.reduction == "norm") l1.reduction = "sum";
  return Reduce(per_pixel, valid, l1, false);
}

namespace {
std::pair<torch::Tensor, torch::Tensor> Extremes(const torch::Tensor& gram, const LossOptions& options) {
  CheckShape(gram, {-1, -1, -1}, "BalanceLoss gram");
  const torch::Tensor evals = torch::linalg_eigvalsh(gram);  // ascending
  const torch::Tensor lmax = evals.select(1, evals.size(1) - 1).clamp_min(1e-12);
  const torch::Tensor floor = torch::maximum(lmax.detach() * options.balance_eps,
                                             torch::full_like(lmax, 1e-12));
  const torch::Tensor lmin = torch::maximum(evals.select(1, 0), floor);
  return {lmax, lmin};
}
}  // namespace

torch::Tensor BalanceLoss(const torch::Tensor& gram, const LossOptions& options) {
  auto [lmax, lmin] = Extremes(gram, options);
  return (lmax.log() - lmin.log()).mean();
}

torch::Tensor LogCondition(const torch::Tensor& gram, const LossOptions& options) {
  torch::NoGradGuard no_grad;
  auto [lmax, lmin] = Extremes(gram.detach(), options);
  return lmax.log() - lmin.log();
}

torch::Tensor SpanLoss(const torch::Tensor& bases, const torch::Tensor& gt, const LossOptions& options) {
  CheckShape(bases, {-1, -1, -1, -1}, "SpanLoss bases");
  CheckShape(gt, {bases.size(0), 1, bases.size(2), bases.size(3)}, "SpanLoss gt");
  // Every pixel a fit point, the valid ones unmasked: the sparse fit's own layer and rule
  // (common/fit_rule.h: the relative ridge, its floor, the fallback of a singular sample).
  const FitPoints all = {torch::Tensor(), gt.flatten(1), (gt > kMinValidDepth).to(gt.dtype()).flatten(1)};
  FitOptions rule;
  rule.ridge = options.span_ridge;
  const FitResult best = FitWeights(bases.flatten(2).transpose(1, 2), all, rule);  // (B, P, N) at the points
  return DepthLoss(CombineBases(bases, best.weights), gt, options);
}

LossTerms ComputeLosses(const torch::Tensor& pred, const torch::Tensor& gt,
                        const torch::Tensor& confidence, const torch::Tensor& gram,
                        const LossOptions& options, const torch::Tensor& bases) {
  LossTerms t;
  t.depth = DepthLoss(pred, gt, options);
  const torch::Tensor zero = torch::zeros({}, pred.options());
  t.confidence = confidence.defined() && options.confidence_weight > 0
                     ? ConfidenceLoss(pred, gt, confidence, options)
                     : zero;
  t.balance = options.balance_weight > 0 ? BalanceLoss(gram, options).to(pred.dtype()) : zero;
  t.span = options.span_weight > 0 && bases.defined() ? SpanLoss(bases, gt, options) : zero;
  t.total = t.depth + options.confidence_weight * t.confidence + options.balance_weight * t.balance;
  if (options.span_weight > 0) t.total = t.total + options.span_weight * t.span;
  return t;
}

}  // namespace bbc
