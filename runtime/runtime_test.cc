// The runtime without any model file: basis sampling and its gradients (plain and interleaved),
// the weight fit (ridge, confidence gating, Huber) and the inference worker's queue, results,
// errors and shutdown.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <atomic>
#include <cmath>
#include <chrono>
#include <random>
#include <thread>

#include "common/check.h"
#include "runtime/basis_depth.h"
#include "runtime/inference_worker.h"
#include "runtime/sparse_text.h"
#include "tests/support/bases.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

// Bases 1, x/W, y/H and a smooth bump: any depth of that span is representable; with
// `confidence`, the left half is unconfident.
BasisDepth MakeBases(int w, int h, bool confidence) {
  return testing_support::BumpBases(w, h, 0.5, 0.5, confidence ? 0.5 : 0.0);
}

std::vector<SparseDepthPoint> PointsOf(const cv::Mat& depth, int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0, depth.cols - 1), v(0, depth.rows - 1);
  std::vector<SparseDepthPoint> points;
  for (int i = 0; i < n; ++i) {
    const float x = std::round(u(rng)), y = std::round(v(rng));
    points.push_back({x, y, depth.at<float>(static_cast<int>(y), static_cast<int>(x))});
  }
  return points;
}

// ---- BasisDepth::SampleWithGradient and its interleaved copy (the SLAM factors' sampling) ----

namespace gradient {

constexpr int kWidth = 64, kHeight = 48;

BasisDepth MakeBases(double bump_x, double bump_y) { return testing_support::BumpBases(kWidth, kHeight, bump_x, bump_y); }

double Uniform(std::mt19937_64& rng, double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }

TEST(BasisDepthGradient, MatchesFiniteDifferencesOfSample) {
  const BasisDepth bd = MakeBases(0.4, 0.6);
  std::mt19937_64 rng(1);
  const double h = 1e-4;
  for (int trial = 0; trial < 200; ++trial) {
    double u = Uniform(rng, 0, kWidth - 1), v = Uniform(rng, 0, kHeight - 1);
    // Keep the ±h stencil inside one bilinear cell, where the interpolant is smooth.
    u = std::floor(u) + 0.1 + 0.8 * (u - std::floor(u));
    v = std::floor(v) + 0.1 + 0.8 * (v - std::floor(v));
    if (u > kWidth - 1 || v > kHeight - 1) continue;
    double values[4], d_du[4], d_dv[4], sample[4], up[4], um[4], vp[4], vm[4];
    ASSERT_TRUE(bd.SampleWithGradient(u, v, values, d_du, d_dv));
    ASSERT_TRUE(bd.Sample(u, v, sample) && bd.Sample(u + h, v, up) && bd.Sample(u - h, v, um) &&
                bd.Sample(u, v + h, vp) && bd.Sample(u, v - h, vm));
    for (int i = 0; i < 4; ++i) {
      EXPECT_EQ(values[i], sample[i]);
      EXPECT_NEAR(d_du[i], (up[i] - um[i]) / (2 * h), 1e-8) << "basis " << i << " at " << u << ", " << v;
      EXPECT_NEAR(d_dv[i], (vp[i] - vm[i]) / (2 * h), 1e-8) << "basis " << i << " at " << u << ", " << v;
    }
    EXPECT_NEAR(d_du[1], 1.0 / kWidth, 1e-7);  // the linear bases have exact gradients
    EXPECT_NEAR(d_dv[2], 1.0 / kHeight, 1e-7);
    EXPECT_NEAR(d_dv[1], 0.0, 1e-7);
  }
}

TEST(BasisDepthGradient, BorderIsOneSidedAndOutsideFails) {
  const BasisDepth bd = MakeBases(0.9, 0.9);
  double values[4], d_du[4], d_dv[4], sample[4], left[4], above[4];
  const double u = kWidth - 1, v = kHeight - 1, h = 1e-4;
  ASSERT_TRUE(bd.SampleWithGradient(u, v, values, d_du, d_dv));
  ASSERT_TRUE(bd.Sample(u, v, sample) && bd.Sample(u - h, v, left) && bd.Sample(u, v - h, above));
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(values[i], sample[i]);
    EXPECT_NEAR(d_du[i], (sample[i] - left[i]) / h, 1e-7);
    EXPECT_NEAR(d_dv[i], (sample[i] - above[i]) / h, 1e-7);
  }
  ASSERT_TRUE(bd.SampleWithGradient(0, 0, values, d_du, d_dv));
  EXPECT_NEAR(d_du[1], 1.0 / kWidth, 1e-7);
  EXPECT_FALSE(bd.SampleWithGradient(kWidth - 1 + 1e-9, 3, values, d_du, d_dv));
  EXPECT_FALSE(bd.SampleWithGradient(3, -1e-9, values, d_du, d_dv));
  EXPECT_FALSE(bd.SampleWithGradient(std::nan(""), 3, values, d_du, d_dv));
  EXPECT_FALSE(BasisDepth().SampleWithGradient(0, 0, values, d_du, d_dv));
}

