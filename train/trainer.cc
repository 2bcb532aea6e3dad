#include "train/trainer.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <numeric>
#include <optional>
#include <sstream>

#include "common/check.h"
#include "common/config.h"
#include "common/file_util.h"
#include "common/logging.h"
#include "common/plot.h"
#include "common/progress.h"
#include "common/random.h"
#include "common/timer.h"
#include "imageio/image_io.h"
#include "losses/losses.h"
#include "net/least_squares_fit.h"
#include "train/batch.h"
#include "train/checkpoint.h"
#include "train/evaluator.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

double LearningRate(const TrainOptions& o, int64_t step, int64_t steps_per_epoch) {
  const double epoch = static_cast<double>(step) / steps_per_epoch;
  double factor = 1.0;
  if (o.warmup_epochs > 0 && epoch < o.warmup_epochs) factor = (step + 1.0) / (o.warmup_epochs * steps_per_epoch);
  if (o.schedule == "cosine") {
    factor *= 0.5 * (1.0 + std::cos(M_PI * std::min(epoch / o.epochs, 1.0)));
  } else if (o.schedule == "step") {
    factor *= std::pow(o.gamma, std::floor(epoch / o.step_epochs));
  }
  return o.learning_rate * factor;
}

void SetLearningRate(torch::optim::Optimizer& optimizer, const std::string& kind, double lr) {
  for (auto& group : optimizer.param_groups()) {
    if (kind == "adamw") {
      static_cast<torch::optim::AdamWOptions&>(group.options()).lr(lr);
    } else {
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    }
  }
}

std::unique_ptr<torch::optim::Optimizer> MakeOptimizer(BBCNet& model, const TrainOptions& o) {
  if (o.optimizer == "adamw") {
    return std::make_unique<torch::optim::AdamW>(model->parameters(),
                                                 torch::optim::AdamWOptions(o.learning_rate).weight_decay(o.weight_decay));
  }
  return std::make_unique<torch::optim::Adam>(model->parameters(),
                                              torch::optim::AdamOptions(o.learning_rate).weight_decay(o.weight_decay));
}

torch::Device MakeDevice(const std::string& name) {
  if (name == "cpu") return torch::kCPU;
  if (!torch::cuda::is_available()) {
    BBC_THROW() << "train.device = '" << name << "': this LibTorch has no CUDA device (use cpu)";
  }
  return torch::Device(name);
}

// Epoch permutation of n indices, deterministic by (seed, epoch).
std::vector<size_t> Permutation(size_t n, int seed, int64_t epoch) {
  std::vector<size_t> p(n);
  std::iota(p.begin(), p.end(), 0);
  Rng rng(HashCombine(static_cast<uint64_t>(seed), 0xe0000 + epoch));
  for (size_t i = n; i > 1; --i) std::swap(p[i - 1], p[rng.Next() % i]);
  return p;
}

// Appends a line to a CSV file, writing the header first when the file is new.
void AppendCsv(const std::string& path, const std::string& header, const std::string& line) {
  const bool fresh = !fs::exists(path);
  std::ofstream out(path, std::ios::app);
  if (!out) BBC_THROW() << path << ": cannot write";
  if (fresh) out << header << "\n";
  out << line << "\n";
}

// Keeps the header and the rows of a log whose `column` is below `limit`, rewriting the file
// atomically when a row goes: a resumed run drops what the killed run logged after its
// checkpoint, so its logs equal an uninterrupted run's (docs/reliability.md, "Resume").
void TruncateLog(const std::string& path, size_t column, int64_t limit) {
  if (!fs::exists(path)) return;
  std::istringstream in(ReadFile(path));
  std::string kept, line;
  bool header = true, dropped = false;
  while (std::getline(in, line)) {
    bool keep = header;
    if (!header) {
      std::stringstream cells(line);
      std::string cell;
      for (size_t c = 0; c <= column && std::getline(cells, cell, ','); ++c) {
      }
      keep = !cell.empty() && std::strtoll(cell.c_str(), nullptr, 10) < limit;
    }
    header = false;
    if (keep) {
      kept += line + "\n";
    } else {
      dropped = true;
    }
  }
  if (dropped) WriteFileAtomic(path, kept);
}

