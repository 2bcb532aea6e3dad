#include "runtime/predictor.h"

#include <atomic>
#include <filesystem>
#include <cstdlib>

#include <onnx/checker.h>
#include <onnx/onnx_pb.h>

#include <opencv2/core/utils/logger.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "common/check.h"
#include "common/config.h"
#include "common/depth_fill.h"
#include "common/file_util.h"
#include "runtime/backends.h"

namespace bbc {

void FillModelInfo(ModelInfo* info) {
  const auto get = [&](const char* key) {
    auto it = info->metadata.find(key);
    if (it == info->metadata.end()) {
      throw Error(info->path + ": not a BBC-Net export (metadata '" + key + "' missing; truncated or foreign model?)");
    }
    return it->second;
  };
  if (get("bbc.format") != "bbcnet-export-1") throw Error(info->path + ": unsupported bbc.format '" + get("bbc.format") + "'");
  try {
    info->num_bases = std::stoi(get("bbc.num_bases"));
    info->stride = std::stoi(get("bbc.stride"));
  } catch (const std::logic_error&) {
    throw Error(info->path + ": metadata bbc.num_bases / bbc.stride is not a number");
  }
  if (info->num_bases < 1 || info->stride < 1) throw Error(info->path + ": metadata bbc.num_bases / bbc.stride must be >= 1");
  info->has_confidence = get("bbc.confidence") == "1";
  // Models exported before bbc.input_fill existed take no fill.
  const auto fill = info->metadata.find("bbc.input_fill");
  info->input_fill = fill == info->metadata.end() ? "none" : fill->second;
  if (info->input_fill != "none" && info->input_fill != "nearest" && info->input_fill != "linear") {
    throw Error(info->path + ": unknown bbc.input_fill '" + info->input_fill + "'");
  }
  const auto config = info->metadata.find("bbc.config");
  if (config != info->metadata.end()) {
    LoadOptionsSubsetFromText(config->second, info->path + " (bbc.config)",
                              VisitFn([&](OptionsVisitor& v) { v.Section("fit", info->fit); }));
    const std::string invalid = info->fit.Validate();
    if (!invalid.empty()) throw Error(info->path + " (bbc.config): " + InSection("fit", invalid));
    if (const auto height = ConfigScalar(config->second, info->path + " (bbc.config)", "augment.resize_height")) {
      char* end = nullptr;
      const long value = std::strtol(height->c_str(), &end, 10);
      if (height->empty() || *end != 0 || value < 0 || value > kMaxPredictSide) {
        throw Error(info->path + " (bbc.config): augment.resize_height = " + *height + ": must be 0 … " +
                    std::to_string(kMaxPredictSide));
      }
      info->resize_height = static_cast<int>(value);
    }
  }
}

namespace {

// Bytes per element of an ONNX TensorProto data type; 0 for strings and unknown types.
size_t ElementSize(int data_type) {
  switch (data_type) {
    case onnx::TensorProto::UINT8: case onnx::TensorProto::INT8: case onnx::TensorProto::BOOL: return 1;
    case onnx::TensorProto::UINT16: case onnx::TensorProto::INT16: case onnx::TensorProto::FLOAT16:
    case onnx::TensorProto::BFLOAT16: return 2;
    case onnx::TensorProto::FLOAT: case onnx::TensorProto::INT32: case onnx::TensorProto::UINT32: return 4;
    case onnx::TensorProto::INT64: case onnx::TensorProto::DOUBLE: case onnx::TensorProto::UINT64: return 8;
    default: return 0;
  }
}

// The number of values a tensor's typed field holds (raw_data aside).
size_t TypedCount(const onnx::TensorProto& t) {
  switch (t.data_type()) {
    case onnx::TensorProto::FLOAT: return t.float_data_size();
    case onnx::TensorProto::DOUBLE: return t.double_data_size();
    case onnx::TensorProto::INT64: return t.int64_data_size();
    case onnx::TensorProto::UINT32: case onnx::TensorProto::UINT64: return t.uint64_data_size();
    case onnx::TensorProto::STRING: return t.string_data_size();
    default: return t.int32_data_size();
  }
}

void CheckTensor(const onnx::TensorProto& t, const std::string& path) {
  const std::string what = path + ": tensor '" + t.name() + "'";
  if (t.data_location() == onnx::TensorProto::EXTERNAL) throw Error(what + " keeps its data in an external file (not supported)");
  uint64_t count = 1;
  for (const int64_t d : t.dims()) {
    if (d < 0 || d > (int64_t{1} << 31) || (d > 0 && count > (uint64_t{1} << 40) / static_cast<uint64_t>(d))) {
      throw Error(what + " has an impossible shape (corrupt model?)");
    }
    count *= static_cast<uint64_t>(d);
  }
  const size_t element = ElementSize(t.data_type());
  const bool ok = t.has_raw_data() ? element > 0 && t.raw_data().size() == count * element : TypedCount(t) == count;
  if (!ok) throw Error(what + " holds fewer or more values than its shape says (corrupt or truncated model?)");
}

// Every tensor of the graph (initializers, constant attributes, subgraphs) holds exactly the
// values its shape and type say. The ONNX checker does not test this and OpenCV DNN 4.6 copies
// shape × type bytes out of raw_data whatever its length (found by fuzz_model;
// docs/reliability.md, "Fuzzing").
void CheckTensorSizes(const onnx::GraphProto& graph, const std::string& path, int depth = 0) {
  if (depth > 8) throw Error(path + ": subgraphs nested too deep");
  for (const auto& t : graph.initializer()) CheckTensor(t, path);
  for (const auto& node : graph.node()) {
    for (const auto& a : node.attribute()) {
      if (a.has_t()) CheckTensor(a.t(), path);
      for (const auto& t : a.tensors()) CheckTensor(t, path);
      if (a.has_g()) CheckTensorSizes(a.g(), path, depth + 1);
      for (const auto& g : a.graphs()) CheckTensorSizes(g, path, depth + 1);
    }
  }
}

// The export's protobuf, checked (the ONNX checker, every tensor's size), and its bbc.*
// metadata as ModelInfo.
ModelInfo ParseOnnx(const std::string& path, const std::string& bytes, onnx::ModelProto* model) {
  ModelInfo info;
  info.backend = "onnx";
  info.path = path;
  if (!model->ParseFromString(bytes)) throw Error(path + ": not a valid ONNX file (corrupt or truncated protobuf)");
  for (const auto& p : model->metadata_props()) info.metadata[p.key()] = p.value();
  FillModelInfo(&info);
  try {
    onnx::checker::check_model(*model);
  } catch (const std::exception& e) {
    throw Error(path + ": the ONNX checker rejects the model (corrupt or truncated?): " + e.what());
  }
  CheckTensorSizes(model->graph(), path);
  return info;
}

// OpenCV's own log lines stay off the terminal while OpenCV DNN loads or runs a model: its ONNX
// importer logs an [ERROR] line per node it cannot take before the exception that becomes our
// one line (docs/reliability.md).
class QuietOpenCv {
 public:
  QuietOpenCv() : level_(cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT)) {}
  ~QuietOpenCv() { cv::utils::logging::setLogLevel(level_); }

