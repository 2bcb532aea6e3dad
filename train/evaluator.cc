#include "train/evaluator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "common/check.h"
#include "common/config.h"
#include "common/depth_fill.h"
#include "common/logging.h"
#include "common/random.h"
#include "common/table.h"
#include "data/sample.h"
#include "imageio/image_io.h"
#include "losses/losses.h"
#include "net/least_squares_fit.h"
#include "runtime/basis_room.h"
#include "runtime/predictor.h"
#include "train/batch.h"
#include "train/checkpoint.h"
#ifdef BBC_RUNTIME_TORCHSCRIPT
#include "runtime/torchscript.h"
#endif

namespace bbc {

std::vector<std::pair<std::string, bool>> EvalSettings(const EvalOptions& options) {
  std::vector<std::pair<std::string, bool>> out;
  for (const char* protocol : {"random", "fast"}) {
    if (options.protocol != "all" && options.protocol != protocol) continue;
    for (bool noise : {false, true}) {
      if (options.noise == "both" || (options.noise == "on") == noise) out.emplace_back(protocol, noise);
    }
  }
  return out;
}

namespace {

cv::Mat ToMat(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kCPU).to(torch::kFloat).contiguous();
  return cv::Mat(static_cast<int>(c.size(-2)), static_cast<int>(c.size(-1)), CV_32F, c.data_ptr<float>()).clone();
}

}  // namespace

std::vector<EvalRow> Evaluate(BBCNet& model, const Dataset& dataset, const ProjectConfig& config,
                              const std::vector<std::pair<std::string, bool>>& settings,
                              int max_images, ProgressBar* progress, int pictures,
                              const PictureFn& picture) {
  torch::NoGradGuard no_grad;
  const bool was_training = model->is_training();
  model->eval();
  const torch::Device device = model->parameters().front().device();
  const ForwardFn forward = [&](const torch::Tensor& gray, const torch::Tensor& sparse) {
    BBCNetOutput out = model->forward(gray.to(device), sparse.to(device));
    out.bases = out.bases.to(torch::kCPU);
    if (out.confidence.defined()) out.confidence = out.confidence.to(torch::kCPU);
    return out;
  };
  auto rows = Evaluate(forward, dataset, config, settings, max_images, progress, pictures, picture);
  if (was_training) model->train();
  return rows;
}

std::unique_ptr<AugmentOptions> EvalGeometry(const ProjectConfig& config) {
  const bool nyu = config.data.kind.rfind("nyu", 0) == 0;  // eval_crop is a NYUv2 reader option
  if (config.data.eval_crop && nyu) return nullptr;
  auto geometry = std::make_unique<AugmentOptions>(config.augment);
  geometry->enabled = false;  // base resize only: no zoom, rotation, flip, jitter
  geometry->crop_width = 0;   // the whole resized frame
  geometry->crop_height = 0;
  return geometry;
}

