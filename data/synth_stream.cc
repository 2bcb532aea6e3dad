#include "data/synth_stream.h"

#include <list>
#include <mutex>

#include "common/check.h"
#include "common/random.h"

namespace bbc {
namespace {

// Train indices are bounded only so that size() is a number.
constexpr size_t kStreamBound = size_t{1} << 40;
// Rooms kept rendered-ready (scene + camera path) for the views that follow.
constexpr size_t kRoomCache = 8;

class SynthStream : public Dataset {
 public:
  SynthStream(const DatasetOptions& options, const synth::SynthOptions& world)
      : world_(world), split_(options.split == "test" ? "test" : "train") {
    const std::string invalid = world.Validate();
    if (!invalid.empty()) throw Error(InSection("synth", invalid));
    size_ = split_ == "test" ? static_cast<size_t>(world.stream_test_frames) : kStreamBound;
    // The held-out frames are each a view of their own.
    reuse_ = split_ == "test" ? 1 : static_cast<size_t>(world.stream_reuse);
    pool_ = static_cast<size_t>(world.stream_pool);
  }

  size_t size() const override { return size_; }
  std::string kind() const override { return "synth-stream"; }
  bool streamed() const override { return split_ == "train"; }

  std::string FrameId(size_t index) const override {
    BBC_CHECK_LT(index, size_);
    const size_t view = ViewOf(index), views = world_.stream_views_per_room;
    return "stream/" + split_ + "/room_" + std::to_string(view / views) + "/view_" + std::to_string(view % views);
  }

  Frame Get(size_t index) const override {
    BBC_CHECK_LT(index, size_);
    const size_t view = ViewOf(index);
    if (reuse_ == 1) return Render(view);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& [v, frame] : views_) {
        if (v == view) return Copy(frame);
      }
    }
    Frame frame = Render(view);
    std::lock_guard<std::mutex> lock(mutex_);
    views_.emplace_front(view, Copy(frame));
    if (views_.size() > pool_ + kRoomCache) views_.pop_back();
    return frame;
  }

 protected:
  std::string ShapeKey() const override { return split_; }

 private:
  struct Room {
    size_t index;
    uint64_t seed;
    PinholeCamera camera;
    std::unique_ptr<synth::SynthSequence> sequence;
  };

  // The rendered view frame `index` shows: with reuse K and pool P, frames gP K … (g + 1)P K − 1
  // show views gP … (g + 1)P − 1, each K times, P frames apart.
  size_t ViewOf(size_t index) const {
    if (reuse_ == 1) return index;
    const size_t block = pool_ * reuse_;
    return (index / block) * pool_ + (index % block) % pool_;
  }

  static Frame Copy(const Frame& f) {
    Frame out = f;
    out.image = f.image.clone();
    out.depth = f.depth.clone();
    return out;
  }

  // View `view` (room view / V, its view view mod V): a function of (synth options, split,
  // view) only.
  Frame Render(size_t view) const {
    const size_t views = world_.stream_views_per_room;
    const std::shared_ptr<const Room> room = RoomAt(view / views);
    const uint64_t key = HashCombine(room->seed, view % views);
    // A point of the path drawn from the key: the path is a closed loop that repeats, and ten
    // minutes of it cover the whole loop many times.
    const double time = 600.0 * (static_cast<double>(key >> 11) / 9007199254740992.0);
    const synth::RenderedFrame rendered = room->sequence->Render(room->camera, time, key);
    Frame frame;
    frame.image = rendered.bgr;
    frame.depth = rendered.depth;
    frame.camera = room->camera;
    frame.T_cam_world = room->sequence->path().PoseAt(time);
    frame.timestamp = time;
    frame.id = "stream/" + split_ + "/room_" + std::to_string(view / views) + "/view_" + std::to_string(view % views);
    ValidateFrame(frame, "synth-stream " + frame.id);
    return frame;
  }

  std::shared_ptr<const Room> RoomAt(size_t index) const {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& room : cache_) {
        if (room->index == index) return room;
      }
    }
    auto room = std::make_shared<Room>();
    room->index = index;
    // The split's key keeps test rooms out of training; a room without a collision-free
    // camera path is replaced by the next draw of the same key (deterministic).
    const uint64_t base = HashCombine(HashCombine(static_cast<uint64_t>(world_.seed), split_ == "test" ? 0x7e57 : 0x7a1e), index);
    for (int attempt = 0; !room->sequence; ++attempt) {
      room->seed = HashCombine(base, attempt);
      synth::Scene scene = synth::GenerateScene(room->seed, world_.Scenes());
      scene.name = "stream_" + split_ + "_" + std::to_string(index);
      try {
        room->sequence = std::make_unique<synth::SynthSequence>(world_, std::move(scene), world_.fps);
      } catch (const Error&) {
        if (attempt == 15) throw;
      }
    }
    room->camera = StreamCamera(world_, room->seed);
    std::lock_guard<std::mutex> lock(mutex_);
    cache_.push_front(room);
    if (cache_.size() > kRoomCache) cache_.pop_back();
    return room;
  }

  const synth::SynthOptions world_;
  const std::string split_;
  size_t size_ = 0, reuse_ = 1, pool_ = 1;
  mutable std::mutex mutex_;
  mutable std::list<std::shared_ptr<const Room>> cache_;
  // Rendered views for their next uses (reuse > 1), newest first.
  mutable std::list<std::pair<size_t, Frame>> views_;
};

}  // namespace

PinholeCamera StreamCamera(const synth::SynthOptions& world, uint64_t room_seed) {
  if (!world.domain.enabled) return world.Camera();
  Rng rng(HashCombine(room_seed, 0xca3e7a));
  const double f = synth::DrawIn(world.domain.focal_scale, rng.Uniform()) * world.width;
  const double jitter = world.domain.principal_jitter;
  return PinholeCamera(f, f, (world.width - 1) / 2.0 + jitter * world.width * rng.Uniform(-1, 1),
                       (world.height - 1) / 2.0 + jitter * world.height * rng.Uniform(-1, 1), world.width,
                       world.height);
}

std::unique_ptr<Dataset> OpenSynthStream(const DatasetOptions& options, const synth::SynthOptions& world) {
  return std::make_unique<SynthStream>(options, world);
}

}  // namespace bbc
