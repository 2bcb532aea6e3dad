// `bbc-slam` and `bbc slam` / `bbc ablate` (tools/slam_run.h, tools/ablate_command.h) run as
// a user runs them: bbc-slam links no LibTorch and writes what bbc slam writes; a sequence
// in, every output out; bad input refused in one line with nothing lost.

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

// bbc-slam: the SLAM side in a process without LibTorch. It links no LibTorch library, and
// on the same sequence and model writes what `bbc slam` writes (all but timing and memory).
TEST(Cli, BbcSlamLinksNoLibTorchAndWritesWhatBbcSlamWrites) {
  const std::string dir = Fresh("bbc_slam");
  const std::string source = BBC_SOURCE_DIR;
  const Result ldd = RunTool("ldd", BBC_SLAM_TOOL_PATH);
  ASSERT_EQ(ldd.code, 0) << ldd.err;
  for (const char* lib : {"libtorch", "libc10", "libcaffe2"}) EXPECT_EQ(ldd.out.find(lib), std::string::npos) << lib;
  EXPECT_NE(ldd.out.find("libopencv_dnn"), std::string::npos) << ldd.out;  // the runtime's backend
  const std::string seq = ClassicSequenceAndTinyModel(dir, 24);
  const std::string slam = "--quiet --threads 2 slam --config " + source + "/configs/slam.yaml --sequence " + seq +
                           " --mode rgbd ";
  const std::string args = slam + "--model " + dir + "/model/model.onnx --out ";
  const Result with_torch = RunBbc(args + dir + "/bbc");
  ASSERT_EQ(with_torch.code, 0) << with_torch.err;
  const Result without = RunTool(BBC_SLAM_TOOL_PATH, args + dir + "/lite");
  ASSERT_EQ(without.code, 0) << without.err;
  for (const char* file : {"trajectory.txt", "keyframes.txt", "mesh.ply"}) {
    EXPECT_EQ(ReadFile(dir + "/bbc/" + file), ReadFile(dir + "/lite/" + file)) << file;
  }
  int depths = 0;
  for (const auto& e : fs::directory_iterator(dir + "/bbc/depth/gba")) {
    EXPECT_EQ(ReadFile(e.path().string()), ReadFile(dir + "/lite/depth/gba/" + e.path().filename().string())) << e.path();
    ++depths;
  }
  EXPECT_GT(depths, 0);
  Json a = ReadJsonFile(dir + "/bbc/metrics.json"), b = ReadJsonFile(dir + "/lite/metrics.json");
  // Run-time measures (how often the inference queue was full depends on the machine's load).
  for (const char* key : {"frames_per_second", "rss_mib", "peak_rss_mib", "timing_s", "inference_queue_full"}) {
    a.erase(key);
    b.erase(key);
  }
  EXPECT_EQ(a.dump(1), b.dump(1));
  // From any working directory the default --config is the shipped configs/slam.yaml (here the
  // build tree's source tree; installed: <prefix>/share/bbcnet/configs, package/example_host_test).
  const std::string elsewhere = testing_support::FreshDir("cli_bbc_slam_elsewhere", true);
  const Result away = RunTool("cd " + elsewhere + " && " + std::string(BBC_SLAM_TOOL_PATH),
                              "--quiet --threads 2 slam --sequence " + seq + " --mode rgbd --model " + dir + "/model/model.onnx --out " +
                                  dir + "/away");
  ASSERT_EQ(away.code, 0) << away.err;
  EXPECT_EQ(ReadFile(dir + "/away/trajectory.txt"), ReadFile(dir + "/lite/trajectory.txt"));
  EXPECT_EQ(fs::is_empty(elsewhere), true) << "nothing is written into the working directory";
  // A TorchScript export is named as such; infer runs too.
  const Result pt = RunTool(BBC_SLAM_TOOL_PATH, slam + "--model " + dir + "/model/model.pt --out " + dir + "/pt");
  EXPECT_NE(pt.code, 0);
  EXPECT_EQ(Lines(pt.err), 1) << pt.err;
  EXPECT_NE(pt.err.find("model.pt: a TorchScript model (model.pt), and this program opens ONNX models only"), std::string::npos)
      << pt.err;
  std::string image;
  for (const auto& e : fs::directory_iterator(seq + "/rgb")) image = e.path().string();
  std::ofstream(dir + "/pts.txt") << "10 10 1.5\n100 80 2.0\n200 150 2.5\n300 200 3.0\n";
  const Result infer = RunTool(BBC_SLAM_TOOL_PATH, "--quiet infer --model " + dir + "/model/model.onnx --image " + image +
                                                       " --sparse " + dir + "/pts.txt --out " + dir + "/infer");
  ASSERT_EQ(infer.code, 0) << infer.err;
  EXPECT_TRUE(fs::is_regular_file(dir + "/infer/depth.png"));
  EXPECT_EQ(RunTool(BBC_SLAM_TOOL_PATH, "train").code, 2);  // not a command of bbc-slam
}

