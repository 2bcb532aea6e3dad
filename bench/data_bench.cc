#include "bench/benchmarks.h"

#include "bench/reference.h"

#include <cstdlib>
#include <filesystem>
#include <opencv2/core/utility.hpp>

#include "common/check.h"
#include "common/process.h"
#include "common/logging.h"
#include "common/timer.h"
#include "data/rosbag.h"
#include "data/sample.h"
#include "data/synth_dataset.h"

namespace bbc {
namespace {

Json TimeSamples(const Dataset& dataset, const FastCache* cache, int samples, const std::string& name) {
  AugmentOptions augment;  // sparse-to-dense: 250-px resize, ±5°, s ∈ [1, 1.5], 304×228 crop
  SparseOptions sparse;
  sparse.split = true;  // the balanced-training case: 125 input + 125 fit corners
  sparse.noise = true;
  // Warm-up (file cache, first decode).
  MakeSample(dataset, 0, cache, &augment, sparse, 0);
  Timer timer;
  int rejected = 0;
  for (int i = 0; i < samples; ++i) {
    try {
      const Sample s = MakeSample(dataset, i % dataset.size(), cache, &augment, sparse, i);
      BBC_CHECK_EQ(s.frame.image.cols, 304);
    } catch (const Error&) {
      ++rejected;  // e.g. too few corners on a blank wall: the trainer skips those too
    }
  }
  const double seconds = timer.ElapsedSeconds();
  return {{"dataset", name}, {"fast_cache", cache != nullptr}, {"samples", samples},
          {"rejected", rejected}, {"samples_per_s", samples / seconds},
          {"ms_per_sample", 1e3 * seconds / samples}};
}

// Reads every frame in order (what bbc slam does): frames/s of the reader alone.
Json TimeSequence(const Dataset& dataset, const std::string& name, double file_mib) {
  dataset.Get(0);  // warm-up (file cache)
  Timer timer;
  for (size_t i = 0; i < dataset.size(); ++i) BBC_CHECK(!dataset.Get(i).image.empty());
  const double seconds = timer.ElapsedSeconds();
  return {{"dataset", name}, {"frames", dataset.size()}, {"frames_per_s", dataset.size() / seconds},
          {"ms_per_frame", 1e3 * seconds / dataset.size()}, {"file_mib", file_mib}};
}

double FolderMib(const std::string& folder) {
  double bytes = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(folder)) {
    if (e.is_regular_file()) bytes += static_cast<double>(e.file_size());
  }
  return bytes / 1048576.0;
}

}  // namespace

