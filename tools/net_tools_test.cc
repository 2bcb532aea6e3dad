// The LibTorch-side commands (tools/net_tools.h) run as a user runs them: info, train, eval
// and export, their one-line errors, exact resume after a kill, exports that evaluate like
// the checkpoint and an export killed at any moment.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "common/file_util.h"
#include "common/json_io.h"
#include "imageio/image_io.h"
#include "tools/cli_test_support.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

using namespace cli_test;

// A small classic-world folder in the native layout (dir/world) for the training tests.
std::string synth_world(const std::string& dir, const std::string& source) {
  return "synth --config " + source + "/configs/demo.yaml --set synth.domain.enabled=false --set synth.scenes=1 --set synth.frames=12 "
         "--set synth.width=64 --set synth.height=48 --out " + dir + "/world";
}


TEST(Cli, InfoPrintsTheNetwork) {
  const std::string source = BBC_SOURCE_DIR;
  const Result paper = RunBbc("info --config " + source + "/configs/bbcnet_nyu.yaml");
  ASSERT_EQ(paper.code, 0) << paper.err;
  EXPECT_NE(paper.out.find("\"parameters\": 28"), std::string::npos) << paper.out;
  EXPECT_NE(paper.out.find("\"output_bases\": [\n    1,\n    4,\n    228,\n    304"), std::string::npos) << paper.out;
  const Result tiny = RunBbc("info --config " + source + "/configs/tiny.yaml --height 60 --width 70 --set net.num_bases=6");
  ASSERT_EQ(tiny.code, 0) << tiny.err;
  EXPECT_NE(tiny.out.find("\"output_bases\": [\n    1,\n    6,\n    60,\n    70"), std::string::npos) << tiny.out;
  const Result bad = RunBbc("info --config " + source + "/configs/tiny.yaml --set net.decoder_channels=[8]");
  EXPECT_EQ(bad.code, 1);
  EXPECT_EQ(Lines(bad.err), 1) << bad.err;
  EXPECT_NE(bad.err.find("net.decoder_channels = 1: needs one width per encoder stage"), std::string::npos) << bad.err;
}

TEST(Cli, TrainAndEvalErrorsAreOneLine) {
  const std::string dir = Fresh("train_eval");
  const std::string source = BBC_SOURCE_DIR;
  std::ofstream(dir + "/junk.pt") << "junk";
  const Result eval = RunBbc("eval --model " + dir + "/junk.pt --dataset native --path " + dir);
  EXPECT_EQ(eval.code, 1);
  EXPECT_EQ(Lines(eval.err), 1) << eval.err;
  EXPECT_NE(eval.err.find("junk.pt: corrupt or truncated checkpoint"), std::string::npos) << eval.err;
  const Result train = RunBbc("train --config " + source + "/configs/tiny.yaml --set train.epochs=0 --out " + dir + "/t");
  EXPECT_EQ(train.code, 1);
  EXPECT_NE(train.err.find("train.epochs = 0: must be in [1, 100000]"), std::string::npos) << train.err;
  const Result missing = RunBbc("train --config " + source + "/configs/tiny.yaml --set data.path=" + dir +
                                "/nothing --out " + dir + "/t2");
  EXPECT_EQ(missing.code, 1);
  EXPECT_EQ(Lines(missing.err), 1) << missing.err;
  EXPECT_NE(missing.err.find("nothing/dataset.json: cannot open"), std::string::npos) << missing.err;
  // A run that fails on its config or its data leaves no folder behind.
  EXPECT_FALSE(fs::exists(dir + "/t"));
  EXPECT_FALSE(fs::exists(dir + "/t2"));
  // Nor one that fails on its --resume checkpoint.
  const Result resume = RunBbc("--quiet train --config " + source + "/configs/tiny.yaml --resume " + dir + "/junk.pt --out " +
                               dir + "/t3");
  EXPECT_NE(resume.code, 0);
  EXPECT_EQ(Lines(resume.err), 1) << resume.err;
  EXPECT_FALSE(fs::exists(dir + "/t3"));
}

