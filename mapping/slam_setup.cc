#include "mapping/slam_setup.h"

#include <memory>

#include "common/check.h"
#include "common/config.h"
#include "data/augment.h"
#include "runtime/predictor.h"

namespace bbc {
namespace {

// configs/slam.yaml: one section, `slam` (kept apart from the training config so that an
// exported model does not carry SLAM settings; docs/design.md, "SLAM integration").
struct SlamConfig {
  SlamOptions slam;
  void Visit(OptionsVisitor& v) { v.Section("slam", slam); }
};

}  // namespace

// The network side of a run: the model on the worker thread, at its training scale (the
// base resize of the config it carries, as training and evaluation apply it) for images of
// `image_size`.
SlamRun NetworkRun(const std::string& model, cv::Size image_size, const std::string& engine) {
  std::shared_ptr<Predictor> predictor(Predictor::Open(model, engine));
  cv::Size size = image_size;
  const auto it = predictor->info().metadata.find("bbc.config");
  if (it != predictor->info().metadata.end()) {
    AugmentOptions augment;
    LoadOptionsSubsetFromText(it->second, model + " (bbc.config)",
                              VisitFn([&](OptionsVisitor& v) { v.Section("augment", augment); }));
    size = BaseResizeSize(augment, image_size);
  }
  if (size.width < predictor->info().stride || size.height < predictor->info().stride) {
    BBC_THROW() << model << ": network input " << size.width << "x" << size.height
                << " is smaller than the model's stride " << predictor->info().stride;
  }
  SlamRun run;
  run.predict = [predictor](int64_t, const cv::Mat& gray, const cv::Mat& sparse) {
    return predictor->Predict(gray, sparse);
  };
  run.network_size = size;
  run.model_name = model + " (" + predictor->info().engine + ")";
  run.fit = predictor->info().fit;
  return run;
}

SlamOptions LoadSlamOptions(const std::string& path, const std::vector<std::string>& overrides) {
  SlamConfig config;
  LoadOptions(path, overrides, VisitFn([&](OptionsVisitor& v) { config.Visit(v); }));
  const std::string invalid = config.slam.Validate();
  if (!invalid.empty()) BBC_THROW() << (path.empty() ? std::string("config") : path) << ": " << InSection("slam", invalid);
  return config.slam;
}


}  // namespace bbc
