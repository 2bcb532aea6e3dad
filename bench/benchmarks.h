#pragma once

// Every `bbc bench` (docs/design.md, "Benchmarks"): a named options struct and a function that
// runs the measurement and returns it as JSON. The CLI writes the result (common/benchmark.h,
// with the machine) to out/bench/<name>.json; BENCHMARKS.md summarises the runs. Only ratios
// measured within one run are compared. The implementations are one file each
// (bench/<name>_bench.cc); LibTorch stays inside net_bench.cc and slam_bench.cc.

#include <string>
#include <utility>
#include <vector>

#include "common/json_io.h"

// `bbc bench synth`: frames/s of the synthetic-world renderer.
namespace bbc::synth {

struct SynthBenchmarkOptions {
  // Frames rendered per configuration (after one warm-up frame).
  int frames = 60;
  // Thread counts to compare, measured in the same run.
  int threads = 2;
};

// Renders a room of the classic world, of the randomized world (whole frames: shadows, camera
// effects, depth sensor) and of the unseen world along its camera path at 320×240 and 640×480
// with 1 and `threads` threads; returns one JSON row per configuration (frames/s, ms/frame,
// speed-up, time per frame as a multiple of the classic world's in the same run).
Json RunSynthBenchmark(const SynthBenchmarkOptions& options);

}  // namespace bbc::synth