namespace {

// The network's sparse input for eval.input: the real map, an empty one, or the same pixels
// with their depths permuted (deterministic by seed).
torch::Tensor AblateInput(const torch::Tensor& sparse, const std::string& input, uint64_t seed) {
  if (input == "real") return sparse;
  if (input == "zero") return torch::zeros_like(sparse);
  torch::Tensor out = sparse.clone().contiguous();
  float* d = out.data_ptr<float>();
  std::vector<int64_t> at;
  for (int64_t k = 0; k < out.numel(); ++k) {
    if (d[k] > 0) at.push_back(k);
  }
  std::vector<float> depths;
  for (int64_t k : at) depths.push_back(d[k]);
  Rng rng(seed);
  for (size_t i = depths.size(); i > 1; --i) std::swap(depths[i - 1], depths[rng.Next() % i]);
  for (size_t i = 0; i < at.size(); ++i) d[at[i]] = depths[i];
  return out;
}

// For the calibration curve: per share of kCalibrationShares, the RMSE of the network and
// of the linear fill over the image's most confident valid pixels.
void AddCalibration(const cv::Mat& pred, const cv::Mat& linear, const cv::Mat& gt, const cv::Mat& confidence,
                    std::vector<double>* net_sums, std::vector<double>* linear_sums) {
  std::vector<std::pair<float, int>> order;  // (confidence, pixel)
  const float* g = gt.ptr<float>();
  for (int k = 0; k < static_cast<int>(gt.total()); ++k) {
    if (g[k] > kMinValidDepth) order.emplace_back(confidence.ptr<float>()[k], k);
  }
  if (order.empty()) return;
  std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  net_sums->resize(kCalibrationShares.size());
  linear_sums->resize(kCalibrationShares.size());
  double net_sq = 0, linear_sq = 0;
  size_t taken = 0;
  for (size_t q = 0; q < kCalibrationShares.size(); ++q) {
    const size_t want = std::max<size_t>(1, static_cast<size_t>(std::lround(kCalibrationShares[q] * order.size())));
    for (; taken < want && taken < order.size(); ++taken) {
      const int k = order[taken].second;
      net_sq += std::pow(pred.ptr<float>()[k] - g[k], 2);
      linear_sq += std::pow(linear.ptr<float>()[k] - g[k], 2);
    }
    (*net_sums)[q] += std::sqrt(net_sq / taken);
    (*linear_sums)[q] += std::sqrt(linear_sq / taken);
  }
}

struct RowAccumulator {
  std::vector<DepthMetrics> all, confident, near, far, best_fit;
  // Per basis: the sum of the finite localities and their count.
  std::vector<double> locality_sum;
  std::vector<int> locality_count;
  void AddBases(const BasisDepth& b, const cv::Mat& gt, const cv::Mat& near_points) {
    best_fit.push_back(ComputeDepthMetrics(b.Depth(BestFitWeights(b, gt, gt > kMinValidDepth)), gt));
    const std::vector<double> l = BasisLocality(b, near_points);
    locality_sum.resize(l.size(), 0.0);
    locality_count.resize(l.size(), 0);
    for (size_t i = 0; i < l.size(); ++i) {
      if (!std::isfinite(l[i])) continue;
      locality_sum[i] += l[i];
      ++locality_count[i];
    }
  }
  std::vector<double> calibration, calibration_linear;  // sums over images
  int calibrated_images = 0;
  // Adds one image's prediction; `near` marks the pixels close to an input point.
  void Add(const cv::Mat& pred, const cv::Mat& gt, const cv::Mat& near_mask) {
    all.push_back(ComputeDepthMetrics(pred, gt));
    near.push_back(ComputeDepthMetrics(pred, gt, near_mask));
    far.push_back(ComputeDepthMetrics(pred, gt, ~near_mask));
  }
  double confident_pixels = 0, valid_pixels = 0, log_condition = 0;
  EvalRow Finish(EvalRow row) const {
    row.all = AverageMetrics(all);
    row.confident = AverageMetrics(confident);
    row.near_points = AverageMetrics(near);
    row.far_from_points = AverageMetrics(far);
    if (!best_fit.empty()) row.best_fit = AverageMetrics(best_fit);
    for (size_t i = 0; i < locality_sum.size(); ++i) {
      row.locality.push_back(locality_count[i] > 0 ? locality_sum[i] / locality_count[i] : NAN);
    }
    row.confident_share = valid_pixels > 0 ? confident_pixels / valid_pixels : 0.0;
    row.log_condition = row.images > 0 ? log_condition / row.images : 0.0;
    for (size_t q = 0; q < calibration.size() && calibrated_images > 0; ++q) {
      row.calibration_rmse.push_back(calibration[q] / calibrated_images);
      row.calibration_linear_rmse.push_back(calibration_linear[q] / calibrated_images);
    }
    return row;
  }
};

}  // namespace

