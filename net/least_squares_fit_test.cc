#include "net/least_squares_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "common/check.h"
#include "runtime/basis_depth.h"
#include "tests/support/bases.h"
#include "tests/support/gradient_check.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

FitPoints Points(const torch::Tensor& depths, const torch::Tensor& mask) {
  return {torch::zeros(depths.sizes(), torch::kLong), depths, mask};
}

TEST(LeastSquaresFit, EqualsADirectEigenSolve) {
  torch::manual_seed(3);
  const int64_t b = 3, k = 20, n = 4;
  const torch::Tensor A = torch::randn({b, k, n}, torch::kDouble);
  const torch::Tensor s = torch::randn({b, k}, torch::kDouble);
  torch::Tensor mask = torch::ones({b, k}, torch::kDouble);
  mask.index_put_({1, torch::indexing::Slice(12, k)}, 0.0);  // sample 1 has K = 12
  FitOptions options;
  options.ridge = 1e-3;
  const FitResult fit = FitWeights(A, Points(s, mask), options);
  EXPECT_EQ(fit.fallbacks, 0);
  for (int64_t i = 0; i < b; ++i) {
    const int64_t valid = mask[i].sum().item<int64_t>();
    Eigen::MatrixXd M(valid, n);
    Eigen::VectorXd S(valid);
    for (int64_t r = 0; r < valid; ++r) {
      for (int64_t c = 0; c < n; ++c) M(r, c) = A[i][r][c].item<double>();
      S(r) = s[i][r].item<double>();
    }
    const Eigen::MatrixXd gram = M.transpose() * M;
    const double lambda = options.ridge * gram.trace() / n + 1e-12;
    const Eigen::VectorXd w =
        (gram + lambda * Eigen::MatrixXd::Identity(n, n)).ldlt().solve(M.transpose() * S);
    for (int64_t c = 0; c < n; ++c) EXPECT_NEAR(fit.weights[i][c].item<double>(), w(c), 1e-10);
  }
}

TEST(LeastSquaresFit, RobustIterationsResistAnOutlier) {
  torch::manual_seed(7);
  const int64_t k = 60, n = 3;
  const torch::Tensor A = torch::rand({1, k, n}, torch::kDouble) + 0.5;
  const torch::Tensor w_true = torch::tensor({1.0, 2.0, 0.5}, torch::kDouble);
  torch::Tensor s = torch::matmul(A[0], w_true).unsqueeze(0).clone();
  s.index_put_({0, 5}, s[0][5] * 1.5);  // one depth 50 % off, as the paper's noise
  const torch::Tensor mask = torch::ones({1, k}, torch::kDouble);
  FitOptions plain;
  FitOptions robust;
  robust.robust_iterations = 3;
  const double plain_error = (FitWeights(A, Points(s, mask), plain).weights[0] - w_true).norm().item<double>();
  const double robust_error = (FitWeights(A, Points(s, mask), robust).weights[0] - w_true).norm().item<double>();
  EXPECT_GT(plain_error, 1e-2) << "the outlier moves the plain fit";
  EXPECT_LT(robust_error, 0.2 * plain_error) << "Huber weights take most of it out";
  // Without outliers every weight stays 1: the robust fit is the plain one.
  const torch::Tensor exact = torch::matmul(A[0], w_true).unsqueeze(0);
  EXPECT_LT((FitWeights(A, Points(exact, mask), robust).weights[0] - w_true).abs().max().item<double>(), 1e-4);
}

TEST(LeastSquaresFit, GradientMatchesCentralDifferences) {
  torch::manual_seed(4);
  const int64_t b = 2, k = 9, n = 3;
  const torch::Tensor A = torch::randn({b, k, n}, torch::kDouble).requires_grad_(true);
  const torch::Tensor s = torch::randn({b, k}, torch::kDouble);
  torch::Tensor mask = torch::ones({b, k}, torch::kDouble);
  mask.index_put_({0, 8}, 0.0);
  const torch::Tensor c = torch::randn({b, n}, torch::kDouble);
  FitOptions options;
  options.ridge = 1e-4;
  const auto objective = [&](const torch::Tensor& bases) {
    return (FitWeights(bases, Points(s, mask), options).weights * c).sum();
  };
  EXPECT_LT(testing_support::MaxGradientError(A, objective), 1e-6);
  objective(A).backward();
  const torch::Tensor analytic = A.grad();
  // Masked points get no gradient.
  EXPECT_EQ(analytic[0][8].abs().sum().item<double>(), 0.0);
}

