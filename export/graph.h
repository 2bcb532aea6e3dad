#pragma once

// The exported form of BBC-Net (docs/design.md, "Export and runtime"): a flat list of inference operations with batch
// norm folded into the convolutions, shared by the ONNX and the TorchScript writers so that
// both files describe one graph. Torch-free.

#include <map>
#include <string>
#include <vector>

namespace bbc {

enum class GraphOpKind {
  kConv,       // 2-D convolution, square kernel, padding kernel / 2, with bias; optional ReLU
  kAdd,        // inputs[0] + inputs[1]
  kMul,        // inputs[0] · inputs[1], element-wise, same shapes
  kRelu,       // max(inputs[0], 0)
  kConcat,     // along channels
  kUpsample2x, // bilinear ×2, half-pixel centres (PyTorch align_corners = false)
  kSoftplus,   // log(1 + exp(x))
  kAffine,     // inputs[0] · scale + shift (input normalization)
  kMask,       // 1 where inputs[0] > 0, else 0 (exported as relu(1 − relu(1 − 1e9·x)): depths < 1 nm
               // count as missing)
};

struct GraphOp {
  GraphOpKind kind = GraphOpKind::kConv;
  std::vector<std::string> inputs;
  std::string output;
  // kConv: weight (out, in, k, k) row-major, bias (out).
  int in_channels = 0, out_channels = 0, kernel = 1, stride = 1;
  bool relu = false;
  std::vector<float> weight, bias;
  // kAffine.
  float scale = 1.0f, shift = 0.0f;
};

struct ExportGraph {
  // Inputs "image" (B, 1, H, W) grey 0–255 and "sparse_depth" (B, 1, H, W) metres, 0 = none;
  // H and W multiples of `stride`; with input_fill != "none" also "fill_depth" (B, 1, H, W),
  // the densified sparse depth (common/depth_fill.h), computed by the caller.
  std::vector<GraphOp> ops;
  std::string input_fill = "none";
  // Outputs "bases" (B, N, H, W) and, with the confidence head, "confidence" (B, 1, H, W).
  bool has_confidence = true;
  int num_bases = 0;
  int stride = 1;
  // Written to the file's metadata (ONNX metadata_props, TorchScript extra files).
  std::map<std::string, std::string> metadata;
  int64_t NumParameters() const;
};

// Metadata keys every exported model carries.
namespace metadata_keys {
inline constexpr const char* kFormat = "bbc.format";            // "bbcnet-export-1"
inline constexpr const char* kVersion = "bbc.version";          // BBC-Net C++ version
inline constexpr const char* kNumBases = "bbc.num_bases";
inline constexpr const char* kStride = "bbc.stride";            // H, W must be multiples
inline constexpr const char* kConfidence = "bbc.confidence";    // "1" / "0"
inline constexpr const char* kImageMean = "bbc.image_mean";     // normalization done inside
inline constexpr const char* kImageStd = "bbc.image_std";
inline constexpr const char* kDepthNorm = "bbc.depth_norm";
inline constexpr const char* kInputFill = "bbc.input_fill";     // none / nearest / linear
inline constexpr const char* kFillBasis = "bbc.fill_basis";     // none / add / scale (inside the graph)
inline constexpr const char* kInputs = "bbc.inputs";            // human-readable description
inline constexpr const char* kConfig = "bbc.config";            // resolved YAML config
}  // namespace metadata_keys

// Writes `graph` as an ONNX model (opset 11, dynamic batch/height/width, metadata_props),
// checked with the ONNX C++ checker, atomically to `path`. Throws bbc::Error.
void WriteOnnx(const ExportGraph& graph, const std::string& path);

}  // namespace bbc
