#include "export/export_model.h"

#include <torch/script.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "common/check.h"
#include "common/file_util.h"
#include "common/version.h"

namespace bbc {
namespace {

std::vector<float> ToVector(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kCPU, torch::kFloat).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

class GraphBuilder {
 public:
  explicit GraphBuilder(ExportGraph* graph) : graph_(graph) {}

  std::string Fresh() { return "t" + std::to_string(next_++); }

  std::string Add(GraphOp op, const std::string& output = "") {
    op.output = output.empty() ? Fresh() : output;
    graph_->ops.push_back(std::move(op));
    return graph_->ops.back().output;
  }

  // Conv (no bias) + batch norm folded: w' = w·γ/σ, b' = β − μ·γ/σ, σ = √(var + ε).
  std::string ConvBnOp(ConvBn& m, const std::string& input) {
    if (!m->bn)
      BBC_THROW() << "export: group normalization (net.norm = group) cannot be folded into the "
                     "convolutions and ONNX opset 11 has no GroupNormalization; train with net.norm = batch";
    torch::NoGradGuard no_grad;
    const auto& conv = m->conv;
    const auto& bn = m->bn;
    const torch::Tensor inv_std = torch::rsqrt(bn->running_var.to(torch::kDouble) + bn->options.eps());
    const torch::Tensor gamma = bn->options.affine() ? bn->weight.to(torch::kDouble) : torch::ones_like(inv_std);
    const torch::Tensor beta = bn->options.affine() ? bn->bias.to(torch::kDouble) : torch::zeros_like(inv_std);
    const torch::Tensor scale = gamma * inv_std;
    const torch::Tensor w = conv->weight.to(torch::kDouble) * scale.view({-1, 1, 1, 1});
    torch::Tensor b = beta - bn->running_mean.to(torch::kDouble) * scale;
    if (conv->bias.defined()) b = b + conv->bias.to(torch::kDouble) * scale;
    return ConvOp(w, b, static_cast<int>(conv->options.stride()->at(0)), m->relu, input);
  }

  std::string PlainConv(torch::nn::Conv2d& conv, const std::string& input, const std::string& output) {
    torch::NoGradGuard no_grad;
    return ConvOp(conv->weight, conv->bias, static_cast<int>(conv->options.stride()->at(0)), false, input, output);
  }

  std::string ConvOp(const torch::Tensor& w, const torch::Tensor& b, int stride, bool relu, const std::string& input,
                     const std::string& output = "") {
    GraphOp op;
    op.kind = GraphOpKind::kConv;
    op.inputs = {input};
    op.out_channels = static_cast<int>(w.size(0));
    op.in_channels = static_cast<int>(w.size(1));
    op.kernel = static_cast<int>(w.size(2));
    op.stride = stride;
    op.relu = relu;
    op.weight = ToVector(w);
    op.bias = b.defined() ? ToVector(b) : std::vector<float>(op.out_channels, 0.0f);
    return Add(std::move(op), output);
  }

  std::string Simple(GraphOpKind kind, std::vector<std::string> inputs, const std::string& output = "") {
    GraphOp op;
    op.kind = kind;
    op.inputs = std::move(inputs);
    return Add(std::move(op), output);
  }

  std::string Affine(const std::string& input, double scale, double shift) {
    GraphOp op;
    op.kind = GraphOpKind::kAffine;
    op.inputs = {input};
    op.scale = static_cast<float>(scale);
    op.shift = static_cast<float>(shift);
    return Add(std::move(op));
  }