std::vector<EvalRow> Evaluate(const ForwardFn& forward, const Dataset& dataset, const ProjectConfig& config,
                              const std::vector<std::pair<std::string, bool>>& settings,
                              int max_images, ProgressBar* progress, int pictures,
                              const PictureFn& picture) {
  torch::NoGradGuard no_grad;
  const torch::Device device = torch::kCPU;
  const size_t count = max_images > 0 ? std::min<size_t>(max_images, dataset.size()) : dataset.size();
  if (count == 0) BBC_THROW() << "evaluation: the dataset split has no images";
  const std::unique_ptr<AugmentOptions> geometry = EvalGeometry(config);
  const FillKind fills[] = {FillKind::kNearest, FillKind::kLinear};
  std::vector<EvalRow> rows;
  for (size_t s = 0; s < settings.size(); ++s) {
    EvalRow row;
    row.protocol = settings[s].first;
    row.noise = settings[s].second;
    SparseOptions sparse = config.sparse;
    sparse.protocol = row.protocol;
    sparse.noise = row.noise;
    // Inference: the input points are the fit points (or, as a diagnostic, as many others).
    sparse.split = config.eval.fit_points == "disjoint";
    sparse.fit_includes_input = false;
    sparse.fit_points = sparse.InputPoints();
    RowAccumulator net, fill[2];
    std::string first_rejection;
    for (size_t i = 0; i < count; ++i) {
      // max_images spread evenly over the split (every room, not the first one only); an
      // image's points depend on its index, not on how many are evaluated.
      const size_t index = i * dataset.size() / count;
      const uint64_t seed = HashCombine(config.eval.seed, index * 2 + row.noise);
      Sample sample;
      try {
        sample = MakeSample(dataset, index, nullptr, geometry.get(), sparse, seed);
      } catch (const Error& e) {
        // e.g. fewer valid pixels than the random protocol needs, or an unreadable file: the
        // first few are named, and more than eval.max_rejected_share of them is an error.
        if (row.rejected < 3) LogWarning(std::string("eval: image skipped: ") + e.what());
        if (row.rejected == 0) first_rejection = e.what();
        ++row.rejected;
        if (progress != nullptr) progress->Advance();
        continue;
      }
      std::vector<Sample> one;
      one.push_back(sample);
      Batch batch = Collate(std::move(one));
      const BBCNetOutput out = forward(batch.gray, AblateInput(batch.sparse, config.eval.input, HashCombine(seed, 3)));
      FitPoints fit = {batch.fit.indices.to(device), batch.fit.depths.to(device), batch.fit.mask.to(device)};
      const FitResult result = FitWeights(GatherBases(out.bases, fit.indices), fit, config.fit);
      const torch::Tensor depth = CombineBases(out.bases, result.weights);
      net.log_condition += LogCondition(result.gram, config.loss).sum().item<double>();
      const cv::Mat pred = ToMat(depth[0][0]);
      const cv::Mat input = ToMat(batch.sparse[0][0]);
      const cv::Mat near_mask = DistanceToPoints(input) <= kNearPointsPx;
      net.Add(pred, sample.frame.depth, near_mask);
      {
        BasisDepth b;
        for (int64_t k = 0; k < out.bases.size(1); ++k) b.bases.push_back(ToMat(out.bases[0][k]));
        net.AddBases(b, sample.frame.depth, DistanceToPoints(input) <= kLocalityPx);
      }
      // The non-learned fills of the same rasterized points the network was given.
      cv::Mat linear;
      for (int f = 0; f < 2; ++f) {
        const cv::Mat filled = FillSparseDepth(input, fills[f]);
        fill[f].Add(filled, sample.frame.depth, near_mask);
        if (fills[f] == FillKind::kLinear) linear = filled;
      }
      if (out.confidence.defined()) {
        const cv::Mat conf = ToMat(out.confidence[0][0]);
        const cv::Mat mask = conf > config.eval.confidence_threshold;
        net.confident.push_back(ComputeDepthMetrics(pred, sample.frame.depth, mask));
        net.confident_pixels += net.confident.back().pixels;
        net.valid_pixels += net.all.back().pixels;
        AddCalibration(pred, linear, sample.frame.depth, conf, &net.calibration, &net.calibration_linear);
        ++net.calibrated_images;
      }
      if (picture && s == 0 && static_cast<int>(i) < pictures) {
        picture(static_cast<int>(i), {&sample, out.bases, out.confidence, depth});
      }
      ++row.images;
      if (progress != nullptr) progress->Advance();
    }
    if (row.rejected > config.eval.max_rejected_share * static_cast<double>(count)) {
      BBC_THROW() << "evaluation: " << row.rejected << " of " << count << " images (" << row.protocol
                  << (row.noise ? ", noise" : "") << ") could not be evaluated (first: " << first_rejection
                  << "), more than eval.max_rejected_share = " << config.eval.max_rejected_share;
    }
    rows.push_back(net.Finish(row));
    for (int f = 0; f < 2; ++f) {
      EvalRow baseline = row;
      baseline.method = std::string(FillKindName(fills[f])) + " fill";
      rows.push_back(fill[f].Finish(baseline));
    }
  }
  return rows;
}

