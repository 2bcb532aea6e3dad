#include "train/trainer.h"

#include <gtest/gtest.h>

#include "tests/support/micro_config.h"
#include "tests/support/test_support.h"

#include <algorithm>
#include <filesystem>
#include <functional>
#include <fstream>

#include "common/check.h"
#include "common/config.h"
#include "common/file_util.h"
#include "data/synth_dataset.h"
#include "imageio/image_io.h"
#include "train/checkpoint.h"
#include "train/evaluator.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

const std::string& SmallDataset() {
  static const std::string path = [] {
    const std::string out = testing::TempDir() + "/trainer_data";
    fs::remove_all(out);
    synth::SynthOptions o;
    o.scenes = 1;
    o.frames = 12;
    o.width = 64;
    o.height = 48;
    synth::WriteSynthDataset(o, out, false);
    return out;
  }();
  return path;
}

ProjectConfig SmallConfig() {
  ProjectConfig c = testing_support::MicroConfig(SmallDataset(), 2);
  c.augment.max_scale = 1.2;
  c.sparse.random_points = 100;  // 4 steps per epoch
  c.train.sample_pictures = 1;
  c.train.keep_last = 2;
  return c;
}

std::string Fresh(const std::string& name) { return testing_support::FreshDir("trainer_" + name, false); }