// The step checkpoints of a run folder, oldest first (step_%08lld: by name is by step).
std::vector<std::string> StepCheckpoints(const std::string& out) {
  std::vector<std::string> steps;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(out + "/checkpoints", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("step_", 0) == 0 && entry.path().extension() == ".pt") steps.push_back(entry.path().string());
  }
  std::sort(steps.begin(), steps.end());
  return steps;
}

// The newest step checkpoint of a run folder ("" when it holds none).
std::string LatestStepCheckpoint(const std::string& out) {
  const std::vector<std::string> steps = StepCheckpoints(out);
  return steps.empty() ? std::string() : steps.back();
}

// Reads a CSV column by name (for the curves of resumed runs).
std::vector<std::vector<double>> ReadCsv(const std::string& path, std::vector<std::string>* header) {
  std::vector<std::vector<double>> rows;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return rows;
  header->clear();
  std::stringstream h(line);
  for (std::string cell; std::getline(h, cell, ',');) header->push_back(cell);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream r(line);
    for (std::string cell; std::getline(r, cell, ',');) row.push_back(std::strtod(cell.c_str(), nullptr));
    rows.push_back(row);
  }
  return rows;
}

// Column `name` of a CSV read by ReadCsv against column 0, as a curve (empty if absent).
Curve Column(const std::vector<std::vector<double>>& rows, const std::vector<std::string>& header,
             const std::string& name, const std::string& label) {
  Curve curve{label, {}, {}};
  const auto it = std::find(header.begin(), header.end(), name);
  if (it == header.end()) return curve;
  const size_t c = it - header.begin();
  for (const auto& row : rows) {
    if (row.size() > c) {
      curve.x.push_back(row[0]);
      curve.y.push_back(row[c]);
    }
  }
  return curve;
}

// curves.png: the training loss terms, the validation RMSE with the two fills of the same
// points as dashed lines, and the validation log condition number.
void PlotLogs(const std::string& out) {
  std::vector<std::string> header;
  const auto train = ReadCsv(out + "/train_log.csv", &header);
  std::vector<Curve> losses;
  for (const auto& [column, label] : {std::pair{"loss", "total L"}, std::pair{"depth", "L_d"},
                                      std::pair{"confidence", "L_c"}, std::pair{"balance", "L_b"}}) {
    Curve c = Column(train, header, column, label);
    if (!c.x.empty()) losses.push_back(c);
  }
  // Per-step losses are noisy: a moving mean over 1 % of the steps (at least 1).
  const size_t window = std::max<size_t>(1, train.size() / 100);
  for (Curve& c : losses) {
    std::vector<double> mean(c.y.size());
    double sum = 0;
    size_t n = 0;
    for (size_t i = 0; i < c.y.size(); ++i) {
      if (std::isfinite(c.y[i])) sum += c.y[i], ++n;
      if (i >= window && std::isfinite(c.y[i - window])) sum -= c.y[i - window], --n;
      mean[i] = n > 0 ? sum / n : NAN;
    }
    c.y = mean;
  }
  std::vector<std::string> val_header;
  const auto val = ReadCsv(out + "/val_log.csv", &val_header);
  std::vector<Curve> metrics = {Column(val, val_header, "rmse", "network")};
  Curve confident = Column(val, val_header, "rmse_confident", "network, confident pixels");
  // An epoch without a confident pixel has no confident RMSE (logged as 0): left out.
  const Curve share = Column(val, val_header, "confident_share", "");
  bool any_confident = false;
  for (size_t i = 0; i < confident.y.size(); ++i) {
    if (i < share.y.size() && share.y[i] <= 0) confident.y[i] = NAN;
    any_confident = any_confident || confident.y[i] > 0;
  }
  if (any_confident) metrics.push_back(confident);
  PlotOptions rmse;
  rmse.title = "validation RMSE on the held-out split";
  rmse.x_label = "epoch";
  rmse.y_label = "RMSE (m)";
  for (const auto& [column, label] : {std::pair{"rmse_nearest_fill", "nearest fill"}, std::pair{"rmse_linear_fill", "linear fill"}}) {
    const Curve fill = Column(val, val_header, column, label);
    if (!fill.y.empty()) rmse.references.push_back({label, fill.y.back()});
  }
  PlotOptions loss;
  loss.title = window > 1 ? "training loss terms (moving mean over " + std::to_string(window) + " steps)" : "training loss terms";
  loss.x_label = "step";
  loss.y_label = "loss (log scale)";
  loss.log_y = true;
  PlotOptions condition;
  condition.title = "validation mean log condition number of B^T B at the fit points";
  condition.x_label = "epoch";
  condition.y_label = "log(lmax / lmin)";
  cv::Mat panels;
  cv::vconcat(std::vector<cv::Mat>{PlotCurves(losses, loss), PlotCurves(metrics, rmse),
                                   PlotCurves({Column(val, val_header, "log_condition", "log cond")}, condition)},
              panels);
  WriteImage(out + "/curves.png", panels);
}

}  // namespace

