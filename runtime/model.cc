// The network as one value (runtime/model.h; docs/design.md, "The plug-in").

#include "runtime/model.h"

#include <utility>

#include "common/check.h"
#include "common/network_input.h"

namespace bbc {

Model Model::Open(const std::string& path, const std::string& engine) {
  std::shared_ptr<Predictor> predictor(Predictor::Open(path, engine));
  const ModelInfo& info = predictor->info();
  ModelSpec spec;
  spec.name = path + " (" + info.engine + ")";
  spec.resize_height = info.resize_height;
  spec.stride = info.stride;
  spec.num_bases = info.num_bases;
  spec.fit = info.fit;
  Predictor* p = predictor.get();
  Model model([p](int64_t, const cv::Mat& gray, const cv::Mat& sparse) { return p->Predict(gray, sparse); }, spec);
  model.predictor_ = std::move(predictor);
  return model;
}

Model::Model(PredictFunction predict, ModelSpec spec) : predict_(std::move(predict)), spec_(std::move(spec)) {
  const std::string name = spec_.name.empty() ? std::string("model") : spec_.name;
  if (!predict_) BBC_THROW() << name << ": no predict function";
  if (spec_.resize_height < 0 || spec_.resize_height > kMaxPredictSide) {
    BBC_THROW() << name << ": resize_height = " << spec_.resize_height << ": must be 0 … " << kMaxPredictSide;
  }
  if (spec_.input_size.width < 0 || spec_.input_size.height < 0 || spec_.input_size.width > kMaxPredictSide ||
      spec_.input_size.height > kMaxPredictSide) {
    BBC_THROW() << name << ": input size " << spec_.input_size.width << "x" << spec_.input_size.height << ": each side must be 0 … "
                << kMaxPredictSide;
  }
  if (spec_.stride < 1 || spec_.stride > 1024) BBC_THROW() << name << ": stride = " << spec_.stride << ": must be 1 … 1024";
  if (spec_.num_bases < 0) BBC_THROW() << name << ": num_bases = " << spec_.num_bases << ": must be >= 0";
  const std::string invalid = spec_.fit.Validate();
  if (!invalid.empty()) BBC_THROW() << name << ": " << InSection("fit", invalid);
}

cv::Size Model::InputSize(cv::Size image) const {
  const std::string name = spec_.name.empty() ? std::string("model") : spec_.name;
  if (image.width <= 0 || image.height <= 0) BBC_THROW() << name << ": the camera has no size";
  const cv::Size size = !spec_.input_size.empty() ? spec_.input_size : BaseResizeSize(image, spec_.resize_height);
  if (size.width < spec_.stride || size.height < spec_.stride || size.width > kMaxPredictSide || size.height > kMaxPredictSide) {
    BBC_THROW() << name << ": network input " << size.width << "x" << size.height << " for " << image.width << "x" << image.height
                << " images: each side must be " << spec_.stride << " (the model's stride) … " << kMaxPredictSide;
  }
  return size;
}

}  // namespace bbc
