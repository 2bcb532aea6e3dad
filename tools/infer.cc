#include "tools/infer.h"

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>

#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "common/check.h"
#include "common/depth_metrics.h"
#include "common/file_util.h"
#include "common/json_io.h"
#include "imageio/image_io.h"
#include "runtime/predictor.h"
#include "runtime/sparse_text.h"
#include "tools/cli_support.h"

namespace bbc {

void RunInfer(const InferOptions& given) {
  InferOptions o = given;
  if (o.model.empty()) o.model = ReleasedModelPath();
  if (!(o.sparse_txt.empty() != o.depth_png.empty()))
    BBC_THROW() << "bbc infer: give exactly one of --sparse and --depth";
  CheckOutputApartFromInputs("--out", o.out, {{"--model", o.model}, {"--image", o.image}, {"--sparse", o.sparse_txt},
                                              {"--depth", o.depth_png}});
  auto predictor = Predictor::Open(o.model, o.engine);
  cv::Mat gray = ReadImage(o.image, cv::IMREAD_GRAYSCALE);
  std::vector<SparseDepthPoint> points;
  cv::Mat depth_gt;
  if (!o.sparse_txt.empty()) {
    points = ReadSparseText(o.sparse_txt);
  } else {
    depth_gt = ReadDepthPng(o.depth_png, o.depth_scale);
    if (!(depth_gt.size() == gray.size()))
      BBC_THROW() << o.depth_png << ": depth " << depth_gt.cols << "x" << depth_gt.rows << " does not match the image "
                  << gray.cols << "x" << gray.rows;
    const SparseSample sample = SampleSparse(gray, depth_gt, o.sparse, o.seed, nullptr, o.depth_png);
    for (size_t i = 0; i < sample.input.size(); ++i) {
      points.push_back({sample.input.uv[i].x(), sample.input.uv[i].y(), sample.input.depth[i]});
    }
  }
  if (points.empty()) BBC_THROW() << "bbc infer: no sparse points";
  const BasisDepth bd = predictor->Predict(gray, points);
  WeightFitOptions fit_options(predictor->info().fit);
  fit_options.min_confidence = o.min_confidence;
  if (o.robust_iterations >= 0) fit_options.robust_iterations = o.robust_iterations;
  const WeightFit fit = FitWeights(bd, points, fit_options);
  const cv::Mat depth = bd.Depth(fit.weights);
  cv::Mat depth_clipped;
  cv::max(depth, 0.0, depth_clipped);
  cv::min(depth_clipped, 65.0, depth_clipped);

  Json result = {{"model", o.model},
                 {"backend", predictor->info().backend},
                 {"engine", predictor->info().engine},
                 {"image", o.image},
                 {"width", gray.cols},
                 {"height", gray.rows},
                 {"sparse_points", points.size()},
                 {"fit_points_used", fit.used},
                 {"fit_points_dropped", fit.dropped},
                 {"fit_rms_m", fit.rms},
                 {"weights", std::vector<double>(fit.weights.data(), fit.weights.data() + fit.weights.size())}};
  if (!depth_gt.empty()) result["metrics"] = MetricsToJson(ComputeDepthMetrics(depth, depth_gt));

  StagingDir stage(o.out, o.overwrite);
  const std::string dir = stage.path();
  WriteDepthPng(dir + "/depth.png", depth_clipped, 1000.0);
  WriteImage(dir + "/depth_color.png", ColorizeDepth(depth_clipped));
  const cv::Mat mask = bd.ConfidenceMask(o.confidence_threshold);
  cv::Mat masked = cv::Mat::zeros(depth.size(), CV_32FC1);
  depth_clipped.copyTo(masked, mask);
  WriteImage(dir + "/depth_masked.png", ColorizeDepth(masked));
  if (bd.has_confidence()) WriteImage(dir + "/confidence.png", ColorizeConfidence(bd.confidence));
  std::vector<cv::Mat> tiles;
  for (const cv::Mat& b : bd.bases) tiles.push_back(ColorizeSigned(b));
  WriteImage(dir + "/bases.png", MakeMontage(tiles, std::min(4, bd.num_bases())));
  WriteFileAtomic(dir + "/result.json", result.dump(2) + "\n");
  stage.Commit();
  std::printf("%s\n", result.dump(2).c_str());
}

namespace {

struct InferCommandOptions {
  InferOptions infer;
  std::string protocol = "fast";
};

}  // namespace

void AddInferCommand(CLI::App& app, std::function<void()>& run) {
  auto o = std::make_shared<InferCommandOptions>();
  InferOptions& infer = o->infer;
  CLI::App* cmd = app.add_subcommand("infer", "Run an exported model on one image (runtime, no LibTorch)");
  cmd->add_option("--model", infer.model, std::string("model.onnx or model.pt; default: the released model ") + kReleasedModel);
  AddEngineOption(cmd, infer.engine);
  cmd->add_option("--image", infer.image, "PNG or JPEG image (converted to grey)")->required();
  cmd->add_option("--sparse", infer.sparse_txt, "Sparse points: text file of 'u v depth' lines");
  cmd->add_option("--depth", infer.depth_png, "Depth PNG to sample sparse points from (and to score against)");
  cmd->add_option("--depth-scale", infer.depth_scale, "Depth PNG units per metre")->capture_default_str()->check(Positive());
  cmd->add_option("--protocol", o->protocol, "fast or random (with --depth)")
      ->capture_default_str()
      ->check(CLI::IsMember({"fast", "random"}));
  cmd->add_option("--seed", infer.seed, "Sampling seed")->capture_default_str();
  cmd->add_option("--min-confidence", infer.min_confidence, "Fit only points at least this confident")
      ->capture_default_str()
      ->check(UnitInterval());
  cmd->add_option("--robust-iterations", infer.robust_iterations,
                  "Huber re-solves of the fit (δ = the model's fit.huber_relative × the depth); -1 = the model's fit.robust_iterations")
      ->capture_default_str()
      ->check(CLI::Range(-1, 20));
  cmd->add_option("--mask-threshold", infer.confidence_threshold, "Confidence below this is masked in depth_masked.png")
      ->capture_default_str()
      ->check(UnitInterval());
  cmd->add_option("--out", infer.out, "Output folder")->required();
  cmd->add_flag("--overwrite", infer.overwrite, "Replace an existing output folder");
  cmd->callback([&run, o] {
    run = [o] {
      o->infer.sparse.protocol = o->protocol;
      RunInfer(o->infer);
    };
  });
}

}  // namespace bbc