Json RunDataBenchmark(const DataBenchmarkOptions& options) {
  namespace fs = std::filesystem;
  fs::remove_all(options.scratch);
  fs::create_directories(options.scratch);
  const int threads = cv::getNumThreads();
  Json rows = Json::array();
  const double reference_before = ReferenceWorkloadMs();

  synth::SynthOptions synth;
  synth.scenes = 1;
  synth.frames = options.nyu_frames;
  LogInfo("bench data: writing a 640×480 NYUv2 h5 tree");
  synth::WriteSynthFormat("nyu-h5", synth, options.scratch + "/nyu", false);
  LogInfo("bench data: writing a " + std::to_string(options.full_sens_frames) + "-frame full-resolution .sens");
  synth.frames = options.full_sens_frames;
  synth::WriteSynthFormat("scannet-sens", synth, options.scratch + "/sens_full", false);
  synth.frames = options.sens_frames;
  synth.format_scale = 0.5;  // colour 648×484 jpeg, depth 320×240 zlib
  LogInfo("bench data: writing a " + std::to_string(options.sens_frames) + "-frame .sens");
  synth::WriteSynthFormat("scannet-sens", synth, options.scratch + "/sens", false);

  cv::setNumThreads(1);  // one core
  DatasetOptions nyu;
  nyu.kind = "nyu-h5";
  nyu.path = options.scratch + "/nyu";
  const auto nyu_set = OpenDataset(nyu);
  ExtractFastCache(*nyu_set, FastExtractOptions(), options.scratch + "/nyu_fast.h5");
  const FastCache nyu_cache(options.scratch + "/nyu_fast.h5", *nyu_set);
  rows.push_back(TimeSamples(*nyu_set, nullptr, options.samples, "nyu-h5 640×480"));
  rows.push_back(TimeSamples(*nyu_set, &nyu_cache, options.samples, "nyu-h5 640×480"));

  DatasetOptions sens_full;
  sens_full.kind = "scannet-sens";
  sens_full.path = options.scratch + "/sens_full/scene0000_00";
  rows.push_back(TimeSamples(*OpenDataset(sens_full), nullptr, options.samples,
                             "scannet-sens 1296×968 jpeg, 640×480 depth"));

  DatasetOptions sens;
  sens.kind = "scannet-sens";
  sens.path = options.scratch + "/sens/scene0000_00";
  const auto sens_set = OpenDataset(sens);
  Timer stream_timer;
  for (size_t i = 0; i < sens_set->size(); ++i) sens_set->Get(i);
  const double stream_seconds = stream_timer.ElapsedSeconds();
  // Peak memory of streaming, measured in a fresh process (this one keeps the heap of the
  // rendering above): `bbc data stats` reads every frame and reports its own peak RSS.
  const std::string self = options.bbc.empty() ? ExecutablePath() : options.bbc;
  const auto child_peak_mib = [](const std::string& command) {
    FILE* pipe = popen(command.c_str(), "r");
    if (pipe == nullptr) BBC_THROW() << "bench data: cannot run '" << command << "'";
    std::string output;
    char buffer[4096];
    while (size_t n = fread(buffer, 1, sizeof(buffer), pipe)) output.append(buffer, n);
    if (pclose(pipe) != 0) BBC_THROW() << "bench data: '" << command << "' failed";
    return Json::parse(output).at("peak_rss_mib").get<double>();
  };
  const double peak = child_peak_mib(self + " --quiet data stats --dataset scannet-sens --path " + sens.path);
  const double before = child_peak_mib(self + " --quiet data stats --dataset scannet-sens --path " + sens.path +
                                       " --stride 1000000");
  Json sens_row = TimeSamples(*sens_set, nullptr, options.samples, "scannet-sens 648×484 jpeg, 320×240 depth");
  rows.push_back(sens_row);
  rows.push_back({{"dataset", "scannet-sens stream"}, {"frames", sens_set->size()},
                  {"frames_per_s", sens_set->size() / stream_seconds},
                  {"peak_rss_mib_streaming_process", peak}, {"peak_rss_mib_one_frame_process", before},
                  {"file_mib", fs::file_size(sens.path + "/scene0000_00.sens") / 1048576.0}});
  // A TUM sequence at its real 640×480 as a folder and as a bag in each compression, read in
  // order (the bag's open includes its one pass over the headers: timed here).
  if (RosbagSupported()) {
    LogInfo("bench data: a 640×480 TUM sequence as a folder and as bags");
    synth::SynthOptions tum = synth;
    tum.frames = options.tum_frames;
    tum.format_scale = 1.0;
    synth::WriteSynthFormat("tum", tum, options.scratch + "/tum", false);
    DatasetOptions folder;
    folder.kind = "tum";
    folder.path = options.scratch + "/tum/rgbd_dataset_freiburg3_synth_0000";
    rows.push_back(TimeSequence(*OpenDataset(folder), "tum folder 640×480", FolderMib(folder.path)));
    for (const std::string compression : {"none", "lz4", "bz2"}) {
      DatasetOptions bag;
      bag.kind = "rosbag";
      bag.path = options.scratch + "/tum_" + compression + ".bag";
      WriteTumBag(folder.path, bag.path, compression);
      Timer open;
      const auto set = OpenDataset(bag);
      const double open_s = open.ElapsedSeconds();
      Json row = TimeSequence(*set, "tum bag 640×480, " + compression, fs::file_size(bag.path) / 1048576.0);
      row["open_s"] = open_s;
      rows.push_back(row);
    }
  }
  cv::setNumThreads(threads);
  fs::remove_all(options.scratch);
  const Json reference = ReferenceRecord(reference_before, ReferenceWorkloadMs());
  for (Json& row : rows) {
    row["reference"] = reference;
    AddReferenceRatios(row, reference["ms"].get<double>());
  }
  return rows;
}

}  // namespace bbc
