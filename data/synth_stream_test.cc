// data.kind synth-stream (data/synth_stream.h): deterministic for a seed, independent of the
// order frames are asked for, test rooms apart from training rooms, intrinsics within the
// configured range, and one clear error where it cannot be used.

#include "data/synth_stream.h"

#include <gtest/gtest.h>

#include <set>
#include <thread>

#include "data/formats.h"
#include "data/synth_dataset.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

synth::SynthOptions World() {
  synth::SynthOptions o;
  o.width = 64;
  o.height = 48;
  o.domain.enabled = true;
  o.stream_test_frames = 6;
  o.stream_views_per_room = 2;
  return o;
}

DatasetOptions Stream(const std::string& split) {
  DatasetOptions d;
  d.kind = "synth-stream";
  d.split = split;
  return d;
}

double Difference(const Frame& a, const Frame& b) {
  return cv::norm(a.image, b.image, cv::NORM_L1) + cv::norm(a.depth, b.depth, cv::NORM_L1);
}

TEST(SynthStream, FramesAreAFunctionOfTheSeedAndIndexOnly) {
  const synth::SynthOptions world = World();
  const auto a = OpenDataset(Stream("train"), &world);
  const auto b = OpenDataset(Stream("train"), &world);
  EXPECT_TRUE(a->streamed());
  EXPECT_GE(a->size(), size_t{1} << 40);
  // Asked in other orders, from other threads: the same frames.
  const Frame a5 = a->Get(5), a2 = a->Get(2);
  Frame b2, b5;
  std::thread t([&] { b5 = b->Get(5); });
  b2 = b->Get(2);
  t.join();
  EXPECT_EQ(Difference(a5, b5), 0.0);
  EXPECT_EQ(Difference(a2, b2), 0.0);
  EXPECT_EQ(a5.id, "stream/train/room_2/view_1");
  EXPECT_EQ(a->FrameId(5), a5.id);
  EXPECT_GT(Difference(a->Get(4), a5), 0.0);  // two views of room 2 differ
  // Another seed: another world.
  synth::SynthOptions other = world;
  other.seed = 2;
  EXPECT_GT(Difference(OpenDataset(Stream("train"), &other)->Get(5), a5), 0.0);
  // Every frame carries its camera, pose and a depth with valid pixels.
  EXPECT_TRUE(a5.T_cam_world.has_value());
  EXPECT_EQ(a5.image.size(), cv::Size(64, 48));
  EXPECT_GT(cv::countNonZero(a5.depth > 0), 64 * 48 / 2);
}

// Rendering ahead (synth.stream_reuse): each view is used stream_reuse times, stream_pool
// frames apart, then the next pool; the uses are the very frame rendered once, in any order
// and from any instance; the test split is not reused.
TEST(SynthStream, ReusedViewsArePoolFramesApartAndTheSame) {
  synth::SynthOptions world = World();
  world.stream_reuse = 3;
  world.stream_pool = 5;
  const synth::SynthOptions plain = World();
  const auto stream = OpenDataset(Stream("train"), &world);
  const auto fresh = OpenDataset(Stream("train"), &plain);
  // Pool 0: frames 0 … 14 show views 0 … 4 three times; pool 1 starts at frame 15 with view 5.
  for (size_t i = 0; i < 15; ++i) EXPECT_EQ(stream->FrameId(i), fresh->FrameId(i % 5)) << i;
  EXPECT_EQ(stream->FrameId(15), fresh->FrameId(5));
  EXPECT_EQ(stream->FrameId(22), fresh->FrameId(7));
  const Frame first = stream->Get(2), again = stream->Get(7), third = stream->Get(12);
  EXPECT_EQ(Difference(first, again), 0.0);
  EXPECT_EQ(Difference(first, third), 0.0);
  // The same frame as the stream without reuse renders for that view.
  EXPECT_EQ(Difference(first, fresh->Get(2)), 0.0);
  EXPECT_GT(Difference(stream->Get(15), first), 0.0);
  // Another instance, asked backwards from two threads, gives the same frames.
  const auto other = OpenDataset(Stream("train"), &world);
  std::vector<Frame> frames(20);
  std::thread a([&] {
    for (int i = 19; i >= 0; i -= 2) frames[static_cast<size_t>(i)] = other->Get(static_cast<size_t>(i));
  });
  for (int i = 18; i >= 0; i -= 2) frames[static_cast<size_t>(i)] = other->Get(static_cast<size_t>(i));
  a.join();
  for (size_t i = 0; i < 20; ++i) EXPECT_EQ(Difference(frames[i], stream->Get(i)), 0.0) << i;
  // A use is a copy: changing it changes no later use.
  Frame mine = stream->Get(3);
  mine.image.setTo(0);
  EXPECT_GT(cv::norm(stream->Get(8).image, cv::NORM_L1), 0.0);
  // The held-out frames are views of their own.
  const auto test = OpenDataset(Stream("test"), &world), test_fresh = OpenDataset(Stream("test"), &plain);
  for (size_t i = 0; i < test->size(); ++i) EXPECT_EQ(test->FrameId(i), test_fresh->FrameId(i));
  synth::SynthOptions bad = world;
  bad.stream_reuse = 0;
  EXPECT_TRUE(ThrowsErrorWith([&] { OpenDataset(Stream("train"), &bad); }, "stream_reuse = 0"));
}

