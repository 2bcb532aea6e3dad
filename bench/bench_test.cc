// bench/: the benchmarks run as functions with tiny workloads and return what BENCHMARKS.md
// is made from (the full runs are `bbc bench …`; their timings are never asserted here).

#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "bench/benchmarks.h"
#include "bench/reference.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

TEST(SynthBench, RowsForEveryWorldSizeAndThreadCountRelativeToOneThread) {
  synth::SynthBenchmarkOptions options;
  options.frames = 2;
  options.threads = 2;
  const Json rows = synth::RunSynthBenchmark(options);
  ASSERT_EQ(rows.size(), 12u);
  std::set<std::pair<int, int>> sizes;
  std::set<std::string> worlds;
  for (const Json& r : rows) {
    sizes.insert({r["width"].get<int>(), r["height"].get<int>()});
    worlds.insert(r["world"].get<std::string>());
    if (r["world"] == "classic") {
      EXPECT_DOUBLE_EQ(r["time_vs_classic"].get<double>(), 1.0);
    }
    EXPECT_GT(r["time_vs_classic"].get<double>(), 0.0);
    EXPECT_EQ(r["frames"].get<int>(), 2);
    EXPECT_GT(r["frames_per_s"].get<double>(), 0.0);
    EXPECT_NEAR(r["ms_per_frame"].get<double>() * r["frames_per_s"].get<double>(), 1000.0, 1e-6);
    if (r["threads"].get<int>() == 1) {
      EXPECT_DOUBLE_EQ(r["speedup_vs_1_thread"].get<double>(), 1.0);
    }
    // The figures travel as multiples of the reference workload timed in the same run.
    const double reference_ms = r["reference"]["ms"].get<double>();
    ASSERT_GT(reference_ms, 0.0);
    EXPECT_NEAR(r["frames_per_reference"].get<double>(), r["frames_per_s"].get<double>() * reference_ms / 1e3, 1e-9);
    EXPECT_NEAR(r["ms_per_frame_in_references"].get<double>(), r["ms_per_frame"].get<double>() / reference_ms, 1e-9);
  }
  EXPECT_EQ(sizes, (std::set<std::pair<int, int>>{{320, 240}, {640, 480}}));
  EXPECT_EQ(worlds, (std::set<std::string>{"classic", "randomized", "unseen"}));
}

TEST(DataBench, EveryReaderRowAndTheStreamingMemoryInAFreshProcess) {
  DataBenchmarkOptions options;
  options.samples = 2;
  options.nyu_frames = 2;
  options.full_sens_frames = 2;
  options.sens_frames = 3;
  options.tum_frames = 3;
  options.bbc = std::string(BBC_BINARY_DIR) + "/tools/bbc";
  options.scratch = testing_support::FreshDir("bench_data", false);
  const Json rows = RunDataBenchmark(options);
  ASSERT_EQ(rows.size(), 9u);  // + the TUM folder and its three bags
  EXPECT_EQ(rows[5]["dataset"], "tum folder 640×480");
  EXPECT_EQ(rows[8]["dataset"], "tum bag 640×480, bz2");
  for (int i = 5; i < 9; ++i) {
    EXPECT_EQ(rows[i]["frames"].get<int>(), 3) << i;
    EXPECT_GT(rows[i]["frames_per_s"].get<double>(), 0.0) << i;
  }
  EXPECT_EQ(rows[0]["dataset"], "nyu-h5 640×480");
  EXPECT_FALSE(rows[0]["fast_cache"].get<bool>());
  EXPECT_TRUE(rows[1]["fast_cache"].get<bool>());
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(rows[i]["samples"].get<int>(), 2) << i;
    EXPECT_GT(rows[i]["samples_per_s"].get<double>(), 0.0) << i;
  }
  for (const Json& r : rows) EXPECT_GT(r["reference"]["ms"].get<double>(), 0.0);
  EXPECT_GT(rows[0]["samples_per_reference"].get<double>(), 0.0);
  const Json& stream = rows[4];
  EXPECT_EQ(stream["frames"].get<int>(), 3);
  EXPECT_GT(stream["peak_rss_mib_streaming_process"].get<double>(), 0.0);
  EXPECT_GT(stream["file_mib"].get<double>(), 0.0);
  EXPECT_FALSE(std::filesystem::exists(options.scratch)) << "the scratch folder is removed";
}

// Rates become "<x>_per_reference", times "<key>_in_references", in nested rows too; other
// numbers and strings are left alone.
TEST(Reference, RatiosOfRatesAndTimes) {
  Json row = {{"frames_per_s", 50.0}, {"solve_ms", 8.0}, {"ms_per_frame", 20.0}, {"keyframes", 7},
              {"name", "x"}, {"nested", {{"insert_ms_total", 4.0}}}};
  AddReferenceRatios(row, 4.0);
  EXPECT_DOUBLE_EQ(row["frames_per_reference"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(row["solve_ms_in_references"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(row["ms_per_frame_in_references"].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(row["nested"]["insert_ms_total_in_references"].get<double>(), 1.0);
  EXPECT_FALSE(row.contains("keyframes_in_references"));
  EXPECT_EQ(row.size(), 9u);
  EXPECT_GT(ReferenceWorkloadMs(), 0.0);
}

}  // namespace
}  // namespace bbc
