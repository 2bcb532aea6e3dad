#pragma once

// The mapping tests' sequence: one synthetic TUM sequence of the classic world, 320×240,
// written under the temporary folder `name` (replaced); returns the sequence's folder (the
// writer's .bbc-output marker beside it is not a sequence).

#include <filesystem>
#include <string>

#include "data/synth_dataset.h"

namespace bbc::testing_support {

inline std::string WriteSyntheticTumSequence(const std::string& name, int frames) {
  namespace fs = std::filesystem;
  const std::string root = (fs::temp_directory_path() / name).string();
  fs::remove_all(root);
  fs::create_directories(root);
  synth::SynthOptions o;
  o.scenes = 1;
  o.frames = frames;
  o.format_scale = 0.5;
  o.val_every = 0;
  synth::WriteSynthFormat("tum", o, root + "/tum", true);
  for (const auto& e : fs::directory_iterator(root + "/tum")) {
    if (e.is_directory()) return e.path().string();
  }
  return std::string();
}

}  // namespace bbc::testing_support