namespace {

// RMSE of the linear fill of the same setting as `r` (0 when the rows have none).
double LinearFillRmse(const std::vector<EvalRow>& rows, const EvalRow& r) {
  for (const EvalRow& b : rows) {
    if (b.method == "linear fill" && b.protocol == r.protocol && b.noise == r.noise) return b.all.rmse;
  }
  return 0.0;
}

}  // namespace

std::string EvalMarkdown(const std::vector<EvalRow>& rows) {
  using F = Table;
  Table paper({"protocol", "noise", "method", "RMSE (m)", "× linear fill", "δ1"});
  for (const EvalRow& r : rows) {
    const double linear = LinearFillRmse(rows, r);
    paper.AddRow({r.protocol, r.noise ? "with" : "without", r.method, F::Format("%.4f", r.all.rmse),
                  F::Format("%.3f", linear > 0 ? r.all.rmse / linear : 0.0), F::Format("%.4f", r.all.delta1)});
  }
  Table full({"protocol", "noise", "method", "images", "RMSE (m)", "MAE (m)", "iRMSE (1/km)", "iMAE (1/km)", "REL", "δ1", "δ2",
              "δ3", "<10 %", "RMSE ≤ 4 px from a point (m)", "RMSE elsewhere (m)", "RMSE confident (m)", "confident share",
              "log cond"});
  for (const EvalRow& r : rows) {
    const bool network = r.method == "network";
    full.AddRow({r.protocol, r.noise ? "with" : "without", r.method, std::to_string(r.images), F::Format("%.4f", r.all.rmse),
                 F::Format("%.4f", r.all.mae), F::Format("%.2f", r.all.irmse), F::Format("%.2f", r.all.imae),
                 F::Format("%.4f", r.all.rel), F::Format("%.4f", r.all.delta1), F::Format("%.4f", r.all.delta2),
                 F::Format("%.4f", r.all.delta3), F::Format("%.4f", r.all.within10), F::Format("%.4f", r.near_points.rmse),
                 F::Format("%.4f", r.far_from_points.rmse), network ? F::Format("%.4f", r.confident.rmse) : "–",
                 network ? F::Format("%.3f", r.confident_share) : "–", network ? F::Format("%.3f", r.log_condition) : "–"});
  }
  std::string out = paper.Markdown() + "\n" + full.Markdown();
  // The bases' room and locality (network rows; docs/design.md, "The bases' room").
  size_t num_bases = 0;
  for (const EvalRow& r : rows) num_bases = std::max(num_bases, r.locality.size());
  if (num_bases > 0) {
    std::vector<std::string> header = {"protocol", "noise", "network fit RMSE (m)", "best fit of the bases (m)", "best fit / fit"};
    for (size_t i = 0; i < num_bases; ++i) header.push_back("locality B" + std::to_string(i + 1));
    Table bases(header);
    for (const EvalRow& r : rows) {
      if (r.locality.empty()) continue;
      std::vector<std::string> cells = {r.protocol, r.noise ? "with" : "without", F::Format("%.4f", r.all.rmse),
                                        F::Format("%.4f", r.best_fit.rmse), F::Format("%.3f", r.best_fit.rmse / r.all.rmse)};
      for (size_t i = 0; i < num_bases; ++i) {
        cells.push_back(i < r.locality.size() && std::isfinite(r.locality[i]) ? F::Format("%.2f", r.locality[i]) : "–");
      }
      bases.AddRow(std::move(cells));
    }
    out += "\nThe bases: the best fit of the bases to the ground truth (the bound of any weights) and each basis's "
           "locality, the share of its high-frequency energy (the basis minus its Gaussian blur, σ 4 px) within " +
           F::Format("%.0f", kLocalityPx) + " px of an input point over the share of the image those pixels cover (1: "
           "spread like the image; ≫ 1: spikes at the points)\n\n" + bases.Markdown();
  }
  bool calibrated = false;
  for (const EvalRow& r : rows) calibrated |= !r.calibration_rmse.empty();
  if (calibrated) {
    std::vector<std::string> header = {"protocol", "noise"};
    for (double q : kCalibrationShares) header.push_back(F::Format("%.0f %%", 100 * q));
    Table calibration(header);
    for (const EvalRow& r : rows) {
      if (r.calibration_rmse.empty()) continue;
      std::vector<std::string> cells = {r.protocol, r.noise ? "with" : "without"};
      for (size_t q = 0; q < r.calibration_rmse.size(); ++q) {
        cells.push_back(F::Format("%.4f / %.4f", r.calibration_rmse[q], r.calibration_linear_rmse[q]));
      }
      calibration.AddRow(std::move(cells));
    }
    out += "\nConfidence calibration: RMSE (m) of each image's most confident share of the valid pixels, network / "
           "linear fill on the same pixels\n\n" + calibration.Markdown();
  }
  return out;
}

