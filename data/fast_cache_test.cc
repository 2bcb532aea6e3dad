#include "data/fast_cache.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "common/check.h"
#include "common/file_util.h"
#include "data/sample.h"
#include "data/synth_dataset.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

std::string MakeNative(const std::string& name, int seed) {
  const std::string out = testing::TempDir() + "/fast_cache_" + name;
  fs::remove_all(out);
  synth::SynthOptions options;
  options.scenes = 1;
  options.frames = 4;
  options.width = 160;
  options.height = 120;
  options.seed = seed;
  synth::WriteSynthDataset(options, out, false);
  return out;
}

std::unique_ptr<Dataset> Open(const std::string& path, const std::string& split = "all") {
  DatasetOptions d;
  d.kind = "native";
  d.path = path;
  d.split = split;
  d.test_every = 2;
  return OpenDataset(d);
}

TEST(FastCache, StoresTheCornersAndChecksTheIdentity) {
  const std::string root = MakeNative("a", 1);
  const auto dataset = Open(root);
  const std::string cache_path = root + "/fast.h5";
  FastExtractOptions extract;
  extract.max_corners = 300;
  ExtractFastCache(*dataset, extract, cache_path);
  const FastCache cache(cache_path, *dataset);
  ASSERT_EQ(cache.size(), 4u);
  const std::vector<Corner> expected = DetectFast(ToGray(dataset->Get(2).image), extract.threshold, 300);
  const std::vector<Corner> stored = cache.Corners(2);
  ASSERT_EQ(stored.size(), expected.size());
  EXPECT_EQ(stored[5].u, expected[5].u);
  EXPECT_EQ(stored[5].score, expected[5].score);

  // Another dataset, another split: refused with both identities named.
  const auto other = Open(MakeNative("b", 2));
  try {
    (void)FastCache(cache_path, *other);
    FAIL();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("fast.h5: FAST cache made for dataset '" + dataset->Identity()), std::string::npos) << m;
    EXPECT_NE(m.find(other->Identity()), std::string::npos) << m;
  }
  EXPECT_TRUE(ThrowsErrorWith([&] { FastCache(cache_path, *Open(root, "train")); },
                              "fast.h5: FAST cache made for dataset 'native:4:"));
  WriteFileAtomic(root + "/corrupt.h5", "garbage");
  EXPECT_TRUE(ThrowsErrorWith([&] { FastCache(root + "/corrupt.h5", *dataset); },
                              "corrupt.h5: not an HDF5 file (or truncated/corrupt)"));
  EXPECT_TRUE(ThrowsErrorWith([&] { FastCache(root + "/missing.h5", *dataset); }, "missing.h5: cannot open"));
}

TEST(MakeSample, UsesTheCacheThroughAugmentation) {
  const std::string root = MakeNative("sample", 3);
  const auto dataset = Open(root);
  ExtractFastCache(*dataset, FastExtractOptions(), root + "/fast.h5");
  const FastCache cache(root + "/fast.h5", *dataset);
  AugmentOptions augment;
  augment.resize_height = 120;
  augment.crop_width = 144;
  augment.crop_height = 108;
  SparseOptions sparse;
  sparse.fast_points = 40;
  sparse.fit_points = 40;
  sparse.split = true;
  const Sample sample = MakeSample(*dataset, 1, &cache, &augment, sparse, 7);
  EXPECT_EQ(sample.frame.image.size(), cv::Size(144, 108));
  EXPECT_EQ(sample.sparse.input.size(), 40u);
  EXPECT_EQ(sample.sparse.fit.size(), 40u);
  for (size_t i = 0; i < sample.sparse.input.size(); ++i) {
    const auto& p = sample.sparse.input.pixel[i];
    EXPECT_EQ(sample.sparse.input.depth[i], sample.frame.depth.at<float>(p.y(), p.x()))
        << "points lie on the augmented depth";
  }
  const Sample again = MakeSample(*dataset, 1, &cache, &augment, sparse, 7);
  EXPECT_EQ(again.sparse.input.uv, sample.sparse.input.uv);
}

}  // namespace
}  // namespace bbc