// A corrupt HDF5 frame met by the data-loading workers: one line from us, nothing from HDF5
// (the bad-input sweep saw HDF5's "infinite loop closing library" after such an error).
TEST(Cli, CorruptHdf5FrameWithWorkersIsOneLine) {
  const std::string dir = Fresh("h5_workers");
  const std::string source = BBC_SOURCE_DIR;
  const Result synth = RunBbc("--quiet synth --format nyu-h5 --set synth.scenes=2 --set synth.frames=10 "
                              "--set synth.format_scale=0.25 --out " + dir + "/ds");
  ASSERT_EQ(synth.code, 0) << synth.err;
  const std::string bad = dir + "/ds/train/synth_0000/00003.h5";
  WriteFileAtomic(bad, ReadFile(bad).substr(0, 3000));
  for (int workers : {1, 2, 3}) {
    const Result train = RunBbc("--quiet train --config " + source + "/configs/tiny.yaml --set data.kind=nyu-h5 --set data.path=" +
                                dir + "/ds --set data.split=train --set train.max_rejected_share=0 --set train.workers=" +
                                std::to_string(workers) + " --max-steps 4 --out " + dir + "/run" + std::to_string(workers));
    EXPECT_EQ(train.code, 1) << workers;
    EXPECT_EQ(Lines(train.err), 1) << workers << ": " << train.err;
    EXPECT_NE(train.err.find("00003.h5: cannot open as HDF5"), std::string::npos) << train.err;
    EXPECT_EQ(train.err.find("HDF5:"), std::string::npos) << train.err;
  }
}

// eval.csv's first data row (the network's): RMSE (column 6, after method, protocol, noise,
// images, rejected).
double EvalRmse(const std::string& csv_path) {
  std::ifstream in(csv_path);
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  std::stringstream s(row);
  std::string cell;
  std::getline(s, cell, ',');
  EXPECT_EQ(cell, "network") << csv_path;
  for (int i = 0; i < 5; ++i) std::getline(s, cell, ',');
  return std::stod(cell);
}

