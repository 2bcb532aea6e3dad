// The transfer evaluation (train/eval_suite.h) end to end on tiny sizes: the training world's
// held-out rooms (the stream), the unseen world and a real-frame folder, each with the fills
// beside the network; the calibration curve; and one clear error for a bad folder.

#include "train/eval_suite.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/support/test_support.h"
#include "tests/support/micro_config.h"
#include "unseen/unseen_world.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

ProjectConfig StreamConfig() {
  ProjectConfig c = testing_support::MicroConfig("", 2);
  c.data.kind = "synth-stream";
  c.synth.width = 64;
  c.synth.height = 48;
  c.synth.domain.enabled = true;
  c.synth.stream_test_frames = 3;
  c.eval.protocol = "fast";
  c.eval.noise = "on";
  c.eval.max_rejected_share = 1.0;
  return c;
}

EvalModel MicroModel(const ProjectConfig& config) {
  torch::manual_seed(0);
  BBCNet net(config.net);
  net->eval();
  EvalModel m;
  m.trained = config;
  m.backend = "checkpoint";
  m.forward = [net](const torch::Tensor& gray, const torch::Tensor& sparse) mutable { return net->forward(gray, sparse); };
  return m;
}

// The unseen world's sequences and, as a stand-in real-frame folder, a copy of one of them
// named tum-desk/ (the reader path is what is tested; the real frames are not in the tree).
struct Folders {
  std::string unseen, real;
};
const Folders& TinyFolders() {
  static const Folders folders = [] {
    Folders f;
    const std::string root = testing_support::FreshDir("eval_suite");
    unseen::UnseenOptions o;
    o.sequences = 2;
    o.frames = 3;
    o.scale = 0.1;
    f.unseen = root + "/unseen";
    unseen::WriteUnseenDataset(o, f.unseen, false);
    f.real = root + "/real";
    fs::create_directories(f.real);
    fs::copy(f.unseen + "/rgbd_dataset_freiburg3_unseen_0001", f.real + "/tum-desk", fs::copy_options::recursive);
    return f;
  }();
  return folders;
}

