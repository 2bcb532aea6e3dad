// `bbc infer` (tools/infer.h) run as a user runs it: pictures written, bad input refused in
// one line.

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

}  // namespace
}  // namespace bbc
