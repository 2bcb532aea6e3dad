// The XNNPACK engine of BBCNet::runtime (docs/design.md, "Export and runtime"): runs an
// exported model.onnx with XNNPACK's operators, NHWC, on a pthreadpool of cv::getNumThreads()
// threads. It interprets the graph our exporter writes (export/onnx_writer.cc), node by node
// in the file's (topological) order: Conv (a Relu that alone reads it is fused as its clamp),
// Relu, Add and Mul (broadcasting, as ONNX's), Concat on channels, Resize (2× bilinear,
// half-pixel), Softplus. Anything else is one error naming the node: Predictor::Open then
// falls back to OpenCV DNN ("auto").

#include <pthreadpool.h>
#include <xnnpack.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <onnx/onnx_pb.h>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/check.h"
#include "runtime/backends.h"

namespace bbc {
namespace {

void Ok(xnn_status status, const std::string& what) {
  if (status != xnn_status_success) BBC_THROW() << "XNNPACK: " << what << " failed (status " << static_cast<int>(status) << ")";
}

std::vector<float> Values(const onnx::TensorProto& t) {
  std::vector<float> v;
  if (t.data_type() != onnx::TensorProto::FLOAT) BBC_THROW() << "tensor '" << t.name() << "' is not float";
  if (t.has_raw_data()) {
    v.resize(t.raw_data().size() / sizeof(float));
    std::memcpy(v.data(), t.raw_data().data(), v.size() * sizeof(float));
  } else {
    v.assign(t.float_data().begin(), t.float_data().end());
  }
  return v;
}

struct OperatorDeleter {
  void operator()(xnn_operator_t op) const { xnn_delete_operator(op); }
};
using Operator = std::unique_ptr<xnn_operator, OperatorDeleter>;

// An activation, NHWC with batch 1: h × w × c floats (a constant: 1 × 1 × c with `constant`).
struct Value {
  int h = 0, w = 0, c = 0;
  std::vector<float> data;
  bool constant = false;
};

// The pool's workers sleep after every operator instead of spinning: the network shares the
// cores with the SLAM tracker (BENCHMARKS.md, "SLAM pipeline").
constexpr uint32_t kFlags = XNN_FLAG_YIELD_WORKERS;

enum class Kind { kConv, kRelu, kAdd, kMul, kConcat, kResize, kSoftplus };

struct Step {
  Kind kind;
  std::vector<std::string> inputs;
  std::string output;
  Operator op;
  // Conv: output channels, kernel, stride; whether a Relu is fused.
  int out_channels = 0, kernel = 1, stride = 1;
};

class XnnpackPredictor : public Predictor {
 public:
  XnnpackPredictor(const ModelInfo& info, const onnx::ModelProto& model) {
    info_ = info;
    info_.engine = "xnnpack";
    static const xnn_status initialized = xnn_initialize(nullptr);
    Ok(initialized, "xnn_initialize (this CPU may lack the instructions it needs)");
    threads_ = std::max(1, cv::getNumThreads());
    pool_.reset(pthreadpool_create(static_cast<size_t>(threads_)));
    const onnx::GraphProto& g = model.graph();
    std::map<std::string, const onnx::TensorProto*> initializers;
    for (const auto& t : g.initializer()) initializers[t.name()] = &t;
    std::map<std::string, int> readers;
    for (const auto& n : g.node()) {
      for (const auto& in : n.input()) ++readers[in];
    }
    for (const auto& o : g.output()) ++readers[o.name()];
    std::map<std::string, std::string> renamed;  // a fused Relu's output → the Conv's
    const auto name = [&](const std::string& n) { return renamed.count(n) ? renamed.at(n) : n; };
    // Whether node k + 1 is a Relu that alone reads node k's output: it is then node k's output
    // clamp, its output renamed to node k's and the node skipped (k advanced).
    const auto fuse_relu = [&](int& k, const std::string& output) {
      if (!(k + 1 < g.node_size() && g.node(k + 1).op_type() == "Relu" && g.node(k + 1).input(0) == output &&
            readers[output] == 1)) {
        return false;
      }
      renamed[g.node(k + 1).output(0)] = output;
      ++k;
      return true;
    };
    for (int k = 0; k < g.node_size(); ++k) {
      const onnx::NodeProto& n = g.node(k);
      const std::string where = info_.path + ": node " + std::to_string(k) + " (" + n.op_type() + ")";
      Step s;
      s.output = n.output(0);
      for (const auto& in : n.input()) {
        if (in.empty()) continue;
        const auto it = initializers.find(in);
        if (it != initializers.end() && n.op_type() != "Conv" && n.op_type() != "Resize") {
          Value c;
          c.data = Values(*it->second);
          c.h = c.w = 1;
          c.c = static_cast<int>(c.data.size());
          c.constant = true;
          constants_[in] = std::move(c);
        }
        s.inputs.push_back(name(in));
      }
      const std::string& type = n.op_type();
      if (type == "Conv") {
        const onnx::TensorProto& w = *initializers.at(n.input(1));
        const onnx::TensorProto& b = *initializers.at(n.input(2));
        int group = 1, stride = 1, pad = 0;
        for (const auto& a : n.attribute()) {
          if (a.name() == "group") group = static_cast<int>(a.i());
          if (a.name() == "strides") stride = static_cast<int>(a.ints(0));
          if (a.name() == "pads") pad = static_cast<int>(a.ints(0));
          if (a.name() == "dilations" && a.ints(0) != 1) BBC_THROW() << where << ": dilation is not supported";
        }
        if (group != 1 || w.dims_size() != 4 || w.dims(2) != w.dims(3)) BBC_THROW() << where << ": only square, ungrouped convolutions";
        const int out = static_cast<int>(w.dims(0)), in = static_cast<int>(w.dims(1)), kernel = static_cast<int>(w.dims(2));
        if (pad != kernel / 2) BBC_THROW() << where << ": only 'same' padding";
        // OIHW → OHWI, XNNPACK's kernel layout.
        const std::vector<float> oihw = Values(w), bias = Values(b);
        std::vector<float> ohwi(oihw.size());
        for (int o = 0; o < out; ++o)
          for (int i = 0; i < in; ++i)
            for (int y = 0; y < kernel; ++y)
              for (int x = 0; x < kernel; ++x)
                ohwi[((static_cast<size_t>(o) * kernel + y) * kernel + x) * in + i] = oihw[((static_cast<size_t>(o) * in + i) * kernel + y) * kernel + x];
        const bool relu = fuse_relu(k, s.output);
        xnn_operator_t op = nullptr;
        Ok(xnn_create_convolution2d_nhwc_f32(pad, pad, pad, pad, kernel, kernel, stride, stride, 1, 1, 1, in, out, in, out, ohwi.data(),
                                             bias.data(), relu ? 0.f : -INFINITY, INFINITY, kFlags, &op),
           where);
        s.kind = Kind::kConv;
        s.op.reset(op);
        s.out_channels = out;
        s.kernel = kernel;
        s.stride = stride;
        s.inputs = {name(n.input(0))};
      } else if (type == "Relu") {
        s.kind = Kind::kRelu;
      } else if (type == "Add" || type == "Mul") {
        xnn_operator_t op = nullptr;
        const bool relu = type == "Add" && fuse_relu(k, s.output);  // the residual blocks' Relu
        if (type == "Add") Ok(xnn_create_add_nd_f32(relu ? 0.f : -INFINITY, INFINITY, kFlags, &op), where);
        else Ok(xnn_create_multiply_nd_f32(-INFINITY, INFINITY, kFlags, &op), where);
        s.kind = type == "Add" ? Kind::kAdd : Kind::kMul;
        s.op.reset(op);
      } else if (type == "Concat") {
        for (const auto& a : n.attribute()) {
          if (a.name() == "axis" && a.i() != 1) BBC_THROW() << where << ": only channel concatenation";
        }
        s.kind = Kind::kConcat;
      } else if (type == "Resize") {
        std::vector<float> scales = Values(*initializers.at(n.input(2)));
        std::string mode, transform;
        for (const auto& a : n.attribute()) {
          if (a.name() == "mode") mode = a.s();
          if (a.name() == "coordinate_transformation_mode") transform = a.s();
        }
        if (scales != std::vector<float>{1, 1, 2, 2} || mode != "linear" || transform != "half_pixel") {
          BBC_THROW() << where << ": only 2x bilinear half-pixel resizing";
        }
        s.kind = Kind::kResize;
        s.inputs = {name(n.input(0))};
      } else if (type == "Softplus") {
        s.kind = Kind::kSoftplus;
      } else {
        BBC_THROW() << where << ": not an operator this engine runs";
      }
      steps_.push_back(std::move(s));
    }
    outputs_ = {"bases"};
    if (info_.has_confidence) outputs_.push_back("confidence");
    // The last step that reads each value: its buffer goes back to the pool after it.
    for (size_t k = 0; k < steps_.size(); ++k) {
      for (const std::string& in : steps_[k].inputs) last_use_[in] = k;
    }
    for (const std::string& o : outputs_) last_use_[o] = steps_.size();
  }