TEST(EvalSuite, EverySetHasTheNetworkAndBothFills) {
  torch::set_num_threads(1);
  const ProjectConfig config = StreamConfig();
  const Folders& f = TinyFolders();
  const std::vector<EvalSet> sets = TransferSets(config, f.unseen, f.real);
  ASSERT_EQ(sets.size(), 3u);
  EXPECT_EQ(sets[0].name, "held-out rooms of the training world");
  EXPECT_EQ(sets[0].parts.at(0).split, "test");
  EXPECT_EQ(sets[1].name, "unseen world");
  EXPECT_EQ(sets[1].parts.size(), 2u);  // both sequences, read as one set
  EXPECT_EQ(sets[2].name, "real: tum-desk");
  EXPECT_EQ(sets[2].parts.at(0).intrinsics, (std::vector<double>{520.9, 521.0, 325.1, 249.7}));
  int pictures = 0;
  const auto results = EvaluateSets(MicroModel(config), config, sets, 1, [&](size_t, int, const EvalPicture& p) {
    EXPECT_TRUE(p.bases.defined());
    ++pictures;
  });
  ASSERT_EQ(results.size(), 3u);
  EXPECT_EQ(pictures, 3);
  EXPECT_EQ(results[0].frames, 3u);
  EXPECT_EQ(results[1].frames, 6u);
  EXPECT_EQ(results[2].frames, 3u);
  for (const EvalSetResult& r : results) {
    ASSERT_EQ(r.rows.size(), 3u) << r.set.name;
    EXPECT_EQ(r.rows[0].method, "network");
    EXPECT_EQ(r.rows[1].method, "nearest fill");
    EXPECT_EQ(r.rows[2].method, "linear fill");
    for (const EvalRow& row : r.rows) {
      EXPECT_GT(row.images, 0) << r.set.name;
      EXPECT_GT(row.all.rmse, 0.0) << r.set.name;
    }
    // The calibration curve: 100 % of the pixels is every valid pixel, for the network and
    // for the linear fill on the same pixels.
    const EvalRow& net = r.rows[0];
    ASSERT_EQ(net.calibration_rmse.size(), kCalibrationShares.size());
    EXPECT_NEAR(net.calibration_rmse.back(), net.all.rmse, 1e-5);
    EXPECT_NEAR(net.calibration_linear_rmse.back(), r.rows[2].all.rmse, 1e-5);
    for (double v : net.calibration_rmse) EXPECT_GT(v, 0.0);
    EXPECT_TRUE(r.rows[2].calibration_rmse.empty());
    // The bases' room: the best fit of the bases bounds the sparse fit; a locality per basis.
    EXPECT_GT(net.best_fit.rmse, 0.0);
    EXPECT_LE(net.best_fit.rmse, net.all.rmse * (1 + 1e-6));
    EXPECT_EQ(net.locality.size(), static_cast<size_t>(config.net.num_bases));
    EXPECT_TRUE(r.rows[2].locality.empty());
  }
  const std::string md = SuiteMarkdown(results);
  for (const char* part : {"| held-out rooms of the training world | 3 | fast | with |", "| unseen world | 6 | fast | with |",
                           "| real: tum-desk | 3 | fast | with |", "## real: tum-desk: real Kinect frames",
                           "Confidence calibration", "| protocol | noise | network fit RMSE (m) | best fit of the bases (m) |"}) {
    EXPECT_NE(md.find(part), std::string::npos) << part << "\n" << md;
  }
  const std::string csv = SuiteCsv(results);
  EXPECT_EQ(csv.rfind("set,method,protocol", 0), 0u) << csv;
  EXPECT_NE(csv.find("\"real: tum-desk\",linear fill,fast,on,"), std::string::npos) << csv;
}

TEST(EvalSuite, BadFoldersAreOneLineNamingThem) {
  const ProjectConfig config = StreamConfig();
  const Folders& f = TinyFolders();
  const std::string empty = testing_support::FreshDir("eval_suite_empty");
  EXPECT_TRUE(ThrowsErrorWith([&] { TransferSets(config, "", empty); },
                              "--real-frames " + empty + ": holds no tum-desk/ or icl-living-room/"));
  EXPECT_TRUE(ThrowsErrorWith([&] { TransferSets(config, empty, ""); },
                              "--unseen " + empty + ": no TUM sequence (a folder with rgb.txt and depth.txt) in it"));
  EXPECT_TRUE(ThrowsErrorWith([&] { TransferSets(config, empty + "/missing", ""); }, "--unseen " + empty + "/missing: not a folder"));
  // A real-frame folder without its depth.
  const std::string no_depth = testing_support::FreshDir("eval_suite_no_depth");
  fs::copy(f.real + "/tum-desk", no_depth + "/icl-living-room", fs::copy_options::recursive);
  fs::remove(no_depth + "/icl-living-room/depth.txt");
  EXPECT_TRUE(ThrowsErrorWith([&] { TransferSets(config, "", no_depth); },
                              "--real-frames " + no_depth + "/icl-living-room: no TUM sequence"));
  // Depth maps listed but gone: the reader names the file when the set is evaluated.
  fs::copy(f.real + "/tum-desk/depth.txt", no_depth + "/icl-living-room/depth.txt");
  fs::remove_all(no_depth + "/icl-living-room/depth");
  const auto sets = TransferSets(config, "", no_depth);
  ProjectConfig strict = config;
  strict.eval.max_rejected_share = 0.05;
  EXPECT_TRUE(ThrowsErrorWith([&] { EvaluateSets(MicroModel(strict), strict, {sets[1]}); }, "icl-living-room/depth/"));
}

}  // namespace
}  // namespace bbc
