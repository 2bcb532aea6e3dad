// WriteSynthFormat: the synthetic world in any format of the table in data/formats.h.

#include "common/check.h"
#include "common/file_util.h"
#include "common/progress.h"
#include "common/timer.h"
#include "data/formats.h"
#include "data/synth_dataset.h"

namespace bbc::synth {

SynthSummary WriteSynthFormat(const std::string& format, const SynthOptions& options,
                              const std::string& out, bool overwrite) {
  const DatasetFormat* found = FindDatasetFormat(format);
  if (found == nullptr) BBC_THROW() << "--format " << format << ": unknown format (use " << DatasetFormatList() << ")";
  if (found->write == nullptr) {
    BBC_THROW() << "--format " << format << ": rendered on demand while training (data.kind), nothing to write";
  }
  const std::string invalid = options.Validate();
  if (!invalid.empty()) throw Error(InSection("synth", invalid));
  Timer timer;
  StagingDir staging(out, overwrite);
  {
    ProgressBar progress("synth " + format, static_cast<int64_t>(options.scenes) * options.frames,
                         "frames");
    found->write(options, staging.path(), progress);
  }
  staging.Commit();
  SynthSummary summary;
  summary.scenes = options.scenes;
  summary.frames = options.scenes * options.frames;
  summary.seconds = timer.ElapsedSeconds();
  summary.out = staging.final_path();
  return summary;
}

std::string WriteSynthSequence(const SynthOptions& world, int frames, int seed, const std::string& root) {
  SynthOptions s = world;
  s.scenes = 1;
  s.frames = frames;
  s.seed = seed;
  s.val_every = 0;
  WriteSynthFormat("tum", s, root, /*overwrite=*/true);
  return root + "/rgbd_dataset_freiburg3_synth_0000";
}

}  // namespace bbc::synth
