#include "net/bbcnet.h"

#include <gtest/gtest.h>

#include "common/check.h"
#include "common/config.h"
#include "tests/support/test_support.h"
#include "train/project_config.h"

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

NetOptions Tiny() {
  ProjectConfig config;
  LoadOptions(std::string(BBC_SOURCE_DIR) + "/configs/tiny.yaml", {}, config);
  return config.net;
}

TEST(BBCNet, PaperScaleParameterCount) {
  const BBCNet net(NetOptions{});
  const double millions = net->NumParameters() / 1e6;
  // The paper reports 28.59 M.
  EXPECT_NEAR(millions, 28.59, 0.05 * 28.59) << millions << " M";
}

TEST(BBCNet, TinyIsSmall) {
  const BBCNet net(Tiny());
  EXPECT_LE(net->NumParameters(), 1000000);
  EXPECT_GT(net->NumParameters(), 100000);
}

TEST(BBCNet, OutputShapesForAlignedAndUnalignedSizes) {
  torch::manual_seed(0);
  BBCNet net(Tiny());
  net->eval();
  torch::NoGradGuard no_grad;
  for (auto [h, w] : {std::pair{64, 80}, std::pair{50, 70}, std::pair{57, 76}}) {
    const torch::Tensor gray = torch::rand({2, 1, h, w}) * 255;
    const torch::Tensor sparse = (torch::rand({2, 1, h, w}) > 0.98).to(torch::kFloat) * 3.0;
    const BBCNetOutput out = net->forward(gray, sparse);
    EXPECT_EQ(out.bases.sizes(), (std::vector<int64_t>{2, 4, h, w}));
    ASSERT_TRUE(out.confidence.defined());
    EXPECT_EQ(out.confidence.sizes(), (std::vector<int64_t>{2, 1, h, w}));
    EXPECT_GE(out.confidence.min().item<float>(), 0.0f) << "softplus confidence";
    EXPECT_TRUE(torch::isfinite(out.bases).all().item<bool>());
  }
}

TEST(BBCNet, PaddingDoesNotLeakIntoTheImage) {
  // The unaligned forward equals the aligned forward of the same image padded by hand.
  torch::manual_seed(1);
  BBCNet net(Tiny());
  net->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor gray = torch::rand({1, 1, 60, 75}) * 255;
  const torch::Tensor sparse = torch::zeros({1, 1, 60, 75});
  const BBCNetOutput a = net->forward(gray, sparse);
  const torch::Tensor padded = torch::replication_pad2d(gray, {0, 5, 0, 4});
  // tiny takes the linear fill, which is 0 for a map without points.
  const BBCNetOutput b = net->ForwardAligned(padded, torch::zeros({1, 1, 64, 80}), torch::zeros({1, 1, 64, 80}));
  using torch::indexing::Slice;
  EXPECT_LT((a.bases - b.bases.index({Slice(), Slice(), Slice(0, 60), Slice(0, 75)})).abs().max().item<float>(), 1e-5);
}

TEST(BBCNet, BaselineHasNoConfidenceAndBadShapesAreNamed) {
  NetOptions baseline = Tiny();
  baseline.confidence_head = false;
  BBCNet net(baseline);
  torch::NoGradGuard no_grad;
  const BBCNetOutput out = net->forward(torch::zeros({1, 1, 32, 32}), torch::zeros({1, 1, 32, 32}));
  EXPECT_FALSE(out.confidence.defined());
  try {
    net->forward(torch::zeros({1, 3, 32, 32}), torch::zeros({1, 1, 32, 32}));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "BBCNet gray: expected shape [*, 1, *, *], got [1, 3, 32, 32]");
  }
  NetOptions bad = Tiny();
  bad.decoder_channels = {8};
  EXPECT_TRUE(ThrowsErrorWith([&] { BBCNet{bad}; }, "NetOptions: decoder_channels = 1: needs one width per encoder stage"));
}

TEST(BBCNet, TheInputFillIsTheLinearFillOfTheSparseMapAndEntersTheBases) {
  torch::NoGradGuard no_grad;
  torch::Tensor sparse = torch::zeros({2, 1, 24, 32});
  sparse[0][0][2][3] = 2.0f;
  sparse[0][0][20][5] = 3.0f;
  sparse[0][0][12][30] = 4.0f;  // sample 1 has no point
  const torch::Tensor fill = InputFill(sparse, "linear");
  EXPECT_FLOAT_EQ(fill[0][0][2][3].item<float>(), 2.0f);
  EXPECT_FLOAT_EQ(fill[0][0][12][30].item<float>(), 4.0f);
  EXPECT_GT(fill[0][0][10][12].item<float>(), 2.0f) << "interpolated between the points";
  EXPECT_EQ(fill[1].abs().max().item<float>(), 0.0f) << "a map without points fills to 0";
  EXPECT_TRUE(
      ThrowsErrorWith([&] { InputFill(sparse, "cubic"); }, "net.input_fill = 'cubic': must be nearest or linear"));

  const torch::Tensor gray = torch::rand({2, 1, 24, 32}) * 255;
  NetOptions plain = Tiny();
  plain.input_fill = "linear";
  plain.fill_basis = "none";
  NetOptions added = plain;
  added.fill_basis = "add";
  torch::manual_seed(2);
  BBCNet a(plain);
  torch::manual_seed(2);
  BBCNet b(added);
  a->eval();
  b->eval();
  const torch::Tensor diff = b->forward(gray, sparse).bases - a->forward(gray, sparse).bases;
  EXPECT_LT((diff.select(1, 0) - fill.select(1, 0)).abs().max().item<float>(), 1e-4) << "B_1 = h_1 + fill";
  EXPECT_LT(diff.slice(1, 1).abs().max().item<float>(), 1e-6) << "the other bases are the heads' output";

  NetOptions bad = Tiny();
  bad.input_fill = "none";
  bad.fill_basis = "add";
  EXPECT_NE(bad.Validate().find("fill_basis"), std::string::npos) << bad.Validate();
}

TEST(BBCNet, FlopsAreCounted) {
  BBCNet net(Tiny());
  torch::NoGradGuard no_grad;
  FlopScope scope;
  net->forward(torch::zeros({1, 1, 64, 64}), torch::zeros({1, 1, 64, 64}));
  const int64_t one = scope.flops();
  EXPECT_GT(one, 1000000);
  net->forward(torch::zeros({2, 1, 64, 64}), torch::zeros({2, 1, 64, 64}));
  EXPECT_EQ(scope.flops(), 3 * one) << "FLOPs scale with the batch";
}

}  // namespace
}  // namespace bbc
