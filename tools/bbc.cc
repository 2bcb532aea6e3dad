// The `bbc` command line: thin CLI11 subcommands over the libraries.

#include <CLI/CLI.hpp>
#include <sstream>
#include <limits>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <opencv2/core/utility.hpp>
#include <thread>
#include <type_traits>

#include "common/benchmark.h"
#include "common/check.h"
#include "common/table.h"
#include "common/config.h"
#include "common/logging.h"
#include "common/process.h"
#include "common/progress.h"
#include "common/version.h"
#include "bench/benchmarks.h"
#include "data/fast_cache.h"
#include "data/inspect.h"
#include "common/file_util.h"
#ifdef BBC_RUNTIME_TORCHSCRIPT
#include "runtime/torchscript.h"
#endif
#include "common/timer.h"
#include "data/synth_dataset.h"
#include "unseen/unseen_world.h"
#include "tools/demo.h"
#include "tools/infer.h"
#include "tools/net_tools.h"
#include "tools/ablate_command.h"
#include "tools/cli_support.h"
#include "tools/slam_run.h"
#include "train/project_config.h"

namespace bbc {

namespace {

// --config and --set on a subcommand, resolved into a ProjectConfig.
struct ConfigFlags {
  std::string path;
  std::vector<std::string> overrides;

