// Two `bbc train` processes on loopback (c10d Gloo, torchrun's environment variables) reach
// the same weights as one process with the combined batch.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "common/config.h"
#include "common/file_util.h"
#include "data/synth_dataset.h"
#include "tests/support/test_support.h"
#include "tests/support/micro_config.h"
#include "train/checkpoint.h"

namespace bbc {
namespace {

std::string WriteConfig(const std::string& dir, const std::string& data, int batch) {
  // Group norm: independent of the batch split, so the comparison can be exact.
  ProjectConfig c = testing_support::MicroConfig(data, batch, {"net.norm=group"});
  c.train.val_samples = 1;
  const std::string path = dir + "/config_b" + std::to_string(batch) + ".yaml";
  WriteFileAtomic(path, OptionsToYaml(c));
  return path;
}

double MaxDifference(BBCNet& a, BBCNet& b) {
  double worst = 0;
  const auto pa = a->parameters(), pb = b->parameters();
  for (size_t i = 0; i < pa.size(); ++i) worst = std::max(worst, (pa[i] - pb[i]).abs().max().item<double>());
  return worst;
}

TEST(Distributed, TwoRanksEqualOneProcessWithTheCombinedBatch) {
  const std::string dir = testing_support::FreshDir("distributed");
  synth::SynthOptions o;
  o.scenes = 1;
  o.frames = 12;
  o.width = 64;
  o.height = 48;
  synth::WriteSynthDataset(o, dir + "/data", false);
  const std::string tool = BBC_TOOL_PATH;
  const std::string single = WriteConfig(dir, dir + "/data", 4), ranks = WriteConfig(dir, dir + "/data", 2);
  const std::string common = " --threads 1 --quiet train --max-steps 3 ";
  ASSERT_EQ(std::system((tool + common + "--config " + single + " --out " + dir + "/single > " + dir + "/single.log 2>&1").c_str()), 0);
  const int port = 20000 + static_cast<int>(::getpid() % 20000);
  const std::string env = "WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port);
  const std::string both = "(" + env + " RANK=1 " + tool + common + "--config " + ranks + " --out " + dir +
                           "/rank1 > " + dir + "/rank1.log 2>&1 & " + env + " RANK=0 " + tool + common +
                           "--config " + ranks + " --out " + dir + "/ddp > " + dir + "/rank0.log 2>&1; r0=$?; wait $!; r1=$?; "
                           "exit $((r0 + r1)))";
  ASSERT_EQ(std::system(("bash -c '" + both + "'").c_str()), 0) << ReadFile(dir + "/rank0.log") << ReadFile(dir + "/rank1.log");
  EXPECT_FALSE(std::filesystem::exists(dir + "/rank1/checkpoints")) << "only rank 0 writes checkpoints";

  BBCNet one = LoadModel(dir + "/single/checkpoints/step_00000003.pt");
  BBCNet ddp = LoadModel(dir + "/ddp/checkpoints/step_00000003.pt");
  ProjectConfig config;
  LoadOptions(single, {}, config);
  torch::manual_seed(config.train.seed);
  BBCNet initial(config.net);
  const double moved = MaxDifference(one, initial);
  const double apart = MaxDifference(one, ddp);
  EXPECT_GT(moved, 1e-3) << "training changed the weights";
  EXPECT_LT(apart, 1e-5) << "moved " << moved;
}

}  // namespace
}  // namespace bbc