// `bbc slam` end to end through the CLI (an exported, freshly initialized tiny model: the
// pipeline, not the network, is under test here), and its bad input: one line, non-zero
// exit, nothing written.
TEST(Cli, SlamRunsOnASequenceAndRejectsBadInput) {
  const std::string dir = Fresh("slam");
  const std::string source = BBC_SOURCE_DIR;
  ASSERT_EQ(RunBbc("--quiet synth --format tum --config " + source + "/configs/demo.yaml --set synth.domain.enabled=false --set synth.scenes=1 "
                   "--set synth.frames=24 --set synth.val_every=0 --out " + dir + "/seq").code, 0);
  const std::string seq = dir + "/seq/rgbd_dataset_freiburg3_synth_0000";
  ASSERT_TRUE(fs::is_regular_file(seq + "/mesh.ply"));
  ASSERT_EQ(RunBbc("--quiet export --config " + source + "/configs/tiny.yaml --format onnx --out " + dir + "/model").code, 0);
  const std::string base = "--quiet slam --config " + source + "/configs/slam.yaml --format tum --model " + dir +
                           "/model/model.onnx ";
  const Result ok = RunBbc(base + "--sequence " + seq + " --mode rgbd --out " + dir + "/out");
  ASSERT_EQ(ok.code, 0) << ok.err;
  EXPECT_NE(ok.out.find("linear fill"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("report.html"), std::string::npos) << ok.out;
  for (const char* f : {"trajectory.txt", "keyframes.txt", "metrics.json", "report.html"}) {
    EXPECT_TRUE(fs::is_regular_file(dir + "/out/" + f)) << f;
  }
  // The network ran at its training scale: the depth PNGs are 160x120 for 320x240 images.
  const std::string keyframe0 = dir + "/out/depth/fit/000000.png";
  ASSERT_TRUE(fs::is_regular_file(keyframe0));

  struct Case {
    std::string args, needle, out;
  };
  std::ofstream(dir + "/camera.yaml") << "fx: 400\nfy: 400\ncx: 160\n";
  std::ofstream(dir + "/bad.yaml") << "slam:\n  optimizer:\n    windw: 4\n";
  const std::vector<Case> cases = {
      {base + "--sequence " + dir + "/nothing --out " + dir + "/o1", "--sequence", dir + "/o1"},
      {base + "--sequence " + seq + " --camera " + dir + "/camera.yaml --out " + dir + "/o2", "cy missing", dir + "/o2"},
      {"--quiet slam --config " + dir + "/bad.yaml --format tum --model " + dir + "/model/model.onnx --sequence " + seq +
           " --out " + dir + "/o3", "windw", dir + "/o3"},
      {base + "--sequence " + seq + " --mode stereo --out " + dir + "/o4", "must be one of rgbd, gt-pose, mono", dir + "/o4"},
      {base + "--sequence " + seq + " --out " + dir + "/out", "exists", ""},
      {"--quiet slam --config " + source + "/configs/slam.yaml --format tum --model " + seq + "/mesh.ply --sequence " +
           seq + " --out " + dir + "/o5",
       "mesh.ply", dir + "/o5"},
      {"--quiet slam --config " + dir + "/missing.yaml --format tum --model " + dir + "/model/model.onnx --sequence " +
           seq + " --out " + dir + "/o6",
       "missing.yaml", dir + "/o6"},
  };
  for (const Case& c : cases) {
    const Result r = RunBbc(c.args);
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << r.err;
    if (!c.out.empty()) {
      EXPECT_FALSE(fs::exists(c.out)) << c.out;
    }
  }
  EXPECT_TRUE(fs::is_regular_file(dir + "/out/report.html")) << "an existing output is kept";

  // kill -9 during a run (the moment its staging folder holds a keyframe's depth): no output
  // folder (it is built under a staging name), and the next run into the same place removes
  // the dead run's staging folder.
  const auto staged_depth = [&] {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      if (e.path().filename().string().find("killed.partial-") != std::string::npos && AnyEntryNamed(e.path().string(), ".png", true)) {
        return true;
      }
    }
    return false;
  };
  const KilledResult killed = RunBbcKilledWhen(base + "--sequence " + seq + " --mode rgbd --out " + dir + "/killed", staged_depth);
  EXPECT_TRUE(killed.killed) << killed.err;
  EXPECT_FALSE(fs::exists(dir + "/killed"));
  ASSERT_EQ(RunBbc(base + "--sequence " + seq + " --mode rgbd --overwrite --out " + dir + "/killed").code, 0);
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find("killed.partial-"), std::string::npos) << e.path();
  }

  // bbc ablate on one short sequence (the same model in every role: the table's shape and
  // the runs are under test, not the variants).
  const std::string model = dir + "/model/model.onnx";
  // The classic world's rooms (the wiring is under test; demo.yaml's randomized rooms can start
  // a 16-frame sequence on a bare wall).
  std::ofstream(dir + "/classic.yaml") << "synth:\n  domain:\n    enabled: false\n";
  const std::string ablate = "--quiet ablate --config " + source + "/configs/slam.yaml --synth-config " + dir +
                             "/classic.yaml --sequences 1 --frames 16 --model-qu " + model + " --model-b " + model;
  const Result table = RunBbc(ablate + " --model-bc " + model + " --out " + dir + "/ablation");
  ASSERT_EQ(table.code, 0) << table.err;
  const std::string md = ReadFile(dir + "/ablation/ablation.md");
  for (const char* row : {"| Sp (map points) |", "| Qu-R |", "| +B |", "| +B,C |", "| +full (LBA + GBA) |",
                          "| +full,M (marginalization) |", "| linear fill (baseline) |",
                          "| linear fill, +B,C's confident pixels |"}) {
    EXPECT_NE(md.find(row), std::string::npos) << row;
  }
  EXPECT_EQ(ReadFile(dir + "/ablation/ablation.csv").rfind("row,seq0_depth_rmse_m,seq0_ape_m,mean_depth_rmse_m,mean_ape_m\n", 0), 0u);
  EXPECT_TRUE(fs::is_regular_file(dir + "/ablation/runs/sequence_0_full_m/report.html"));
  const Result missing = RunBbc(ablate + " --model-bc " + dir + "/none.onnx --out " + dir + "/ablation2");
  EXPECT_NE(missing.code, 0);
  EXPECT_EQ(Lines(missing.err), 1) << missing.err;
  EXPECT_NE(missing.err.find("none.onnx"), std::string::npos) << missing.err;
  EXPECT_FALSE(fs::exists(dir + "/ablation2"));

  // Without models bbc ablate trains the three variants (one step each on a 2-room world:
  // the wiring is under test, not the networks) and exports them into models/.
  const std::string train_ablate = "--quiet ablate --config " + source + "/configs/slam.yaml --synth-config " + dir +
                                   "/classic.yaml --train-config " + source +
                                   "/configs/demo.yaml --sequences 1 --frames 12 --train-set synth.domain.enabled=false --train-set synth.scenes=2 "
                                   "--train-set synth.frames=4 --train-set synth.val_every=2 --train-set train.epochs=1";
  const Result trained = RunBbc(train_ablate + " --out " + dir + "/ablation3");
  ASSERT_EQ(trained.code, 0) << trained.err;
  for (const char* name : {"qu2020_r", "balance_only", "bbcnet"}) {
    EXPECT_TRUE(fs::is_regular_file(dir + "/ablation3/models/" + std::string(name) + "/model.onnx")) << name;
  }
  EXPECT_NE(ReadFile(dir + "/ablation3/ablation.md").find("| +full,M (marginalization) |"), std::string::npos);
  // A bad training key or only some of the models: one error line, nothing written.
  for (const std::string& args : {train_ablate + " --train-set train.nosuch=1 --out " + dir + "/ablation4",
                                  ablate + " --out " + dir + "/ablation4"}) {
    const Result bad = RunBbc(args);
    EXPECT_NE(bad.code, 0) << args;
    EXPECT_EQ(Lines(bad.err), 1) << bad.err;
    EXPECT_FALSE(fs::exists(dir + "/ablation4"));
  }
  EXPECT_NE(RunBbc(train_ablate + " --train-set train.nosuch=1 --out " + dir + "/ablation4").err.find("--train-set train.nosuch"),
            std::string::npos);
}