 private:
  cv::utils::logging::LogLevel level_;
};

class OnnxPredictor : public Predictor {
 public:
  OnnxPredictor(const ModelInfo& info, const std::string& bytes) {
    info_ = info;
    info_.engine = "opencv-dnn";
    const std::string& path = info_.path;
    const QuietOpenCv quiet;
    try {
      net_ = cv::dnn::readNetFromONNX(bytes.data(), bytes.size());
    } catch (const cv::Exception& e) {
      throw Error(path + ": OpenCV DNN cannot load the model: " + e.msg);
    }
    if (net_.empty()) BBC_THROW() << path << ": OpenCV DNN loaded an empty network";
    net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    outputs_ = {"bases"};
    if (info_.has_confidence) outputs_.push_back("confidence");
  }

 protected:
  void Run(const cv::Mat& image, const cv::Mat& sparse, const cv::Mat& fill, BasisDepth* out) override {
    const int shape[] = {1, 1, image.rows, image.cols};
    std::vector<cv::Mat> results;
    const QuietOpenCv quiet;
    try {
      net_.setInput(cv::Mat(4, shape, CV_32F, const_cast<uchar*>(image.data)), "image");
      net_.setInput(cv::Mat(4, shape, CV_32F, const_cast<uchar*>(sparse.data)), "sparse_depth");
      if (!fill.empty()) net_.setInput(cv::Mat(4, shape, CV_32F, const_cast<uchar*>(fill.data)), "fill_depth");
      net_.forward(results, outputs_);
    } catch (const cv::Exception& e) {
      throw Error(info_.path + ": OpenCV DNN inference failed at " + std::to_string(image.cols) + "x" +
                  std::to_string(image.rows) + ": " + e.msg);
    }
    // Both outputs must be what the metadata says before their planes are copied: a model whose
    // graph disagrees with its bbc.* metadata would be read out of bounds (found by fuzz_model).
    const auto fits = [&](const cv::Mat& m, int channels) {
      return m.type() == CV_32F && m.dims == 4 && m.size[0] == 1 && m.size[1] == channels &&
             m.size[2] == image.rows && m.size[3] == image.cols;
    };
    if (results.size() != outputs_.size()) BBC_THROW() << info_.path << ": the model gave " << results.size() << " outputs";
    const cv::Mat& bases = results.at(0);
    if (!fits(bases, info_.num_bases)) {
      BBC_THROW() << info_.path << ": output 'bases' is not 1×" << info_.num_bases << "×" << image.rows << "×" << image.cols;
    }
    if (info_.has_confidence && !fits(results.at(1), 1)) {
      BBC_THROW() << info_.path << ": output 'confidence' is not 1×1×" << image.rows << "×" << image.cols;
    }
    for (int i = 0; i < info_.num_bases; ++i) {
      out->bases.push_back(cv::Mat(image.rows, image.cols, CV_32F, const_cast<float*>(bases.ptr<float>(0, i))).clone());
    }
    if (info_.has_confidence) {
      out->confidence = cv::Mat(image.rows, image.cols, CV_32F, const_cast<float*>(results.at(1).ptr<float>(0, 0))).clone();
    }
  }

