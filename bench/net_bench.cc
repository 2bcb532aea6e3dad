#include "bench/benchmarks.h"

#include <torch/torch.h>

#include <algorithm>
#include <filesystem>

#include "common/check.h"
#include "common/config.h"
#include "common/file_util.h"
#include "common/json_io.h"
#include "common/process.h"
#include "common/progress.h"
#include "common/timer.h"
#include "data/synth_dataset.h"
#include "export/export_model.h"
#include "losses/losses.h"
#include "net/bbcnet.h"
#include "net/least_squares_fit.h"
#include "runtime/predictor.h"
#ifdef BBC_RUNTIME_TORCHSCRIPT
#include "runtime/torchscript.h"
#endif
#include "train/project_config.h"
#include "train/trainer.h"

namespace bbc {

namespace {

// Median of `repeats` timings of fn (after one warm-up).
template <class Fn>
double TimeMs(int repeats, Fn&& fn) {
  fn();
  std::vector<double> ms;
  for (int i = 0; i < repeats; ++i) {
    Timer t;
    fn();
    ms.push_back(t.ElapsedMs());
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

// Random fit points: 125 per sample.
FitPoints RandomPoints(int64_t batch, int64_t height, int64_t width) {
  FitPoints p;
  p.indices = torch::randint(height * width, {batch, 125}, torch::kLong);
  p.depths = torch::rand({batch, 125}) * 4 + 0.5;
  p.mask = torch::ones({batch, 125});
  return p;
}

// Reference: one 3×3 convolution 256→256 at 57×76 (the network's 1/4 scale at 228×304).
Json ReferenceConvolution(int repeats) {
  torch::NoGradGuard no_grad;
  auto conv = torch::nn::Conv2d(torch::nn::Conv2dOptions(256, 256, 3).padding(1).bias(false));
  const torch::Tensor x = torch::randn({1, 256, 57, 76});
  const double ms = TimeMs(std::max(5, repeats), [&] { conv(x); });
  const double gflop = 2.0 * 256 * 256 * 9 * 57 * 76 / 1e9;
  return {{"what", "conv3x3 256->256 at 57x76, batch 1"}, {"ms", ms}, {"gflops_per_s", gflop / (ms / 1e3)}};
}

}  // namespace

Json RunTrainBenchmark(const TrainBenchmarkOptions& options) {
  namespace fs = std::filesystem;
  fs::remove_all(options.scratch);
  synth::SynthOptions synth;
  synth.scenes = 2;
  synth.frames = 40;
  synth.val_every = 2;
  bool tree = false;
  Json rows = Json::array();
  for (const std::string& path : options.configs) {
    ProjectConfig loaded;
    LoadOptions(path, {}, loaded);
    const bool stream = loaded.data.kind == "synth-stream";
    std::vector<int> reuses = {stream ? loaded.synth.stream_reuse : 1};
    if (stream && !options.reuse.empty()) reuses = options.reuse;
    if (!stream && !tree) {
      synth::WriteSynthFormat("nyu-h5", synth, options.scratch + "/nyu", false);
      tree = true;
    }
    for (int reuse : reuses) {
      for (int threads : options.threads) {
        ProjectConfig config = loaded;
        int steps = options.steps;
        if (stream) {
          // As the config trains: its stream, batch and crops; past one whole pool of views.
          config.synth.stream_reuse = reuse;
          const int pool_frames = config.synth.stream_pool * reuse;
          steps = std::max(steps, (pool_frames + config.train.batch_size - 1) / config.train.batch_size);
        } else {
          config.data.kind = "nyu-h5";
          config.data.path = options.scratch + "/nyu";
          config.train.batch_size = options.batch_size;
          config.augment.resize_height = 250;  // sparse-to-dense on 640×480
          config.augment.crop_width = 304;
          config.augment.crop_height = 228;
        }
        const int batch = config.train.batch_size;
        config.train.epochs = 1000;  // the step limit ends the run, not the epochs
        config.train.samples_per_epoch = batch * (steps + 1);
        config.train.val_samples = 1;
        config.train.sample_pictures = 0;
        torch::set_num_threads(threads);
        TrainRun run;
        run.out = options.scratch + "/run";
        run.max_steps = 1;  // warm-up
        Train(config, run);
        fs::remove_all(run.out);
        run.max_steps = steps;
        const TrainSummary s = Train(config, run);
        fs::remove_all(run.out);
        Json row = {{"config", path}, {"threads", threads}, {"batch", batch}, {"steps", steps}, {"seconds", s.seconds},
                    {"samples_per_s", steps * batch / s.seconds}, {"data_wait_share", s.data_wait_seconds / s.seconds},
                    {"workers", config.train.workers}, {"data", stream ? "synth-stream" : "nyu-h5 tree"}};
        if (stream) {
          row["stream_reuse"] = reuse;
          row["stream_pool"] = config.synth.stream_pool;
        }
        rows.push_back(row);
      }
    }
  }
  fs::remove_all(options.scratch);
  return rows;
}

Json RunRuntimeBenchmark(const RuntimeBenchmarkOptions& options) {
#ifdef BBC_RUNTIME_TORCHSCRIPT
  EnableTorchScriptModels();  // the TorchScript rows
#endif
  torch::manual_seed(0);
  Json result;
  result["reference"] = ReferenceConvolution(options.repeats);
  Json rows = Json::array();
  ProgressBar progress("bench runtime", static_cast<int64_t>(options.configs.size() * options.sizes.size() * 4), "runs");
  for (const std::string& path : options.configs) {
    ProjectConfig config;
    LoadOptions(path, {}, config);
    BBCNet net(config.net);
    net->eval();
    const std::string dir = options.scratch + "/" + std::filesystem::path(path).stem().string();
    ExportModel(net, OptionsToYaml(config), "both", dir);
    // For the peer, which pads its inputs to the stride as Predictor::Predict does.
    WriteFileAtomic(dir + "/stride", std::to_string(config.net.Stride()));
    for (const auto& [height, width] : options.sizes) {
      cv::Mat gray(height, width, CV_8UC1), sparse(height, width, CV_32FC1, cv::Scalar(0));
      cv::randu(gray, 0, 255);
      for (int y = 3; y < height; y += 19)
        for (int x = 5; x < width; x += 23) sparse.at<float>(y, x) = 1.0f + 0.001f * x;
      const torch::Tensor g = torch::from_blob(gray.clone().data, {1, 1, height, width}, torch::kUInt8).to(torch::kFloat);
      const torch::Tensor d = torch::from_blob(sparse.data, {1, 1, height, width}, torch::kFloat).clone();
      int64_t flops = 0;
      {
        torch::NoGradGuard no_grad;
        FlopScope scope;
        net->forward(g, d);
        flops = scope.flops();
      }
      // The machine is shared: the reference is measured again next to every row.
      const double local_reference = ReferenceConvolution(options.repeats)["gflops_per_s"].get<double>();
      std::vector<std::string> backends = {"eager", "torchscript", "opencv_dnn"};
      if (Predictor::HasEngine("xnnpack")) backends.push_back("xnnpack");
      for (const std::string& backend : backends) {
        ResetPeakRss();
        const double rss_before = PeakRssMiB();
        double ms = 0;
        if (backend == "eager") {
          torch::NoGradGuard no_grad;
          ms = TimeMs(options.repeats, [&] { net->forward(g, d); });
        } else {
          auto predictor = Predictor::Open(dir + (backend == "torchscript" ? "/model.pt" : "/model.onnx"),
                                           backend == "xnnpack" ? "xnnpack" : backend == "opencv_dnn" ? "opencv-dnn" : "auto");
          ms = TimeMs(options.repeats, [&] { predictor->Predict(gray, sparse); });
        }
        const double gflops = flops / 1e9 / (ms / 1e3);
        rows.push_back({{"config", path},
                        {"backend", backend},
                        {"height", height},
                        {"width", width},
                        {"parameters_millions", net->NumParameters() / 1e6},
                        {"gflop_per_forward", flops / 1e9},
                        {"latency_ms", ms},
                        {"gflops_per_s", gflops},
                        {"reference_gflops_per_s", local_reference},
                        {"vs_reference", gflops / local_reference},
                        {"peak_rss_increase_mib", PeakRssMiB() - rss_before}});
        progress.Advance();
      }
    }
  }
  progress.Finish();
  // The peer, on the same exports and threads, after our rows (it runs in its own process).
  if (!options.peer.empty() && std::filesystem::exists(options.peer)) {
    const std::string out = options.scratch + "/onnxruntime.json";
    std::vector<std::string> args = {"/bin/bash", options.peer, out, options.scratch, std::to_string(cv::getNumThreads()),
                                     std::to_string(options.repeats)};
    for (const auto& [height, width] : options.sizes) args.push_back(std::to_string(height) + "x" + std::to_string(width));
    int code = -1;
    try {
      code = RunProcess(args);
    } catch (const Error&) {
    }
    if (code != 0 || !std::filesystem::exists(out)) {
      result["onnxruntime"] = {{"skipped", "the peer script failed"}};
    } else {
      const Json peer = ReadJsonFile(out);
      result["onnxruntime"] = peer;
      if (peer.is_array()) {
        for (const Json& p : peer) {
          const std::string config = p.at("config").get<std::string>();
          for (Json& row : rows) {
            if (std::filesystem::path(row["config"].get<std::string>()).stem().string() != config ||
                row["height"] != p.at("height") || row["width"] != p.at("width")) {
              continue;
            }
            row["vs_onnxruntime"] = row["latency_ms"].get<double>() / p.at("latency_ms").get<double>();
          }
        }
      }
    }
  }
  result["rows"] = rows;
  return result;
}

Json RunNetBenchmark(const NetBenchmarkOptions& options) {
  torch::manual_seed(0);
  Json result;
  result["reference"] = ReferenceConvolution(options.repeats);
  const double reference = result["reference"]["gflops_per_s"].get<double>();
  Json rows = Json::array();
  ProgressBar progress("bench net", static_cast<int64_t>(options.configs.size() * options.batches.size()), "configs");
  for (const std::string& path : options.configs) {
    ProjectConfig config;
    LoadOptions(path, {}, config);
    BBCNet net(config.net);
    for (int batch : options.batches) {
      const torch::Tensor gray = torch::rand({batch, 1, options.height, options.width}) * 255;
      const torch::Tensor sparse = torch::zeros({batch, 1, options.height, options.width});
      const torch::Tensor gt = torch::rand({batch, 1, options.height, options.width}) * 4 + 0.5;
      const FitPoints points = RandomPoints(batch, options.height, options.width);
      ResetPeakRss();
      const double rss_before = PeakRssMiB();
      // Forward for inference (eval mode, no autograd): FLOPs and GFLOP/s.
      net->eval();
      int64_t flops = 0;
      double forward_ms;
      {
        torch::NoGradGuard no_grad;
        {
          FlopScope scope;
          net->forward(gray, sparse);
          flops = scope.flops();
        }
        forward_ms = TimeMs(options.repeats, [&] { net->forward(gray, sparse); });
      }
      // Training step, split into network forward, fit + losses forward/backward, network backward.
      net->train();
      double net_fwd = 0, fit_fwd = 0, fit_bwd = 0, net_bwd = 0;
      for (int r = 0; r <= options.repeats; ++r) {
        Timer t;
        const BBCNetOutput out = net->forward(gray, sparse);
        const double a = t.ElapsedMs();
        t.Restart();
        const torch::Tensor bases = out.bases.detach().requires_grad_(true);
        const torch::Tensor conf = out.confidence.defined() ? out.confidence.detach().requires_grad_(true) : torch::Tensor();
        const FitResult fit = FitWeights(GatherBases(bases, points.indices), points, config.fit);
        const torch::Tensor pred = CombineBases(bases, fit.weights);
        const LossTerms loss = ComputeLosses(pred, gt, conf, fit.gram, config.loss);
        const double b = t.ElapsedMs();
        t.Restart();
        loss.total.backward();
        const double c = t.ElapsedMs();
        t.Restart();
        std::vector<torch::Tensor> outputs = {out.bases}, grads = {bases.grad()};
        if (conf.defined()) {
          outputs.push_back(out.confidence);
          grads.push_back(conf.grad().defined() ? conf.grad() : torch::zeros_like(conf));
        }
        torch::autograd::backward(outputs, grads);
        const double d = t.ElapsedMs();
        net->zero_grad();
        if (r == 0) continue;  // warm-up
        net_fwd += a / options.repeats;
        fit_fwd += b / options.repeats;
        fit_bwd += c / options.repeats;
        net_bwd += d / options.repeats;
      }
      const double step = net_fwd + fit_fwd + fit_bwd + net_bwd;
      const double gflops = flops / 1e9 / (forward_ms / 1e3);
      rows.push_back({{"config", path},
                      {"parameters_millions", net->NumParameters() / 1e6},
                      {"batch", batch},
                      {"height", options.height},
                      {"width", options.width},
                      {"gflop_per_forward", flops / 1e9},
                      {"forward_ms", forward_ms},
                      {"forward_gflops_per_s", gflops},
                      {"forward_vs_reference", gflops / reference},
                      {"train_step_ms", step},
                      {"train_net_forward_ms", net_fwd},
                      {"train_net_backward_ms", net_bwd},
                      {"fit_and_losses_ms", fit_fwd + fit_bwd},
                      {"fit_and_losses_share", (fit_fwd + fit_bwd) / step},
                      {"peak_rss_mib", PeakRssMiB()},
                      {"peak_rss_increase_mib", PeakRssMiB() - rss_before}});
      progress.Advance();
    }
  }
  progress.Finish();
  result["rows"] = rows;
  return result;
}

}  // namespace bbc