namespace bbc {

// `bbc bench data`: read + augment + sample throughput on one core for the NYUv2 h5 layout
// and ScanNet .sens, the peak memory while streaming a long .sens, and a TUM sequence read as
// a folder and as a ROS bag.

struct DataBenchmarkOptions {
  // Samples timed per configuration.
  int samples = 300;
  // Frames in the streamed .sens (memory check).
  int sens_frames = 1000;
  // Frames of the 640×480 NYUv2 h5 tree and of the full-resolution .sens that are timed.
  int nyu_frames = 40;
  int full_sens_frames = 30;
  // Frames of the 640×480 TUM sequence read as a folder and as bags (none, lz4, bz2).
  int tum_frames = 60;
  // The `bbc` executable whose `data stats` measures the streaming memory in a fresh process
  // (empty: this process's own executable, i.e. when run as `bbc bench data`).
  std::string bbc;
  // Scratch folder for the generated datasets (removed afterwards).
  std::string scratch = "out/bench/data_scratch";
};

Json RunDataBenchmark(const DataBenchmarkOptions& options);

// `bbc bench net`, `bbc bench train` and `bbc bench runtime`: the network's speed in LibTorch,
// training throughput, and the exported model's latency through the runtime's backends.
// Results are JSON (written by the caller with common/benchmark.h); BENCHMARKS.md summarises
// them. LibTorch stays in net_bench.cc.

struct NetBenchmarkOptions {
  // Timed repetitions per measurement (after one warm-up).
  int repeats = 3;
  int height = 228;
  int width = 304;
  // Configs to measure, e.g. {"configs/bbcnet_nyu.yaml", "configs/tiny.yaml"}.
  std::vector<std::string> configs;
  std::vector<int> batches = {1, 8};
};
// Forward / forward + backward timing, the fit + losses share of a training step, GFLOP/s
// against a reference 3×3 convolution 256→256 at 57×76 measured in the same run, peak memory.
Json RunNetBenchmark(const NetBenchmarkOptions& options);

struct TrainBenchmarkOptions {
  std::vector<std::string> configs;
  std::vector<int> threads = {1, 2};
  // Timed optimizer steps per configuration (after one warm-up step). A stream config is timed
  // over at least one pool of its render-ahead (synth.stream_pool × stream_reuse frames).
  int steps = 4;
  int batch_size = 8;
  // Stream configs: each measured with every synth.stream_reuse listed (empty: the config's).
  std::vector<int> reuse;
  std::string scratch = "out/bench/train_scratch";
};
// Training samples/s and the share of time the model waits for data: a config that trains on
// the stream (data.kind synth-stream, the demo's) on that stream, as configured (its batch,
// augmentation, sparse points; synth.stream_reuse as listed); any other config on a synthetic
// NYUv2 h5 tree (640×480, the configs' augmentation and sparse settings, batch_size).
Json RunTrainBenchmark(const TrainBenchmarkOptions& options);

struct RuntimeBenchmarkOptions {
  std::vector<std::string> configs;
  // (height, width) pairs.
  std::vector<std::pair<int, int>> sizes = {{228, 304}, {480, 640}};
  int repeats = 3;
  std::string scratch = "out/bench/runtime_scratch";
  // The ONNX Runtime peer (bench/peer/ort_peer.sh, npm's onnxruntime-node in a temporary
  // folder), timed on the same exports after our rows ("" = none).
  std::string peer = "bench/peer/ort_peer.sh";
};
// Latency of eager LibTorch, TorchScript (runtime), OpenCV DNN and XNNPACK (runtime, ONNX)
// per config and size, and of the ONNX Runtime peer on the same exports; GFLOP/s against the
// reference convolution measured in the same run; peak memory; each engine's latency × the
// peer's ("vs_onnxruntime").
Json RunRuntimeBenchmark(const RuntimeBenchmarkOptions& options);

// `bbc bench optimizer`: speed of the depth-weight optimizer (slam/optimizer.h) on one
// thread, on a cheap analytic scene (a box room, exact depth by ray casting).

struct OptimizerBenchmarkOptions {
  // Timed repetitions per measurement; the median is reported.
  int repeats = 3;
  // "all", "lba" (the LBA rows only) or "gba".
  std::string part = "all";
};

// LBA: a window of W keyframes with S relative-factor samples each, keyframes added one by one
// (each fitted to its points) and LBA run after each; "lba_ms_per_keyframe" is the median
// over the keyframes added once the window is full of the LBA solve, "marginalize_ms" that
// of AddKeyframe (which marginalizes the leaving keyframe). W ∈ {8, 12}, S ∈ {500, 1000 (W = 8
// only), 2000}, relative factors to every overlapping window keyframe; and W = 8, S = 1000 with
// max_neighbours = 2. Each row once per LBA solver ("solver": "dense", the default, and
// "ceres"). Target ≤ 10 ms per keyframe at W = 8, S = 1000.
//
// GBA: N ∈ {10, 50, 200} keyframes (200 samples each, poses perturbed by 1 cm / 0.3°, points
// by 1 cm) are added one by one, then one GlobalBundleAdjust(with_points = true) is timed.
// "batch": marginalize = false, the solve covers all N keyframes and every map point they
// observe. "marginalized": marginalize = true with window 8, so N − 8 keyframes were
// marginalized on insertion (that time is reported separately as "marginalize_ms_total") and
// the solve covers the last 8 keyframes, their points, and the marginal prior that stands in
// for the rest. Target: marginalized ≥ 3× faster than batch at N = 200.
Json RunOptimizerBenchmark(const OptimizerBenchmarkOptions& options);

// `bbc bench slam`: the whole SLAM pipeline (slam_app/pipeline.h) on a synthetic sequence.

struct SlamBenchmarkOptions {
  // Frames of the long sequence (tiny model) and of the paper model's run.
  int frames = 1000;
  int paper_frames = 60;
  // The sequence's world: the classic one (a randomized room may have no collision-free
  // camera path for a long sequence; speed and memory, not transfer, are measured here).
  std::string synth_config = "configs/classic.yaml";
  std::string tiny_config = "configs/demo.yaml";
  std::string paper_config = "configs/bbcnet_nyu.yaml";
  std::string slam_config = "configs/slam.yaml";
  std::string scratch = "out/bench/slam_scratch";
  // The executables whose whole-process peak memory is measured on the first
  // `process_frames` frames with the tiny model, each as a child process in the same run
  // ("" = skipped): bbc (links LibTorch) and bbc-slam (does not).
  std::string bbc, bbc_slam;
  int process_frames = 200;
};

// `bbc bench slam`: the whole pipeline's frames/s at 320×240 with the tiny and the paper
// model (freshly initialized: speed only), seconds per stage, peak memory after a quarter of
// the sequence and after all of it, and a fixed reference workload (OpenCV + Eigen) timed in
// the same run, every time also given as a multiple of it; and the peak resident memory of
// the `bbc slam` and `bbc-slam slam` processes on the same frames.
Json RunSlamBenchmark(const SlamBenchmarkOptions& options);

}  // namespace bbc