TEST(LeastSquaresFit, GatherAndCombine) {
  const torch::Tensor bases = torch::arange(2 * 3 * 4 * 5, torch::kFloat).view({2, 3, 4, 5});
  const torch::Tensor indices = torch::tensor({{0, 7}, {19, 6}}, torch::kLong);  // (y, x) = (1, 2) is 7
  const torch::Tensor at = GatherBases(bases, indices);
  ASSERT_EQ(at.sizes(), (std::vector<int64_t>{2, 2, 3}));
  EXPECT_EQ(at[0][1][2].item<float>(), bases[0][2][1][2].item<float>());
  EXPECT_EQ(at[1][0][1].item<float>(), bases[1][1][3][4].item<float>());
  const torch::Tensor depth = CombineBases(bases, torch::tensor({{1.0, 0.0, 2.0}, {0.5, 0.5, 0.0}}, torch::kDouble));
  EXPECT_EQ(depth.sizes(), (std::vector<int64_t>{2, 1, 4, 5}));
  EXPECT_FLOAT_EQ(depth[0][0][1][2].item<float>(), bases[0][0][1][2].item<float>() + 2 * bases[0][2][1][2].item<float>());
  EXPECT_TRUE(ThrowsErrorWith(
      [&] {
        GatherBases(bases, torch::tensor({{0, 20}, {0, 0}}, torch::kLong));
      },
      "fit point index outside the image"));
}

TEST(LeastSquaresFit, UnderdeterminedIsRidgeOrAClearError) {
  const torch::Tensor A = torch::randn({2, 3, 4}, torch::kDouble);
  const torch::Tensor s = torch::randn({2, 3}, torch::kDouble);
  const torch::Tensor mask = torch::ones({2, 3}, torch::kDouble);
  FitOptions options;
  const FitResult ridge = FitWeights(A, Points(s, mask), options);
  EXPECT_TRUE(torch::isfinite(ridge.weights).all().item<bool>());
  // The ridge solution still fits the 3 points almost exactly.
  const torch::Tensor residual = torch::matmul(A, ridge.weights.unsqueeze(2)).squeeze(2) - s;
  EXPECT_LT(residual.abs().max().item<double>(), 1e-3);
  options.underdetermined = "error";
  try {
    FitWeights(A, Points(s, mask), options);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "fit: sample 0 has K = 3 fit points < N = 4 bases (fit.underdetermined = error)");
  }
  // Without ridge the system is singular; the fallback ridge is close to the minimum-norm
  // solution.
  options.underdetermined = "ridge";
  options.ridge = 0.0;
  const FitResult pinv = FitWeights(A, Points(s, mask), options);
  EXPECT_EQ(pinv.fallbacks, 2);
  EXPECT_TRUE(torch::isfinite(pinv.weights).all().item<bool>());
  const torch::Tensor exact = torch::linalg_pinv(A[0]).matmul(s[0]);
  EXPECT_LT((pinv.weights[0] - exact).abs().max().item<double>(), 1e-4);
}

TEST(LeastSquaresFit, DegenerateInputsStayFinite) {
  FitOptions options;
  const int64_t k = 6, n = 4;
  torch::Tensor A = torch::randn({4, k, n}, torch::kDouble);
  torch::Tensor s = torch::rand({4, k}, torch::kDouble) + 1;
  torch::Tensor mask = torch::ones({4, k}, torch::kDouble);
  mask.index_put_({0, torch::indexing::Slice(n, k)}, 0.0);      // K = N
  A.index_put_({1, torch::indexing::Slice(1, k)}, A[1][0]);      // every point repeated
  A.index_put_({2, torch::indexing::Slice(), 2}, 0.0);           // a zero basis
  s.index_put_({3}, 0.0);                                        // all-zero sparse depth
  A.requires_grad_(true);
  const FitResult fit = FitWeights(A, Points(s, mask), options);
  EXPECT_TRUE(torch::isfinite(fit.weights).all().item<bool>());
  fit.weights.sum().backward();
  EXPECT_TRUE(torch::isfinite(A.grad()).all().item<bool>());
  // K = N: the points are interpolated.
  const torch::Tensor r0 = torch::matmul(A[0].slice(0, 0, n), fit.weights[0]) - s[0].slice(0, 0, n);
  EXPECT_LT(r0.abs().max().item<double>(), 1e-3);
  EXPECT_LT(fit.weights[3].abs().max().item<double>(), 1e-12) << "zero depths, zero weights";
  // No points at all: zero weights, not NaN.
  const FitResult none = FitWeights(A.detach(), Points(s, torch::zeros({4, k}, torch::kDouble)), options);
  EXPECT_TRUE(torch::isfinite(none.weights).all().item<bool>());
}

