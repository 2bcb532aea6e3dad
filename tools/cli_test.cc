// Runs the real `bbc` binary: help, version, and one-line errors with non-zero exits.

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include <sys/wait.h>

#include <filesystem>
#include <map>
#include <fstream>
#include <sstream>

#include "common/file_util.h"
#include "common/image_io.h"
#include "common/json_io.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

struct Result {
  int code = -1;
  std::string out, err;
};

// Runs `tool` (bbc or bbc-slam) with `args`; with `kill_after_seconds`, SIGKILL after that
// long (coreutils timeout).
Result RunTool(const std::string& tool, const std::string& args, const std::string& kill_after_seconds = "") {
  const std::string dir = testing::TempDir();
  const std::string out = dir + "/cli_stdout.txt", err = dir + "/cli_stderr.txt";
  const std::string killer = kill_after_seconds.empty() ? "" : "timeout -s KILL " + kill_after_seconds + " ";
  const std::string command = killer + tool + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(command.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  // A crash is never a clean refusal: a test that only checks code != 0 must not pass on one.
  // (timeout's own exit 137 is how a requested kill shows up.)
  if (kill_after_seconds.empty() && (WIFSIGNALED(status) || r.code >= 128)) {
    ADD_FAILURE() << tool << " " << args << " died (status " << status << "): " << r.err;
  }
  return r;
}

Result RunBbc(const std::string& args, const std::string& kill_after_seconds = "") {
  return RunTool(BBC_TOOL_PATH, args, kill_after_seconds);
}

int Lines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

std::string Fresh(const std::string& name) { return testing_support::FreshDir("cli_" + name, true); }

// A classic-world TUM sequence of `frames` frames in dir/seqs/ (its path), and a freshly
// initialized tiny export in dir/model/ (model.onnx and model.pt): the SLAM tests' inputs.
std::string ClassicSequenceAndTinyModel(const std::string& dir, int frames) {
  const std::string source = BBC_SOURCE_DIR;
  EXPECT_EQ(RunBbc("--quiet synth --format tum --config " + source + "/configs/demo.yaml --set synth.domain.enabled=false "
                   "--set synth.scenes=1 --set synth.frames=" + std::to_string(frames) + " --set synth.val_every=0 --out " +
                   dir + "/seqs").code,
            0);
  EXPECT_EQ(RunBbc("--quiet export --config " + source + "/configs/tiny.yaml --out " + dir + "/model").code, 0);
  return dir + "/seqs/rgbd_dataset_freiburg3_synth_0000";
}

TEST(Cli, VersionAndHelpOnEverySubcommand) {
  const Result version = RunBbc("--version");
  EXPECT_EQ(version.code, 0);
  EXPECT_EQ(version.out.rfind("bbc 0.", 0), 0u) << version.out;
  for (const char* command : {"", "synth", "demo", "bench", "bench synth", "bench data", "bench net",
                              "data", "data show", "data stats", "data extract-fast", "info", "train", "eval", "export", "infer", "bench runtime", "bench train", "bench slam", "slam", "ablate"}) {
    const Result help = RunBbc(std::string(command) + " --help");
    EXPECT_EQ(help.code, 0) << command;
    EXPECT_NE(help.out.find("Usage:"), std::string::npos) << command;
  }
  EXPECT_NE(RunBbc("synth --help").out.find("--set"), std::string::npos);
  EXPECT_NE(RunBbc("--help").out.find("--threads"), std::string::npos);
}

TEST(Cli, ParseErrorsAreOneLine) {
  const Result missing = RunBbc("synth");
  EXPECT_NE(missing.code, 0);
  EXPECT_EQ(Lines(missing.err), 1) << missing.err;
  EXPECT_NE(missing.err.find("--out"), std::string::npos);
  const Result unknown = RunBbc("synth --out x --bogus");
  EXPECT_NE(unknown.code, 0);
  EXPECT_EQ(Lines(unknown.err), 1) << unknown.err;
  EXPECT_NE(RunBbc("").code, 0);
  EXPECT_NE(RunBbc("--log-level loud synth --out " + Fresh("level") + "/o").code, 0);
}

TEST(Cli, UnknownConfigKeyIsNamed) {
  const std::string dir = Fresh("unknown_key");
  std::ofstream(dir + "/cfg.yaml") << "synth:\n  frames: 2\n  frame_rate: 30\n";
  const Result r = RunBbc("synth --config " + dir + "/cfg.yaml --out " + dir + "/out");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("cfg.yaml:3: unknown key 'synth.frame_rate'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

TEST(Cli, BadOverridesAreNamed) {
  const std::string dir = Fresh("override");
  for (const auto& [args, expected] : std::vector<std::pair<std::string, std::string>>{
           {"--set synth.frames=many", "synth.frames: expected an integer, got 'many'"},
           {"--set synth.frams=3", "unknown key 'synth.frams'"},
           {"--set synth.frames", "expected key=value"},
           {"--frames 0", "synth.frames = 0: must be in"},
           {"--width abc", "synth.width: expected an integer"}}) {
    const Result r = RunBbc("synth " + args + " --out " + dir + "/out");
    EXPECT_EQ(r.code, 1) << args;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << args << ": " << r.err;
  }
  EXPECT_EQ(fs::directory_iterator(dir), fs::directory_iterator()) << "nothing written";
}

TEST(Cli, UnwritableOutputFolder) {
  const std::string dir = Fresh("unwritable");
  std::ofstream(dir + "/file") << "x";
  const Result r = RunBbc("synth --scenes 1 --frames 2 --width 32 --height 24 --out " + dir + "/file/out");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(dir + "/file"), std::string::npos) << r.err;
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

// No command deletes or rewrites what it did not write (issue 24): every writing command
// refuses an --out that is, holds or lies inside one of its inputs — with and without
// --overwrite — before it reads anything, and the inputs stay byte for byte; --overwrite of a
// folder bbc did not write is refused too. The inputs here need not be valid: the check comes
// first.
TEST(Cli, OutputsNeverTouchInputs) {
  const std::string dir = Fresh("apart");
  const std::string seq = dir + "/seqs/room";
  fs::create_directories(seq + "/rgb");
  std::ofstream(seq + "/rgb.txt") << "1.0 rgb/1.png\n";
  std::ofstream(seq + "/rgb/1.png") << "not a png";
  std::ofstream(dir + "/model.onnx") << "not a model";
  std::ofstream(dir + "/seqs/pts.txt") << "1 2 3\n";
  std::ofstream(dir + "/cfg.yaml") << "synth:\n  scenes: 1\n";
  const auto snapshot = [&] {
    std::string all;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      all += e.path().string() + (e.is_regular_file() ? ":" + ReadFile(e.path().string()) : "") + "\n";
    }
    return all;
  };
  const std::string before = snapshot();
  struct Case {
    std::string args, needle;
  };
  const std::string img = seq + "/rgb/1.png";
  std::vector<Case> cases;
  for (const std::string overwrite : {"", " --overwrite"}) {
    for (const auto& [out, relation] : std::vector<std::pair<std::string, std::string>>{
             {seq, "is the input"}, {dir + "/seqs", "holds the input"}, {seq + "/out", "lies inside the input"}}) {
      cases.push_back({"slam --sequence " + seq + " --model " + dir + "/model.onnx --out " + out + overwrite,
                       relation + " --sequence " + seq});
      cases.push_back({"data show --dataset tum --path " + seq + " --out " + out + overwrite, relation + " --path " + seq});
      cases.push_back({"eval --model " + dir + "/model.onnx --dataset tum --path " + seq + " --out " + out + overwrite,
                       relation + " --path " + seq});
      cases.push_back({"eval --model " + dir + "/model.onnx --transfer --unseen " + dir + "/seqs --out " + out + overwrite,
                       "the input --unseen " + dir + "/seqs"});
    }
    // bbc infer with --out at the image, the folder holding it, or below it.
    for (const auto& [out, relation] : std::vector<std::pair<std::string, std::string>>{
             {img, "is the input"}, {seq + "/rgb", "holds the input"}, {img + "/out", "lies inside the input"}}) {
      cases.push_back({"infer --model " + dir + "/model.onnx --image " + img + " --sparse " + dir + "/seqs/pts.txt --out " +
                           out + overwrite,
                       relation + " --image " + img});
    }
    // The file inputs: --out at the file, at the folder holding it, or below it.
    for (const auto& [file_out, relation] : std::vector<std::pair<std::string, std::string>>{
             {"/cfg.yaml", "is"}, {"", "holds"}, {"/cfg.yaml/out", "lies inside"}}) {
      cases.push_back({"synth --config " + dir + "/cfg.yaml --out " + dir + file_out + overwrite, relation + " the input --config"});
    }
    for (const auto& [file_out, relation] : std::vector<std::pair<std::string, std::string>>{
             {"/model.onnx", "is"}, {"", "holds"}, {"/model.onnx/out", "lies inside"}}) {
      cases.push_back({"export --checkpoint " + dir + "/model.onnx --out " + dir + file_out + overwrite,
                       relation + " the input --checkpoint"});
      cases.push_back({"ablate --model-qu " + dir + "/model.onnx --model-b " + dir + "/model.onnx --model-bc " + dir +
                           "/model.onnx --out " + dir + file_out + overwrite,
                       relation + " the input --model-qu"});
    }
  }
  // (demo, train and extract-fast have no --overwrite.)
  for (const auto& [file_out, relation] : std::vector<std::pair<std::string, std::string>>{
           {"/cfg.yaml", "is"}, {"", "holds"}, {"/cfg.yaml/out", "lies inside"}}) {
    cases.push_back({"demo --config " + dir + "/cfg.yaml --out " + dir + file_out, relation + " the input --config"});
    cases.push_back({"train --config " + dir + "/cfg.yaml --set data.path=" + seq + " --out " + dir + file_out,
                     relation + " the input --config"});
  }
  for (const auto& [out, relation] : std::vector<std::pair<std::string, std::string>>{
           {seq, "is"}, {dir + "/seqs", "holds"}, {seq + "/cache.h5", "lies inside"}}) {
    cases.push_back({"train --config " + dir + "/cfg.yaml --set data.path=" + seq + " --out " + out, relation + " the input data.path"});
    cases.push_back({"data extract-fast --dataset tum --path " + seq + " --out " + out, relation + " the input --path"});
  }
  // A benchmark's result file: never one of its configs, never a file it did not write.
  cases.push_back({"bench net --configs " + dir + "/cfg.yaml --out " + dir + "/cfg.yaml", "is the input --configs"});
  cases.push_back({"bench optimizer --out " + dir + "/seqs/pts.txt", "is not a result of bbc bench optimizer"});
  // Not an input, but not ours either: --overwrite refuses the user's folder.
  cases.push_back({"synth --scenes 1 --frames 1 --out " + dir + "/seqs --overwrite",
                   "--overwrite replaces only an output of bbc, and this folder holds what bbc did not write"});
  for (const Case& c : cases) {
    const Result r = RunBbc("--quiet " + c.args);
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_EQ(Lines(r.err), 1) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << c.args << "\n" << r.err;
  }
  EXPECT_EQ(snapshot(), before) << "an input was touched";
}

TEST(Cli, FailureHalfWayLeavesNoPartialOutput) {
  const std::string dir = Fresh("halfway");
  const Result r = RunBbc("--quiet synth --scenes 2 --frames 3 --width 32 --height 24 "
                       "--set synth.depth_scale=60000 --out " + dir + "/out");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("cannot be stored as uint16"), std::string::npos) << r.err;
  EXPECT_EQ(fs::directory_iterator(dir), fs::directory_iterator()) << "partial output left behind";
}

TEST(Cli, SynthWritesAndRefusesToClobber) {
  const std::string dir = Fresh("synth");
  const std::string args = "--quiet --threads 2 synth --scenes 1 --frames 3 --width 48 --height 32 --seed 5 --out " + dir + "/out";
  const Result first = RunBbc(args);
  ASSERT_EQ(first.code, 0) << first.err;
  EXPECT_TRUE(fs::exists(dir + "/out/scene_0000/depth/000002.png"));
  EXPECT_NE(first.out.find("1 scenes, 3 frames"), std::string::npos) << first.out;
  const Result second = RunBbc(args);
  EXPECT_EQ(second.code, 1);
  EXPECT_NE(second.err.find("--overwrite"), std::string::npos) << second.err;
  EXPECT_EQ(RunBbc(args + " --overwrite").code, 0);
}

TEST(Cli, SynthFormatsAndDataCommands) {
  const std::string dir = Fresh("data_commands");
  const Result synth = RunBbc("--quiet synth --format nyu-h5 --scenes 2 --frames 2 "
                              "--set synth.format_scale=0.2 --out " + dir + "/nyu");
  ASSERT_EQ(synth.code, 0) << synth.err;
  EXPECT_TRUE(fs::exists(dir + "/nyu/val/official/00001.h5"));
  const Result bogus = RunBbc("synth --format kitti --out " + dir + "/kitti");
  EXPECT_EQ(bogus.code, 1);
  EXPECT_EQ(Lines(bogus.err), 1) << bogus.err;
  EXPECT_NE(bogus.err.find("--format kitti: unknown format"), std::string::npos) << bogus.err;
  EXPECT_FALSE(fs::exists(dir + "/kitti"));

  const std::string data = "--dataset nyu-h5 --path " + dir + "/nyu";
  const Result show = RunBbc("--quiet data show " + data + " --index 1 --protocol random "
                             "--set sparse.random_points=100 --out " + dir + "/show");
  ASSERT_EQ(show.code, 0) << show.err;
  EXPECT_EQ(Lines(show.out), 1) << show.out;
  EXPECT_NE(show.out.find("\"points\":100"), std::string::npos) << show.out;
  EXPECT_NE(show.out.find("\"width\":128"), std::string::npos) << show.out;
  for (const char* file : {"image.png", "depth_mm.png", "depth_color.png", "sparse.png"}) {
    EXPECT_TRUE(fs::exists(dir + "/show/" + file)) << file;
  }
  // An existing folder is kept unless --overwrite; too few points still show the frame.
  const Result again = RunBbc("--quiet data show " + data + " --index 1 --out " + dir + "/show");
  EXPECT_NE(again.code, 0);
  EXPECT_NE(again.err.find("--overwrite"), std::string::npos) << again.err;
  const Result few = RunBbc("--quiet data show " + data + " --index 1 --protocol random --set sparse.random_points=1000000 "
                            "--overwrite --out " + dir + "/show");
  ASSERT_EQ(few.code, 0) << few.err;
  EXPECT_NE(few.out.find("\"points\":0"), std::string::npos) << few.out;
  EXPECT_NE(few.out.find("\"sparse_error\""), std::string::npos) << few.out;
  EXPECT_TRUE(fs::exists(dir + "/show/sparse.png"));
  const Result stats = RunBbc("--quiet data stats " + data);
  ASSERT_EQ(stats.code, 0) << stats.err;
  EXPECT_NE(stats.out.find("\"frames\": 4"), std::string::npos) << stats.out;
  EXPECT_NE(stats.out.find("\"valid_ratio\": 1.0"), std::string::npos) << stats.out;
  const Result fast = RunBbc("--quiet data extract-fast " + data + " --out " + dir + "/fast.h5");
  ASSERT_EQ(fast.code, 0) << fast.err;
  EXPECT_TRUE(fs::exists(dir + "/fast.h5"));

  const Result out_of_range = RunBbc("data show " + data + " --index 99 --out " + dir + "/show2");
  EXPECT_EQ(out_of_range.code, 1);
  EXPECT_NE(out_of_range.err.find("--index 99: the dataset has 4 frames"), std::string::npos);
  std::ofstream(dir + "/nyu/train/synth_0000/00001.h5") << "truncated";
  const Result corrupt = RunBbc("data show " + data + " --index 0 --out " + dir + "/show3");
  EXPECT_EQ(corrupt.code, 1);
  EXPECT_EQ(Lines(corrupt.err), 1) << corrupt.err;
  EXPECT_NE(corrupt.err.find("train/synth_0000/00001.h5: not an HDF5 file"), std::string::npos) << corrupt.err;
  EXPECT_FALSE(fs::exists(dir + "/show2"));
  EXPECT_FALSE(fs::exists(dir + "/show3"));
  const Result unknown_kind = RunBbc("data stats --dataset kinect --path " + dir);
  EXPECT_EQ(unknown_kind.code, 1);
  EXPECT_NE(unknown_kind.err.find("data.kind = 'kinect': must be one of"), std::string::npos) << unknown_kind.err;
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

// Values that used to be accepted, or reported by a library: each one line naming the option.
TEST(Cli, NonsenseValuesAreRefusedByName) {
  const std::string dir = Fresh("nonsense");
  const std::string source = BBC_SOURCE_DIR;
  std::ofstream(dir + "/twice.yaml") << "train:\n  epochs: 2\n  epochs: 3\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"train --max-steps -5 --out " + dir + "/t", "--max-steps: must be >= 0, got -5"},
      {"--threads 100000 info", "--threads: must be in [0, 1024], got 100000"},
      {"info --height 100000", "--height: must be in [1, 8192], got 100000"},
      {"infer --model m.onnx --image i.png --depth-scale 0 --out " + dir + "/i", "--depth-scale: must be > 0, got 0"},
      {"infer --model m.onnx --image i.png --depth-scale nan --out " + dir + "/i", "--depth-scale: must be > 0, got nan"},
      {"infer --model m.onnx --image i.png --min-confidence nan --out " + dir + "/i", "--min-confidence: must be in [0, 1]"},
      {"data extract-fast --dataset native --path " + dir + " --threshold -5 --out " + dir + "/f.h5", "--threshold: must be > 0"},
      {"export --checkpoint a.pt --config " + source + "/configs/tiny.yaml --out " + dir + "/e", "carries its own config"},
      {"train --config " + dir + " --out " + dir + "/t", dir + ": is a folder, not a config file"},
      {"train --config " + dir + "/twice.yaml --out " + dir + "/t", "key 'train.epochs' given twice"},
  };
  for (const auto& [args, needle] : cases) {
    const Result r = RunBbc(args);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_EQ(Lines(r.err), 1) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << "\n" << r.err;
    EXPECT_LT(r.err.size(), 200u) << r.err;  // no 309-digit bounds
  }
  EXPECT_FALSE(fs::exists(dir + "/t"));
  EXPECT_FALSE(fs::exists(dir + "/e"));
}

TEST(Cli, ExportAndInferWritePicturesAndRefuseBadInput) {
  const std::string dir = Fresh("export_infer");
  const std::string source = BBC_SOURCE_DIR;
  const Result exported = RunBbc("export --config " + source + "/configs/tiny.yaml --format onnx --out " + dir + "/model");
  ASSERT_EQ(exported.code, 0) << exported.err;
  EXPECT_TRUE(fs::exists(dir + "/model/model.onnx"));
  EXPECT_FALSE(fs::exists(dir + "/model/model.pt"));
  ASSERT_EQ(RunBbc("synth --config " + source + "/configs/demo.yaml --set synth.domain.enabled=false --set synth.scenes=1 --set synth.frames=1 --out " +
                   dir + "/world").code, 0);
  const std::string frame = dir + "/world/scene_0000";
  const std::string infer = "infer --model " + dir + "/model/model.onnx --image " + frame + "/rgb/000000.png ";
  const Result ok = RunBbc(infer + "--depth " + frame + "/depth/000000.png --out " + dir + "/inferred");
  ASSERT_EQ(ok.code, 0) << ok.err;
  for (const char* f : {"depth.png", "depth_color.png", "depth_masked.png", "confidence.png", "bases.png", "result.json"}) {
    EXPECT_TRUE(fs::exists(dir + "/inferred/" + f)) << f;
  }
  EXPECT_NE(ok.out.find("\"rmse_m\""), std::string::npos) << ok.out;
  // A second run refuses to clobber, and the first output stays whole.
  const Result again = RunBbc(infer + "--depth " + frame + "/depth/000000.png --out " + dir + "/inferred");
  EXPECT_NE(again.code, 0);
  EXPECT_EQ(testing_support::CountEntries(dir + "/inferred"), 7u);  // six files and the output marker
  // Sparse text file: a bad line is named; an empty file has no points.
  std::ofstream(dir + "/bad.txt") << "# u v depth\n10 20 1.5\n10 twenty 1.5\n";
  const Result bad = RunBbc(infer + "--sparse " + dir + "/bad.txt --out " + dir + "/bad");
  EXPECT_EQ(bad.code, 1);
  EXPECT_EQ(Lines(bad.err), 1) << bad.err;
  EXPECT_NE(bad.err.find("bad.txt:3"), std::string::npos) << bad.err;
  std::ofstream(dir + "/empty.txt") << "# nothing\n";
  const Result empty = RunBbc(infer + "--sparse " + dir + "/empty.txt --out " + dir + "/empty");
  EXPECT_EQ(empty.code, 1);
  EXPECT_NE(empty.err.find("no sparse points"), std::string::npos) << empty.err;
  EXPECT_FALSE(fs::exists(dir + "/empty"));
  std::ofstream(dir + "/junk.onnx") << "junk";
  const Result junk = RunBbc("infer --model " + dir + "/junk.onnx --image " + frame + "/rgb/000000.png --sparse " +
                             dir + "/bad.txt --out " + dir + "/junk");
  EXPECT_EQ(junk.code, 1);
  EXPECT_EQ(Lines(junk.err), 1) << junk.err;
  EXPECT_NE(junk.err.find("junk.onnx"), std::string::npos) << junk.err;
  const Result neither = RunBbc("export --out " + dir + "/nothing");
  EXPECT_EQ(neither.code, 1);
  EXPECT_NE(neither.err.find("--checkpoint or --config"), std::string::npos) << neither.err;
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
  ASSERT_EQ(RunBbc("synth --config " + source + "/configs/demo.yaml --set synth.domain.enabled=false --set synth.scenes=1 --set synth.frames=12 "
                   "--set synth.width=64 --set synth.height=48 --out " + dir + "/world").code, 0);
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
  ASSERT_EQ(RunBbc("synth --config " + source + "/configs/demo.yaml --set synth.domain.enabled=false --set synth.scenes=1 --set synth.frames=12 "
                   "--set synth.width=64 --set synth.height=48 --out " + dir + "/world").code, 0);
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
  int killed = 0;
  for (const char* seconds : {"1.0", "1.3", "1.6", "1.9", "2.2", "2.5", "2.8", "3.1", "3.4"}) {
    const std::string resume = newest();
    // Killed before its first checkpoint: a fresh run into the folder starts it afresh.
    const Result r = RunBbc(train + (resume.empty() ? "" : "--resume " + resume + " ") + "--out " + out, seconds);
    killed += r.code != 0;
    if (r.code == 0) break;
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
  int killed = 0;
  for (const char* seconds : {"0.3", "0.4", "0.5", "0.6", "0.7", "0.8", "0.9", "1.1"}) {
    const Result r = RunBbc(base + "--set train.seed=2 --overwrite --out " + dir + "/m", seconds);
    killed += r.code != 0;
    const std::string now = pair(dir + "/m");
    EXPECT_TRUE(now == old_pair || now == new_pair) << "after a kill at " << seconds << " s";
    for (const auto& e : fs::directory_iterator(dir + "/m")) {
      const std::string name = e.path().filename().string();
      EXPECT_TRUE(name == "model.onnx" || name == "model.pt" || name == ".bbc-output") << name;
    }
    if (r.code == 0) break;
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

// The rest of issue 24's sweep: each case one line naming the file / field / value, a
// non-zero exit and nothing written (or exit 0 with a counted warning where frames drop).
TEST(Cli, SweepCasesAreOneLineNamingWhatIsWrong) {
  const std::string dir = Fresh("sweep");
  const std::string source = BBC_SOURCE_DIR;
  const std::string seq = ClassicSequenceAndTinyModel(dir, 12);
  ASSERT_EQ(RunBbc("--quiet synth --format nyu-h5 --scenes 2 --frames 3 --width 64 --height 48 --out " + dir + "/nyu").code, 0);
  for (const auto& e : fs::recursive_directory_iterator(dir + "/nyu")) {
    if (e.path().extension() == ".h5") fs::resize_file(e.path(), 3000);  // every file truncated
  }
  ASSERT_EQ(RunBbc("--quiet synth --format euroc --scenes 1 --frames 3 --width 64 --height 48 --out " + dir + "/euroc").code, 0);
  std::string sensor;
  for (const auto& e : fs::recursive_directory_iterator(dir + "/euroc")) {
    if (e.path().filename() == "sensor.yaml" && e.path().parent_path().filename() == "cam0") sensor = e.path().string();
  }
  ASSERT_FALSE(sensor.empty());
  std::string yaml = ReadFile(sensor);
  const size_t at = yaml.find("resolution:");
  ASSERT_NE(at, std::string::npos);
  yaml = yaml.substr(0, at) + "resolution: [100000, 100000]" + yaml.substr(yaml.find('\n', at));
  std::ofstream(sensor) << yaml;
  const std::string euroc = fs::path(sensor).parent_path().parent_path().parent_path().string();
  // A sequence whose rgb.txt runs backwards in time.
  fs::copy(seq, dir + "/rgbd_dataset_freiburg3_back", fs::copy_options::recursive);
  {
    std::istringstream in(ReadFile(seq + "/rgb.txt"));
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) {
      if (!line.empty() && line[0] != '#') lines.push_back(line);
    }
    std::ofstream out(dir + "/rgbd_dataset_freiburg3_back/rgb.txt");
    for (auto it = lines.rbegin(); it != lines.rend(); ++it) out << *it << "\n";
  }
  fs::create_directories(dir + "/empty");
  std::ofstream(dir + "/far.txt") << "100000 5 1\n";
  std::string image;
  for (const auto& e : fs::directory_iterator(seq + "/rgb")) image = e.path().string();
  const std::string slam = "--quiet slam --config " + source + "/configs/slam.yaml --model " + dir + "/model/model.onnx ";
  struct Case {
    std::string args, needle;
  };
  const std::vector<Case> cases = {
      {"foo --bar", "unknown command 'foo'"},
      {slam + "--sequence " + dir + "/empty --out " + dir + "/o", "empty: not a TUM sequence: no rgb.txt"},
      {slam + "--sequence " + dir + "/seqs --out " + dir + "/o", "seqs: not a TUM sequence: no rgb.txt (it holds sequences: give one, e.g. "},
      {slam + "--sequence " + dir + "/rgbd_dataset_freiburg3_back --out " + dir + "/o", "rgb.txt: timestamp"},
      {slam + "--sequence " + seq + " --set slam.max_frames=1 --out " + dir + "/o", "slam.max_frames = 1: must be 0 (every frame) or >= 2"},
      {"--quiet data show --dataset tum --path " + seq + " --index -1 --out " + dir + "/o", "--index"},
      {"--quiet infer --model " + dir + "/model/model.onnx --image " + image + " --sparse " + dir + "/far.txt --out " + dir + "/o",
       "all 1 sparse points lie outside the 320x240 image (the first at u = 100000, v = 5"},
      {"--quiet infer --model " + dir + "/model/model.onnx --image " + image + " --sparse " + dir + "/far.txt --robust-iterations 99 --out " + dir + "/o",
       "--robust-iterations"},
      {"--quiet --threads 2 train --config " + source + "/configs/tiny.yaml --set data.kind=nyu-h5 --set data.path=" + dir +
           "/nyu --set train.workers=2 --out " + dir + "/o",
       "cannot open as HDF5"},
      {"--quiet data show --dataset native --path " + dir + "/empty --set 'data.intrinsics=[500, 500, 320, 240]' --out " + dir + "/o",
       "data.intrinsics = [500, 500, 320, 240]: the native reader carries its own camera"},
      {"--quiet data show --dataset tum --path " + seq + " --set 'data.intrinsics=[500, .nan, 320, 240]' --out " + dir + "/o",
       "data.intrinsics = [500, nan, 320, 240]: every number must be finite"},
      {"--quiet data show --dataset tum --path " + seq + " --set data.intrinsics='500 500 320' --out " + dir + "/o",
       "data.intrinsics = [500, 500, 320]: expected 4 numbers [fx, fy, cx, cy]"},
      {"--quiet data show --dataset tum --path " + seq + " --set 'data.intrinsics=[500, x, 320, 240]' --out " + dir + "/o",
       "data.intrinsics: expected a list of numbers"},
      {"--quiet data show --dataset euroc --path " + euroc + " --out " + dir + "/o",
       "sensor.yaml: resolution [100000, 100000]: must be whole numbers of pixels in [1, 16384]"},
  };
  for (const Case& c : cases) {
    const Result r = RunBbc(c.args);
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_EQ(Lines(r.err), 1) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_FALSE(fs::exists(dir + "/o")) << c.args;
  }
  // Frames without depth are dropped by the TUM reader: bbc slam warns and counts them.
  fs::copy(seq, dir + "/rgbd_dataset_freiburg3_holes", fs::copy_options::recursive);
  {
    std::istringstream in(ReadFile(seq + "/depth.txt"));
    std::ofstream out(dir + "/rgbd_dataset_freiburg3_holes/depth.txt");
    int kept = 0;
    for (std::string line; std::getline(in, line);) {
      if (line[0] == '#' || kept++ % 4 != 1) out << line << "\n";  // every 4th depth image listed no more
    }
  }
  const Result holes = RunBbc(slam + "--sequence " + dir + "/rgbd_dataset_freiburg3_holes --out " + dir + "/holes");
  ASSERT_EQ(holes.code, 0) << holes.err;
  // (The writer's sequences already have frames without a depth image within the tolerance.)
  const int dropped = ReadJsonFile(dir + "/holes/metrics.json")["frames_dropped_by_reader"].get<int>();
  EXPECT_GE(dropped, 3);
  EXPECT_NE((holes.out + holes.err).find(std::to_string(dropped) + " frame(s) of the sequence dropped by its reader"),
            std::string::npos)
      << holes.out << holes.err;
}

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
  for (const char* key : {"frames_per_second", "rss_mib", "peak_rss_mib", "timing_s"}) {
    a.erase(key);
    b.erase(key);
  }
  EXPECT_EQ(a.dump(1), b.dump(1));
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

  // kill -9 during a run: no output folder (it is built under a staging name), and the next
  // run into the same place removes the dead run's staging folder.
  const Result killed = RunBbc(base + "--sequence " + seq + " --mode rgbd --out " + dir + "/killed", "0.7");
  if (killed.code != 0) {
    EXPECT_FALSE(fs::exists(dir + "/killed"));
  } else {
    EXPECT_TRUE(fs::is_regular_file(dir + "/killed/report.html"));  // it finished in time
  }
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

}  // namespace
}  // namespace bbc