// The message of the error `Train` must end with.
std::string TrainError(const ProjectConfig& config, const TrainRun& run) {
  try {
    Train(config, run);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an error";
  return "";
}

TEST(Trainer, ResumeIsExactAndWorkersDoNotChangeTheResult) {
  torch::set_num_threads(1);
  ProjectConfig config = SmallConfig();
  TrainRun straight;
  straight.out = Fresh("straight");
  const TrainSummary a = Train(config, straight);
  ASSERT_EQ(a.steps, 8);
  ASSERT_EQ(a.step_losses.size(), 8u);

  config.train.workers = 2;
  TrainRun first;
  first.out = Fresh("halves");
  first.max_steps = 4;
  const TrainSummary b = Train(config, first);
  ASSERT_EQ(b.steps, 4);
  // As if the run had gone on past its step-4 checkpoint and been killed: rows logged
  // after the checkpoint (two steps, and an epoch's validation) that a resume must drop.
  TrainRun overrun;
  overrun.out = first.out;
  overrun.resume = b.last_checkpoint;
  overrun.max_steps = 6;
  ASSERT_EQ(Train(config, overrun).steps, 6);
  std::ofstream(first.out + "/val_log.csv", std::ios::app) << "1,8,0.5,0.4,0.9,1,0.3,0.5,2,0.6,0.55\n";
  TrainRun second;
  second.out = first.out;
  second.resume = b.last_checkpoint;
  const TrainSummary c = Train(config, second);
  ASSERT_EQ(c.steps, 8);
  ASSERT_EQ(c.step_losses.size(), 4u);
  // The logs hold each step once, as the uninterrupted run's (byte for byte: no timing column).
  EXPECT_EQ(ReadFile(first.out + "/train_log.csv"), ReadFile(straight.out + "/train_log.csv"));
  EXPECT_EQ(ReadFile(first.out + "/val_log.csv"), ReadFile(straight.out + "/val_log.csv"));
  for (int i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(b.step_losses[i], a.step_losses[i]) << "step " << i;
    EXPECT_DOUBLE_EQ(c.step_losses[i], a.step_losses[4 + i]) << "step " << 4 + i;
  }
  // What a run leaves behind.
  for (const char* file : {"config.yaml", "train_log.csv", "val_log.csv", "curves.png",
                           "checkpoints/best.pt", "samples/epoch_0001_0.png"}) {
    EXPECT_TRUE(fs::exists(straight.out + "/" + file)) << file;
  }
  int step_checkpoints = 0;
  for (const auto& e : fs::directory_iterator(straight.out + "/checkpoints")) {
    step_checkpoints += e.path().filename().string().rfind("step_", 0) == 0;
  }
  EXPECT_EQ(step_checkpoints, config.train.keep_last);
  EXPECT_GT(a.best_val_rmse, 0.0);
}

// A run killed before its first checkpoint is no dead end: a fresh `bbc train` into its
// folder (or --resume of the folder) starts it afresh, and its logs are an uninterrupted run's.
TEST(Trainer, ARunKilledBeforeItsFirstCheckpointStartsAfresh) {
  torch::set_num_threads(1);
  ProjectConfig config = SmallConfig();
  config.train.epochs = 1;
  TrainRun straight;
  straight.out = Fresh("afresh_straight");
  Train(config, straight);
  for (const bool by_resume : {false, true}) {
    TrainRun run;
    run.out = Fresh(by_resume ? "afresh_resume" : "afresh_train");
    // What a kill during the first epoch leaves: the marker, a config, logged steps, a
    // sample picture and a staged checkpoint nobody holds.
    fs::create_directories(run.out + "/checkpoints");
    fs::create_directories(run.out + "/samples");
    std::ofstream(run.out + "/" + kOutputMarker) << "a bbc train run\n";
    std::ofstream(run.out + "/train_log.csv") << "step,epoch\n0,0\n1,0\n";
    std::ofstream(run.out + "/samples/epoch_0000_0.png") << "half a picture";
    std::ofstream(run.out + "/checkpoints/step_00000004.pt.tmp-999999-0") << "half a checkpoint";
    if (by_resume) run.resume = run.out;
    const TrainSummary s = Train(config, run);
    EXPECT_EQ(s.steps, 4);
    EXPECT_EQ(ReadFile(run.out + "/train_log.csv"), ReadFile(straight.out + "/train_log.csv"));
    EXPECT_FALSE(fs::exists(run.out + "/checkpoints/step_00000004.pt.tmp-999999-0"));
    EXPECT_TRUE(fs::exists(run.out + "/checkpoints/step_00000004.pt"));
  }
  // --resume of a run folder with step checkpoints takes the newest.
  TrainRun more;
  more.out = straight.out;
  more.resume = straight.out;
  config.train.epochs = 2;
  EXPECT_EQ(Train(config, more).steps, 8);
  // A folder bbc did not write is never cleared, and a folder with no checkpoint is no --resume.
  TrainRun foreign;
  foreign.out = Fresh("afresh_foreign");
  fs::create_directories(foreign.out);
  std::ofstream(foreign.out + "/train_log.csv") << "mine\n";
  EXPECT_NE(TrainError(config, foreign).find("holds a training run already"), std::string::npos);
  EXPECT_EQ(ReadFile(foreign.out + "/train_log.csv"), "mine\n");
  TrainRun elsewhere;
  elsewhere.out = Fresh("afresh_elsewhere");
  elsewhere.resume = foreign.out;
  EXPECT_NE(TrainError(config, elsewhere).find("holds no step checkpoint"), std::string::npos);
}

// A fresh run that fails before its first checkpoint leaves no folder behind.
TEST(Trainer, AFreshRunThatFailsLeavesNoFolder) {
  torch::set_num_threads(1);
  ProjectConfig config = SmallConfig();
  config.train.max_nonfinite = 1;
  TrainRun run;
  run.out = Fresh("fails") + "/run";
  run.loss_hook = [](int64_t, torch::Tensor& loss) { loss = loss * std::numeric_limits<float>::quiet_NaN(); };
  EXPECT_NE(TrainError(config, run).find("last checkpoint none is intact"), std::string::npos);
  EXPECT_FALSE(fs::exists(run.out));
}

// train.init: a fresh run starts from a checkpoint's weights (pre-training), not its step.
TEST(Trainer, InitStartsFromACheckpointsWeights) {
  torch::set_num_threads(1);
  ProjectConfig config = SmallConfig();
  config.train.epochs = 1;
  TrainRun pre;
  pre.out = Fresh("init_pre");
  const TrainSummary a = Train(config, pre);
  config.train.init = a.last_checkpoint;
  config.train.learning_rate = 1e-30;  // the weights cannot move: they must be the checkpoint's
  TrainRun tuned;
  tuned.out = Fresh("init_tuned");
  tuned.max_steps = 1;
  const TrainSummary b = Train(config, tuned);
  EXPECT_EQ(b.steps, 1);
  BBCNet from = LoadModel(a.last_checkpoint), to = LoadModel(b.last_checkpoint);
  config.train.init = "";
  TrainRun fresh;
  fresh.out = Fresh("init_fresh");
  fresh.max_steps = 1;
  BBCNet scratch = LoadModel(Train(config, fresh).last_checkpoint);
  const auto p = from->named_parameters(), q = to->named_parameters(), r = scratch->named_parameters();
  ASSERT_EQ(p.size(), q.size());
  double moved = 0, differs = 0;
  for (size_t k = 0; k < p.size(); ++k) {
    moved = std::max(moved, (p[k].value() - q[k].value()).abs().max().item<double>());
    differs = std::max(differs, (p[k].value() - r[k].value()).abs().max().item<double>());
  }
  EXPECT_LT(moved, 1e-6);
  EXPECT_GT(differs, 1e-3);
  // A checkpoint of another network is one clear error.
  config.train.init = a.last_checkpoint;
  config.net.encoder_channels = {8, 12, 16, 32};
  TrainRun other;
  other.out = Fresh("init_other");
  EXPECT_NE(TrainError(config, other).find("checkpoint does not fit this network"), std::string::npos);
}

// The stream (data.kind synth-stream) trains, validates on its held-out rooms and resumes
// exactly: the frames of an epoch are a function of (seed, epoch, index) there too.
TEST(Trainer, TheStreamResumesExactly) {
  torch::set_num_threads(1);
  ProjectConfig config = SmallConfig();
  config.data.kind = "synth-stream";
  config.data.path = "";
  config.synth.width = 64;
  config.synth.height = 48;
  config.synth.domain.enabled = true;
  config.synth.stream_test_frames = 3;
  config.train.val_samples = 3;
  config.train.max_rejected_share = 0.5;
  TrainRun straight;
  straight.out = Fresh("stream_straight");
  const TrainSummary a = Train(config, straight);
  ASSERT_EQ(a.steps, 8);
  EXPECT_GT(a.best_val_rmse, 0.0);
  config.train.workers = 2;
  TrainRun first;
  first.out = Fresh("stream_halves");
  first.max_steps = 4;
  const TrainSummary b = Train(config, first);
  TrainRun second;
  second.out = first.out;
  second.resume = b.last_checkpoint;
  const TrainSummary c = Train(config, second);
  ASSERT_EQ(c.step_losses.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(b.step_losses[i], a.step_losses[i]) << "step " << i;
    EXPECT_DOUBLE_EQ(c.step_losses[i], a.step_losses[4 + i]) << "step " << 4 + i;
  }
  // An epoch of a stream needs a length, and the stream has nothing to cache.
  config.train.samples_per_epoch = 0;
  TrainRun run;
  run.out = Fresh("stream_no_epoch");
  EXPECT_EQ(TrainError(config, run),
            "train.samples_per_epoch = 0: must be > 0 with data.kind = synth-stream (the stream has no end to count an "
            "epoch by)");
  EXPECT_FALSE(fs::exists(run.out));
  config.train.samples_per_epoch = 8;
  config.train.fast_cache = "cache.h5";
  EXPECT_EQ(TrainError(config, run),
            "train.fast_cache: data.kind = synth-stream renders fresh frames; there is nothing to cache");
  EXPECT_FALSE(fs::exists(run.out));
}

TEST(Trainer, NonFiniteStepsAreSkippedThenStopTraining) {
  torch::set_num_threads(1);
  ProjectConfig config = SmallConfig();
  TrainRun run;
  run.out = Fresh("nonfinite");
  run.loss_hook = [](int64_t step, torch::Tensor& loss) {
    if (step == 1 || step == 2) loss = loss * std::numeric_limits<float>::quiet_NaN();
  };
  const TrainSummary s = Train(config, run);
  EXPECT_EQ(s.steps, 8);
  EXPECT_EQ(s.nonfinite, 2);
  EXPECT_TRUE(std::isnan(s.step_losses[1]));
  EXPECT_TRUE(std::isfinite(s.step_losses[3]));

  // Past the limit: a clear error, and the last checkpoint is intact.
  config.train.max_nonfinite = 1;
  run.out = Fresh("nonfinite_stop");
  run.loss_hook = [](int64_t step, torch::Tensor& loss) {
    if (step >= 5) loss = loss * std::numeric_limits<float>::infinity();
  };
  const std::string m = TrainError(config, run);
  EXPECT_NE(m.find("2 non-finite steps (train.max_nonfinite = 1)"), std::string::npos) << m;
  EXPECT_NE(m.find("step_00000004.pt is intact"), std::string::npos) << m;
  ProjectConfig stored;
  BBCNet model = LoadModel(run.out + "/checkpoints/step_00000004.pt", &stored);
  EXPECT_EQ(stored.net.encoder_channels, config.net.encoder_channels);
  EXPECT_EQ(ReadCheckpointState(run.out + "/checkpoints/step_00000004.pt").step, 4);
}

// Unusable training images (here: depth maps without a valid pixel) are replaced by the
// next one; above train.max_rejected_share of an epoch training stops, naming the first.
TEST(Trainer, TooManyUnusableImagesStopTrainingNamingTheFirst) {
  torch::set_num_threads(1);
  const std::string data = Fresh("unusable_data");
  fs::copy(SmallDataset(), data, fs::copy_options::recursive);
  // Frames 0 and 1 of the 9 training frames (frames 3, 7, 11 validate: test_every 4).
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(data + "/scene_0000/depth")) files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), 12u);
  for (int i : {0, 1}) {
    const cv::Mat depth = ReadDepthPng(files[i], 1000.0);
    WriteDepthPng(files[i], cv::Mat::zeros(depth.size(), CV_32F), 1000.0);
  }
  ProjectConfig config = SmallConfig();
  config.data.path = data;
  TrainRun run;
  run.out = Fresh("unusable");
  const std::string m = TrainError(config, run);
  EXPECT_NE(m.find("training images of epoch 1 could not be used (first: "), std::string::npos) << m;
  EXPECT_NE(m.find("more than train.max_rejected_share = 0.05"), std::string::npos) << m;
  // With the bound raised, the same data trains (the images are replaced).
  config.train.max_rejected_share = 1.0;
  run.out = Fresh("unusable_allowed");
  const TrainSummary s = Train(config, run);
  EXPECT_EQ(s.steps, 8);
  EXPECT_GT(s.rejected, 0);
}

