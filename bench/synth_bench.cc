#include "bench/benchmarks.h"

#include "bench/reference.h"

#include <functional>
#include <opencv2/core/utility.hpp>

#include "common/check.h"
#include "common/progress.h"
#include "common/timer.h"
#include "synth/world.h"
#include "unseen/unseen_world.h"

namespace bbc::synth {

Json RunSynthBenchmark(const SynthBenchmarkOptions& options) {
  // The three worlds along their own camera paths: the classic training world, the randomized
  // one (whole frames: shadows, camera effects, the depth sensor; synth/domain.h) and the unseen
  // world (unseen/unseen_world.h).
  SynthOptions classic;
  classic.frames = std::max(2, options.frames);
  SynthOptions randomized = classic;
  randomized.domain.enabled = true;
  const SynthSequence classic_room(classic, 0, 30.0);
  // The first randomized room with a free camera path.
  std::unique_ptr<SynthSequence> randomized_room;
  for (int index = 0; !randomized_room; ++index) {
    try {
      randomized_room = std::make_unique<SynthSequence>(randomized, index, 30.0);
    } catch (const Error&) {
      if (index == 20) throw;
    }
  }
  const unseen::UnseenRoom unseen_room(1);
  using RenderFn = std::function<void(const PinholeCamera&, int frame)>;
  const std::vector<std::pair<const char*, RenderFn>> worlds = {
      {"classic", [&](const PinholeCamera& c, int f) { classic_room.Render(c, f / 30.0, f); }},
      {"randomized", [&](const PinholeCamera& c, int f) { randomized_room->Render(c, f / 30.0, f); }},
      {"unseen", [&](const PinholeCamera& c, int f) {
         cv::Mat bgr, depth;
         unseen_room.Render(c, f / 30.0, &bgr, &depth);
       }}};
  Json rows = Json::array();
  const int previous_threads = cv::getNumThreads();
  const double reference_before = ReferenceWorkloadMs();
  ProgressBar progress("bench synth", 2LL * 3 * 2 * (options.frames + 1), "frames");
  for (const auto& [width, height] : {std::pair{320, 240}, std::pair{640, 480}}) {
    classic.width = width;
    classic.height = height;
    const PinholeCamera camera = classic.Camera();
    double classic_fps[2] = {0, 0};
    for (const auto& [world, render] : worlds) {
      double single_fps = 0.0;
      for (int t = 0; t < 2; ++t) {
        const int threads = t == 0 ? 1 : options.threads;
        cv::setNumThreads(threads);
        render(camera, 0);  // warm-up
        progress.Advance();
        Timer timer;
        for (int f = 0; f < options.frames; ++f) {
          render(camera, f);
          progress.Advance();
        }
        const double seconds = timer.ElapsedSeconds();
        const double fps = options.frames / seconds;
        if (t == 0) single_fps = fps;
        if (std::string(world) == "classic") classic_fps[t] = fps;
        rows.push_back({{"world", world},
                        {"width", width},
                        {"height", height},
                        {"threads", threads},
                        {"frames", options.frames},
                        {"frames_per_s", fps},
                        {"ms_per_frame", 1e3 * seconds / options.frames},
                        {"speedup_vs_1_thread", fps / single_fps},
                        {"time_vs_classic", classic_fps[t] / fps}});
      }
    }
  }
  progress.Finish();
  cv::setNumThreads(previous_threads);
  // Every row also in multiples of the reference workload timed in this run.
  const Json reference = ReferenceRecord(reference_before, ReferenceWorkloadMs());
  for (Json& row : rows) {
    row["reference"] = reference;
    AddReferenceRatios(row, reference["ms"].get<double>());
  }
  return rows;
}

}  // namespace bbc::synth
