#include <onnx/checker.h>
#include <onnx/onnx_pb.h>

#include <exception>

#include "common/check.h"
#include "common/file_util.h"
#include "common/version.h"
#include "export/graph.h"

namespace bbc {

int64_t ExportGraph::NumParameters() const {
  int64_t n = 0;
  for (const GraphOp& op : ops) n += static_cast<int64_t>(op.weight.size() + op.bias.size());
  return n;
}

namespace {

// OpenCV 4.6's DNN importer and every current runtime read opset 11.
constexpr int kOpset = 11;

class OnnxBuilder {
 public:
  explicit OnnxBuilder(onnx::GraphProto* graph) : graph_(graph) {}

  std::string Initializer(const std::string& name, const std::vector<int64_t>& dims, const std::vector<float>& values) {
    onnx::TensorProto* t = graph_->add_initializer();
    t->set_name(name);
    t->set_data_type(onnx::TensorProto::FLOAT);
    for (int64_t d : dims) t->add_dims(d);
    t->set_raw_data(std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float)));
    return name;
  }

  onnx::NodeProto* Node(const std::string& type, const std::vector<std::string>& inputs, const std::string& output) {
    onnx::NodeProto* node = graph_->add_node();
    node->set_op_type(type);
    node->set_name(type + "_" + std::to_string(graph_->node_size()));
    for (const auto& in : inputs) node->add_input(in);
    node->add_output(output);
    return node;
  }

  static void Ints(onnx::NodeProto* node, const std::string& name, const std::vector<int64_t>& values) {
    onnx::AttributeProto* a = node->add_attribute();
    a->set_name(name);
    a->set_type(onnx::AttributeProto::INTS);
    for (int64_t v : values) a->add_ints(v);
  }
  static void Int(onnx::NodeProto* node, const std::string& name, int64_t value) {
    onnx::AttributeProto* a = node->add_attribute();
    a->set_name(name);
    a->set_type(onnx::AttributeProto::INT);
    a->set_i(value);
  }
  static void String(onnx::NodeProto* node, const std::string& name, const std::string& value) {
    onnx::AttributeProto* a = node->add_attribute();
    a->set_name(name);
    a->set_type(onnx::AttributeProto::STRING);
    a->set_s(value);
  }

  // A float tensor value (batch, channels, height, width) with symbolic batch/height/width.
  static void ImageValue(onnx::ValueInfoProto* v, const std::string& name, int channels) {
    v->set_name(name);
    onnx::TypeProto_Tensor* t = v->mutable_type()->mutable_tensor_type();
    t->set_elem_type(onnx::TensorProto::FLOAT);
    onnx::TensorShapeProto* s = t->mutable_shape();
    s->add_dim()->set_dim_param("batch");
    s->add_dim()->set_dim_value(channels);
    s->add_dim()->set_dim_param("height");
    s->add_dim()->set_dim_param("width");
  }

 private:
  onnx::GraphProto* graph_;
};

}  // namespace

