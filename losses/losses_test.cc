#include "losses/losses.h"

#include <gtest/gtest.h>

#include "net/least_squares_fit.h"
#include "tests/support/gradient_check.h"

namespace bbc {
namespace {

torch::Tensor Gram(const torch::Tensor& A) { return torch::matmul(A.transpose(1, 2), A); }

TEST(BalanceLoss, ZeroForOrthonormalLargeForCollinear) {
  LossOptions options;
  torch::Tensor q = std::get<0>(torch::linalg_qr(torch::randn({1, 30, 4}, torch::kDouble)));
  EXPECT_LT(BalanceLoss(Gram(q), options).item<double>(), 1e-9);
  // Scaling all bases together keeps them balanced.
  EXPECT_LT(BalanceLoss(Gram(q * 7.0), options).item<double>(), 1e-9);
  torch::Tensor collinear = torch::randn({1, 30, 1}, torch::kDouble).repeat({1, 1, 4}) +
                            1e-4 * torch::randn({1, 30, 4}, torch::kDouble);
  EXPECT_GT(BalanceLoss(Gram(collinear), options).item<double>(), 10.0);
  // A zero basis: λmin is clamped, the loss is large but finite.
  torch::Tensor zero = torch::randn({1, 30, 4}, torch::kDouble);
  zero.index_put_({0, torch::indexing::Slice(), 3}, 0.0);
  const double clamped = BalanceLoss(Gram(zero), options).item<double>();
  EXPECT_TRUE(std::isfinite(clamped));
  EXPECT_NEAR(clamped, -std::log(options.balance_eps), 1e-6);
}

TEST(BalanceLoss, GradientMatchesCentralDifferences) {
  torch::manual_seed(5);
  LossOptions options;
  const torch::Tensor A = torch::randn({2, 12, 3}, torch::kDouble).requires_grad_(true);
  const auto objective = [&](const torch::Tensor& a) { return BalanceLoss(Gram(a), options); };
  EXPECT_LT(testing_support::MaxGradientError(A, objective), 1e-6);
}

TEST(ConfidenceLoss, MinimizerIsSqrtW0OverErrorMinusOne) {
  // L_c alone over C, per pixel: |e| C + w0 / (C + 1) → C* = √(w0/|e|) − 1 where |e| < w0, else 0.
  LossOptions options;
  const torch::Tensor errors = torch::tensor({0.001, 0.01, 0.05, 0.09, 0.2, 0.5}, torch::kDouble);
  const torch::Tensor gt = torch::full({1, 1, 1, 6}, 2.0, torch::kDouble);
  const torch::Tensor pred = gt - errors.view({1, 1, 1, 6});
  torch::Tensor c = torch::ones({1, 1, 1, 6}, torch::kDouble).requires_grad_(true);
  torch::optim::Adam adam({c}, torch::optim::AdamOptions(0.05));
  for (int step = 0; step < 4000; ++step) {
    adam.zero_grad();
    ConfidenceLoss(pred, gt, c, options).backward();
    adam.step();
    torch::NoGradGuard no_grad;
    c.clamp_(0.0);  // C ≥ 0, as the softplus head guarantees
  }
  for (int i = 0; i < 6; ++i) {
    const double e = errors[i].item<double>();
    const double expected = e < options.confidence_w0 ? std::sqrt(options.confidence_w0 / e) - 1 : 0.0;
    EXPECT_NEAR(c[0][0][0][i].item<double>(), expected, 0.02 * std::max(1.0, expected)) << "|e| = " << e;
  }
}

TEST(ConfidenceLoss, TheErrorScaleIsTheDepthOrTheBatchMedian) {
  // confidence_scale = depth: w0 × D_gt per pixel; batch: w0 × the median |e| (L_c in metres).
  const torch::Tensor gt = torch::tensor({1.0, 2.0, 4.0, 0.0}, torch::kDouble).view({1, 1, 2, 2});
  const torch::Tensor pred = torch::tensor({0.9, 2.4, 4.2, 3.0}, torch::kDouble).view({1, 1, 2, 2});
  const torch::Tensor conf = torch::tensor({0.5, 1.0, 2.0, 7.0}, torch::kDouble).view({1, 1, 2, 2});
  LossOptions o;
  const double w0 = o.confidence_w0;
  const auto expected = [&](const double scale[3]) {
    const double e[3] = {0.1, 0.4, 0.2}, c[3] = {0.5, 1.0, 2.0};
    double sum = 0;
    for (int k = 0; k < 3; ++k) sum += e[k] * c[k] + w0 * scale[k] / (c[k] + 1);
    return sum / 3;  // the mean over the three valid pixels
  };
  const double absolute[3] = {1, 1, 1}, depth[3] = {1, 2, 4}, median[3] = {0.2, 0.2, 0.2};
  EXPECT_NEAR(ConfidenceLoss(pred, gt, conf, o).item<double>(), expected(absolute), 1e-12);
  o.confidence_scale = "depth";
  EXPECT_NEAR(ConfidenceLoss(pred, gt, conf, o).item<double>(), expected(depth), 1e-12);
  o.confidence_scale = "batch";
  EXPECT_NEAR(ConfidenceLoss(pred, gt, conf, o).item<double>(), expected(median), 1e-12);
  o.confidence_scale = "relative";
  EXPECT_EQ(o.Validate(), "confidence_scale = 'relative': must be one of absolute, depth, batch");
}

TEST(DepthLoss, ReductionsAndValidity) {
  const torch::Tensor gt = torch::tensor({1.0, 2.0, 0.0, 4.0}).view({1, 1, 2, 2});
  const torch::Tensor pred = torch::tensor({1.5, 1.0, 9.0, 4.0}).view({1, 1, 2, 2});
  LossOptions o;
  // Errors on valid pixels: 0.5, 1.0, 0.0 (the 0 ground truth is ignored).
  EXPECT_NEAR(DepthLoss(pred, gt, o).item<float>(), 0.5, 1e-6);
  o.reduction = "sum";
  EXPECT_NEAR(DepthLoss(pred, gt, o).item<float>(), 1.5, 1e-6);
  o.depth_norm = "l2";
  EXPECT_NEAR(DepthLoss(pred, gt, o).item<float>(), 1.25, 1e-6);
  o.reduction = "norm";
  EXPECT_NEAR(DepthLoss(pred, gt, o).item<float>(), std::sqrt(1.25), 1e-5);
  o.reduction = "mean";
  EXPECT_NEAR(DepthLoss(pred, gt, o).item<float>(), 1.25 / 3, 1e-6);
}

TEST(ComputeLosses, WeightedSumAndDetachedError) {
  torch::manual_seed(6);
  const torch::Tensor gt = torch::rand({2, 1, 8, 8}) + 1;
  const torch::Tensor pred = (gt + 0.1 * torch::randn({2, 1, 8, 8})).requires_grad_(true);
  const torch::Tensor conf = torch::rand({2, 1, 8, 8}).requires_grad_(true);
  const torch::Tensor gram = Gram(torch::randn({2, 10, 4}, torch::kDouble));
  LossOptions o;
  const LossTerms t = ComputeLosses(pred, gt, conf, gram, o);
  EXPECT_NEAR(t.total.item<float>(),
              t.depth.item<float>() + 2.0f * t.confidence.item<float>() + 0.1f * t.balance.item<float>(), 1e-5);
  // With the error detached, L_c sends no gradient into the depth.
  ConfidenceLoss(pred, gt, conf, o).backward();
  EXPECT_FALSE(pred.grad().defined() && pred.grad().abs().sum().item<float>() > 0);
  EXPECT_GT(conf.grad().abs().sum().item<float>(), 0.0f);
  o.confidence_detach_error = false;
  ConfidenceLoss(pred, gt, conf, o).backward();
  EXPECT_GT(pred.grad().abs().sum().item<float>(), 0.0f);
  // The baseline: no confidence, no balance.
  o.balance_weight = 0;
  const LossTerms baseline = ComputeLosses(pred, gt, torch::Tensor(), gram, o);
  EXPECT_FLOAT_EQ(baseline.total.item<float>(), baseline.depth.item<float>());
}

// L_s: 0 when the ground truth lies in the bases' span (invalid pixels ignored), positive
// and with gradients into the bases when it does not, and added to the total by w_s only.
TEST(SpanLoss, ZeroInTheSpanPositiveOutsideAndWeightedIntoTheTotal) {
  torch::manual_seed(7);
  const torch::Tensor bases = torch::rand({2, 3, 8, 8}) + 0.5;
  torch::Tensor gt = 2.0 * bases.select(1, 0).unsqueeze(1) - 0.5 * bases.select(1, 2).unsqueeze(1);
  gt.index_put_({0, 0, 0, 0}, 0.0);  // no ground truth there
  LossOptions o;
  EXPECT_LT(SpanLoss(bases, gt, o).item<float>(), 1e-4f);
  const torch::Tensor off = (gt + 0.2 * torch::randn_like(gt)).clamp_min(0.1);
  const torch::Tensor b = bases.clone().requires_grad_(true);
  const torch::Tensor l = SpanLoss(b, off, o);
  EXPECT_GT(l.item<float>(), 0.01f);
  l.backward();
  EXPECT_GT(b.grad().abs().sum().item<float>(), 0.0f);
  const torch::Tensor pred = off + 0.1;
  const torch::Tensor gram = Gram(torch::randn({2, 10, 3}, torch::kDouble));
  o.confidence_weight = 0;
  o.balance_weight = 0;
  EXPECT_FLOAT_EQ(ComputeLosses(pred, off, torch::Tensor(), gram, o, bases).total.item<float>(),
                  ComputeLosses(pred, off, torch::Tensor(), gram, o).total.item<float>());  // w_s = 0
  o.span_weight = 0.5;
  const LossTerms t = ComputeLosses(pred, off, torch::Tensor(), gram, o, bases);
  EXPECT_NEAR(t.total.item<float>(), t.depth.item<float>() + 0.5f * t.span.item<float>(), 1e-6);
  EXPECT_GT(t.span.item<float>(), 0.01f);
}

TEST(LogCondition, MatchesTheEigenvalueRatio) {
  const torch::Tensor gram = torch::diag(torch::tensor({1.0, 10.0, 100.0}, torch::kDouble)).unsqueeze(0);
  EXPECT_NEAR(LogCondition(gram, LossOptions())[0].item<double>(), std::log(100.0), 1e-9);
}

}  // namespace
}  // namespace bbc
