#include "common/prefetcher.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <random>
#include <stdexcept>
#include <string>

// The loader behind training (common/prefetcher.h). These tests also run under the thread
// sanitizer (docs/reliability.md, "Sanitizers").

namespace bbc {
namespace {

// Item i after a pseudo-random delay, so workers finish out of order.
std::string Slow(int64_t i) {
  std::this_thread::sleep_for(std::chrono::microseconds((i * 7919) % 500));
  return "item " + std::to_string(i);
}

TEST(Prefetcher, ItemsComeInOrderWhateverTheWorkerCount) {
  for (int workers : {0, 1, 3, 8}) {
    Prefetcher<std::string> loader(200, workers, Slow);
    std::string item;
    int64_t expected = 0;
    double waited = 0;
    while (loader.Next(&item, &waited)) EXPECT_EQ(item, "item " + std::to_string(expected++)) << workers;
    EXPECT_EQ(expected, 200) << workers;
    EXPECT_FALSE(loader.Next(&item));
    EXPECT_GE(waited, 0.0);
  }
}

TEST(Prefetcher, StaysAtMostWorkersPlusOneAhead) {
  std::atomic<int64_t> made{0};
  const int workers = 3;
  Prefetcher<int64_t> loader(100, workers, [&](int64_t i) {
    ++made;
    return i;
  });
  int64_t item = -1;
  for (int64_t k = 0; k < 10; ++k) {
    ASSERT_TRUE(loader.Next(&item));
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    // Returned k + 1 items; at most workers + 1 beyond them were started.
    EXPECT_LE(made.load(), k + 1 + workers + 1);
  }
}

TEST(Prefetcher, AnErrorReachesTheNextThatWouldReturnIt) {
  Prefetcher<int64_t> loader(50, 4, [](int64_t i) -> int64_t {
    if (i == 17) throw std::runtime_error("frame 17 is corrupt");
    return i;
  });
  int64_t item = -1;
  for (int64_t k = 0; k < 17; ++k) {
    ASSERT_TRUE(loader.Next(&item));
    EXPECT_EQ(item, k);
  }
  try {
    loader.Next(&item);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "frame 17 is corrupt");
  }
}

TEST(Prefetcher, DestroyedMidwayJoinsItsWorkers) {
  std::atomic<int> running{0};
  for (int round = 0; round < 20; ++round) {
    Prefetcher<int64_t> loader(1000, 4, [&](int64_t i) {
      ++running;
      std::this_thread::sleep_for(std::chrono::microseconds(100));
      --running;
      return i;
    });
    int64_t item;
    for (int k = 0; k < round; ++k) ASSERT_TRUE(loader.Next(&item));
  }
  EXPECT_EQ(running.load(), 0);
}

}  // namespace
}  // namespace bbc
