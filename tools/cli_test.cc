// Runs the real `bbc` binary (tools/bbc.cc, tools/cli_support.h): help, version, one-line
// errors with non-zero exits, outputs that never touch inputs, and the synth and data
// commands. The LibTorch-side commands are in net_tools_test.cc, infer in infer_test.cc,
// bbc-slam and bbc slam / ablate in slam_run_test.cc.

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

// No command deletes or rewrites what it did not write: every writing command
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

// The rest of the robustness sweep: each case one line naming the file / field / value, a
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
  // Camera files with absurd values (the sequence is 320x240).
  std::ofstream(dir + "/huge_f.yaml") << "fx: 1e308\nfy: 1e308\ncx: 160\ncy: 120\nwidth: 320\nheight: 240\n";
  std::ofstream(dir + "/far_cx.yaml") << "fx: 270\nfy: 270\ncx: 1e6\ncy: 120\nwidth: 320\nheight: 240\n";
  std::ofstream(dir + "/zero_scale.yaml") << "fx: 270\nfy: 270\ncx: 160\ncy: 120\nwidth: 320\nheight: 240\ndepth_scale: 0\n";
  std::ofstream(dir + "/deep.txt") << "10 5 1e30\n";
  fs::create_symlink(dir + "/nowhere", dir + "/dangling");  // an --out that is a link to nothing
  std::ofstream(dir + "/noise.pt") << "certainly not a zip archive";
  // A sequence whose ground-truth mesh is cut short: RPly's own complaint comes inside our line.
  fs::copy(seq, dir + "/rgbd_dataset_freiburg3_cut", fs::copy_options::recursive);
  fs::resize_file(dir + "/rgbd_dataset_freiburg3_cut/mesh.ply", fs::file_size(seq + "/mesh.ply") / 2);
  std::string image;
  for (const auto& e : fs::directory_iterator(seq + "/rgb")) image = e.path().string();
  const std::string slam_without_model = "--quiet slam --config " + source + "/configs/slam.yaml ";
  const std::string slam = slam_without_model + "--model " + dir + "/model/model.onnx ";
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
      // Absurd numbers: refused by name before they allocate, loop or crash.
      {slam + "--sequence " + seq + " --set slam.pixels.block_size=2147483647 --out " + dir + "/o",
       "slam.pixels.block_size = 2147483647: must be in [1, 4096]"},
      {slam + "--sequence " + seq + " --set slam.fusion.truncation=1e300 --out " + dir + "/o",
       "slam.fusion.truncation = 1e+300: must be in [voxel_size, 32 voxel_size]"},
      {slam + "--sequence " + seq + " --set slam.frontend.tracker.klt_window=2147483647 --out " + dir + "/o",
       "slam.frontend.tracker.klt_window = 2147483647: must be odd and in [3, 101]"},
      {slam + "--sequence " + seq + " --set slam.optimizer.num_threads=2147483647 --out " + dir + "/o",
       "slam.optimizer.num_threads = 2147483647: must be in [1, 64]"},
      {slam + "--sequence " + seq + " --camera " + dir + "/huge_f.yaml --out " + dir + "/o", "fx = 1e+308, fy = 1e+308: must be in (0, 1e6)"},
      {slam + "--sequence " + seq + " --camera " + dir + "/far_cx.yaml --out " + dir + "/o",
       "principal point (cx, cy) = (1e+06, 120) must lie inside the 320x240 image"},
      {slam + "--sequence " + seq + " --camera " + dir + "/zero_scale.yaml --out " + dir + "/o", "depth_scale = 0: must be in (0, 1e6]"},
      {slam + "--sequence " + dir + "/rgbd_dataset_freiburg3_cut --out " + dir + "/o",
       "mesh.ply: cannot read a triangle mesh (missing or corrupt PLY: "},
      // Values accepted or options dropped before: refused by name.
      {"--quiet infer --model " + dir + "/model/model.onnx --image " + image + " --sparse " + dir + "/deep.txt --out " + dir + "/o",
       "deep.txt:1: '10 5 1e30': depth 1e+30 m: must be at most 10000 m"},
      {"--quiet data show --dataset tum --path " + seq + " --seed -1 --out " + dir + "/o", "--seed"},
      {slam_without_model + "--sequence " + seq + " --model " + dir + "/model/model.pt --engine xnnpack --out " + dir + "/o",
       "engine = \"xnnpack\" runs ONNX models; a TorchScript model (model.pt) runs on LibTorch"},
      {"--quiet eval --model " + dir + "/model/model.pt --transfer --dataset tum --out " + dir + "/o",
       "--dataset: not with --transfer"},
      {"--quiet synth --world unseen --format tum --width 100 --out " + dir + "/o", "--width / --height: the unseen world is 640x480"},
      {"--quiet synth --world unseen --format tum --set synth.domain.enabled=true --out " + dir + "/o",
       "synth.domain.enabled = true: the domain randomization is the training world's"},
      {"--quiet train --config " + source + "/configs/demo.yaml --set data.path=" + dir + " --max-steps 1 --out " + dir + "/o",
       "data.path = '" + dir + "': the synth-stream renders its rooms"},
      {slam_without_model + "--sequence " + seq + " --model " + dir + "/model --out " + dir + "/o", "model: a folder, not a model file"},
      {slam_without_model + "--sequence " + seq + " --model " + dir + "/noise.pt --out " + dir + "/o", "noise.pt: not a TorchScript export"},
      {slam + "--sequence " + seq + " --out " + dir + "/dangling", "dangling: a symbolic link (to " + dir + "/nowhere); give the output folder itself"},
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

}  // namespace
}  // namespace bbc