TEST(SynthStream, TestRoomsAreHeldOutAndFinite) {
  const synth::SynthOptions world = World();
  const auto train = OpenDataset(Stream("train"), &world);
  const auto test = OpenDataset(Stream("test"), &world);
  EXPECT_FALSE(test->streamed());
  ASSERT_EQ(test->size(), 6u);
  EXPECT_EQ(test->FrameId(0), "stream/test/room_0/view_0");
  // Room k of the test split is not room k of the training split.
  for (size_t i = 0; i < test->size(); ++i) EXPECT_GT(Difference(test->Get(i), train->Get(i)), 0.0) << i;
  // Its identity is the world's: another seed is another test set.
  synth::SynthOptions other = world;
  other.seed = 9;
  EXPECT_EQ(test->Identity(), OpenDataset(Stream("test"), &world)->Identity());
  EXPECT_NE(test->Identity(), OpenDataset(Stream("test"), &other)->Identity());
}

TEST(SynthStream, IntrinsicsVaryWithinTheConfiguredRange) {
  synth::SynthOptions world = World();
  world.domain.focal_scale = {0.72, 0.9};
  world.domain.principal_jitter = 0.02;
  const auto stream = OpenDataset(Stream("train"), &world);
  std::set<double> focals;
  for (size_t i = 0; i < 24; i += 2) {
    const PinholeCamera camera = stream->Get(i).camera;
    EXPECT_GE(camera.fx(), 0.72 * 64 - 1e-9);
    EXPECT_LE(camera.fx(), 0.9 * 64 + 1e-9);
    EXPECT_EQ(camera.fx(), camera.fy());
    EXPECT_LE(std::abs(camera.cx() - 31.5), 0.02 * 64 + 1e-9);
    EXPECT_LE(std::abs(camera.cy() - 23.5), 0.02 * 48 + 1e-9);
    focals.insert(camera.fx());
  }
  EXPECT_GE(focals.size(), 10u);
  double lo = 1e9, hi = 0;
  for (double f : focals) lo = std::min(lo, f), hi = std::max(hi, f);
  EXPECT_GT(hi - lo, 0.3 * (0.9 - 0.72) * 64);
  // The classic world keeps its one camera.
  world.domain.enabled = false;
  EXPECT_EQ(StreamCamera(world, 1).fx(), world.Camera().fx());
  EXPECT_EQ(StreamCamera(world, 2).fx(), world.Camera().fx());
}

TEST(SynthStream, CannotBeUsedWhereThereIsNoWorldOrNothingToWrite) {
  EXPECT_TRUE(ThrowsErrorWith([] { OpenDataset(Stream("train")); }, "data.kind = synth-stream: this command reads datasets on disk only"));
  const std::string out = testing_support::FreshDir("stream_write", false);
  EXPECT_TRUE(ThrowsErrorWith([&] { synth::WriteSynthFormat("synth-stream", World(), out, false); },
                              "--format synth-stream: rendered on demand while training (data.kind), nothing to write"));
  EXPECT_FALSE(std::filesystem::exists(out));
  synth::SynthOptions bad = World();
  bad.domain.light_power = {8.0, 2.5};
  EXPECT_TRUE(ThrowsErrorWith([&] { OpenDataset(Stream("train"), &bad); }, "synth.domain.light_power = [8, 2.5]"));
  EXPECT_NE(FindDatasetFormat("synth-stream"), nullptr);
}

}  // namespace
}  // namespace bbc
