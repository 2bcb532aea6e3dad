#pragma once

// Depth-completion evaluation (paper Table 1 protocol, docs/design.md, "Metrics"): for each sparse
// protocol × noise setting, the network's bases are fitted to the same sparse points that
// it got as input (inference), and the metrics are averaged over images.

#include <functional>
#include <string>
#include <vector>

#include "common/depth_metrics.h"
#include "common/progress.h"
#include "data/dataset.h"
#include "data/sample.h"
#include "net/bbcnet.h"
#include "train/project_config.h"

namespace bbc {

struct EvalRow {
  // "network", or a non-learned fill of exactly the network's input points: "nearest fill",
  // "linear fill" (common/depth_fill.h).
  std::string method = "network";
  std::string protocol;  // "random" or "fast"
  bool noise = false;
  DepthMetrics all;        // every valid pixel
  DepthMetrics confident;  // pixels with confidence > eval.confidence_threshold
  DepthMetrics near_points;  // pixels within kNearPointsPx of an input point (and the rest)
  DepthMetrics far_from_points;
  double confident_share = 0;  // share of valid pixels that are confident
  double log_condition = 0;    // mean log(λmax / λmin) of BᵀB at the fit points
  int images = 0;
  int rejected = 0;  // images without enough sparse points for the protocol
  // The confidence's calibration curve (network rows of a model with a confidence head): for
  // each share q of kCalibrationShares, the RMSE over each image's q most confident valid
  // pixels, and the linear fill's RMSE on the very same pixels, averaged over the images.
  std::vector<double> calibration_rmse, calibration_linear_rmse;
  // Network rows: the best fit of the bases to the ground truth (runtime/basis_room.h; the
  // bound of any weights), and each basis's locality (BasisLocality within kLocalityPx of an
  // input point, mean over the images; docs/design.md, "The bases' room").
  DepthMetrics best_fit;
  std::vector<double> locality;
};

// The radius of EvalRow::locality's `near` mask, px.
inline constexpr double kLocalityPx = 2.0;

// The shares of the calibration curve.
inline const std::vector<double> kCalibrationShares = {0.1, 0.25, 0.5, 0.75, 1.0};

// Radius of EvalRow::near_points: where a network that overfits its sparse input differs
// from one that does not (the paper's motivation for balanced training).
inline constexpr double kNearPointsPx = 4.0;

// The settings eval.protocol × eval.noise asks for, in table order.
std::vector<std::pair<std::string, bool>> EvalSettings(const EvalOptions& options);

// The geometry evaluation applies to every frame, derived from the training config so that
// the network is tested at the scale it was trained at (docs/design.md, "Evaluation
// geometry"): the training's base resize (augment.resize_height) without the random zoom,
// rotation, flip, jitter or crop. With data.eval_crop a NYUv2 reader already applies the
// peers' protocol (240×320, centre 228×304) and nothing more is done (null).
std::unique_ptr<AugmentOptions> EvalGeometry(const ProjectConfig& config);

// Called for the first images of the first setting (pictures): sample, prediction.
struct EvalPicture {
  const Sample* sample;
  torch::Tensor bases, confidence, depth;  // (1, N, H, W), (1, 1, H, W), (1, 1, H, W)
};
using PictureFn = std::function<void(int index, const EvalPicture&)>;

// Evaluate() returns, for every setting, the network's row followed by the rows of the two
// fills ("nearest fill", "linear fill") computed from the very sparse map the network got.
// max_images > 0 evaluates that many images spread evenly over the dataset. With
// eval.fit_points = disjoint the protocol draws twice the points and splits them at random:
// one half is the network's input (and the fills'), the other half the fit's.
// With eval.input = zero / shuffle the network gets an empty map / the depths permuted among
// the points, while its fit and the fills keep the real points.
//
// The network as a function (eager, or an exported model through the runtime): gray and
// sparse (1, 1, H, W) on the CPU → bases (and confidence, undefined without the head).
using ForwardFn = std::function<BBCNetOutput(const torch::Tensor& gray, const torch::Tensor& sparse)>;
std::vector<EvalRow> Evaluate(const ForwardFn& forward, const Dataset& dataset, const ProjectConfig& config,
                              const std::vector<std::pair<std::string, bool>>& settings,
                              int max_images, ProgressBar* progress = nullptr,
                              int pictures = 0, const PictureFn& picture = nullptr);
std::vector<EvalRow> Evaluate(BBCNet& model, const Dataset& dataset, const ProjectConfig& config,
                              const std::vector<std::pair<std::string, bool>>& settings,
                              int max_images, ProgressBar* progress = nullptr,
                              int pictures = 0, const PictureFn& picture = nullptr);

// A model to evaluate, opened by its file: a training checkpoint from bbc train (the LibTorch
// network), or an export (model.onnx / model.pt) run through the runtime exactly as a SLAM
// system would (a file without the .onnx extension that is no checkpoint is tried as an
// export; the checkpoint's error is reported when neither opens). `trained` is the config
// it was trained with (stored in the checkpoint, or the export's bbc.config metadata).
struct EvalModel {
  ProjectConfig trained;
  ForwardFn forward;  // keeps the network or the predictor alive
  std::string backend;  // "checkpoint", "onnx" or "torchscript"
};
EvalModel OpenEvalModel(const std::string& path);

// The paper's table (RMSE and δ1 per protocol × noise) and the full metrics, as Markdown;
// the calibration curves when the rows have them.
std::string EvalMarkdown(const std::vector<EvalRow>& rows);
std::string EvalCsv(const std::vector<EvalRow>& rows);

// A picture of one prediction: input with points, ground truth, prediction, error,
// confidence and the N bases.
cv::Mat PredictionPicture(const EvalPicture& p);

}  // namespace bbc
