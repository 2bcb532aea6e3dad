// One libFuzzer target per dataset reader (docs/reliability.md, "Fuzzing"): the reader's
// files in a small dataset written by our own writer are replaced, one at a time, by the
// fuzz input. Built once per entry of kTargets, with BBC_FUZZ_DATASET naming the entry.

#include <cstring>
#include <memory>

#include "fuzz/fuzz_support.h"

namespace {

struct Target {
  const char* name;  // the CMake target is fuzz_<name>
  const char* kind;  // DatasetOptions::kind
  const char* open_path;
  const char* split;
  std::vector<std::string> files;
};

const std::vector<Target>& Targets() {
  static const std::vector<Target> targets = {
      {"native", "native", "", "all",
       {"dataset.json", "scene_0000/poses.txt", "scene_0000/intrinsics.txt", "scene_0000/depth/*.png",
        "scene_0000/rgb/*.png"}},
      {"nyu_mat", "nyu-mat", "nyu_depth_v2_labeled.mat", "train", {"nyu_depth_v2_labeled.mat", "splits.mat"}},
      {"nyu_h5", "nyu-h5", "", "train", {"train/synth_0000/*.h5"}},
      {"scannet_sens", "scannet-sens", "scene0000_00", "all", {"scene0000_00/scene0000_00.sens"}},
      {"scannet_frames", "scannet-frames", "scene0000_00", "all",
       {"scene0000_00/intrinsic/intrinsic_color.txt", "scene0000_00/intrinsic/intrinsic_depth.txt",
        "scene0000_00/pose/*.txt", "scene0000_00/color/*.jpg", "scene0000_00/depth/*.png"}},
      {"tum", "tum", "rgbd_dataset_freiburg3_synth_0000", "all",
       {"rgbd_dataset_freiburg3_synth_0000/rgb.txt", "rgbd_dataset_freiburg3_synth_0000/depth.txt",
        "rgbd_dataset_freiburg3_synth_0000/groundtruth.txt", "rgbd_dataset_freiburg3_synth_0000/depth/*.png",
        "rgbd_dataset_freiburg3_synth_0000/rgb/*.png"}},
      {"euroc", "euroc", "synth_0000", "all",
       {"synth_0000/mav0/cam0/data.csv", "synth_0000/mav0/cam0/sensor.yaml",
        "synth_0000/mav0/state_groundtruth_estimate0/data.csv", "synth_0000/mav0/cam0/data/*.png"}},
  };
  return targets;
}

std::unique_ptr<bbc::fuzz::DatasetUnderFuzz> dataset;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  for (const Target& t : Targets()) {
    if (std::strcmp(t.name, BBC_FUZZ_DATASET) != 0) continue;
    dataset = std::make_unique<bbc::fuzz::DatasetUnderFuzz>(t.kind, t.open_path, t.files, t.split);
  }
  if (!dataset) bbc::fuzz::FailWithMessage(std::string("no dataset target ") + BBC_FUZZ_DATASET);
  bbc::fuzz::WriteSeedsIntoEmptyCorpora(*argc, *argv, dataset->Seeds());
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  dataset->Run(data, size);
  return 0;
}