TrainSummary Train(const ProjectConfig& input, const TrainRun& run) {
  ProjectConfig config = input;
  const std::string invalid = config.Validate();
  if (!invalid.empty()) throw Error(invalid);
  const TrainOptions& o = config.train;
  Timer total_timer;
  Distributed dist(run.distributed);
  const int world = run.distributed.world_size, rank = run.distributed.rank;
  if (run.max_steps < -1) BBC_THROW() << "--max-steps " << run.max_steps << ": must be >= 0";
  // --resume of a run folder: its newest step checkpoint, or step 0 when the run was killed
  // before its first one (the folder is then started afresh, below).
  std::string resume = run.resume;
  if (!resume.empty() && fs::is_directory(resume)) {
    resume = LatestStepCheckpoint(run.resume);
    if (resume.empty() && fs::weakly_canonical(run.resume) != fs::weakly_canonical(run.out)) {
      BBC_THROW() << "--resume " << run.resume << ": holds no step checkpoint (checkpoints/step_*.pt), and it is not --out "
                  << run.out << " (where a run killed before its first checkpoint restarts)";
    }
  }
  // A fresh run into a folder that holds one would mix the two (step files of both, a
  // second step-0 row in train_log.csv, the config rewritten). A run of ours killed before
  // its first checkpoint is no dead end: it starts afresh.
  bool restart = false;
  if (dist.is_main() && resume.empty()) {
    const bool ours_without_checkpoint = fs::exists(run.out + "/" + kOutputMarker) && StepCheckpoints(run.out).empty();
    for (const char* part : {"/train_log.csv", "/checkpoints"}) {
      if (!fs::exists(run.out + part)) continue;
      if (ours_without_checkpoint) {
        restart = true;
        continue;
      }
      BBC_THROW() << run.out << ": holds a training run already (" << part + 1 << "); resume it with --resume "
                  << run.out << ", or give another --out";
    }
  }

  DatasetOptions train_data = config.data, val_data = config.data;
  train_data.split = "train";
  val_data.split = "test";
  const auto train_set = OpenDataset(train_data, &config.synth);
  const auto val_set = OpenDataset(val_data, &config.synth);
  if (train_set->size() == 0) BBC_THROW() << config.data.path << ": the training split is empty";
  if (val_set->size() == 0) BBC_THROW() << config.data.path << ": the validation split is empty (nothing to select best.pt by)";
  // A stream has no end: an epoch is train.samples_per_epoch of its frames, fresh each epoch.
  const bool streamed = train_set->streamed();
  if (streamed && o.samples_per_epoch <= 0) {
    BBC_THROW() << "train.samples_per_epoch = " << o.samples_per_epoch << ": must be > 0 with data.kind = "
                << config.data.kind << " (the stream has no end to count an epoch by)";
  }
  std::unique_ptr<FastCache> cache;
  if (!o.fast_cache.empty()) {
    if (streamed) BBC_THROW() << "train.fast_cache: data.kind = " << config.data.kind << " renders fresh frames; there is nothing to cache";
    cache = std::make_unique<FastCache>(o.fast_cache, *train_set);
  }

  const torch::Device device = MakeDevice(o.device);
  torch::manual_seed(o.seed);
  BBCNet model(config.net);
  model->to(device);
  auto optimizer = MakeOptimizer(model, o);
  CheckpointState state;
  state.config_yaml = OptionsToYaml(config);
  if (!resume.empty()) {
    const CheckpointState loaded = LoadCheckpoint(resume, model, optimizer.get());
    // A resumed run continues its own weights: a train.init other than the one it started from
    // would be ignored, so it is refused.
    if (!o.init.empty()) {
      const std::optional<std::string> own = ConfigScalar(loaded.config_yaml, resume + " (its config)", "train.init");
      if (!own || *own != o.init) {
        BBC_THROW() << "train.init = " << o.init << ": not with --resume of a run that did not start from it (a resumed run "
                    << "continues its own weights; train.init starts a fresh run from a checkpoint's)";
      }
    }
    state.step = loaded.step;
    state.nonfinite = loaded.nonfinite;
    state.best_val_rmse = loaded.best_val_rmse;
    LogInfo("train: resumed from " + resume + " at step " + std::to_string(state.step));
  } else if (!o.init.empty()) {
    // Pre-trained weights (e.g. on the randomized stream); optimizer, schedule and step start fresh.
    LoadCheckpoint(o.init, model, nullptr);
    torch::manual_seed(o.seed);  // the checkpoint's generator state is not this run's
    LogInfo("train: weights from train.init = " + o.init);
  }
  dist.BroadcastModel(*model);  // every rank starts from rank 0's weights
  // The output folders only now: a run that fails on its data or its --resume checkpoint
  // leaves nothing behind.
  // A fresh run that fails before its first checkpoint (on its data, say) removes the folder
  // it created; one killed then restarts afresh (above).
  const bool created_out = !fs::exists(run.out);
  struct RemoveUnlessCheckpointed {
    std::string folder;
    bool keep = false;
    ~RemoveUnlessCheckpointed() {
      std::error_code ec;
      if (!keep && !folder.empty()) fs::remove_all(folder, ec);
    }
  } cleanup{dist.is_main() && created_out && resume.empty() ? run.out : std::string()};
  if (dist.is_main()) {
    if (restart) {
      LogInfo("train: " + run.out + " holds a run stopped before its first checkpoint; starting it afresh");
      for (const char* part : {"train_log.csv", "val_log.csv", "curves.png", "samples", "checkpoints"}) {
        fs::remove_all(run.out + "/" + part);
      }
    }
    if (!resume.empty()) {
      // The rows the killed run logged past its checkpoint go (train_log by step; val_log's
      // row of an epoch is logged before the epoch's checkpoint, at that checkpoint's step).
      TruncateLog(run.out + "/train_log.csv", 0, state.step);
      TruncateLog(run.out + "/val_log.csv", 1, state.step + 1);
    }
    // The marker first: a run killed at any moment after this is recognised as ours.
    CreateDirectories(run.out);
    WriteFileAtomic(run.out + "/" + kOutputMarker, "a bbc train run\n");
    CreateDirectories(run.out + "/checkpoints");
    CreateDirectories(run.out + "/samples");
    WriteFileAtomic(run.out + "/config.yaml", state.config_yaml);
  }

  const size_t per_epoch = o.samples_per_epoch > 0 ? std::min<size_t>(o.samples_per_epoch, train_set->size())
                                                   : train_set->size();
  const int64_t global_batch = static_cast<int64_t>(o.batch_size) * world;
  const int64_t steps_per_epoch = std::max<int64_t>(1, per_epoch / global_batch);
  const int64_t total_steps = steps_per_epoch * o.epochs;
  const int64_t stop_step = run.max_steps >= 0 ? std::min(total_steps, run.max_steps) : total_steps;

  TrainSummary summary;
  summary.best_val_rmse = state.best_val_rmse;
  std::atomic<int64_t> rejected{0};
  std::mutex first_rejection_mutex;
  std::string first_rejection;
  const auto make_sample = [&](int64_t epoch, const std::vector<size_t>& order, size_t i) {
    // A training image without enough sparse points is replaced by the next one in the order.
    // A stream's epoch e is its frames e·per_epoch … (e + 1)·per_epoch − 1, in order.
    for (size_t attempt = 0; attempt < 16; ++attempt) {
      const size_t index = streamed ? (static_cast<size_t>(epoch) * per_epoch + i + attempt) % train_set->size()
                                    : order[(i + attempt) % order.size()];
      try {
        return MakeSample(*train_set, index, cache.get(), &config.augment, config.sparse,
                          HashCombine(HashCombine(o.seed, epoch), i));
      } catch (const Error& e) {
        if (attempt == 0) {
          const int64_t n = ++rejected;
          // The first few are named (the message names the file); past that only counted.
          if (n <= 3) LogWarning(std::string("train: image replaced: ") + e.what());
          std::lock_guard<std::mutex> lock(first_rejection_mutex);
          if (first_rejection.empty()) first_rejection = e.what();
        }
        if (attempt == 15) throw;
      }
    }
    BBC_THROW() << "unreachable";
  };

  ProgressBar progress("train", dist.is_main() ? stop_step - state.step : 0, "steps");
  std::string last_checkpoint = resume;
  // The step checkpoints already there (a resumed run): train.keep_last counts them too.
  std::vector<std::string> kept;
  if (dist.is_main()) kept = StepCheckpoints(run.out);
  const auto save = [&](const std::string& name) {
    const std::string path = run.out + "/checkpoints/" + name;
    SaveCheckpoint(path, model, optimizer.get(), state);
    return path;
  };

  while (state.step < stop_step) {
    const int64_t epoch = state.step / steps_per_epoch;
    const int64_t first = state.step % steps_per_epoch;
    const int64_t last = std::min(steps_per_epoch, stop_step - epoch * steps_per_epoch);
    const std::vector<size_t> order = streamed ? std::vector<size_t>() : Permutation(train_set->size(), o.seed, epoch);
    const int64_t rejected_before = rejected;
    BatchPrefetcher loader(last - first, o.workers, [&](int64_t k) {
      const int64_t b = first + k;
      std::vector<Sample> samples;
      // This rank's share of the step's world × batch_size samples.
      for (int j = 0; j < o.batch_size; ++j) {
        samples.push_back(make_sample(epoch, order, b * global_batch + rank * o.batch_size + j));
      }
      return Collate(std::move(samples));
    });
    model->train();
    Batch batch;
    while (loader.Next(&batch, &summary.data_wait_seconds)) {
      const double lr = LearningRate(o, state.step, steps_per_epoch);
      SetLearningRate(*optimizer, o.optimizer, lr);
      const BBCNetOutput out = model->forward(batch.gray.to(device), batch.sparse.to(device));
      const FitPoints fit = {batch.fit.indices.to(device), batch.fit.depths.to(device), batch.fit.mask.to(device)};
      const FitResult result = FitWeights(GatherBases(out.bases, fit.indices), fit, config.fit);
      const torch::Tensor pred = CombineBases(out.bases, result.weights);
      LossTerms terms = ComputeLosses(pred, batch.gt.to(device), out.confidence, result.gram, config.loss, out.bases);
      if (run.loss_hook) run.loss_hook(state.step, terms.total);
      optimizer->zero_grad();
      // Every rank takes the same decision: skip when any rank's loss is not finite.
      const std::vector<double> agreed = dist.Sum({std::isfinite(terms.total.item<double>()) ? 0.0 : 1.0});
      bool finite = agreed[0] == 0.0;
      double grad_norm = 0;
      if (finite) {
        terms.total.backward();
        dist.AverageGradients(*model);
        for (const auto& p : model->parameters()) {
          if (p.grad().defined()) grad_norm += p.grad().pow(2).sum().item<double>();
        }
        grad_norm = std::sqrt(grad_norm);
        finite = std::isfinite(grad_norm);
      }
      // Logged values are the means over ranks.
      const std::vector<double> sums = dist.Sum({finite ? terms.total.item<double>() : 0.0, terms.depth.item<double>(),
                                                 terms.confidence.item<double>(), terms.balance.item<double>()});
      const double loss_value = finite ? sums[0] / world : NAN;
      if (!finite) {
        ++state.nonfinite;
        LogWarning("train: step " + std::to_string(state.step) + ": non-finite loss or gradient, step skipped (" +
                   std::to_string(state.nonfinite) + " of at most " + std::to_string(o.max_nonfinite) + ")");
        if (state.nonfinite > o.max_nonfinite) {
          BBC_THROW() << "train: " << state.nonfinite << " non-finite steps (train.max_nonfinite = "
                      << o.max_nonfinite << "); stopped, last checkpoint "
                      << (last_checkpoint.empty() ? std::string("none") : last_checkpoint) << " is intact";
        }
        optimizer->zero_grad();
      } else {
        if (o.grad_clip > 0) torch::nn::utils::clip_grad_norm_(model->parameters(), o.grad_clip);
        optimizer->step();
      }
      const double log_cond = LogCondition(result.gram, config.loss).mean().item<double>();
      if (dist.is_main()) {
        char line[256];
        std::snprintf(line, sizeof(line), "%lld,%lld,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d",
                      static_cast<long long>(state.step), static_cast<long long>(epoch), lr, loss_value,
                      sums[1] / world, sums[2] / world, sums[3] / world, log_cond, grad_norm, finite ? 0 : 1);
        AppendCsv(run.out + "/train_log.csv", "step,epoch,lr,loss,depth,confidence,balance,log_condition,grad_norm,skipped", line);
      }
      summary.step_losses.push_back(loss_value);
      ++state.step;
      progress.Advance();
    }

    const bool epoch_done = state.step % steps_per_epoch == 0;
    if (epoch_done && dist.is_main()) {
      // Validation on the test split with the configured protocol and noise (fast_or_random
      // trains on both; best.pt is chosen on the FAST one, the paper's headline).
      const std::string val_protocol =
          config.sparse.protocol == "fast_or_random" ? "fast" : config.sparse.protocol;
      const auto rows = Evaluate(model, *val_set, config, {{val_protocol, config.sparse.noise}},
                                 o.val_samples, nullptr, o.sample_pictures,
                                 [&](int k, const EvalPicture& p) {
                                   char name[64];
                                   std::snprintf(name, sizeof(name), "/samples/epoch_%04lld_%d.png",
                                                 static_cast<long long>(epoch), k);
                                   WriteImage(run.out + name, PredictionPicture(p));
                                 });
      // rows: the network, then the nearest and the linear fill of the same points.
      const EvalRow& r = rows[0];
      char line[320];
      std::snprintf(line, sizeof(line), "%lld,%lld,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%.6g,%.6g", static_cast<long long>(epoch),
                    static_cast<long long>(state.step), r.all.rmse, r.all.mae, r.all.delta1, r.log_condition,
                    r.confident.rmse, r.confident_share, r.images, rows[1].all.rmse, rows[2].all.rmse);
      AppendCsv(run.out + "/val_log.csv",
                "epoch,step,rmse,mae,delta1,log_condition,rmse_confident,confident_share,images,rmse_nearest_fill,"
                "rmse_linear_fill",
                line);
      LogInfo("train: epoch " + std::to_string(epoch) + " validation RMSE " + std::to_string(r.all.rmse) +
              " m, δ1 " + std::to_string(r.all.delta1));
      if (r.images > 0 && (state.best_val_rmse < 0 || r.all.rmse < state.best_val_rmse)) {
        state.best_val_rmse = r.all.rmse;
        save("best.pt");
      }
      PlotLogs(run.out);
    }
    char name[64];
    std::snprintf(name, sizeof(name), "step_%08lld.pt", static_cast<long long>(state.step));
    last_checkpoint = run.out + "/checkpoints/" + name;
    if (dist.is_main()) {
      save(name);
      cleanup.keep = true;
      kept.push_back(last_checkpoint);
      while (static_cast<int>(kept.size()) > o.keep_last) {
        fs::remove(kept.front());
        kept.erase(kept.begin());
      }
    }
    dist.Barrier();  // the other ranks wait for validation and the checkpoint
    const int64_t drawn = (last - first) * o.batch_size, replaced = rejected - rejected_before;
    if (replaced > o.max_rejected_share * drawn) {
      BBC_THROW() << "train: " << replaced << " of " << drawn << " training images of epoch " << epoch + 1
                  << " could not be used (first: " << first_rejection << "), more than train.max_rejected_share = "
                  << o.max_rejected_share;
    }
  }
  progress.Finish();
  cleanup.keep = true;
  summary.steps = state.step;
  summary.nonfinite = state.nonfinite;
  summary.rejected = rejected;
  summary.best_val_rmse = state.best_val_rmse;
  summary.last_checkpoint = last_checkpoint;
  summary.seconds = total_timer.ElapsedSeconds();
  return summary;
}

}  // namespace bbc