TEST(InterleavedBases, SamplesEqualBasisDepthBitForBit) {
  const BasisDepth bd = MakeBases(0.4, 0.6);
  const InterleavedBases interleaved(bd);
  EXPECT_EQ(interleaved.num_bases(), 4);
  EXPECT_EQ(interleaved.size(), bd.size());
  std::mt19937_64 rng(31);
  std::vector<Eigen::Vector2d> points = {{0, 0}, {kWidth - 1, kHeight - 1}, {kWidth - 1, 3.5}, {7.0, kHeight - 1}, {12, 9}};
  for (int k = 0; k < 200; ++k) points.emplace_back(Uniform(rng, 0, kWidth - 1), Uniform(rng, 0, kHeight - 1));
  for (const Eigen::Vector2d& p : points) {
    Eigen::Vector4d a, a_du, a_dv, b, b_du, b_dv;
    ASSERT_TRUE(bd.SampleWithGradient(p.x(), p.y(), a.data(), a_du.data(), a_dv.data()));
    ASSERT_TRUE(interleaved.SampleWithGradient(p.x(), p.y(), b.data(), b_du.data(), b_dv.data()));
    EXPECT_TRUE(a == b && a_du == b_du && a_dv == b_dv) << p.transpose();
  }
  Eigen::Vector4d v, du, dv;
  EXPECT_FALSE(interleaved.SampleWithGradient(-0.01, 3, v.data(), du.data(), dv.data()));
  EXPECT_FALSE(interleaved.SampleWithGradient(3, kHeight - 0.99, v.data(), du.data(), dv.data()));
  InterleavedBases::Cell cell;
  EXPECT_FALSE(interleaved.Locate(std::nan(""), 3, &cell));
}

}  // namespace gradient

TEST(BasisDepth, BilinearSampleAndBorder) {
  const BasisDepth bd = MakeBases(40, 30, false);
  double v[4];
  ASSERT_TRUE(bd.Sample(10.25, 7.5, v));
  EXPECT_NEAR(v[0], 1.0, 1e-6);
  EXPECT_NEAR(v[1], 10.25 / 40, 1e-6);  // linear bases are sampled exactly
  EXPECT_NEAR(v[2], 7.5 / 30, 1e-6);
  EXPECT_TRUE(bd.Sample(39.0, 29.0, v));
  EXPECT_FALSE(bd.Sample(39.01, 5, v));
  EXPECT_FALSE(bd.Sample(-0.01, 5, v));
  EXPECT_TRUE(std::isinf(bd.SampleConfidence(3, 3)));  // no confidence head
}