TEST(Cli, ExportedModelsEvaluateLikeTheCheckpoint) {
  const std::string dir = Fresh("eval_exported");
  const std::string source = BBC_SOURCE_DIR;
  ASSERT_EQ(RunBbc(synth_world(dir, source)).code, 0);
  const std::string data = " --set data.kind=native --set data.path=" + dir + "/world";
  const Result train = RunBbc("--quiet train --config " + source + "/configs/tiny.yaml" + data +
                              " --set train.batch_size=2 --max-steps 3 --out " + dir + "/train");
  ASSERT_EQ(train.code, 0) << train.err;
  const std::string checkpoint = dir + "/train/checkpoints/step_00000003.pt";
  ASSERT_EQ(RunBbc("export --checkpoint " + checkpoint + " --out " + dir + "/model").code, 0);
  const std::string eval = "--quiet eval --config " + source + "/configs/tiny.yaml" + data +
                           " --protocol fast --noise off --split test --model ";
  const Result a = RunBbc(eval + checkpoint + " --out " + dir + "/eval_ckpt");
  const Result b = RunBbc(eval + dir + "/model/model.onnx --out " + dir + "/eval_onnx");
  const Result c = RunBbc(eval + dir + "/model/model.pt --out " + dir + "/eval_pt");
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  ASSERT_EQ(c.code, 0) << c.err;
  const double rmse = EvalRmse(dir + "/eval_ckpt/eval.csv");
  EXPECT_GT(rmse, 0.0);
  EXPECT_NEAR(EvalRmse(dir + "/eval_onnx/eval.csv"), rmse, 1e-4 * rmse);
  EXPECT_NEAR(EvalRmse(dir + "/eval_pt/eval.csv"), rmse, 1e-4 * rmse);

  // Earlier work is not replaced without --overwrite: a fresh run into a folder with a run,
  // an export onto a model, an evaluation onto a table. Each is one line, the files unchanged.
  const std::string log_before = ReadFile(dir + "/train/train_log.csv");
  const std::string csv_before = ReadFile(dir + "/eval_ckpt/eval.csv");
  const std::string model_before = ReadFile(dir + "/model/model.onnx");
  for (const std::string& args :
       {"--quiet train --config " + source + "/configs/tiny.yaml" + data + " --max-steps 1 --out " + dir + "/train",
        "--quiet export --checkpoint " + checkpoint + " --format onnx --out " + dir + "/model",
        eval + checkpoint + " --out " + dir + "/eval_ckpt"}) {
    const Result r = RunBbc(args);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_TRUE(r.err.find("holds a training run") != std::string::npos || r.err.find("--overwrite") != std::string::npos)
        << r.err;
  }
  EXPECT_EQ(ReadFile(dir + "/train/train_log.csv"), log_before);
  EXPECT_EQ(ReadFile(dir + "/eval_ckpt/eval.csv"), csv_before);
  EXPECT_EQ(ReadFile(dir + "/model/model.onnx"), model_before);
  EXPECT_EQ(RunBbc("--quiet export --checkpoint " + checkpoint + " --format onnx --overwrite --out " + dir + "/model").code, 0);
  EXPECT_EQ(RunBbc(eval + checkpoint + " --overwrite --out " + dir + "/eval_ckpt").code, 0);
  // A dataset in which no frame has valid depth: an error saying so, not a table of zeros.
  fs::copy(dir + "/world", dir + "/no_depth", fs::copy_options::recursive);
  for (const auto& e : fs::recursive_directory_iterator(dir + "/no_depth")) {
    if (e.path().parent_path().filename() == "depth" && e.path().extension() == ".png") {
      const cv::Mat depth = ReadDepthPng(e.path().string(), 1000.0);
      WriteDepthPng(e.path().string(), cv::Mat::zeros(depth.size(), CV_32F), 1000.0);
    }
  }
  const Result empty = RunBbc("--quiet eval --config " + source + "/configs/tiny.yaml --set data.kind=native --set data.path=" +
                              dir + "/no_depth --protocol fast --noise off --split test --model " + checkpoint + " --out " +
                              dir + "/eval_empty");
  EXPECT_NE(empty.code, 0);
  EXPECT_EQ(Lines(empty.err), 1) << empty.err;
  // More than eval.max_rejected_share of the images cannot be used: the first is named.
  EXPECT_NE(empty.err.find("could not be evaluated (first: "), std::string::npos) << empty.err;
  EXPECT_FALSE(fs::exists(dir + "/eval_empty"));
  // Resuming applies train.keep_last to the step checkpoints of the first run too.
  const Result resumed = RunBbc("--quiet train --config " + source + "/configs/tiny.yaml" + data +
                                " --set train.batch_size=2 --set train.keep_last=1 --max-steps 5 --resume " + checkpoint +
                                " --out " + dir + "/train");
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  std::vector<std::string> steps;
  for (const auto& e : fs::directory_iterator(dir + "/train/checkpoints")) {
    if (e.path().filename().string().rfind("step_", 0) == 0) steps.push_back(e.path().filename().string());
  }
  ASSERT_EQ(steps.size(), 1u);
  EXPECT_EQ(steps[0], "step_00000005.pt");
}


// The loss of every step of a train_log.csv, the last row of a step winning (a resumed run
// logs again the steps after its checkpoint).
std::map<std::string, std::string> StepLosses(const std::string& csv) {
  std::map<std::string, std::string> losses;
  std::istringstream lines(ReadFile(csv));
  std::string line;
  std::getline(lines, line);  // header: step,epoch,lr,loss,…
  while (std::getline(lines, line)) {
    std::vector<std::string> cells;
    std::istringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    if (cells.size() > 3) losses[cells[0]] = cells[3];
  }
  return losses;
}

