// The `bbc` command line: thin CLI11 subcommands over the libraries.

#include <CLI/CLI.hpp>
#include <sstream>
#include <limits>
#include <cstdio>
#include <functional>
#include <opencv2/core/utility.hpp>
#include <thread>

#include "common/benchmark.h"
#include "common/check.h"
#include "common/config.h"
#include "common/logging.h"
#include "common/process.h"
#include "common/progress.h"
#include "common/version.h"
#include "data/data_benchmark.h"
#include "data/fast_cache.h"
#include "data/inspect.h"
#include "data/synth_benchmark.h"
#include "data/synth_dataset.h"
#include "tools/demo.h"
#include "tools/infer.h"
#include "tools/net_tools.h"
#include "tools/slam_command.h"
#include "tools/slam_tools.h"
#include "train/project_config.h"

namespace bbc {

namespace {

// Numeric option checks with short messages: CLI11's PositiveNumber / NonNegativeNumber print
// the double's 309-digit maximum as their bound, and CLI::Range lets NaN through (both of its
// comparisons are false). `open` excludes the lower bound.
CLI::Validator InRange(double lower, double upper, bool open = false) {
  const auto text = [](double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  };
  const std::string rule = upper == std::numeric_limits<double>::infinity()
                               ? std::string(open ? "> " : ">= ") + text(lower)
                               : std::string("in ") + (open ? "(" : "[") + text(lower) + ", " + text(upper) + "]";
  return CLI::Validator(
      [=](std::string& input) {
        double value = 0;
        const bool ok = CLI::detail::lexical_cast(input, value) && (open ? value > lower : value >= lower) && value <= upper;
        return ok ? std::string() : "must be " + rule + ", got " + input;
      },
      rule);
}
CLI::Validator Positive() { return InRange(0, std::numeric_limits<double>::infinity(), true); }
CLI::Validator NonNegative() { return InRange(0, std::numeric_limits<double>::infinity()); }
CLI::Validator UnitInterval() { return InRange(0, 1); }

}  // namespace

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
    LoadOptions(path, all, config);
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

int Main(int argc, char** argv) {
  ConfigureAllocator();
  CLI::App app{"BBC-Net C++: depth completion with balanced bases and confidence, for dense "
               "monocular SLAM"};
  app.set_version_flag("--version", std::string("bbc ") + BBC_VERSION_STRING);
  app.require_subcommand(1);
  app.fallthrough();
  int threads = 0;
  bool quiet = false;
  std::string log_level = "info";
  // Bounded: pthreadpool hangs creating 100000 threads.
  app.add_option("--threads", threads, "Worker threads (0 = all cores, at most 1024)")->check(InRange(0, 1024));
  app.add_flag("--quiet", quiet, "No progress bars; warnings and errors only");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
      ->capture_default_str();

  std::function<void()> run;

  // bbc synth
  CLI::App* synth_cmd = app.add_subcommand("synth", "Render synthetic indoor scenes (native layout)");
  ConfigFlags synth_config;
  synth_config.Add(synth_cmd);
  std::vector<OverrideFlag> synth_flags = {{"synth.scenes", ""}, {"synth.frames", ""},
                                           {"synth.width", ""},  {"synth.height", ""},
                                           {"synth.seed", ""}};
  synth_cmd->add_option("--scenes", synth_flags[0].value, "Number of scenes");
  synth_cmd->add_option("--frames", synth_flags[1].value, "Frames per scene");
  synth_cmd->add_option("--width", synth_flags[2].value, "Image width");
  synth_cmd->add_option("--height", synth_flags[3].value, "Image height");
  synth_cmd->add_option("--seed", synth_flags[4].value, "Dataset seed");
  std::string synth_out, synth_format = "native";
  bool synth_overwrite = false;
  synth_cmd->add_option("--out", synth_out, "Output folder")->required();
  synth_cmd->add_option("--format", synth_format,
                        "native, nyu-mat, nyu-h5, tum, euroc, scannet-sens or scannet-frames")
      ->capture_default_str();
  synth_cmd->add_flag("--overwrite", synth_overwrite, "Replace an existing output folder");
  synth_cmd->callback([&] {
    run = [&] {
      const ProjectConfig config = synth_config.Load(FlagOverrides(synth_flags));
      const synth::SynthSummary s =
          synth::WriteSynthFormat(synth_format, config.synth, synth_out, synth_overwrite);
      std::printf("synth: %d scenes, %d frames in %.1f s (%.1f frames/s) -> %s\n", s.scenes,
                  s.frames, s.seconds, s.frames / std::max(s.seconds, 1e-9), s.out.c_str());
    };
  });

  // bbc demo
  CLI::App* demo_cmd = app.add_subcommand("demo", "The main job: the bundled synthetic demo");
  ConfigFlags demo_config;
  demo_config.Add(demo_cmd, "configs/demo.yaml");
  DemoOptions demo;
  demo_cmd->add_option("--out", demo.out, "Output folder")->capture_default_str();
  demo_cmd->add_option("--slam-config", demo.slam_config, "SLAM config of the last step")->capture_default_str();
  demo_cmd->callback([&] { run = [&] { RunDemo(demo_config.Load(), demo); }; });

  // bbc slam
  AddSlamCommand(app, run);
  AddAblateCommand(app, run);

  // bbc data …
  CLI::App* data_cmd = app.add_subcommand("data", "Inspect datasets and pre-extract FAST corners");
  data_cmd->require_subcommand(1);
  ConfigFlags data_config;
  std::vector<OverrideFlag> data_flags = {{"data.kind", ""}, {"data.path", ""}, {"sparse.protocol", ""}};
  const auto add_dataset_flags = [&](CLI::App* command) {
    command->add_option("--dataset", data_flags[0].value,
                        "native, nyu-mat, nyu-h5, scannet-sens, scannet-frames, tum or euroc");
    command->add_option("--path", data_flags[1].value, "Dataset file or folder");
    data_config.Add(command);
  };
  CLI::App* show_cmd = data_cmd->add_subcommand("show", "Write one frame's pictures and print it as JSON");
  add_dataset_flags(show_cmd);
  size_t show_index = 0;
  int show_seed = 0;
  std::string show_out;
  show_cmd->add_option("--index", show_index, "Frame index")->capture_default_str();
  show_cmd->add_option("--protocol", data_flags[2].value, "Sparse protocol: fast, random or mixed");
  show_cmd->add_option("--seed", show_seed, "Sampling seed")->capture_default_str();
  show_cmd->add_option("--out", show_out, "Output folder")->required();
  bool show_overwrite = false;
  show_cmd->add_flag("--overwrite", show_overwrite, "Replace an existing output folder");
  show_cmd->callback([&] {
    run = [&] {
      const ProjectConfig config = data_config.Load(FlagOverrides(data_flags));
      const auto dataset = OpenDataset(config.data);
      std::printf("%s\n", ShowFrame(*dataset, show_index, config.sparse, show_seed, show_out, show_overwrite).dump().c_str());
    };
  });
  CLI::App* stats_cmd = data_cmd->add_subcommand("stats", "Frame count, depth range, valid ratio");
  add_dataset_flags(stats_cmd);
  int stats_stride = 1;
  stats_cmd->add_option("--stride", stats_stride, "Inspect every N-th frame")
      ->capture_default_str()
      ->check(Positive());
  stats_cmd->callback([&] {
    run = [&] {
      const ProjectConfig config = data_config.Load(FlagOverrides(data_flags));
      const auto dataset = OpenDataset(config.data);
      ProgressBar progress("stats", (dataset->size() + stats_stride - 1) / stats_stride, "frames");
      Json stats = DatasetStats(*dataset, stats_stride, &progress);
      progress.Finish();
      stats["peak_rss_mib"] = PeakRssMiB();
      std::printf("%s\n", stats.dump(2).c_str());
    };
  });
  CLI::App* fast_cmd = data_cmd->add_subcommand("extract-fast", "Pre-extract FAST corners into an HDF5 cache");
  add_dataset_flags(fast_cmd);
  FastExtractOptions fast_options;
  std::string fast_out;
  fast_cmd->add_option("--threshold", fast_options.threshold, "FAST threshold")
      ->capture_default_str()
      ->check(Positive());
  fast_cmd->add_option("--max-corners", fast_options.max_corners, "Corners kept per image")
      ->capture_default_str()
      ->check(Positive());
  fast_cmd->add_option("--out", fast_out, "Cache file (.h5)")->required();
  fast_cmd->callback([&] {
    run = [&] {
      const ProjectConfig config = data_config.Load(FlagOverrides(data_flags));
      const auto dataset = OpenDataset(config.data);
      ProgressBar progress("extract-fast", dataset->size(), "images");
      ExtractFastCache(*dataset, fast_options, fast_out, &progress);
      progress.Finish();
      std::printf("extract-fast: %zu images -> %s (identity %s)\n", dataset->size(), fast_out.c_str(),
                  dataset->Identity().c_str());
    };
  });

  // bbc train
  CLI::App* train_cmd = app.add_subcommand("train", "Train BBC-Net (checkpoints, logs, pictures, validation)");
  ConfigFlags train_config;
  train_config.Add(train_cmd, "configs/tiny.yaml");
  std::string train_out = "out/train", train_resume;
  int64_t train_max_steps = -1;
  train_cmd->add_option("--out", train_out, "Output folder")->capture_default_str();
  train_cmd->add_option("--resume", train_resume, "Checkpoint to resume from");
  train_cmd->add_option("--max-steps", train_max_steps, "Stop after this many steps in total (checkpointed)")
      ->check(NonNegative());
  train_cmd->callback([&] {
    run = [&] { RunTrainCommand(train_config.Load(), train_out, train_resume, train_max_steps); };
  });

  // bbc eval
  CLI::App* eval_cmd = app.add_subcommand("eval", "Evaluate a checkpoint: the paper's table and the full metrics");
  ConfigFlags eval_config;
  eval_config.Add(eval_cmd);
  std::string eval_model, eval_out = "out/eval";
  std::vector<OverrideFlag> eval_flags = {{"data.kind", ""}, {"data.path", ""}, {"eval.protocol", ""},
                                          {"eval.noise", ""}, {"eval.max_images", ""}, {"data.split", ""}};
  eval_cmd->add_option("--model", eval_model, "Checkpoint (.pt from bbc train)")->required();
  eval_cmd->add_option("--dataset", eval_flags[0].value, "Dataset kind");
  eval_cmd->add_option("--path", eval_flags[1].value, "Dataset file or folder");
  eval_cmd->add_option("--protocol", eval_flags[2].value, "random, fast or all");
  eval_cmd->add_option("--noise", eval_flags[3].value, "off, on or both");
  eval_cmd->add_option("--max-images", eval_flags[4].value, "Images to evaluate (0 = all)");
  eval_cmd->add_option("--split", eval_flags[5].value, "all, train or test");
  eval_cmd->add_option("--out", eval_out, "Output folder for eval.md and eval.csv")->capture_default_str();
  bool eval_overwrite = false;
  eval_cmd->add_flag("--overwrite", eval_overwrite, "Replace an existing eval.md / eval.csv");
  eval_cmd->callback([&] {
    run = [&] { RunEvalCommand(eval_config.Load(FlagOverrides(eval_flags)), eval_model, eval_out, eval_overwrite); };
  });

  // bbc export
  CLI::App* export_cmd = app.add_subcommand("export", "Export a checkpoint (or fresh weights) to ONNX and/or TorchScript");
  ConfigFlags export_config;
  export_config.Add(export_cmd);
  std::string export_checkpoint, export_format = "both", export_out = "out/export";
  export_cmd->add_option("--checkpoint", export_checkpoint, "Checkpoint from bbc train (else --config's fresh, seeded weights)");
  export_cmd->add_option("--format", export_format, "onnx, torchscript or both")
      ->capture_default_str()
      ->check(CLI::IsMember({"onnx", "torchscript", "both"}));
  export_cmd->add_option("--out", export_out, "Output folder (model.onnx, model.pt)")->capture_default_str();
  bool export_overwrite = false;
  export_cmd->add_flag("--overwrite", export_overwrite, "Replace an existing model.onnx / model.pt");
  export_cmd->callback([&] {
    run = [&] {
      if (export_checkpoint.empty() && export_config.path.empty()) BBC_THROW() << "bbc export: give --checkpoint or --config";
      // The checkpoint carries its own config; a second one would be ignored without a word.
      if (!export_checkpoint.empty() && !export_config.path.empty()) {
        BBC_THROW() << "bbc export: --config " << export_config.path << " with --checkpoint: the checkpoint carries "
                    << "its own config; give one of them";
      }
      RunExportCommand(export_config.Load(), export_checkpoint, export_format, export_out, export_overwrite);
    };
  });

  // bbc infer
  CLI::App* infer_cmd = app.add_subcommand("infer", "Run an exported model on one image (runtime, no LibTorch)");
  InferOptions infer;
  std::string infer_protocol = "fast";
  infer_cmd->add_option("--model", infer.model, "model.onnx or model.pt")->required();
  infer_cmd->add_option("--image", infer.image, "Image (converted to grey)")->required();
  infer_cmd->add_option("--sparse", infer.sparse_txt, "Sparse points: text file of 'u v depth' lines");
  infer_cmd->add_option("--depth", infer.depth_png, "Depth PNG to sample sparse points from (and to score against)");
  infer_cmd->add_option("--depth-scale", infer.depth_scale, "Depth PNG units per metre")
      ->capture_default_str()
      ->check(Positive());
  infer_cmd->add_option("--protocol", infer_protocol, "fast or random (with --depth)")
      ->capture_default_str()
      ->check(CLI::IsMember({"fast", "random"}));
  infer_cmd->add_option("--seed", infer.seed, "Sampling seed")->capture_default_str();
  infer_cmd->add_option("--min-confidence", infer.fit.min_confidence, "Fit only points at least this confident")
      ->capture_default_str()
      ->check(UnitInterval());
  infer_cmd->add_option("--huber", infer.fit.huber_delta, "Huber threshold of the fit, metres (0 = off)")->capture_default_str();
  infer_cmd->add_option("--mask-threshold", infer.confidence_threshold, "Confidence below this is masked in depth_masked.png")
      ->capture_default_str();
  infer_cmd->add_option("--out", infer.out, "Output folder")->required();
  infer_cmd->add_flag("--overwrite", infer.overwrite, "Replace an existing output folder");
  infer_cmd->callback([&] {
    run = [&] {
      infer.sparse.protocol = infer_protocol;
      RunInfer(infer);
    };
  });

  // bbc info
  CLI::App* info_cmd = app.add_subcommand("info", "Parameters, FLOPs and shapes of the configured network");
  ConfigFlags info_config;
  info_config.Add(info_cmd, "configs/bbcnet_nyu.yaml");
  int info_height = 228, info_width = 304;
  // Bounded: a 100000-pixel side ends in a LibTorch allocation backtrace.
  info_cmd->add_option("--height", info_height, "Input height (at most 8192)")->capture_default_str()->check(InRange(1, 8192));
  info_cmd->add_option("--width", info_width, "Input width (at most 8192)")->capture_default_str()->check(InRange(1, 8192));
  info_cmd->callback([&] {
    run = [&] { std::printf("%s\n", NetInfo(info_config.Load(), info_height, info_width).dump(2).c_str()); };
  });

  // bbc bench …
  CLI::App* bench_cmd = app.add_subcommand("bench", "Benchmarks; results written to a JSON file");
  bench_cmd->require_subcommand(1);
  CLI::App* bench_synth = bench_cmd->add_subcommand("synth", "Renderer frames/s at 320×240 and 640×480");
  synth::SynthBenchmarkOptions bench_synth_options;
  std::string bench_synth_out = "bench/synth.json";
  bench_synth->add_option("--frames", bench_synth_options.frames, "Frames per configuration")
      ->capture_default_str()
      ->check(Positive());
  bench_synth->add_option("--out", bench_synth_out, "Result file")->capture_default_str();
  bench_synth->callback([&] {
    run = [&] {
      bench_synth_options.threads = cv::getNumThreads();
      const Json rows = synth::RunSynthBenchmark(bench_synth_options);
      WriteBenchmarkFile(bench_synth_out, "synth", rows);
      std::printf("| size | threads | frames/s | ms/frame | speed-up |\n|---|---|---|---|---|\n");
      for (const Json& r : rows) {
        std::printf("| %d×%d | %d | %.1f | %.2f | %.2f |\n", r["width"].get<int>(),
                    r["height"].get<int>(), r["threads"].get<int>(), r["frames_per_s"].get<double>(),
                    r["ms_per_frame"].get<double>(), r["speedup_vs_1_thread"].get<double>());
      }
      std::printf("written: %s\n", bench_synth_out.c_str());
    };
  });

  CLI::App* bench_data = bench_cmd->add_subcommand("data", "Read + augment + sample throughput, .sens memory");
  DataBenchmarkOptions bench_data_options;
  std::string bench_data_out = "bench/data.json";
  bench_data->add_option("--samples", bench_data_options.samples, "Samples per configuration")
      ->capture_default_str()
      ->check(Positive());
  bench_data->add_option("--sens-frames", bench_data_options.sens_frames, "Frames of the streamed .sens")
      ->capture_default_str()
      ->check(Positive());
  bench_data->add_option("--out", bench_data_out, "Result file")->capture_default_str();
  bench_data->callback([&] {
    run = [&] {
      const Json rows = RunDataBenchmark(bench_data_options);
      WriteBenchmarkFile(bench_data_out, "data", rows);
      std::printf("%s\nwritten: %s\n", rows.dump(2).c_str(), bench_data_out.c_str());
    };
  });

  CLI::App* bench_net = bench_cmd->add_subcommand("net", "Network forward/backward speed, fit + loss share, GFLOP/s");
  NetBenchmarkOptions bench_net_options;
  bench_net_options.configs = {"configs/bbcnet_nyu.yaml", "configs/tiny.yaml"};
  std::string bench_net_out = "bench/net.json";
  bench_net->add_option("--configs", bench_net_options.configs, "Configs to measure")->capture_default_str();
  bench_net->add_option("--batches", bench_net_options.batches, "Batch sizes")->capture_default_str();
  bench_net->add_option("--repeats", bench_net_options.repeats, "Timed repetitions")
      ->capture_default_str()
      ->check(Positive());
  bench_net->add_option("--out", bench_net_out, "Result file")->capture_default_str();
  bench_net->callback([&] {
    run = [&] {
      const Json result = RunNetBenchmark(bench_net_options);
      WriteBenchmarkFile(bench_net_out, "net", result);
      std::printf("%s\nwritten: %s\n", result.dump(2).c_str(), bench_net_out.c_str());
    };
  });

  CLI::App* bench_train = bench_cmd->add_subcommand("train", "Training samples/s and data-wait share");
  TrainBenchmarkOptions bench_train_options;
  bench_train_options.configs = {"configs/tiny.yaml", "configs/bbcnet_nyu.yaml"};
  std::string bench_train_out = "bench/train.json";
  bench_train->add_option("--configs", bench_train_options.configs, "Configs to measure")->capture_default_str();
  bench_train->add_option("--threads-list", bench_train_options.threads, "Thread counts")->capture_default_str();
  bench_train->add_option("--steps", bench_train_options.steps, "Timed steps")->capture_default_str()->check(Positive());
  bench_train->add_option("--out", bench_train_out, "Result file")->capture_default_str();
  bench_train->callback([&] {
    run = [&] {
      const Json rows = RunTrainBenchmark(bench_train_options);
      WriteBenchmarkFile(bench_train_out, "train", rows);
      std::printf("%s\nwritten: %s\n", rows.dump(2).c_str(), bench_train_out.c_str());
    };
  });

  CLI::App* bench_slam = bench_cmd->add_subcommand("slam", "The whole SLAM pipeline's frames/s, time per stage and memory");
  SlamBenchmarkOptions bench_slam_options;
  std::string bench_slam_out = "bench/slam.json";
  bench_slam->add_option("--frames", bench_slam_options.frames, "Frames of the tiny model's sequence")->capture_default_str();
  bench_slam->add_option("--paper-frames", bench_slam_options.paper_frames, "Frames of the paper model's run")
      ->capture_default_str();
  bench_slam->add_option("--out", bench_slam_out, "Result file")->capture_default_str();
  bench_slam->callback([&] {
    run = [&] {
      const Json result = RunSlamBenchmark(bench_slam_options);
      WriteBenchmarkFile(bench_slam_out, "slam", result);
      std::printf("%s\nwritten: %s\n", result.dump(2).c_str(), bench_slam_out.c_str());
    };
  });
  CLI::App* bench_optimizer = bench_cmd->add_subcommand("optimizer", "LBA / GBA time on one thread, with and without marginalization");
  OptimizerBenchmarkOptions bench_optimizer_options;
  std::string bench_optimizer_out = "bench/optimizer.json";
  bench_optimizer->add_option("--repeats", bench_optimizer_options.repeats, "Timed repetitions (median)")
      ->capture_default_str()
      ->check(Positive());
  bench_optimizer->add_option("--part", bench_optimizer_options.part, "Which measurements: all, lba or gba")
      ->capture_default_str()
      ->check(CLI::IsMember({"all", "lba", "gba"}));
  bench_optimizer->add_option("--out", bench_optimizer_out, "Result file")->capture_default_str();
  bench_optimizer->callback([&] {
    run = [&] {
      const Json result = RunOptimizerBenchmark(bench_optimizer_options);
      WriteBenchmarkFile(bench_optimizer_out, "optimizer", result);
      std::printf("written: %s\n", bench_optimizer_out.c_str());
    };
  });

  CLI::App* bench_runtime = bench_cmd->add_subcommand("runtime", "Exported-model latency: eager, TorchScript, OpenCV DNN");
  RuntimeBenchmarkOptions bench_runtime_options;
  bench_runtime_options.configs = {"configs/bbcnet_nyu.yaml", "configs/tiny.yaml"};
  std::string bench_runtime_out = "bench/runtime.json";
  bench_runtime->add_option("--configs", bench_runtime_options.configs, "Configs to measure")->capture_default_str();
  bench_runtime->add_option("--repeats", bench_runtime_options.repeats, "Timed repetitions")
      ->capture_default_str()
      ->check(Positive());
  bench_runtime->add_option("--out", bench_runtime_out, "Result file")->capture_default_str();
  bench_runtime->callback([&] {
    run = [&] {
      const Json result = RunRuntimeBenchmark(bench_runtime_options);
      WriteBenchmarkFile(bench_runtime_out, "runtime", result);
      std::printf("%s\nwritten: %s\n", result.dump(2).c_str(), bench_runtime_out.c_str());
    };
  });

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "bbc: error: %s (see bbc --help)\n", e.what());
    return e.get_exit_code() != 0 ? e.get_exit_code() : 2;
  }

  try {
    SetLogLevel(quiet && !app.get_option("--log-level")->count() ? "warn" : log_level);
    ProgressBar::SetQuiet(quiet);
    const int workers = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
    cv::setNumThreads(workers);
    SetTorchThreads(workers);
    if (run) run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bbc: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace
}  // namespace bbc

int main(int argc, char** argv) { return bbc::Main(argc, argv); }