void WriteOnnx(const ExportGraph& graph, const std::string& path) {
  onnx::ModelProto model;
  model.set_ir_version(7);
  model.set_producer_name("bbcnet-cpp");
  model.set_producer_version(BBC_VERSION_STRING);
  model.set_doc_string("BBC-Net: grey image + sparse depth -> depth bases and confidence");
  onnx::OperatorSetIdProto* opset = model.add_opset_import();
  opset->set_domain("");
  opset->set_version(kOpset);
  for (const auto& [key, value] : graph.metadata) {
    onnx::StringStringEntryProto* p = model.add_metadata_props();
    p->set_key(key);
    p->set_value(value);
  }
  onnx::GraphProto* g = model.mutable_graph();
  g->set_name("bbcnet");
  OnnxBuilder b(g);
  OnnxBuilder::ImageValue(g->add_input(), "image", 1);
  OnnxBuilder::ImageValue(g->add_input(), "sparse_depth", 1);
  if (graph.input_fill != "none") OnnxBuilder::ImageValue(g->add_input(), "fill_depth", 1);
  OnnxBuilder::ImageValue(g->add_output(), "bases", graph.num_bases);
  if (graph.has_confidence) OnnxBuilder::ImageValue(g->add_output(), "confidence", 1);

  int index = 0;
  for (const GraphOp& op : graph.ops) {
    const std::string id = std::to_string(index++);
    switch (op.kind) {
      case GraphOpKind::kConv: {
        BBC_CHECK_EQ(static_cast<int64_t>(op.weight.size()),
                     static_cast<int64_t>(op.out_channels) * op.in_channels * op.kernel * op.kernel);
        BBC_CHECK_EQ(static_cast<int64_t>(op.bias.size()), static_cast<int64_t>(op.out_channels));
        const std::string w = b.Initializer("w" + id, {op.out_channels, op.in_channels, op.kernel, op.kernel}, op.weight);
        const std::string bias = b.Initializer("b" + id, {op.out_channels}, op.bias);
        const std::string conv_out = op.relu ? op.output + "_pre" : op.output;
        onnx::NodeProto* n = b.Node("Conv", {op.inputs.at(0), w, bias}, conv_out);
        const int64_t pad = op.kernel / 2;
        OnnxBuilder::Ints(n, "kernel_shape", {op.kernel, op.kernel});
        OnnxBuilder::Ints(n, "pads", {pad, pad, pad, pad});
        OnnxBuilder::Ints(n, "strides", {op.stride, op.stride});
        OnnxBuilder::Ints(n, "dilations", {1, 1});
        OnnxBuilder::Int(n, "group", 1);
        if (op.relu) b.Node("Relu", {conv_out}, op.output);
        break;
      }
      case GraphOpKind::kAdd:
        b.Node("Add", {op.inputs.at(0), op.inputs.at(1)}, op.output);
        break;
      case GraphOpKind::kRelu:
        b.Node("Relu", {op.inputs.at(0)}, op.output);
        break;
      case GraphOpKind::kConcat:
        OnnxBuilder::Int(b.Node("Concat", op.inputs, op.output), "axis", 1);
        break;
      case GraphOpKind::kUpsample2x: {
        const std::string roi = b.Initializer("roi" + id, {0}, {});
        const std::string scales = b.Initializer("scales" + id, {4}, {1.0f, 1.0f, 2.0f, 2.0f});
        onnx::NodeProto* n = b.Node("Resize", {op.inputs.at(0), roi, scales}, op.output);
        OnnxBuilder::String(n, "mode", "linear");
        OnnxBuilder::String(n, "coordinate_transformation_mode", "half_pixel");
        break;
      }
      case GraphOpKind::kSoftplus:
        b.Node("Softplus", {op.inputs.at(0)}, op.output);
        break;
      case GraphOpKind::kMul:
        b.Node("Mul", {op.inputs.at(0), op.inputs.at(1)}, op.output);
        break;
      case GraphOpKind::kAffine: {
        const std::string scale = b.Initializer("scale" + id, {1}, {op.scale});
        const std::string shift = b.Initializer("shift" + id, {1}, {op.shift});
        b.Node("Mul", {op.inputs.at(0), scale}, op.output + "_scaled");
        b.Node("Add", {op.output + "_scaled", shift}, op.output);
        break;
      }
      case GraphOpKind::kMask: {
        // relu(1 − relu(1 − 1e9·x)): 1 for x ≥ 1e-9, 0 for x ≤ 0 (OpenCV 4.6 reads Clip only
        // in its pre-opset-11 attribute form).
        const std::string neg = b.Initializer("neg" + id, {1}, {-1e9f});
        const std::string minus_one = b.Initializer("minus_one" + id, {1}, {-1.0f});
        const std::string one = b.Initializer("one" + id, {1}, {1.0f});
        b.Node("Mul", {op.inputs.at(0), neg}, op.output + "_a");
        b.Node("Add", {op.output + "_a", one}, op.output + "_b");
        b.Node("Relu", {op.output + "_b"}, op.output + "_c");
        b.Node("Mul", {op.output + "_c", minus_one}, op.output + "_d");
        b.Node("Add", {op.output + "_d", one}, op.output + "_e");
        b.Node("Relu", {op.output + "_e"}, op.output);
        break;
      }
    }
  }
  try {
    onnx::checker::check_model(model);
  } catch (const std::exception& e) {
    throw Error("ONNX export " + path + ": the ONNX checker rejects the model: " + e.what());
  }
  std::string bytes;
  BBC_CHECK(model.SerializeToString(&bytes)) << "ONNX export " << path << ": serialization failed";
  WriteFileAtomic(path, bytes);
}

}  // namespace bbc