// kill -9 at moments spread over a training run (every step writes a checkpoint, so some
// kills land in checkpoint writing), then resume from the newest step checkpoint each time:
// it always loads, and the finished run's losses equal an uninterrupted run's, step by step.
TEST(Cli, TrainingKilledAtAnyMomentResumesExactly) {
  const std::string dir = Fresh("killed");
  const std::string source = BBC_SOURCE_DIR;
  ASSERT_EQ(RunBbc(synth_world(dir, source)).code, 0);
  const std::string train = "--threads 1 --quiet train --config " + source + "/configs/tiny.yaml --set data.kind=native "
                            "--set data.path=" + dir + "/world --set train.batch_size=2 --set train.samples_per_epoch=2 "
                            "--set train.keep_last=2 --max-steps 16 ";
  ASSERT_EQ(RunBbc(train + "--out " + dir + "/straight").code, 0);
  const std::string out = dir + "/killed";
  const auto newest = [&] {
    std::string best;
    if (!fs::exists(out + "/checkpoints")) return best;
    for (const auto& e : fs::directory_iterator(out + "/checkpoints")) {
      const std::string name = e.path().filename().string();
      if (name.rfind("step_", 0) == 0 && name.size() == 16 && (best.empty() || e.path().string() > best)) best = e.path().string();
    }
    return best;
  };
  // Kill moments by progress, not by the clock: two more steps logged than before the run,
  // and (every third run) while a checkpoint is being written (its temporary file exists).
  const std::string log = out + "/train_log.csv";
  int killed = 0;
  for (int k = 0; k < 12; ++k) {
    const std::string resume = newest();
    const int lines = FileLines(log);
    const std::function<bool()> moment = k % 3 == 2 ? std::function<bool()>([&] { return AnyEntryNamed(out + "/checkpoints", ".tmp-"); })
                                                    : std::function<bool()>([&, lines] { return FileLines(log) >= lines + 2; });
    // Killed before its first checkpoint: a fresh run into the folder starts it afresh.
    const KilledResult r = RunBbcKilledWhen(train + (resume.empty() ? "" : "--resume " + resume + " ") + "--out " + out, moment);
    killed += r.killed;
    if (!r.killed) {
      ASSERT_EQ(r.code, 0) << r.err;
      break;
    }
  }
  std::printf("killed %d times\n", killed);
  EXPECT_GE(killed, 3);
  const std::string resume = newest();
  ASSERT_FALSE(resume.empty());
  const Result last = RunBbc(train + "--resume " + resume + " --out " + out);
  ASSERT_EQ(last.code, 0) << last.err;
  EXPECT_EQ(newest(), out + "/checkpoints/step_00000016.pt");
  EXPECT_EQ(StepLosses(out + "/train_log.csv"), StepLosses(dir + "/straight/train_log.csv"));
  EXPECT_EQ(StepLosses(out + "/train_log.csv").size(), 16u);
  // Nothing half-written is left: no temporary checkpoint files.
  for (const auto& e : fs::directory_iterator(out + "/checkpoints")) {
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  }
}

