// The TorchScript backend of the runtime (BBCNet::runtime_torchscript, built with
// BBC_RUNTIME_TORCHSCRIPT). LibTorch stays inside this translation unit and this library:
// BBCNet::runtime itself does not link it.

#include <torch/script.h>

#include <nlohmann/json.hpp>

#include "common/check.h"
#include "common/zip_check.h"
#include "runtime/backends.h"
#include "runtime/predictor.h"
#include "runtime/torchscript.h"

namespace bbc {
namespace {

class TorchScriptPredictor : public Predictor {
 public:
  explicit TorchScriptPredictor(const std::string& path) {
    info_.backend = "torchscript";
    info_.engine = "libtorch";
    info_.path = path;
    torch::jit::ExtraFilesMap extra{{"bbc_metadata.json", ""}};
    // LibTorch does not check the archive's CRCs and can crash on corrupt contents (common/zip_check.h).
    CheckZipFile(path, "TorchScript model");
    try {
      module_ = torch::jit::load(path, torch::kCPU, extra);
    } catch (const c10::Error& e) {
      throw Error(path + ": not a loadable TorchScript model (corrupt or truncated?): " + e.what_without_backtrace());
    } catch (const std::exception& e) {  // torch::jit::ErrorReport: a corrupt TorchScript source
      throw Error(path + ": not a loadable TorchScript model (corrupt?): " + e.what());
    }
    try {
      const auto j = nlohmann::json::parse(extra["bbc_metadata.json"]);
      for (const auto& [key, value] : j.items()) info_.metadata[key] = value.get<std::string>();
    } catch (const nlohmann::json::exception&) {
      throw Error(path + ": not a BBC-Net export (extra file bbc_metadata.json missing or invalid)");
    }
    FillModelInfo(&info_);
    module_.eval();
  }

 protected:
  void Run(const cv::Mat& image, const cv::Mat& sparse, const cv::Mat& fill, BasisDepth* out) override {
    torch::NoGradGuard no_grad;
    const auto wrap = [](const cv::Mat& m) {
      return torch::from_blob(const_cast<uchar*>(m.data), {1, 1, m.rows, m.cols}, torch::kFloat);
    };
    torch::IValue result;
    try {
      std::vector<torch::IValue> inputs = {wrap(image), wrap(sparse)};
      if (!fill.empty()) inputs.push_back(wrap(fill));
      result = module_.forward(inputs);
    } catch (const c10::Error& e) {
      throw Error(info_.path + ": TorchScript inference failed: " + e.what_without_backtrace());
    }
    torch::Tensor bases, confidence;
    if (result.isTuple()) {
      bases = result.toTuple()->elements().at(0).toTensor();
      confidence = result.toTuple()->elements().at(1).toTensor();
    } else {
      bases = result.toTensor();
    }
    bases = bases.contiguous();
    for (int i = 0; i < info_.num_bases; ++i) {
      out->bases.push_back(cv::Mat(image.rows, image.cols, CV_32F, bases[0][i].data_ptr<float>()).clone());
    }
    if (confidence.defined()) {
      confidence = confidence.contiguous();
      out->confidence = cv::Mat(image.rows, image.cols, CV_32F, confidence.data_ptr<float>()).clone();
    }
  }

 private:
  torch::jit::Module module_;
};

}  // namespace

void EnableTorchScriptModels() {
  Predictor::SetTorchScriptOpener(
      [](const std::string& path) -> std::unique_ptr<Predictor> { return std::make_unique<TorchScriptPredictor>(path); });
}

}  // namespace bbc