 private:
  cv::dnn::Net net_;
  std::vector<std::string> outputs_;
};

// What Open() calls for zip archives (Predictor::SetTorchScriptOpener).
std::atomic<Predictor::TorchScriptOpener> torchscript_opener{nullptr};

}  // namespace

void Predictor::SetTorchScriptOpener(TorchScriptOpener opener) { torchscript_opener = opener; }

bool Predictor::HasEngine(const std::string& engine) {
#ifdef BBC_HAVE_XNNPACK
  if (engine == "xnnpack") return true;
#endif
  return engine == "opencv-dnn" || engine == "auto";
}

std::unique_ptr<Predictor> Predictor::Open(const std::string& path, const std::string& engine) {
  if (engine != "auto" && engine != "opencv-dnn" && engine != "xnnpack") {
    throw Error("engine = \"" + engine + "\": must be auto, opencv-dnn or xnnpack");
  }
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw Error(path + ": a folder, not a model file (give the export's model.onnx" +
                (std::filesystem::exists(path + "/model.onnx", ec) ? ", " + path + "/model.onnx" : std::string()) + ")");
  }
  const std::string bytes = ReadFile(path);
  if (bytes.empty()) throw Error(path + ": empty model file");
  const bool named_pt = std::filesystem::path(path).extension() == ".pt";
  if (bytes.compare(0, 4, "PK\x03\x04") == 0) {
    if (engine != "auto") {
      throw Error(path + ": engine = \"" + engine + "\" runs ONNX models; a TorchScript model (model.pt) runs on LibTorch (leave the engine at auto)");
    }
    if (const TorchScriptOpener open = torchscript_opener.load()) return open(path);
    throw Error(path + ": a TorchScript model (model.pt), and this program opens ONNX models only (it does not link "
                "LibTorch); give the export's model.onnx");
  }
  if (named_pt) throw Error(path + ": not a TorchScript export (a model.pt is a zip archive; this file is not one)");
  onnx::ModelProto model;
  const ModelInfo info = ParseOnnx(path, bytes, &model);
#ifdef BBC_HAVE_XNNPACK
  if (engine != "opencv-dnn") {
    try {
      return OpenXnnpack(info, model);
    } catch (const Error&) {
      if (engine == "xnnpack") throw;  // "auto": a graph it does not run goes to OpenCV DNN
    }
  }
#else
  if (engine == "xnnpack") throw Error(path + ": this build has no XNNPACK engine (built without libxnnpack-dev)");
#endif
  return std::make_unique<OnnxPredictor>(info, bytes);
}