 private:
  ExportGraph* graph_;
  int next_ = 0;
};

std::string FormatDouble(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

}  // namespace

ExportGraph BuildExportGraph(BBCNet& model, const std::string& config_yaml) {
  const NetOptions& o = model->options();
  ExportGraph graph;
  graph.input_fill = o.input_fill;
  graph.num_bases = o.num_bases;
  graph.stride = o.Stride();
  graph.has_confidence = o.confidence_head;
  GraphBuilder b(&graph);
  // Same arithmetic as BBCNetImpl::ForwardAligned.
  const std::string image = b.Affine("image", 1.0 / (255.0 * o.image_std), -o.image_mean / o.image_std);
  std::string depth = b.Affine("sparse_depth", 1.0 / o.depth_norm, 0.0);
  if (o.mask_channel) depth = b.Simple(GraphOpKind::kConcat, {depth, b.Simple(GraphOpKind::kMask, {"sparse_depth"})});
  if (o.input_fill != "none") depth = b.Simple(GraphOpKind::kConcat, {depth, b.Affine("fill_depth", 1.0 / o.depth_norm, 0.0)});
  std::string x = b.Simple(GraphOpKind::kConcat, {b.ConvBnOp(model->image_stem, image), b.ConvBnOp(model->depth_stem, depth)});
  std::vector<std::string> skips = {x};
  for (size_t s = 0; s < model->encoder->size(); ++s) {
    auto stage = model->encoder[s]->as<torch::nn::Sequential>();
    for (size_t k = 0; k < stage->size(); ++k) {
      auto block = stage->ptr(k)->as<BasicBlockImpl>();
      BBC_CHECK(block != nullptr) << "export: unexpected encoder module";
      const std::string identity = block->shortcut ? b.ConvBnOp(block->shortcut, x) : x;
      const std::string y = b.ConvBnOp(block->conv2, b.ConvBnOp(block->conv1, x));
      x = b.Simple(GraphOpKind::kRelu, {b.Simple(GraphOpKind::kAdd, {y, identity})});
    }
    skips.push_back(x);
  }
  const int stages = static_cast<int>(model->encoder->size());
  for (int s = 0; s < stages; ++s) {
    auto stage = model->decoder[s]->as<DecoderStageImpl>();
    const std::string up = b.Simple(GraphOpKind::kUpsample2x, {x});
    const std::string cat = b.Simple(GraphOpKind::kConcat, {up, skips[stages - 1 - s]});
    x = b.ConvBnOp(stage->conv2, b.ConvBnOp(stage->conv1, cat));
  }
  const std::string heads = o.fill_basis == "none" ? "bases" : "";
  const std::string h = b.PlainConv(model->bases_out, b.ConvBnOp(model->bases_hidden, x), heads);
  if (o.fill_basis != "none") {
    // As BBCNetImpl::ForwardAligned: the fill (metres) added to the first basis, or every
    // basis scaled by it; the fill stacked N times (zeros after the first for "add").
    const std::string zero = o.fill_basis == "add" && o.num_bases > 1 ? b.Affine("fill_depth", 0.0, 0.0) : "";
    std::vector<std::string> stack = {"fill_depth"};
    for (int i = 1; i < o.num_bases; ++i) stack.push_back(o.fill_basis == "add" ? zero : "fill_depth");
    const std::string fill = o.num_bases > 1 ? b.Simple(GraphOpKind::kConcat, stack) : "fill_depth";
    b.Simple(o.fill_basis == "add" ? GraphOpKind::kAdd : GraphOpKind::kMul, {h, fill}, "bases");
  }
  if (o.confidence_head) {
    const std::string logit = b.PlainConv(model->confidence_out, b.ConvBnOp(model->confidence_hidden, x), "");
    b.Simple(GraphOpKind::kSoftplus, {logit}, "confidence");
  }
  namespace k = metadata_keys;
  graph.metadata[k::kFormat] = "bbcnet-export-1";
  graph.metadata[k::kVersion] = BBC_VERSION_STRING;
  graph.metadata[k::kNumBases] = std::to_string(o.num_bases);
  graph.metadata[k::kStride] = std::to_string(o.Stride());
  graph.metadata[k::kConfidence] = o.confidence_head ? "1" : "0";
  graph.metadata[k::kImageMean] = FormatDouble(o.image_mean);
  graph.metadata[k::kImageStd] = FormatDouble(o.image_std);
  graph.metadata[k::kDepthNorm] = FormatDouble(o.depth_norm);
  graph.metadata[k::kInputFill] = o.input_fill;
  graph.metadata[k::kFillBasis] = o.fill_basis;
  graph.metadata[k::kInputs] =
      "image: float (B, 1, H, W) grey levels 0-255; sparse_depth: float (B, 1, H, W) metres, 0 = no point" +
      std::string(o.input_fill != "none" ? "; fill_depth: float (B, 1, H, W) metres, the " + o.input_fill +
                                               " fill of sparse_depth (bbc.input_fill) computed before padding, "
                                               "padded by replication"
                                         : "") +
      "; H and W multiples of bbc.stride; normalization ((grey/255 - image_mean)/image_std, depth/depth_norm) "
      "is inside the model";
  graph.metadata[k::kConfig] = config_yaml;
  return graph;
}

std::string TorchScriptSource(const ExportGraph& graph) {
  std::ostringstream s;
  s.precision(9);
  s << "def forward(self, image: Tensor, sparse_depth: Tensor" << (graph.input_fill != "none" ? ", fill_depth: Tensor" : "") << ") -> "
    << (graph.has_confidence ? "Tuple[Tensor, Tensor]" : "Tensor") << ":\n";
  int index = 0;
  for (const GraphOp& op : graph.ops) {
    const std::string id = std::to_string(index++);
    const std::string& in = op.inputs.at(0);
    s << "    " << op.output << " = ";
    switch (op.kind) {
      case GraphOpKind::kConv:
        s << (op.relu ? "torch.relu(" : "") << "torch.conv2d(" << in << ", self.w" << id << ", self.b" << id << ", ["
          << op.stride << ", " << op.stride << "], [" << op.kernel / 2 << ", " << op.kernel / 2 << "])"
          << (op.relu ? ")" : "");
        break;
      case GraphOpKind::kAdd: s << in << " + " << op.inputs.at(1); break;
      case GraphOpKind::kMul: s << in << " * " << op.inputs.at(1); break;
      case GraphOpKind::kRelu: s << "torch.relu(" << in << ")"; break;
      case GraphOpKind::kConcat:
        s << "torch.cat([";
        for (size_t i = 0; i < op.inputs.size(); ++i) s << (i ? ", " : "") << op.inputs[i];
        s << "], 1)";
        break;
      case GraphOpKind::kUpsample2x: s << "torch.upsample_bilinear2d(" << in << ", None, False, [2.0, 2.0])"; break;
      case GraphOpKind::kSoftplus: s << "torch.softplus(" << in << ", 1.0, 20.0)"; break;
      case GraphOpKind::kAffine: s << in << " * " << op.scale << " + " << op.shift; break;
      case GraphOpKind::kMask: s << "torch.gt(" << in << ", 0.0).type_as(" << in << ")"; break;
    }
    s << "\n";
  }
  s << "    return " << (graph.has_confidence ? "(bases, confidence)" : "bases") << "\n";
  return s.str();
}

void WriteTorchScript(const ExportGraph& graph, const std::string& path) {
  torch::jit::Module module("BBCNetExport");
  int index = 0;
  for (const GraphOp& op : graph.ops) {
    const std::string id = std::to_string(index++);
    if (op.kind != GraphOpKind::kConv) continue;
    std::vector<float> w = op.weight, bias = op.bias;
    module.register_parameter("w" + id, torch::from_blob(w.data(), {op.out_channels, op.in_channels, op.kernel, op.kernel}).clone(), false);
    module.register_parameter("b" + id, torch::from_blob(bias.data(), {op.out_channels}).clone(), false);
  }
  module.define(TorchScriptSource(graph));
  module.eval();
  torch::jit::ExtraFilesMap extra;
  extra["bbc_metadata.json"] = nlohmann::json(graph.metadata).dump(2);
  std::ostringstream bytes;
  module.save(bytes, extra);
  WriteFileAtomic(path, bytes.str());
}

void ExportModel(BBCNet& model, const std::string& config_yaml, const std::string& format, const std::string& out_dir) {
  if (!(format == "onnx" || format == "torchscript" || format == "both"))
    BBC_THROW() << "--format must be onnx, torchscript or both, got '" << format << "'";
  model->eval();
  const ExportGraph graph = BuildExportGraph(model, config_yaml);
  CreateDirectories(out_dir);
  if (format != "torchscript") WriteOnnx(graph, out_dir + "/model.onnx");
  if (format != "onnx") WriteTorchScript(graph, out_dir + "/model.pt");
}

}  // namespace bbc