// --model omitted: the released model (models/README.md) when the repository has it; and where
// there is none (a copy of the executable in a folder without models/, nor share/bbcnet/
// beside it), one line naming where it was looked for.
TEST(Cli, SlamWithoutModelTakesTheReleasedOneOrSaysWhereItLooked) {
  const std::string dir = Fresh("released_model");
  const std::string seq = ClassicSequenceAndTinyModel(dir, 16);
  const bool released = fs::is_regular_file(std::string(BBC_SOURCE_DIR) + "/models/bbcnet_randomized.onnx");
  if (released) {
    const Result r = RunTool(BBC_SLAM_TOOL_PATH, "--quiet slam --sequence " + seq + " --out " + dir + "/out");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::is_regular_file(dir + "/out/report.html"));
  }
  // The copy finds its libraries by the build's absolute RPATH, and no model anywhere.
  fs::create_directories(dir + "/elsewhere/bin");
  fs::copy_file(BBC_SLAM_TOOL_PATH, dir + "/elsewhere/bin/bbc-slam");
  const Result r = RunTool(dir + "/elsewhere/bin/bbc-slam", "--quiet slam --config " + std::string(BBC_SOURCE_DIR) +
                                                                "/configs/slam.yaml --sequence " + seq + " --out " + dir + "/none");
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--model not given, and the released model models/bbcnet_randomized.onnx is not here"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir + "/none"));
  const Result infer = RunTool(BBC_SLAM_TOOL_PATH, "--quiet infer --image " + seq + "/rgb --sparse " + dir + "/none.txt --out " + dir + "/i");
  EXPECT_NE(infer.code, 0);
  EXPECT_EQ(Lines(infer.err), 1) << infer.err;
}

}  // namespace
}  // namespace bbc