 protected:
  // A buffer of n floats from the pool (buffers are reused from run to run: no page faults).
  std::vector<float> Take(size_t n) {
    size_t best = pool_buffers_.size();
    for (size_t k = 0; k < pool_buffers_.size(); ++k) {
      if (pool_buffers_[k].capacity() >= n && (best == pool_buffers_.size() || pool_buffers_[k].capacity() < pool_buffers_[best].capacity())) {
        best = k;
      }
    }
    std::vector<float> v;
    if (best < pool_buffers_.size()) {
      v = std::move(pool_buffers_[best]);
      pool_buffers_.erase(pool_buffers_.begin() + static_cast<std::ptrdiff_t>(best));
    }
    v.resize(n);
    return v;
  }

  void Run(const cv::Mat& image, const cv::Mat& sparse, const cv::Mat& fill, BasisDepth* out) override {
    std::map<std::string, Value> values;
    const auto input = [&](const std::string& n, const cv::Mat& m) {
      Value& v = values[n];
      v.h = m.rows, v.w = m.cols, v.c = 1;
      v.data = Take(m.total());
      std::memcpy(v.data.data(), m.ptr<float>(), m.total() * sizeof(float));
    };
    input("image", image);
    input("sparse_depth", sparse);
    if (!fill.empty()) input("fill_depth", fill);
    const auto get = [&](const std::string& n) -> const Value& {
      const auto it = values.find(n);
      if (it != values.end()) return it->second;
      const auto c = constants_.find(n);
      if (c != constants_.end()) return c->second;
      BBC_THROW() << info_.path << ": XNNPACK: no value '" << n << "'";
    };
    pthreadpool_t pool = pool_.get();
    for (size_t k = 0; k < steps_.size(); ++k) {
      Step& s = steps_[k];
      Value r;
      const Value& a = get(s.inputs.at(0));
      switch (s.kind) {
        case Kind::kConv: {
          r.h = (a.h + 2 * (s.kernel / 2) - s.kernel) / s.stride + 1;
          r.w = (a.w + 2 * (s.kernel / 2) - s.kernel) / s.stride + 1;
          r.c = s.out_channels;
          r.data = Take(static_cast<size_t>(r.h) * r.w * r.c);
          Ok(xnn_setup_convolution2d_nhwc_f32(s.op.get(), 1, a.h, a.w, a.data.data(), r.data.data(), pool), "convolution setup");
          Ok(xnn_run_operator(s.op.get(), pool), "convolution");
          break;
        }
        case Kind::kRelu:
        case Kind::kSoftplus:
          r.h = a.h, r.w = a.w, r.c = a.c;
          r.data = Take(a.data.size());
          for (size_t i = 0; i < a.data.size(); ++i) {
            const float x = a.data[i];
            r.data[i] = s.kind == Kind::kRelu ? std::max(x, 0.f) : x > 20.f ? x : std::log1p(std::exp(x));
          }
          break;
        case Kind::kAdd:
        case Kind::kMul: {
          const Value& b = get(s.inputs.at(1));
          const size_t shape_a[4] = {1, static_cast<size_t>(a.h), static_cast<size_t>(a.w), static_cast<size_t>(a.c)};
          const size_t shape_b[4] = {1, static_cast<size_t>(b.h), static_cast<size_t>(b.w), static_cast<size_t>(b.c)};
          r.h = std::max(a.h, b.h), r.w = std::max(a.w, b.w), r.c = std::max(a.c, b.c);
          r.data = Take(static_cast<size_t>(r.h) * r.w * r.c);
          // A constant is a [1] (scalar) or [C] initializer: ONNX broadcasts it on the last axis of
          // NCHW (width) only when scalar, which is what the exporter writes.
          const size_t dims_a = a.constant ? 1 : 4, dims_b = b.constant ? 1 : 4;
          const size_t* sa = a.constant ? shape_a + 3 : shape_a;
          const size_t* sb = b.constant ? shape_b + 3 : shape_b;
          if ((a.constant && a.c != 1) || (b.constant && b.c != 1)) BBC_THROW() << info_.path << ": XNNPACK: a non-scalar constant operand";
          if (s.kind == Kind::kAdd) {
            Ok(xnn_setup_add_nd_f32(s.op.get(), dims_a, sa, dims_b, sb, a.data.data(), b.data.data(), r.data.data(), pool), "add setup");
          } else {
            Ok(xnn_setup_multiply_nd_f32(s.op.get(), dims_a, sa, dims_b, sb, a.data.data(), b.data.data(), r.data.data(), pool),
               "multiply setup");
          }
          Ok(xnn_run_operator(s.op.get(), pool), "add / multiply");
          break;
        }
        case Kind::kConcat: {
          r.h = a.h, r.w = a.w, r.c = 0;
          for (const std::string& n : s.inputs) r.c += get(n).c;
          r.data = Take(static_cast<size_t>(r.h) * r.w * r.c);
          int offset = 0;
          for (const std::string& n : s.inputs) {
            const Value& v = get(n);
            if (v.h != r.h || v.w != r.w) BBC_THROW() << info_.path << ": XNNPACK: concatenation of different sizes";
            for (size_t p = 0; p < static_cast<size_t>(r.h) * r.w; ++p) {
              std::memcpy(&r.data[p * r.c + offset], &v.data[p * v.c], sizeof(float) * v.c);
            }
            offset += v.c;
          }
          break;
        }
        case Kind::kResize: {
          r.h = 2 * a.h, r.w = 2 * a.w, r.c = a.c;
          r.data = Take(static_cast<size_t>(r.h) * r.w * r.c);
          auto& op = resize_[a.c];
          if (!op) {
            xnn_operator_t created = nullptr;
            Ok(xnn_create_resize_bilinear2d_nhwc_f32(a.c, a.c, a.c, kFlags, &created), "resize");
            op.reset(created);
          }
          Ok(xnn_setup_resize_bilinear2d_nhwc_f32(op.get(), 1, a.h, a.w, r.h, r.w, a.data.data(), r.data.data(), pool), "resize setup");
          Ok(xnn_run_operator(op.get(), pool), "resize");
          break;
        }
      }
      values[s.output] = std::move(r);
      // Values no later step reads go back to the pool (kept: the outputs).
      for (const std::string& in : s.inputs) {
        const auto it = values.find(in);
        if (it != values.end() && last_use_.at(in) == k) {
          pool_buffers_.push_back(std::move(it->second.data));
          values.erase(it);
        }
      }
    }
    const auto fits = [&](const Value& v, int channels) { return v.h == image.rows && v.w == image.cols && v.c == channels; };
    const Value& bases = get("bases");
    if (!fits(bases, info_.num_bases)) {
      BBC_THROW() << info_.path << ": output 'bases' is not 1×" << info_.num_bases << "×" << image.rows << "×" << image.cols;
    }
    for (int i = 0; i < info_.num_bases; ++i) {
      cv::Mat plane(image.rows, image.cols, CV_32F);
      float* p = plane.ptr<float>();
      for (size_t q = 0; q < plane.total(); ++q) p[q] = bases.data[q * bases.c + i];
      out->bases.push_back(plane);
    }
    if (info_.has_confidence) {
      const Value& c = get("confidence");
      if (!fits(c, 1)) BBC_THROW() << info_.path << ": output 'confidence' is not 1×1×" << image.rows << "×" << image.cols;
      out->confidence = cv::Mat(image.rows, image.cols, CV_32F);
      std::memcpy(out->confidence.ptr<float>(), c.data.data(), c.data.size() * sizeof(float));
    }
    for (auto& [name, v] : values) pool_buffers_.push_back(std::move(v.data));
  }

 private:
  struct PoolDeleter {
    void operator()(pthreadpool_t p) const { pthreadpool_destroy(p); }
  };
  int threads_ = 1;
  std::unique_ptr<pthreadpool, PoolDeleter> pool_;
  std::vector<Step> steps_;
  std::map<std::string, Value> constants_;
  std::map<int, Operator> resize_;
  std::vector<std::string> outputs_;
  std::map<std::string, size_t> last_use_;
  std::vector<std::vector<float>> pool_buffers_;
};

}  // namespace

std::unique_ptr<Predictor> OpenXnnpack(const ModelInfo& info, const onnx::ModelProto& model) {
  return std::make_unique<XnnpackPredictor>(info, model);
}

}  // namespace bbc