TEST(BasisDepth, FitRecoversWeightsAndDepth) {
  const BasisDepth bd = MakeBases(64, 48, false);
  Eigen::VectorXd w(4);
  w << 2.0, 0.5, -0.3, 0.8;
  const cv::Mat depth = bd.Depth(w);
  const WeightFit fit = FitWeights(bd, PointsOf(depth, 50, 1), {});
  EXPECT_EQ(fit.used, 50);
  EXPECT_LT((fit.weights - w).norm(), 1e-4);
  EXPECT_LT(fit.rms, 1e-4);
  EXPECT_LT(cv::norm(bd.Depth(fit.weights), depth, cv::NORM_INF), 1e-3);
  EXPECT_TRUE(ThrowsErrorWith([&] { bd.Depth(Eigen::VectorXd(3)); }, "BasisDepth::Depth: one weight per basis"));
}

TEST(BasisDepth, HuberResistsOutliers) {
  const BasisDepth bd = MakeBases(64, 48, false);
  Eigen::VectorXd w(4);
  w << 2.0, 0.5, -0.3, 0.8;
  std::vector<SparseDepthPoint> points = PointsOf(bd.Depth(w), 100, 2);
  for (int i = 0; i < 10; ++i) points[i].depth *= 1.5f;  // 10 % gross outliers
  WeightFitOptions huber;
  huber.robust_iterations = 9;
  huber.huber_relative = 0.02;
  const double plain = (FitWeights(bd, points, {}).weights - w).norm();
  const double robust = (FitWeights(bd, points, huber).weights - w).norm();
  EXPECT_LT(robust, 0.25 * plain) << "plain " << plain << " huber " << robust;
}

TEST(BasisDepth, ConfidenceGatingDropsPoints) {
  const BasisDepth bd = MakeBases(64, 48, true);
  Eigen::VectorXd w(4);
  w << 2.0, 0.5, -0.3, 0.8;
  std::vector<SparseDepthPoint> points = PointsOf(bd.Depth(w), 200, 3);
  for (auto& p : points) {
    if (p.u < 32) p.depth += 1.0f;  // the unconfident half is wrong
  }
  WeightFitOptions gated;
  gated.min_confidence = 0.5;
  const WeightFit fit = FitWeights(bd, points, gated);
  EXPECT_GT(fit.dropped, 50);
  EXPECT_EQ(fit.used + fit.dropped, 200);
  EXPECT_LT((fit.weights - w).norm(), 1e-3);
  const cv::Mat mask = bd.ConfidenceMask(0.5);
  EXPECT_EQ(mask.at<uint8_t>(10, 5), 0);
  EXPECT_EQ(mask.at<uint8_t>(10, 50), 255);
}

TEST(BasisDepth, DegenerateFitsAreCleanErrorsOrFinite) {
  const BasisDepth bd = MakeBases(32, 24, false);
  EXPECT_TRUE(ThrowsErrorWith([&] { FitWeights(bd, {}); }, "FitWeights: no usable sparse depth point (0 given: 0 with a depth"));
  EXPECT_TRUE(ThrowsErrorWith(
      [&] {
        FitWeights(bd, {{-5, 3, 1.0f}, {4, 4, std::nanf("")}, {5, 5, 0.0f}});
      },
      "FitWeights: no usable sparse depth point (3 given: 2 with a depth that is not positive and finite, 1 outside the "
      "image, 0 where the bases are not finite, 0 below the confidence threshold 0)"));
  // Bases that are not finite (a network's NaN output) are said to be so, not "outside".
  BasisDepth nan = bd;
  nan.bases[0] = bd.bases[0].clone();
  nan.bases[0].setTo(std::nanf(""));
  EXPECT_TRUE(ThrowsErrorWith([&] { FitWeights(nan, {{10, 10, 2.0f}, {20, 12, 2.5f}}); },
                              "2 given: 0 with a depth that is not positive and finite, 0 outside the image, 2 where the bases are not finite"));
  // Fewer points than bases: the ridge solution, finite.
  const WeightFit few = FitWeights(bd, {{10, 10, 2.0f}, {20, 12, 2.5f}});
  EXPECT_TRUE(few.weights.allFinite());
  EXPECT_LT(few.rms, 0.05);
  // A zero basis.
  BasisDepth zero = bd;
  zero.bases[3].setTo(0);
  EXPECT_TRUE(FitWeights(zero, PointsOf(bd.bases[0], 20, 4)).weights.allFinite());
}