std::string EvalCsv(const std::vector<EvalRow>& rows) {
  Table csv({"method", "protocol", "noise", "images", "rejected", "rmse_m", "mae_m", "irmse_per_km", "imae_per_km", "rel", "delta1",
             "delta2", "delta3", "within10", "rmse_confident_m", "confident_share", "log_condition", "rmse_near_points_m",
             "rmse_far_from_points_m"});
  const auto g = [](double value) { return Table::Format("%g", value); };
  for (const EvalRow& r : rows) {
    csv.AddRow({r.method, r.protocol, r.noise ? "on" : "off", std::to_string(r.images), std::to_string(r.rejected), g(r.all.rmse),
                g(r.all.mae), g(r.all.irmse), g(r.all.imae), g(r.all.rel), g(r.all.delta1), g(r.all.delta2), g(r.all.delta3),
                g(r.all.within10), g(r.confident.rmse), g(r.confident_share), g(r.log_condition), g(r.near_points.rmse),
                g(r.far_from_points.rmse)});
  }
  return csv.Csv();
}

cv::Mat PredictionPicture(const EvalPicture& p) {
  const Frame& frame = p.sample->frame;
  const SparsePoints& points = p.sample->sparse.input;
  cv::Mat input;
  cv::cvtColor(p.sample->gray, input, cv::COLOR_GRAY2BGR);
  const double up = std::ceil(320.0 / input.cols);  // tiles are scaled up to >= 320 px
  cv::resize(input, input, cv::Size(), up, up, cv::INTER_NEAREST);
  for (size_t k = 0; k < points.size(); ++k) {
    const cv::Point q(static_cast<int>(std::lround((points.uv[k].x() + 0.5) * up - 0.5)),
                      static_cast<int>(std::lround((points.uv[k].y() + 0.5) * up - 0.5)));
    cv::circle(input, q, 2, points.perturbed[k] ? cv::Scalar(0, 0, 255) : cv::Scalar(0, 255, 0), cv::FILLED);
  }
  const cv::Mat& gt = frame.depth;
  // One depth range for the ground truth, the prediction and the fill; one error range.
  const double lo = Percentile(gt, 0.01, true), hi = std::max(Percentile(gt, 0.99, true), lo + 1e-3);
  const cv::Mat pred = ToMat(p.depth[0][0]);
  const cv::Mat linear = FillSparseDepth(RasterizeSparse(points, gt.size()), FillKind::kLinear);
  const auto abs_error = [&](const cv::Mat& d) {
    cv::Mat e = cv::abs(d - gt);
    e.setTo(0, gt <= 0);
    return e;
  };
  const cv::Mat error = abs_error(pred), linear_error = abs_error(linear);
  const double e_max = std::max({Percentile(error, 0.98, false), Percentile(linear_error, 0.98, false), 0.05});
  const auto rmse = [&](const cv::Mat& d) { return ComputeDepthMetrics(d, gt).rmse; };
  char text[96];
  std::vector<cv::Mat> tiles;
  std::snprintf(text, sizeof(text), "input, %zu points (red: perturbed)", points.size());
  tiles.push_back(LabelledTile(input, text));
  tiles.push_back(LabelledTile(ColorizeDepth(gt, lo, hi), "ground truth depth", ColorScale::kDepth, lo, hi, " m"));
  std::snprintf(text, sizeof(text), "network depth (RMSE %.3f m)", rmse(pred));
  tiles.push_back(LabelledTile(ColorizeDepth(pred, lo, hi), text, ColorScale::kDepth, lo, hi, " m"));
  tiles.push_back(LabelledTile(ColorizeConfidence(error, e_max), "network |error|", ColorScale::kConfidence, 0, e_max, " m"));
  std::snprintf(text, sizeof(text), "linear fill, same points (RMSE %.3f m)", rmse(linear));
  tiles.push_back(LabelledTile(ColorizeDepth(linear, lo, hi), text, ColorScale::kDepth, lo, hi, " m"));
  tiles.push_back(LabelledTile(ColorizeConfidence(linear_error, e_max), "linear fill |error|", ColorScale::kConfidence, 0, e_max, " m"));
  if (p.confidence.defined()) {
    const cv::Mat c = ToMat(p.confidence[0][0]);
    const double c_max = std::max(Percentile(c, 0.98, false), 1e-6);
    tiles.push_back(LabelledTile(ColorizeConfidence(c, c_max), "confidence C", ColorScale::kConfidence, 0, c_max));
  }
  for (int64_t n = 0; n < p.bases.size(1); ++n) {
    const cv::Mat b = ToMat(p.bases[0][n]);
    const cv::Mat b_abs = cv::abs(b);
    const double m = std::max(Percentile(b_abs, 0.98, false), 1e-12);
    std::snprintf(text, sizeof(text), "basis %lld", static_cast<long long>(n + 1));
    tiles.push_back(LabelledTile(ColorizeSigned(b, m), text, ColorScale::kSigned, -m, m));
  }
  // Tiles with and without a colour bar differ in height: pad every tile to the tallest.
  int height = 0;
  for (const cv::Mat& t : tiles) height = std::max(height, t.rows);
  for (cv::Mat& t : tiles) cv::copyMakeBorder(t, t, 0, height - t.rows, 0, 0, cv::BORDER_CONSTANT, cv::Scalar(255, 255, 255));
  return MakeMontage(tiles, 4);
}


