// Dataset::Get() is thread-safe (data/dataset.h): the trainer's data-loading workers call it
// at once. Every reader, four threads reading every frame together, gives what one thread
// reads alone. Also run under the thread sanitizer (docs/reliability.md, "Sanitizers").

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <thread>

#include "data/dataset.h"
#include "data/synth_dataset.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

struct Case {
  const char* kind;
  const char* open_path;
};

TEST(DatasetConcurrency, FourThreadsReadWhatOneReads) {
  // OpenCV's own thread pool (TBB) synchronizes in uninstrumented code that the thread
  // sanitizer cannot see: OpenCV runs on the calling thread here, the readers' threads are ours.
  cv::setNumThreads(0);
  const Case cases[] = {{"native", ""},
                        {"nyu-mat", "/nyu_depth_v2_labeled.mat"},
                        {"nyu-h5", ""},
                        {"tum", "/rgbd_dataset_freiburg3_synth_0000"},
                        {"euroc", "/synth_0000"},
                        {"scannet-sens", "/scene0000_00"},
                        {"scannet-frames", "/scene0000_00"}};
  synth::SynthOptions options;
  options.scenes = 1;
  options.frames = 6;
  options.width = 32;
  options.height = 24;
  options.format_scale = 0.1;
  options.val_every = 0;
  for (const Case& c : cases) {
    const std::string dir = testing_support::FreshDir(std::string("concurrency_") + c.kind, false);
    synth::WriteSynthFormat(c.kind, options, dir, false);
    DatasetOptions d;
    d.kind = c.kind;
    d.path = dir + c.open_path;
    const auto dataset = OpenDataset(d);
    ASSERT_EQ(dataset->size(), 6u) << c.kind;
    std::vector<Frame> alone;
    for (size_t i = 0; i < dataset->size(); ++i) alone.push_back(dataset->Get(i));
    std::vector<std::vector<Frame>> together(4, std::vector<Frame>(dataset->size()));
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) {
      threads.emplace_back([&, t] {
        // Each thread in its own order, so the reads interleave differently.
        for (size_t k = 0; k < dataset->size(); ++k) {
          const size_t n = dataset->size(), r = (k + t) % n;
          const size_t i = t % 2 == 1 ? n - 1 - r : r;
          together[t][i] = dataset->Get(i);
        }
      });
    }
    for (std::thread& th : threads) th.join();
    for (int t = 0; t < 4; ++t) {
      for (size_t i = 0; i < dataset->size(); ++i) {
        const Frame& a = alone[i];
        const Frame& b = together[t][i];
        ASSERT_FALSE(b.image.empty()) << c.kind << " thread " << t << " frame " << i;
        EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0) << c.kind << " frame " << i;
        if (!a.depth.empty()) {
          EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_INF), 0) << c.kind << " frame " << i;
        }
        EXPECT_EQ(a.id, b.id);
      }
    }
  }
}

}  // namespace
}  // namespace bbc