TEST(BasisDepth, SparsePointsFromMap) {
  cv::Mat m(10, 12, CV_32FC1, cv::Scalar(0));
  m.at<float>(2, 3) = 1.5f;
  m.at<float>(9, 11) = 4.0f;
  const auto points = SparsePointsFromMap(m);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[1].u, 11);
  EXPECT_EQ(points[1].v, 9);
  EXPECT_EQ(points[1].depth, 4.0f);
}

// A predictor without a model: bases are the image and the sparse map, and it fails on
// demand; it can be slowed down to fill the queue.
class FakePredictor : public Predictor {
 public:
  explicit FakePredictor(std::atomic<int>* delay_ms) : delay_ms_(delay_ms) {
    info_.backend = "fake";
    info_.num_bases = 2;
    info_.stride = 4;
  }

 protected:
  void Run(const cv::Mat& image, const cv::Mat& sparse, const cv::Mat&, BasisDepth* out) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms_->load()));
    if (image.at<float>(0, 0) == 13.0f) throw Error("fake failure");
    out->bases = {image.clone(), sparse.clone()};
  }
  std::atomic<int>* delay_ms_;
};

cv::Mat Gray(uint8_t value) { return cv::Mat(6, 10, CV_8UC1, cv::Scalar(value)); }
cv::Mat Sparse() {
  cv::Mat s(6, 10, CV_32FC1, cv::Scalar(0));
  s.at<float>(1, 1) = 2.0f;
  return s;
}

TEST(InferenceWorker, ThousandSubmissionsInAnyCollectionOrder) {
  std::atomic<int> delay{0};
  InferenceWorker worker(std::make_unique<FakePredictor>(&delay), 3);
  for (int64_t id = 0; id < 1000; ++id) worker.Submit(id, Gray(static_cast<uint8_t>(id % 200 + 20)), Sparse());
  // Collect in reverse: results are keyed by id, not by order.
  for (int64_t id = 999; id >= 0; --id) {
    const BasisDepth r = worker.Wait(id);
    ASSERT_EQ(r.size(), cv::Size(10, 6));  // padded to 12×8 inside, cropped back
    ASSERT_EQ(r.bases[0].at<float>(5, 9), static_cast<float>(id % 200 + 20));
  }
  EXPECT_EQ(worker.Outstanding(), 0u);
  EXPECT_TRUE(ThrowsErrorWith([&] { worker.Wait(5); },
                              "InferenceWorker: unknown or already collected keyframe 5"));  // already collected
}

TEST(InferenceWorker, ErrorsReachTheCallerAndTheWorkerGoesOn) {
  std::atomic<int> delay{0};
  InferenceWorker worker(std::make_unique<FakePredictor>(&delay), 2);
  worker.Submit(1, Gray(13), Sparse());
  worker.Submit(2, Gray(40), Sparse());
  worker.Submit(3, Gray(40), cv::Mat(6, 10, CV_32FC1, cv::Scalar(0)));  // no point: Predict refuses
  EXPECT_TRUE(ThrowsErrorWith([&] { worker.Wait(1); }, "fake failure"));
  EXPECT_EQ(worker.Wait(2).bases[0].at<float>(0, 0), 40.0f);
  EXPECT_TRUE(ThrowsErrorWith([&] { worker.Wait(3); }, "Predict: the sparse depth has no points"));
  // A collected id may be used again; a pending one may not.
  worker.Submit(2, Gray(41), Sparse());
  EXPECT_TRUE(ThrowsErrorWith([&] { worker.Submit(2, Gray(42), Sparse()); },
                              "InferenceWorker: keyframe 2 is already submitted"));
  EXPECT_EQ(worker.Wait(2).bases[0].at<float>(0, 0), 41.0f);
}