  void Add(CLI::App* command, const std::string& default_path = "") {
    path = default_path;
    command->add_option("--config", path, "YAML config file")->capture_default_str();
    command->add_option("--set", overrides, "Override a config key, e.g. --set synth.frames=10")
        ->type_name("KEY=VALUE")
        ->expected(1)
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  }
  ProjectConfig Load(const std::vector<std::string>& extra = {}) const {
    std::vector<std::string> all = overrides;
    all.insert(all.end(), extra.begin(), extra.end());
    ProjectConfig config;
    LoadOptions(ShippedConfigPath(path), all, config);
    const std::string invalid = config.Validate();
    if (!invalid.empty()) {
      BBC_THROW() << (path.empty() ? std::string("config") : path) << ": " << invalid;
    }
    return config;
  }
};

// A flag that, when given, becomes the override "key=value".
struct OverrideFlag {
  std::string key, value;
};

std::vector<std::string> FlagOverrides(const std::vector<OverrideFlag>& flags) {
  std::vector<std::string> out;
  for (const OverrideFlag& f : flags) {
    if (!f.value.empty()) out.push_back(f.key + "=" + f.value);
  }
  return out;
}

// Each subcommand: its named options (kept alive by the callbacks that share them) and one
// Add<X>Command(CLI::App&, run) that declares its flags; the callback sets `run`, which Main
// calls after parsing and the global flags.

// The unseen world's options from the synth section's counts (its generator reads nothing else).
unseen::UnseenOptions UnseenFromSynth(const synth::SynthOptions& synth) {
  unseen::UnseenOptions o;
  o.sequences = synth.scenes;
  o.frames = synth.frames;
  o.seed = synth.seed;
  o.scale = synth.format_scale;
  return o;
}

struct SynthCommandOptions {
  ConfigFlags config;
  std::vector<OverrideFlag> flags = {{"synth.scenes", ""}, {"synth.frames", ""}, {"synth.width", ""},
                                     {"synth.height", ""}, {"synth.seed", ""}};
  std::string out, format = "native", world = "training";
  bool overwrite = false;
};

void AddSynthCommand(CLI::App& app, std::function<void()>& run) {
  auto o = std::make_shared<SynthCommandOptions>();
  CLI::App* cmd = app.add_subcommand("synth", "Render synthetic indoor scenes (native layout)");
  o->config.Add(cmd);
  cmd->add_option("--scenes", o->flags[0].value, "Number of scenes");
  cmd->add_option("--frames", o->flags[1].value, "Frames per scene");
  cmd->add_option("--width", o->flags[2].value, "Image width");
  cmd->add_option("--height", o->flags[3].value, "Image height");
  cmd->add_option("--seed", o->flags[4].value, "Dataset seed");
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_option("--format", o->format, "native, nyu-mat, nyu-h5, tum, euroc, rosbag, scannet-sens or scannet-frames")
      ->capture_default_str();
  cmd->add_option("--world", o->world,
                  "training (the world bbc trains on) or unseen (an independently written world no training sees; "
                  "TUM sequences, --format tum)")
      ->capture_default_str()
      ->check(CLI::IsMember({"training", "unseen"}));
  cmd->add_flag("--overwrite", o->overwrite, "Replace an existing output folder");
  cmd->callback([&run, o] {
    run = [o] {
      CheckOutputApartFromInputs("--out", o->out, {{"--config", o->config.path}});
      const ProjectConfig config = o->config.Load(FlagOverrides(o->flags));
      if (o->world == "unseen") {
        if (o->format != "tum") BBC_THROW() << "--format " << o->format << ": the unseen world is written as TUM sequences only (--format tum)";
        // Its generator takes the counts, seed and scale only: nothing else is silently dropped.
        if (!o->flags[2].value.empty() || !o->flags[3].value.empty()) {
          BBC_THROW() << "--width / --height: the unseen world is 640x480 x synth.format_scale (use --set synth.format_scale=…)";
        }
        if (config.synth.domain.enabled) {
          BBC_THROW() << "synth.domain.enabled = true: the domain randomization is the training world's; the unseen world is "
                         "written apart from it (--world training for the randomized world)";
        }
        Timer timer;
        const std::string first = unseen::WriteUnseenDataset(UnseenFromSynth(config.synth), o->out, o->overwrite);
        std::printf("synth: unseen world, %d sequences of %d frames in %.1f s -> %s\n", config.synth.scenes,
                    config.synth.frames, timer.ElapsedSeconds(), first.c_str());
        return;
      }
      const synth::SynthSummary s = synth::WriteSynthFormat(o->format, config.synth, o->out, o->overwrite);
      std::printf("synth: %d scenes, %d frames in %.1f s (%.1f frames/s) -> %s\n", s.scenes, s.frames, s.seconds,
                  s.frames / std::max(s.seconds, 1e-9), s.out.c_str());
    };
  });
}

struct DemoCommandOptions {
  ConfigFlags config;
  DemoOptions demo;
};

void AddDemoCommand(CLI::App& app, std::function<void()>& run) {
  auto o = std::make_shared<DemoCommandOptions>();
  CLI::App* cmd = app.add_subcommand("demo", "The main job: the bundled synthetic demo");
  o->config.Add(cmd, "configs/demo.yaml");
  cmd->add_option("--out", o->demo.out, "Output folder")->capture_default_str();
  cmd->add_option("--slam-config", o->demo.slam_config, "SLAM config of the last step")->capture_default_str();
  cmd->add_option("--real-frames", o->demo.real_frames, "The real frames to evaluate on (tum-desk/, icl-living-room/)")
      ->capture_default_str();
  cmd->callback([&run, o] {
    run = [o] {
      CheckOutputApartFromInputs("--out", o->demo.out, {{"--config", o->config.path}, {"--slam-config", o->demo.slam_config},
                                                        {"--real-frames", o->demo.real_frames}});
      RunDemo(o->config.Load(), o->demo);
    };
  });
}

// --dataset, --path (and --protocol where a command samples points) with --config / --set.
struct DatasetFlags {
  ConfigFlags config;
  std::vector<OverrideFlag> flags = {{"data.kind", ""}, {"data.path", ""}, {"sparse.protocol", ""}};
  void Add(CLI::App* cmd) {
    cmd->add_option("--dataset", flags[0].value, "native, nyu-mat, nyu-h5, scannet-sens, scannet-frames, tum, euroc or rosbag");
    cmd->add_option("--path", flags[1].value, "Dataset file or folder");
    config.Add(cmd);
  }
  ProjectConfig Load() const { return config.Load(FlagOverrides(flags)); }
};

// The dataset of the config for commands that read every frame: a stream's training split
// has no end.
std::unique_ptr<Dataset> OpenFiniteDataset(const ProjectConfig& config) {
  auto dataset = OpenDataset(config.data, &config.synth);
  if (dataset->streamed()) {
    BBC_THROW() << "data.kind = " << config.data.kind << ", data.split = " << config.data.split
                << ": the training stream has no end (its held-out frames are data.split = test)";
  }
  return dataset;
}

struct DataShowOptions {
  DatasetFlags data;
  int64_t index = 0;  // signed: CLI11 would read -1 into a size_t as 2^64 − 1
  int seed = 0;
  std::string out;
  bool overwrite = false;
};

void AddDataShowCommand(CLI::App& data, std::function<void()>& run) {
  auto o = std::make_shared<DataShowOptions>();
  CLI::App* cmd = data.add_subcommand("show", "Write one frame's pictures and print it as JSON");
  o->data.Add(cmd);
  cmd->add_option("--index", o->index, "Frame index")->capture_default_str()->check(NonNegative());
  cmd->add_option("--protocol", o->data.flags[2].value, "Sparse protocol: fast, random or mixed");
  cmd->add_option("--seed", o->seed, "Sampling seed")->capture_default_str()->check(NonNegative());
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_flag("--overwrite", o->overwrite, "Replace an existing output folder");
  cmd->callback([&run, o] {
    run = [o] {
      const ProjectConfig config = o->data.Load();
      CheckOutputApartFromInputs("--out", o->out, {{"--config", o->data.config.path}, {"--path", config.data.path}});
      const auto dataset = OpenDataset(config.data, &config.synth);
      std::printf("%s\n", ShowFrame(*dataset, static_cast<size_t>(o->index), config.sparse, o->seed, o->out, o->overwrite).dump().c_str());
    };
  });
}

struct DataStatsOptions {
  DatasetFlags data;
  int stride = 1;
};

void AddDataStatsCommand(CLI::App& data, std::function<void()>& run) {
  auto o = std::make_shared<DataStatsOptions>();
  CLI::App* cmd = data.add_subcommand("stats", "Frame count, depth range, valid ratio");
  o->data.Add(cmd);
  cmd->add_option("--stride", o->stride, "Inspect every N-th frame")->capture_default_str()->check(Positive());
  cmd->callback([&run, o] {
    run = [o] {
      const ProjectConfig config = o->data.Load();
      const auto dataset = OpenFiniteDataset(config);
      ProgressBar progress("stats", (dataset->size() + o->stride - 1) / o->stride, "frames");
      Json stats = DatasetStats(*dataset, o->stride, &progress);
      progress.Finish();
      stats["peak_rss_mib"] = PeakRssMiB();
      std::printf("%s\n", stats.dump(2).c_str());
    };
  });
}

struct ExtractFastOptions {
  DatasetFlags data;
  FastExtractOptions fast;
  std::string out;
};

void AddExtractFastCommand(CLI::App& data, std::function<void()>& run) {
  auto o = std::make_shared<ExtractFastOptions>();
  CLI::App* cmd = data.add_subcommand("extract-fast", "Pre-extract FAST corners into an HDF5 cache");
  o->data.Add(cmd);
  cmd->add_option("--threshold", o->fast.threshold, "FAST threshold")->capture_default_str()->check(Positive());
  cmd->add_option("--max-corners", o->fast.max_corners, "Corners kept per image")->capture_default_str()->check(Positive());
  cmd->add_option("--out", o->out, "Cache file (.h5)")->required();
  cmd->callback([&run, o] {
    run = [o] {
      const ProjectConfig config = o->data.Load();
      CheckOutputApartFromInputs("--out", o->out, {{"--config", o->data.config.path}, {"--path", config.data.path}});
      const auto dataset = OpenFiniteDataset(config);
      ProgressBar progress("extract-fast", dataset->size(), "images");
      ExtractFastCache(*dataset, o->fast, o->out, &progress);
      progress.Finish();
      std::printf("extract-fast: %zu images -> %s (identity %s)\n", dataset->size(), o->out.c_str(),
                  dataset->Identity().c_str());
    };
  });
}

void AddDataCommands(CLI::App& app, std::function<void()>& run) {
  CLI::App* data = app.add_subcommand("data", "Inspect datasets and pre-extract FAST corners");
  data->require_subcommand(1);
  AddDataShowCommand(*data, run);
  AddDataStatsCommand(*data, run);
  AddExtractFastCommand(*data, run);
}

struct TrainCommandOptions {
  ConfigFlags config;
  std::string out = "out/train", resume;
  int64_t max_steps = -1;
};

void AddTrainCommand(CLI::App& app, std::function<void()>& run) {
  auto o = std::make_shared<TrainCommandOptions>();
  CLI::App* cmd = app.add_subcommand("train", "Train BBC-Net (checkpoints, logs, pictures, validation)");
  o->config.Add(cmd, "configs/tiny.yaml");
  cmd->add_option("--out", o->out, "Output folder")->capture_default_str();
  cmd->add_option("--resume", o->resume, "Checkpoint to resume from, or a run folder (its newest step checkpoint; step 0 when it has none)");
  cmd->add_option("--max-steps", o->max_steps, "Stop after this many steps in total (checkpointed)")->check(NonNegative());
  cmd->callback([&run, o] {
    run = [o] {
      const ProjectConfig config = o->config.Load();
      // (--resume lies inside --out by design: a run resumes in its own folder.)
      CheckOutputApartFromInputs("--out", o->out, {{"--config", o->config.path}, {"data.path", config.data.path},
                                                   {"train.fast_cache", config.train.fast_cache},
                                                   {"train.init", config.train.init}});
      RunTrainCommand(config, o->out, o->resume, o->max_steps);
    };
  });
}

struct EvalCommandOptions {
  ConfigFlags config;
  std::string model, out = "out/eval";
  std::vector<OverrideFlag> flags = {{"data.kind", ""},  {"data.path", ""},      {"eval.protocol", ""},
                                     {"eval.noise", ""}, {"eval.max_images", ""}, {"data.split", ""}};
  std::string unseen, real_frames;
  bool overwrite = false, transfer = false;
};

void AddEvalCommand(CLI::App& app, std::function<void()>& run) {
  auto o = std::make_shared<EvalCommandOptions>();
  CLI::App* cmd = app.add_subcommand("eval", "Evaluate a checkpoint: the paper's table and the full metrics");
  o->config.Add(cmd);
  cmd->add_option("--model", o->model, "Checkpoint (.pt from bbc train)")->required();
  cmd->add_option("--dataset", o->flags[0].value, "Dataset kind");
  cmd->add_option("--path", o->flags[1].value, "Dataset file or folder");
  cmd->add_option("--protocol", o->flags[2].value, "random, fast or all");
  cmd->add_option("--noise", o->flags[3].value, "off, on or both");
  cmd->add_option("--max-images", o->flags[4].value, "Images to evaluate (0 = all)");
  cmd->add_option("--split", o->flags[5].value, "all, train or test");
  cmd->add_option("--out", o->out, "Output folder for eval.md and eval.csv")->capture_default_str();
  cmd->add_flag("--transfer", o->transfer,
               "Evaluate on the data the model never saw instead of --dataset: the held-out rooms of its training "
               "world, --unseen and --real-frames (docs/design.md, \"Measuring transfer\")");
  cmd->add_option("--unseen", o->unseen, "With --transfer: TUM sequences of the unseen world (bbc synth --world unseen)");
  cmd->add_option("--real-frames", o->real_frames, "With --transfer: the real-frame folder (tum-desk/, icl-living-room/)");
  cmd->add_flag("--overwrite", o->overwrite, "Replace an earlier evaluation folder written by bbc");
  cmd->callback([&run, o] {
    run = [o] {
      const ProjectConfig config = o->config.Load(FlagOverrides(o->flags));
      CheckOutputApartFromInputs("--out", o->out, {{"--config", o->config.path}, {"--model", o->model},
                                                   {"--path", o->transfer ? std::string() : config.data.path},
                                                   {"--unseen", o->unseen}, {"--real-frames", o->real_frames}});
      if (o->transfer) {
        // The sets of --transfer are fixed (docs/design.md, "Measuring transfer"): a dataset flag would be ignored.
        for (int k : {0, 1, 5}) {
          if (!o->flags[static_cast<size_t>(k)].value.empty()) {
            BBC_THROW() << (k == 0 ? "--dataset" : k == 1 ? "--path" : "--split")
                        << ": not with --transfer (it evaluates the held-out rooms, --unseen and --real-frames)";
          }
        }
        RunTransferEvalCommand(config, o->model, o->unseen, o->real_frames, o->out, o->overwrite);
      } else {
        if (!o->unseen.empty() || !o->real_frames.empty()) BBC_THROW() << "--unseen / --real-frames: only with --transfer";
        RunEvalCommand(config, o->model, o->out, o->overwrite);
      }
    };
  });
}

struct ExportCommandOptions {
  ConfigFlags config;
  std::string checkpoint, format = "both", out = "out/export";
  bool overwrite = false;
};

void AddExportCommand(CLI::App& app, std::function<void()>& run) {
  auto o = std::make_shared<ExportCommandOptions>();
  CLI::App* cmd = app.add_subcommand("export", "Export a checkpoint (or fresh weights) to ONNX and/or TorchScript");
  o->config.Add(cmd);
  cmd->add_option("--checkpoint", o->checkpoint, "Checkpoint from bbc train (else --config's fresh, seeded weights)");
  cmd->add_option("--format", o->format, "onnx, torchscript or both")
      ->capture_default_str()
      ->check(CLI::IsMember({"onnx", "torchscript", "both"}));
  cmd->add_option("--out", o->out, "Output folder (model.onnx, model.pt)")->capture_default_str();
  cmd->add_flag("--overwrite", o->overwrite, "Replace an earlier export folder written by bbc");
  cmd->callback([&run, o] {
    run = [o] {
      if (o->checkpoint.empty() && o->config.path.empty()) BBC_THROW() << "bbc export: give --checkpoint or --config";
      // The checkpoint carries its own config; a second one would be ignored without a word.
      if (!o->checkpoint.empty() && !o->config.path.empty()) {
        BBC_THROW() << "bbc export: --config " << o->config.path << " with --checkpoint: the checkpoint carries "
                    << "its own config; give one of them";
      }
      CheckOutputApartFromInputs("--out", o->out, {{"--config", o->config.path}, {"--checkpoint", o->checkpoint}});
      RunExportCommand(o->config.Load(), o->checkpoint, o->format, o->out, o->overwrite);
    };
  });
}

struct InfoCommandOptions {
  ConfigFlags config;
  int height = 228, width = 304;
};

void AddInfoCommand(CLI::App& app, std::function<void()>& run) {
  auto o = std::make_shared<InfoCommandOptions>();
  CLI::App* cmd = app.add_subcommand("info", "Parameters, FLOPs and shapes of the configured network");
  o->config.Add(cmd, "configs/bbcnet_nyu.yaml");
  // Bounded: a 100000-pixel side ends in a LibTorch allocation backtrace.
  cmd->add_option("--height", o->height, "Input height (at most 8192)")->capture_default_str()->check(InRange(1, 8192));
  cmd->add_option("--width", o->width, "Input width (at most 8192)")->capture_default_str()->check(InRange(1, 8192));
  cmd->callback([&run, o] {
    run = [o] { std::printf("%s\n", NetInfo(o->config.Load(), o->height, o->width).dump(2).c_str()); };
  });
}

// `bbc bench X`: the options of bench/X_bench.h, a result file (--out, default
// out/bench/X.json), and what is printed after the file is written.
template <class Options>
struct BenchCommand {
  Options options;
  std::string out;
};

// The files a benchmark reads (its configs), which its --out must stay apart from.
template <class Options>
std::vector<NamedPath> BenchInputs(const Options& options) {
  std::vector<NamedPath> inputs;
  if constexpr (std::is_same_v<Options, NetBenchmarkOptions> || std::is_same_v<Options, TrainBenchmarkOptions> ||
                std::is_same_v<Options, RuntimeBenchmarkOptions>) {
    for (const std::string& c : options.configs) inputs.push_back({"--configs", c});
  }
  return inputs;
}

template <class Options, class Measure, class Print>
void AddBench(const char* name, std::function<void()>& run, std::shared_ptr<BenchCommand<Options>> o, CLI::App* cmd,
              Measure measure, Print print) {
  o->out = std::string("out/bench/") + name + ".json";
  cmd->add_option("--out", o->out, "Result file")->capture_default_str();
  cmd->callback([&run, o, name, measure, print] {
    run = [o, name, measure, print] {
      if constexpr (std::is_same_v<Options, NetBenchmarkOptions> || std::is_same_v<Options, TrainBenchmarkOptions> ||
                    std::is_same_v<Options, RuntimeBenchmarkOptions>) {
        for (std::string& c : o->options.configs) c = ShippedConfigPath(c);
      }
      CheckOutputApartFromInputs("--out", o->out, BenchInputs(o->options));
      CheckBenchmarkFileReplaceable(o->out, name);
      const Json result = measure(o->options);
      WriteBenchmarkFile(o->out, name, result);
      print(result);
      std::printf("written: %s\n", o->out.c_str());
    };
  });
}

void PrintJson(const Json& result) { std::printf("%s\n", result.dump(2).c_str()); }

void AddBenchSynthCommand(CLI::App& bench, std::function<void()>& run) {
  auto o = std::make_shared<BenchCommand<synth::SynthBenchmarkOptions>>();
  CLI::App* cmd = bench.add_subcommand("synth", "Renderer frames/s at 320×240 and 640×480");
  cmd->add_option("--frames", o->options.frames, "Frames per configuration")->capture_default_str()->check(Positive());
  AddBench("synth", run, o, cmd,
           [](synth::SynthBenchmarkOptions options) {
             options.threads = cv::getNumThreads();
             return synth::RunSynthBenchmark(options);
           },
           [](const Json& rows) {
             Table table({"world", "size", "threads", "frames/s", "ms/frame", "speed-up", "time × classic"});
             for (const Json& r : rows) {
               table.AddRow({r["world"].get<std::string>(), Table::Format("%d×%d", r["width"].get<int>(), r["height"].get<int>()),
                             std::to_string(r["threads"].get<int>()), Table::Format("%.1f", r["frames_per_s"].get<double>()),
                             Table::Format("%.2f", r["ms_per_frame"].get<double>()),
                             Table::Format("%.2f", r["speedup_vs_1_thread"].get<double>()),
                             Table::Format("%.2f", r["time_vs_classic"].get<double>())});
             }
             std::printf("%s", table.Markdown().c_str());
           });
}

void AddBenchDataCommand(CLI::App& bench, std::function<void()>& run) {
  auto o = std::make_shared<BenchCommand<DataBenchmarkOptions>>();
  CLI::App* cmd = bench.add_subcommand("data", "Read + augment + sample throughput, .sens memory");
  cmd->add_option("--samples", o->options.samples, "Samples per configuration")->capture_default_str()->check(Positive());
  cmd->add_option("--sens-frames", o->options.sens_frames, "Frames of the streamed .sens")
      ->capture_default_str()
      ->check(Positive());
  AddBench("data", run, o, cmd, RunDataBenchmark, PrintJson);
}

void AddBenchNetCommand(CLI::App& bench, std::function<void()>& run) {
  auto o = std::make_shared<BenchCommand<NetBenchmarkOptions>>();
  o->options.configs = {"configs/bbcnet_nyu.yaml", "configs/tiny.yaml"};
  CLI::App* cmd = bench.add_subcommand("net", "Network forward/backward speed, fit + loss share, GFLOP/s");
  cmd->add_option("--configs", o->options.configs, "Configs to measure")->capture_default_str();
  cmd->add_option("--batches", o->options.batches, "Batch sizes")->capture_default_str();
  cmd->add_option("--repeats", o->options.repeats, "Timed repetitions")->capture_default_str()->check(Positive());
  AddBench("net", run, o, cmd, RunNetBenchmark, PrintJson);
}

void AddBenchTrainCommand(CLI::App& bench, std::function<void()>& run) {
  auto o = std::make_shared<BenchCommand<TrainBenchmarkOptions>>();
  o->options.configs = {"configs/tiny.yaml", "configs/bbcnet_nyu.yaml"};
  CLI::App* cmd = bench.add_subcommand("train", "Training samples/s and data-wait share");
  cmd->add_option("--configs", o->options.configs, "Configs to measure")->capture_default_str();
  cmd->add_option("--threads-list", o->options.threads, "Thread counts")->capture_default_str();
  cmd->add_option("--steps", o->options.steps, "Timed steps")->capture_default_str()->check(Positive());
  cmd->add_option("--reuse", o->options.reuse,
                  "Stream configs: synth.stream_reuse values to measure, e.g. --reuse 1 4 (default: the config's)")
      ->check(CLI::Range(1, 64));
  AddBench("train", run, o, cmd, RunTrainBenchmark, PrintJson);
}

void AddBenchSlamCommand(CLI::App& bench, std::function<void()>& run) {
  auto o = std::make_shared<BenchCommand<SlamBenchmarkOptions>>();
  CLI::App* cmd = bench.add_subcommand("slam", "The whole SLAM pipeline's frames/s, time per stage and memory");
  cmd->add_option("--frames", o->options.frames, "Frames of the tiny model's sequence")->capture_default_str();
  cmd->add_option("--paper-frames", o->options.paper_frames, "Frames of the paper model's run")->capture_default_str();
  cmd->add_option("--process-frames", o->options.process_frames, "Frames of the whole-process memory runs")
      ->capture_default_str()
      ->check(InRange(2, 1e9));
  AddBench("slam", run, o, cmd,
           [](SlamBenchmarkOptions options) {
             // The two executables whose processes are measured: this one and bbc-slam beside it.
             options.bbc = ExecutablePath();
             if (!options.bbc.empty()) {
               options.bbc_slam = (std::filesystem::path(options.bbc).parent_path() / "bbc-slam").string();
             }
             return RunSlamBenchmark(options);
           },
           PrintJson);
}

void AddBenchOptimizerCommand(CLI::App& bench, std::function<void()>& run) {
  auto o = std::make_shared<BenchCommand<OptimizerBenchmarkOptions>>();
  CLI::App* cmd = bench.add_subcommand("optimizer", "LBA / GBA time on one thread, with and without marginalization");
  cmd->add_option("--repeats", o->options.repeats, "Timed repetitions (median)")->capture_default_str()->check(Positive());
  cmd->add_option("--part", o->options.part, "Which measurements: all, lba or gba")
      ->capture_default_str()
      ->check(CLI::IsMember({"all", "lba", "gba"}));
  AddBench("optimizer", run, o, cmd, RunOptimizerBenchmark, [](const Json&) {});
}

void AddBenchRuntimeCommand(CLI::App& bench, std::function<void()>& run) {
  auto o = std::make_shared<BenchCommand<RuntimeBenchmarkOptions>>();
  o->options.configs = {"configs/bbcnet_nyu.yaml", "configs/tiny.yaml"};
  CLI::App* cmd = bench.add_subcommand("runtime", "Exported-model latency: eager, TorchScript, OpenCV DNN, XNNPACK");
  cmd->add_option("--configs", o->options.configs, "Configs to measure")->capture_default_str();
  cmd->add_option("--repeats", o->options.repeats, "Timed repetitions")->capture_default_str()->check(Positive());
  cmd->add_option("--peer", o->options.peer, "ONNX Runtime peer script (\"\" = none)")->capture_default_str();
  AddBench("runtime", run, o, cmd, RunRuntimeBenchmark, PrintJson);
}

void AddBenchCommands(CLI::App& app, std::function<void()>& run) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks; results written to a JSON file");
  bench->require_subcommand(1);
  AddBenchSynthCommand(*bench, run);
  AddBenchDataCommand(*bench, run);
  AddBenchNetCommand(*bench, run);
  AddBenchTrainCommand(*bench, run);
  AddBenchSlamCommand(*bench, run);
  AddBenchOptimizerCommand(*bench, run);
  AddBenchRuntimeCommand(*bench, run);
}

int Main(int argc, char** argv) {
#ifdef BBC_RUNTIME_TORCHSCRIPT
  EnableTorchScriptModels();  // bbc opens model.pt as well as model.onnx
#endif
  CommandLine cli("bbc", "BBC-Net C++: depth completion with balanced bases and confidence, for dense monocular SLAM");
  CLI::App& app = cli.app();
  std::function<void()>& run = cli.run();
  AddSynthCommand(app, run);
  AddDemoCommand(app, run);
  AddSlamCommand(app, run);
  AddAblateCommand(app, run);
  AddDataCommands(app, run);
  AddTrainCommand(app, run);
  AddEvalCommand(app, run);
  AddExportCommand(app, run);
  AddInferCommand(app, run);
  AddInfoCommand(app, run);
  AddBenchCommands(app, run);
  return cli.Run(argc, argv, SetTorchThreads);
}

}  // namespace
}  // namespace bbc

int main(int argc, char** argv) { return bbc::Main(argc, argv); }