BasisDepth Predictor::Predict(const cv::Mat& gray, const cv::Mat& sparse) {
  if (gray.empty()) BBC_THROW() << "Predict: empty image";
  // OpenCV DNN's int arithmetic overflows far below a 12000×12000 input (3.7 GB of activations).
  if (gray.cols > kMaxPredictSide || gray.rows > kMaxPredictSide) {
    BBC_THROW() << info_.path << ": image " << gray.cols << "x" << gray.rows << " is larger than " << kMaxPredictSide
                << " px on a side, the most this runtime gives a network; resize it first";
  }
  if (!(gray.channels() == 1 && (gray.depth() == CV_8U || gray.depth() == CV_32F)))
    BBC_THROW() << "Predict: the image must be single-channel 8-bit or float grey, got type " << gray.type();
  if (!(sparse.type() == CV_32FC1))
    BBC_THROW() << "Predict: sparse depth must be CV_32FC1 metres, got type " << sparse.type();
  if (!(sparse.size() == gray.size()))
    BBC_THROW() << "Predict: sparse depth " << sparse.cols << "x" << sparse.rows << " does not match the image "
                << gray.cols << "x" << gray.rows;
  int points = 0;
  for (int y = 0; y < sparse.rows; ++y) {
    const float* row = sparse.ptr<float>(y);
    for (int x = 0; x < sparse.cols; ++x) {
      if (!(std::isfinite(row[x]) && row[x] >= 0))
        BBC_THROW() << "Predict: sparse depth at (" << x << ", " << y << ") is " << row[x]
                    << " (must be finite and >= 0, 0 = none)";
      points += row[x] > 0;
    }
  }
  if (!(points > 0)) BBC_THROW() << "Predict: the sparse depth has no points (every pixel is 0, none has a depth)";
  cv::Mat image;
  gray.convertTo(image, CV_32F);
  const int s = info_.stride;
  const int pad_h = (s - gray.rows % s) % s, pad_w = (s - gray.cols % s) % s;
  cv::Mat image_p, sparse_p, fill_p;
  cv::copyMakeBorder(image, image_p, 0, pad_h, 0, pad_w, cv::BORDER_REPLICATE);
  cv::copyMakeBorder(sparse, sparse_p, 0, pad_h, 0, pad_w, cv::BORDER_CONSTANT, cv::Scalar(0));
  if (info_.input_fill != "none") {
    // As the eager network (BBCNetImpl::forward): the fill of the unpadded map, replicated.
    const cv::Mat fill = FillSparseDepth(sparse, ParseFillKind(info_.input_fill, info_.path + ": bbc.input_fill"));
    cv::copyMakeBorder(fill, fill_p, 0, pad_h, 0, pad_w, cv::BORDER_REPLICATE);
  }
  BasisDepth padded;
  Run(image_p, sparse_p, fill_p, &padded);
  if (pad_h == 0 && pad_w == 0) return padded;
  const cv::Rect roi(0, 0, gray.cols, gray.rows);
  BasisDepth out;
  for (const cv::Mat& b : padded.bases) out.bases.push_back(b(roi).clone());
  if (!padded.confidence.empty()) out.confidence = padded.confidence(roi).clone();
  return out;
}

BasisDepth Predictor::Predict(const cv::Mat& gray, const std::vector<SparseDepthPoint>& points) {
  cv::Mat sparse(gray.size(), CV_32FC1, cv::Scalar(0));
  int inside = 0;
  for (const SparseDepthPoint& p : points) {
    const int x = static_cast<int>(std::lround(p.u)), y = static_cast<int>(std::lround(p.v));
    if (x >= 0 && y >= 0 && x < sparse.cols && y < sparse.rows) {
      ++inside;
      if (sparse.at<float>(y, x) == 0) sparse.at<float>(y, x) = p.depth;
    }
  }
  // Say why there is nothing to fit rather than "no points".
  if (points.empty()) BBC_THROW() << "Predict: no sparse points given";
  if (inside == 0) {
    BBC_THROW() << "Predict: all " << points.size() << " sparse points lie outside the " << gray.cols << "x" << gray.rows
                << " image (the first at u = " << points[0].u << ", v = " << points[0].v
                << "; pixels are 0 <= u < " << gray.cols << ", 0 <= v < " << gray.rows << ")";
  }
  return Predict(gray, sparse);
}

}  // namespace bbc