// One rule (common/fit_rule.h): the training layer and the runtime's FitWeights fit the same
// bases and points to the same weights — plain, robust, underdetermined (ridge and the
// fallback of a singular system) — and refuse K < N alike with underdetermined = error.
TEST(LeastSquaresFit, TheRuntimeFitGivesTheTrainingWeights) {
  const int w = 40, h = 30;
  const BasisDepth bd = testing_support::BumpBases(w, h, 0.3, 0.6);
  const int n = bd.num_bases();
  torch::Tensor bases = torch::empty({1, n, h, w}, torch::kFloat);
  for (int i = 0; i < n; ++i) {
    bases[0][i].copy_(torch::from_blob(const_cast<float*>(bd.bases[i].ptr<float>()), {h, w}, torch::kFloat));
  }
  Eigen::VectorXd truth(n);
  truth << 2.0, 0.6, -0.4, 0.9;
  const cv::Mat depth = bd.Depth(truth);
  std::mt19937 rng(5);
  const auto points_of = [&](int count, int outliers) {
    std::vector<SparseDepthPoint> points;
    for (int k = 0; k < count; ++k) {
      const int x = static_cast<int>(rng() % w), y = static_cast<int>(rng() % h);
      points.push_back({static_cast<float>(x), static_cast<float>(y), depth.at<float>(y, x) * (k < outliers ? 1.4f : 1.0f)});
    }
    return points;
  };
  const auto training_fit = [&](const std::vector<SparseDepthPoint>& points, const FitRule& rule) {
    const int64_t k = static_cast<int64_t>(points.size());
    torch::Tensor indices = torch::empty({1, k}, torch::kLong), depths = torch::empty({1, k}, torch::kFloat);
    for (int64_t i = 0; i < k; ++i) {
      indices[0][i] = static_cast<int64_t>(points[i].v) * w + static_cast<int64_t>(points[i].u);
      depths[0][i] = points[i].depth;
    }
    const FitPoints fit_points{indices, depths, torch::ones({1, k}, torch::kFloat)};
    const torch::Tensor weights = FitWeights(GatherBases(bases, indices), fit_points, rule).weights[0].contiguous();
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(weights.data_ptr<double>(), n));
  };
  struct Case {
    const char* name;
    int points, outliers;
    double ridge;
    int robust_iterations;
    double tolerance;
  };
  for (const Case& c : {Case{"plain", 60, 0, 1e-6, 0, 1e-9}, Case{"ridge", 60, 0, 1e-2, 0, 1e-9},
                        Case{"robust", 80, 12, 1e-6, 4, 1e-8}, Case{"K < N, ridge", 3, 0, 1e-6, 0, 1e-6},
                        Case{"K < N, singular: fallback ridge", 3, 0, 0.0, 0, 1e-6}}) {
    const std::vector<SparseDepthPoint> points = points_of(c.points, c.outliers);
    WeightFitOptions rule;
    rule.ridge = c.ridge;
    rule.robust_iterations = c.robust_iterations;
    const Eigen::VectorXd trained = training_fit(points, rule);
    const Eigen::VectorXd runtime = FitWeights(bd, points, rule).weights;
    EXPECT_LT((trained - runtime).norm(), c.tolerance * std::max(1.0, trained.norm()))
        << c.name << ": training " << trained.transpose() << ", runtime " << runtime.transpose();
    if (c.outliers > 0) {  // the robust rule matters here: the plain fit is far off
      WeightFitOptions plain = rule;
      plain.robust_iterations = 0;
      EXPECT_GT((FitWeights(bd, points, plain).weights - runtime).norm(), 100 * c.tolerance) << c.name;
      EXPECT_LT((runtime - truth).norm(), 0.5 * (FitWeights(bd, points, plain).weights - truth).norm()) << c.name;
    }
  }
  WeightFitOptions refuse;
  refuse.underdetermined = "error";
  const std::vector<SparseDepthPoint> few = points_of(3, 0);
  EXPECT_TRUE(ThrowsErrorWith([&] { training_fit(few, refuse); }, "fit.underdetermined = error"));
  EXPECT_TRUE(ThrowsErrorWith([&] { FitWeights(bd, few, refuse); }, "fit.underdetermined = error"));
}

}  // namespace
}  // namespace bbc