EvalModel OpenEvalModel(const std::string& path) {
#ifdef BBC_RUNTIME_TORCHSCRIPT
  EnableTorchScriptModels();  // model.pt through the runtime
#endif
  EvalModel out;
  std::shared_ptr<Predictor> predictor;
  if (std::filesystem::path(path).extension() != ".onnx") {
    try {
      BBCNet model = LoadModel(path, &out.trained);
      model->eval();
      out.backend = "checkpoint";
      out.forward = [model](const torch::Tensor& gray, const torch::Tensor& sparse) mutable {
        return model->forward(gray, sparse);
      };
      return out;
    } catch (const Error& checkpoint_error) {
      try {
        predictor = Predictor::Open(path);
      } catch (const Error&) {
        throw checkpoint_error;
      }
    }
  } else {
    predictor = Predictor::Open(path);
  }
  LoadOptionsFromText(predictor->info().metadata.at("bbc.config"), path + " (bbc.config)", {}, out.trained);
  out.backend = predictor->info().backend;
  out.forward = [predictor](const torch::Tensor& gray, const torch::Tensor& sparse) {
    const auto to_mat = [](const torch::Tensor& t) {
      const torch::Tensor c = t.to(torch::kFloat).contiguous();
      return cv::Mat(static_cast<int>(c.size(2)), static_cast<int>(c.size(3)), CV_32F, c.data_ptr<float>()).clone();
    };
    const BasisDepth bd = predictor->Predict(to_mat(gray), to_mat(sparse));
    BBCNetOutput o;
    std::vector<torch::Tensor> bases;
    for (const cv::Mat& b : bd.bases) bases.push_back(torch::from_blob(b.data, {b.rows, b.cols}, torch::kFloat).clone());
    o.bases = torch::stack(bases).unsqueeze(0);
    if (bd.has_confidence()) {
      const cv::Mat& c = bd.confidence;
      o.confidence = torch::from_blob(c.data, {1, 1, c.rows, c.cols}, torch::kFloat).clone();
    }
    return o;
  };
  return out;
}

}  // namespace bbc