TEST(Checkpoint, BadFilesAreNamed) {
  const std::string dir = Fresh("bad_checkpoint");
  fs::create_directories(dir);
  std::ofstream(dir + "/junk.pt") << "not a checkpoint";
  try {
    LoadModel(dir + "/junk.pt");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("junk.pt: corrupt or truncated checkpoint"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(ThrowsErrorWith([&] { LoadModel(dir + "/missing.pt"); }, "missing.pt: checkpoint not found"));
  // A checkpoint of another network shape does not load into this one.
  ProjectConfig config = SmallConfig();
  BBCNet model(config.net);
  CheckpointState state;
  state.config_yaml = OptionsToYaml(config);
  SaveCheckpoint(dir + "/small.pt", model, nullptr, state);
  NetOptions other = config.net;
  other.num_bases = 6;
  BBCNet wrong(other);
  EXPECT_TRUE(ThrowsErrorWith([&] { LoadCheckpoint(dir + "/small.pt", wrong, nullptr); },
                              "small.pt: checkpoint does not fit this network ('bases_out.weight' has another shape)"));
  const std::string bytes = [&] {
    std::ifstream in(dir + "/small.pt", std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  std::ofstream(dir + "/truncated.pt", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  EXPECT_TRUE(ThrowsErrorWith([&] { LoadModel(dir + "/truncated.pt"); },
                              "truncated.pt: corrupt or truncated checkpoint (no end-of-central-directory record)"));

  // Two code files of the archive swapped (their central-directory offsets exchanged): the
  // archive check refuses it. (The input fuzz_checkpoint found passed every ZIP check and made
  // LibTorch throw torch::jit::ErrorReport — a std::exception with a multi-line message, not a
  // c10::Error — which is now caught too; fuzz/regressions/checkpoint/ replays it.)
  std::string swapped = bytes;
  std::vector<size_t> entries;  // central-directory entries of code/…/*.py
  for (size_t at = swapped.find("PK\x01\x02"); at != std::string::npos; at = swapped.find("PK\x01\x02", at + 4)) {
    const auto u16 = [&](size_t o) { return static_cast<size_t>(static_cast<uint8_t>(swapped[at + o])) |
                                            static_cast<size_t>(static_cast<uint8_t>(swapped[at + o + 1])) << 8; };
    const std::string name = swapped.substr(at + 46, u16(28));
    if (name.find("/code/") != std::string::npos && name.size() > 3 && name.compare(name.size() - 3, 3, ".py") == 0) {
      entries.push_back(at);
    }
  }
  ASSERT_GE(entries.size(), 2u);
  for (int k = 0; k < 4; ++k) std::swap(swapped[entries[0] + 42 + k], swapped[entries[1] + 42 + k]);
  std::ofstream(dir + "/swapped.pt", std::ios::binary) << swapped;
  // One bit of a tensor's data flipped: LibTorch reads it without checking the CRC (and on
  // some such files crashes in its TorchScript importer); the archive check refuses it.
  std::string flipped = bytes;
  const size_t data = flipped.find("/data/0");
  ASSERT_NE(data, std::string::npos);
  flipped[flipped.find("PK", data) - 3] ^= 0x10;  // the last stored bytes of data/0
  std::ofstream(dir + "/flipped.pt", std::ios::binary) << flipped;
  try {
    LoadModel(dir + "/flipped.pt");
    FAIL() << "a checkpoint with a flipped bit loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("flipped.pt: corrupt or truncated checkpoint ('.checkpoint/data/0' fails its CRC-32)"),
              std::string::npos) << e.what();
  }
  try {
    LoadModel(dir + "/swapped.pt");
    FAIL() << "a checkpoint with swapped code files loaded";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("swapped.pt: corrupt"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

TEST(Evaluator, TableHasEveryProtocolAndNoiseSettingWithBothFills) {
  torch::set_num_threads(1);
  ProjectConfig config = SmallConfig();
  BBCNet model(config.net);
  DatasetOptions d = config.data;
  d.split = "test";
  const auto dataset = OpenDataset(d);
  const auto rows = Evaluate(model, *dataset, config, EvalSettings(config.eval), 0);
  ASSERT_EQ(rows.size(), 12u) << "4 settings × (network, nearest fill, linear fill)";
  const char* methods[] = {"network", "nearest fill", "linear fill"};
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].method, methods[i % 3]);
    EXPECT_EQ(rows[i].protocol, i < 6 ? "random" : "fast");
    EXPECT_EQ(rows[i].noise, (i / 3) % 2 == 1);
    EXPECT_EQ(rows[i].images, 3);
    EXPECT_GT(rows[i].all.rmse, 0.0);
    EXPECT_TRUE(std::isfinite(rows[i].log_condition));
  }
  // Interpolating more exact points is better than filling from the nearest one.
  EXPECT_LT(rows[2].all.rmse, rows[1].all.rmse) << "random, exact: linear vs nearest";
  const std::string md = EvalMarkdown(rows);
  EXPECT_NE(md.find("| fast | with | linear fill |"), std::string::npos) << md;
  EXPECT_NE(md.find("× linear fill"), std::string::npos) << md;
  const std::string csv = EvalCsv(rows);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 13);
  EvalOptions fast_only;
  fast_only.protocol = "fast";
  fast_only.noise = "on";
  EXPECT_EQ(EvalSettings(fast_only).size(), 1u);
}

TEST(Evaluator, InputAblationsChangeOnlyTheNetworksInput) {
  torch::set_num_threads(1);
  ProjectConfig config = SmallConfig();
  config.net.input_fill = "linear";
  config.eval.protocol = "fast";
  config.eval.noise = "off";
  torch::manual_seed(5);
  BBCNet model(config.net);
  DatasetOptions d = config.data;
  d.split = "test";
  const auto dataset = OpenDataset(d);
  const auto real = Evaluate(model, *dataset, config, EvalSettings(config.eval), 0);
  for (const char* input : {"zero", "shuffle"}) {
    config.eval.input = input;
    const auto ablated = Evaluate(model, *dataset, config, EvalSettings(config.eval), 0);
    ASSERT_EQ(ablated.size(), 3u);
    EXPECT_NE(ablated[0].all.rmse, real[0].all.rmse) << input << ": the network's input changed";
    EXPECT_EQ(ablated[1].all.rmse, real[1].all.rmse) << input << ": the fills keep the real points";
    EXPECT_EQ(ablated[2].all.rmse, real[2].all.rmse) << input;
  }
}

TEST(Evaluator, DisjointFitPointsAndTheRegionsNearAndFarFromThePoints) {
  torch::set_num_threads(1);
  ProjectConfig config = SmallConfig();
  config.eval.protocol = "random";
  config.eval.noise = "off";
  torch::manual_seed(3);
  BBCNet model(config.net);
  DatasetOptions d = config.data;
  d.split = "test";
  const auto dataset = OpenDataset(d);
  const auto points_of = [&](std::vector<std::pair<size_t, size_t>>* sizes, std::vector<bool>* disjoint) {
    return [=](int, const EvalPicture& p) {
      const SparseSample& s = p.sample->sparse;
      sizes->push_back({s.input.pixel.size(), s.fit.pixel.size()});
      bool shared = false;
      for (const auto& a : s.input.pixel)
        for (const auto& b : s.fit.pixel) shared = shared || a == b;
      disjoint->push_back(!shared);
    };
  };
  std::vector<std::pair<size_t, size_t>> sizes;
  std::vector<bool> disjoint;
  const auto input = Evaluate(model, *dataset, config, EvalSettings(config.eval), 0, nullptr, 3, points_of(&sizes, &disjoint));
  ASSERT_EQ(input.size(), 3u);
  for (size_t i = 0; i < sizes.size(); ++i) {
    EXPECT_EQ(sizes[i].first, sizes[i].second) << "the protocol: fitted to the input points";
    EXPECT_FALSE(disjoint[i]);
  }
  // Exact points: the linear fill is exact at them, so its error is lower near the points.
  const EvalRow& linear = input[2];
  EXPECT_LT(linear.near_points.rmse, linear.far_from_points.rmse);
  EXPECT_LE(linear.near_points.rmse, linear.all.rmse);
  EXPECT_GE(linear.far_from_points.rmse, linear.all.rmse);

  config.eval.fit_points = "disjoint";
  sizes.clear();
  disjoint.clear();
  const auto other = Evaluate(model, *dataset, config, EvalSettings(config.eval), 0, nullptr, 3, points_of(&sizes, &disjoint));
  ASSERT_EQ(sizes.size(), 3u);
  for (size_t i = 0; i < sizes.size(); ++i) {
    EXPECT_EQ(sizes[i].first, static_cast<size_t>(config.sparse.random_points)) << "the protocol's count as input";
    EXPECT_EQ(sizes[i].second, sizes[i].first) << "as many fit points";
    EXPECT_TRUE(disjoint[i]) << "never shown to the network";
  }
  EXPECT_NE(other[0].all.rmse, input[0].all.rmse) << "the network's fit moved to other points";
}

TEST(Evaluator, TheDiagnosticKeysRejectBadValuesByName) {
  const std::vector<std::pair<std::function<void(ProjectConfig&)>, std::string>> cases = {
      {[](ProjectConfig& c) { c.eval.fit_points = "bogus"; }, "eval.fit_points = 'bogus'"},
      {[](ProjectConfig& c) { c.eval.input = "nope"; }, "eval.input = 'nope'"},
      {[](ProjectConfig& c) { c.fit.robust_iterations = 99; }, "fit.robust_iterations = 99"},
      {[](ProjectConfig& c) { c.fit.huber_relative = 0; }, "fit.huber_relative = 0"},
      {[](ProjectConfig& c) { c.net.fill_basis = "twice"; }, "net.fill_basis = 'twice'"},
  };
  EXPECT_EQ(SmallConfig().Validate(), "");
  for (const auto& [spoil, want] : cases) {
    ProjectConfig c = SmallConfig();
    spoil(c);
    EXPECT_NE(c.Validate().find(want), std::string::npos) << c.Validate();
  }
}

TEST(Evaluator, FramesAreEvaluatedAtTheTrainingScale) {
  torch::set_num_threads(1);
  ProjectConfig config = SmallConfig();
  config.eval.protocol = "fast";
  config.eval.noise = "off";
  BBCNet model(config.net);
  DatasetOptions d = config.data;
  d.split = "test";
  const auto dataset = OpenDataset(d);
  for (int resize : {48, 24}) {
    config.augment.resize_height = resize;
    std::vector<cv::Size> seen;
    Evaluate(model, *dataset, config, EvalSettings(config.eval), 0, nullptr, 3,
             [&](int, const EvalPicture& p) { seen.push_back(p.sample->frame.depth.size()); });
    ASSERT_EQ(seen.size(), 3u);
    for (const cv::Size& s : seen) EXPECT_EQ(s, cv::Size(64 * resize / 48, resize)) << "the whole frame, resized";
  }
  config.data.eval_crop = true;  // NYUv2's reader applies the peers' protocol: no further resize
  EXPECT_NE(EvalGeometry(config), nullptr) << "eval_crop means nothing to the native reader";
  config.data.kind = "nyu-h5";
  EXPECT_EQ(EvalGeometry(config), nullptr);
}

}  // namespace
}  // namespace bbc