TEST(InferenceWorker, BoundedQueueDuplicateIdsAndShutdown) {
  std::atomic<int> delay{200};
  auto worker = std::make_unique<InferenceWorker>(std::make_unique<FakePredictor>(&delay), 2);
  worker->Submit(0, Gray(30), Sparse());
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // 0 is running
  EXPECT_TRUE(worker->TrySubmit(1, Gray(30), Sparse()));
  EXPECT_TRUE(worker->TrySubmit(2, Gray(30), Sparse()));
  EXPECT_FALSE(worker->TrySubmit(3, Gray(30), Sparse()));  // full
  EXPECT_TRUE(ThrowsErrorWith([&] { worker->Submit(1, Gray(30), Sparse()); },
                              "InferenceWorker: keyframe 1 is already submitted"));
  EXPECT_FALSE(worker->Poll(2).has_value());
  worker->Shutdown();  // 0 finishes; 1 and 2 are dropped
  EXPECT_NO_THROW(worker->Wait(0));
  EXPECT_TRUE(ThrowsErrorWith([&] { worker->Wait(1); }, "InferenceWorker: shut down before keyframe 1 ran"));
  EXPECT_TRUE(ThrowsErrorWith([&] { worker->Wait(2); }, "InferenceWorker: shut down before keyframe 2 ran"));
  EXPECT_TRUE(
      ThrowsErrorWith([&] { worker->Submit(9, Gray(30), Sparse()); }, "InferenceWorker: Submit after Shutdown"));
  worker.reset();  // a second shutdown in the destructor is harmless
}


// The sparse point text of `bbc infer --sparse` (runtime/sparse_text.h; fuzzed by
// fuzz_sparse_text, docs/reliability.md).
// The engine is checked before the file is read (the file here does not exist).
TEST(Predictor, UnknownEngineIsOneError) {
  EXPECT_TRUE(ThrowsErrorWith([] { Predictor::Open("/nonexistent/model.onnx", "cuda"); },
                              "engine = \"cuda\": must be auto, opencv-dnn or xnnpack"));
  EXPECT_TRUE(ThrowsErrorWith([] { Predictor::Open("/nonexistent/model.onnx", "xnnpack"); }, "/nonexistent/model.onnx"));
}

TEST(SparseText, ReadsPointsAndNamesTheBadLine) {
  const auto points = ParseSparseText("# u v depth\n10 20 1.5\n\n  30.5 40.25 2.75 # note\r\n", "p.txt");
  ASSERT_EQ(points.size(), 2u);
  EXPECT_FLOAT_EQ(points[1].u, 30.5f);
  EXPECT_FLOAT_EQ(points[1].depth, 2.75f);
  const auto error_of = [](const std::string& text) {
    try {
      ParseSparseText(text, "p.txt");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of("1 2 3\n1 2\n"), "p.txt:2: expected 'u v depth', got '1 2'");
  EXPECT_EQ(error_of("1 2 3 4\n"), "p.txt:1: expected 'u v depth', got '1 2 3 4'");
  EXPECT_EQ(error_of("1 2 -1\n"), "p.txt:1: '1 2 -1': coordinates must be finite and the depth > 0");
  EXPECT_EQ(error_of("1 2 3\nnan 2 1\n"), "p.txt:2: 'nan 2 1': coordinates must be finite and the depth > 0");
  EXPECT_EQ(error_of("1 2 1e999\n"), "p.txt:1: '1 2 1e999': coordinates must be finite and the depth > 0");
  EXPECT_EQ(error_of("1 2 3x\n"), "p.txt:1: expected 'u v depth', got '1 2 3x'");
  EXPECT_EQ(error_of(std::string("1 2\0 3\n", 7)), "p.txt:1: expected 'u v depth', got '1 2\\x00 3'");
  EXPECT_TRUE(ThrowsErrorWith([&] { ReadSparseText(testing::TempDir() + "/no_such_points.txt"); },
                              "no_such_points.txt: cannot open sparse point file"));
}

}  // namespace
}  // namespace bbc
