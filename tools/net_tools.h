#pragma once

// `bbc info` and `bbc bench net`: LibTorch-side tools, kept out of bbc.cc so that only this
// translation unit includes torch.

#include <string>

#include "common/json_io.h"
#include "train/project_config.h"

namespace bbc {

// torch::set_num_threads (intra-op); called from --threads.
void SetTorchThreads(int threads);

// Parameters, FLOPs, input and output shapes of the configured network at height × width.
Json NetInfo(const ProjectConfig& config, int height, int width);

struct NetBenchmarkOptions {
  // Timed repetitions per measurement (after one warm-up).
  int repeats = 3;
  int height = 228;
  int width = 304;
  // Configs to measure, e.g. {"configs/bbcnet_nyu.yaml", "configs/tiny.yaml"}.
  std::vector<std::string> configs;
  std::vector<int> batches = {1, 8};
};

// `bbc train`: trains and prints a summary line.
void RunTrainCommand(const ProjectConfig& config, const std::string& out, const std::string& resume,
                     int64_t max_steps);
// `bbc eval`: evaluates a checkpoint on config.data; writes eval.md and eval.csv into `out`
// and prints the Markdown table.
// An existing eval.md / eval.csv in `out` is an error unless `overwrite`.
void RunEvalCommand(const ProjectConfig& config, const std::string& model, const std::string& out,
                    bool overwrite = false);

struct TrainBenchmarkOptions {
  std::vector<std::string> configs;
  std::vector<int> threads = {1, 2};
  // Timed optimizer steps per configuration (after one warm-up step).
  int steps = 4;
  int batch_size = 8;
  std::string scratch = "bench/train_scratch";
};
// Training samples/s and the share of time the model waits for data, on a synthetic NYUv2
// h5 tree (640×480, the configs' augmentation and sparse settings).
Json RunTrainBenchmark(const TrainBenchmarkOptions& options);

// `bbc export`: from a checkpoint, or (checkpoint empty) freshly initialized weights of
// config.net seeded by config.train.seed; format onnx, torchscript or both.
// An existing model file of `format` in `out` is an error unless `overwrite`.
void RunExportCommand(const ProjectConfig& config, const std::string& checkpoint, const std::string& format,
                      const std::string& out, bool overwrite = false);

struct RuntimeBenchmarkOptions {
  std::vector<std::string> configs;
  // (height, width) pairs.
  std::vector<std::pair<int, int>> sizes = {{228, 304}, {480, 640}};
  int repeats = 3;
  std::string scratch = "bench/runtime_scratch";
};
// Latency of eager LibTorch, TorchScript (runtime) and OpenCV DNN (runtime, ONNX) per config
// and size; GFLOP/s against the reference convolution measured in the same run; peak memory.
Json RunRuntimeBenchmark(const RuntimeBenchmarkOptions& options);

// Forward / forward + backward timing, the fit + losses share of a training step, GFLOP/s
// against a reference 3×3 convolution 256→256 at 57×76 measured in the same run, peak memory.
Json RunNetBenchmark(const NetBenchmarkOptions& options);

}  // namespace bbc