// Two runs into one output: while one run holds the output (its OutputLock, held here as a
// live run holds it), a second export or training into it is refused at once with one line and
// writes nothing; once it is free the same command runs.
TEST(Cli, ASecondRunIntoTheSameOutputIsRefused) {
  const std::string dir = Fresh("two_runs");
  const std::string source = BBC_SOURCE_DIR;
  const std::string exporting = "--quiet --threads 1 export --config " + source + "/configs/tiny.yaml --out " + dir + "/m";
  ASSERT_EQ(RunBbc(synth_world(dir, source)).code, 0);
  const std::string train = "--threads 1 --quiet train --config " + source + "/configs/tiny.yaml --set data.kind=native "
                            "--set data.path=" + dir + "/world --set train.batch_size=2 --set train.samples_per_epoch=2 "
                            "--max-steps 2 --out " + dir + "/run";
  {
    const OutputLock live_export(dir + "/m"), live_training(dir + "/run");
    for (const std::string& command : {exporting, exporting + " --overwrite", train}) {
      const Result r = RunBbc(command);
      EXPECT_NE(r.code, 0) << command;
      EXPECT_EQ(Lines(r.err), 1) << r.err;
      EXPECT_NE(r.err.find("another bbc run is writing this output now"), std::string::npos) << r.err;
    }
    EXPECT_FALSE(fs::exists(dir + "/m"));
    EXPECT_FALSE(fs::exists(dir + "/run"));
    EXPECT_FALSE(AnyEntryNamed(dir, ".partial-"));
  }
  EXPECT_EQ(RunBbc(exporting).code, 0);
  EXPECT_EQ(RunBbc(train).code, 0);
  EXPECT_EQ(StepLosses(dir + "/run/train_log.csv").size(), 2u);
}

// `bbc export` killed with SIGKILL at any moment leaves the previous pair of model files or
// the new one, never model.onnx of one export beside model.pt of another, never a temporary
// file in the folder; the next run removes what the killed one staged.
TEST(Cli, ExportKilledAtAnyMomentLeavesTheOldPairOrTheNew) {
  const std::string dir = Fresh("export_killed");
  const std::string source = BBC_SOURCE_DIR;
  const std::string base = "--quiet --threads 1 export --config " + source + "/configs/tiny.yaml ";
  ASSERT_EQ(RunBbc(base + "--set train.seed=1 --out " + dir + "/m").code, 0);
  ASSERT_EQ(RunBbc(base + "--set train.seed=2 --out " + dir + "/new").code, 0);
  const auto pair = [&](const std::string& folder) {
    return ReadFile(folder + "/model.onnx") + "|" + ReadFile(folder + "/model.pt");
  };
  const std::string old_pair = pair(dir + "/m"), new_pair = pair(dir + "/new");
  ASSERT_NE(old_pair, new_pair);
  // Kill moments by progress: the staging folder made, its model.onnx written, its model.pt
  // written, the old pair moved aside for the new one.
  const auto staged = [&](const std::string& file) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string name = e.path().filename().string();
      if (name.find("m.partial-") != std::string::npos && fs::exists(e.path() / file, ec)) return true;
    }
    return false;
  };
  const std::vector<std::pair<std::string, std::function<bool()>>> moments = {
      {"the staging folder made", [&] { return AnyEntryNamed(dir, "m.partial-"); }},
      {"model.onnx staged", [&] { return staged("model.onnx"); }},
      {"model.pt staged", [&] { return staged("model.pt"); }},
      {"the old pair moved aside", [&] { return AnyEntryNamed(dir, ".old-"); }}};
  int killed = 0;
  for (const auto& [when, moment] : moments) {
    const KilledResult r = RunBbcKilledWhen(base + "--set train.seed=2 --overwrite --out " + dir + "/m", moment);
    killed += r.killed;
    const std::string now = pair(dir + "/m");
    EXPECT_TRUE(now == old_pair || now == new_pair) << "after a kill when " << when;
    for (const auto& e : fs::directory_iterator(dir + "/m")) {
      const std::string name = e.path().filename().string();
      EXPECT_TRUE(name == "model.onnx" || name == "model.pt" || name == ".bbc-output") << name;
    }
    if (!r.killed) break;
  }
  std::printf("killed %d times\n", killed);
  EXPECT_GE(killed, 2);
  ASSERT_EQ(RunBbc(base + "--set train.seed=2 --overwrite --out " + dir + "/m").code, 0);
  EXPECT_EQ(pair(dir + "/m"), new_pair);
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
    EXPECT_EQ(e.path().filename().string().find(".old-"), std::string::npos) << e.path();
  }
}

}  // namespace
}  // namespace bbc
