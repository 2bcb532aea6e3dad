#include "net/bbcnet.h"

#include <cstring>
#include <numeric>
#include <opencv2/core.hpp>
#include <sstream>

#include "common/check.h"
#include "common/depth_fill.h"
#include "net/tensor_check.h"

namespace bbc {
namespace {
thread_local int64_t* g_flops = nullptr;
}

FlopScope::FlopScope() {
  BBC_CHECK(g_flops == nullptr) << "nested FlopScope";
  g_flops = new int64_t(0);
}
FlopScope::~FlopScope() {
  delete g_flops;
  g_flops = nullptr;
}
int64_t FlopScope::flops() const { return *g_flops; }
void FlopScope::Add(int64_t flops) {
  if (g_flops != nullptr) *g_flops += flops;
}


ConvBnImpl::ConvBnImpl(int in, int out, int kernel, int stride, bool relu_, const std::string& norm)
    : relu(relu_) {
  conv = register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, kernel)
                                                       .stride(stride)
                                                       .padding(kernel / 2)
                                                       .bias(false)));
  if (norm == "group") {
    gn = register_module("gn", torch::nn::GroupNorm(std::gcd(out, 8), out));
  } else {
    bn = register_module("bn", torch::nn::BatchNorm2d(out));
  }
}

torch::Tensor ConvBnImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = bn ? bn(conv(x)) : gn(conv(x));
  const auto& w = conv->weight;
  FlopScope::Add(2 * w.size(0) * w.size(1) * w.size(2) * w.size(3) * y.size(0) * y.size(2) * y.size(3));
  return relu ? torch::relu(y) : y;
}

BasicBlockImpl::BasicBlockImpl(int in, int out, int stride, const std::string& norm) {
  conv1 = register_module("conv1", ConvBn(in, out, 3, stride, true, norm));
  conv2 = register_module("conv2", ConvBn(out, out, 3, 1, false, norm));
  if (stride != 1 || in != out) shortcut = register_module("shortcut", ConvBn(in, out, 1, stride, false, norm));
}

torch::Tensor BasicBlockImpl::forward(const torch::Tensor& x) {
  const torch::Tensor identity = shortcut ? shortcut(x) : x;
  return torch::relu(conv2(conv1(x)) + identity);
}

DecoderStageImpl::DecoderStageImpl(int in, int skip, int out, const std::string& norm) {
  conv1 = register_module("conv1", ConvBn(in + skip, out, 3, 1, true, norm));
  conv2 = register_module("conv2", ConvBn(out, out, 3, 1, true, norm));
}

torch::Tensor DecoderStageImpl::forward(const torch::Tensor& x, const torch::Tensor& skip) {
  const torch::Tensor up = torch::upsample_bilinear2d(x, c10::nullopt, false, std::vector<double>{2.0, 2.0});
  return conv2(conv1(torch::cat({up, skip}, 1)));
}

BBCNetImpl::BBCNetImpl(const NetOptions& options) : options_(options) {
  const std::string invalid = options.Validate();
  if (!invalid.empty()) throw Error("NetOptions: " + invalid);
  const std::string& norm = options.norm;
  image_stem = register_module("image_stem", ConvBn(1, options.image_stem, 3, 1, true, norm));
  depth_stem = register_module("depth_stem", ConvBn(options.DepthChannels(), options.depth_stem, 3, 1, true, norm));
  const int stem = options.image_stem + options.depth_stem;
  encoder = register_module("encoder", torch::nn::ModuleList());
  int in = stem;
  for (size_t s = 0; s < options.encoder_blocks.size(); ++s) {
    torch::nn::Sequential stage;
    for (int b = 0; b < options.encoder_blocks[s]; ++b) {
      stage->push_back(BasicBlock(b == 0 ? in : options.encoder_channels[s], options.encoder_channels[s], b == 0 ? 2 : 1, norm));
    }
    encoder->push_back(stage);
    in = options.encoder_channels[s];
  }
  decoder = register_module("decoder", torch::nn::ModuleList());
  const int stages = static_cast<int>(options.encoder_blocks.size());
  for (int s = 0; s < stages; ++s) {
    // Decoder stage s up-samples to the resolution of encoder stage (stages − 2 − s), or the stem.
    const int skip_index = stages - 2 - s;
    const int skip = skip_index >= 0 ? options.encoder_channels[skip_index] : stem;
    decoder->push_back(DecoderStage(in, skip, options.decoder_channels[s], norm));
    in = options.decoder_channels[s];
  }
  bases_hidden = register_module("bases_hidden", ConvBn(in, options.head_channels, 3, 1, true, norm));
  bases_out = register_module("bases_out", torch::nn::Conv2d(torch::nn::Conv2dOptions(options.head_channels, options.num_bases, 1)));
  if (options.confidence_head) {
    confidence_hidden = register_module("confidence_hidden", ConvBn(in, std::max(1, options.head_channels / 2), 3, 1, true, norm));
    confidence_out = register_module("confidence_out", torch::nn::Conv2d(torch::nn::Conv2dOptions(confidence_hidden->conv->weight.size(0), 1, 1)));
  }
}

int64_t BBCNetImpl::NumParameters() const {
  int64_t n = 0;
  for (const auto& p : parameters()) n += p.numel();
  return n;
}

torch::Tensor InputFill(const torch::Tensor& sparse, const std::string& kind) {
  const FillKind fill_kind = ParseFillKind(kind, "net.input_fill");
  const torch::Tensor cpu = sparse.detach().to(torch::kCPU, torch::kFloat).contiguous();
  torch::Tensor out = torch::zeros_like(cpu);
  for (int64_t b = 0; b < cpu.size(0); ++b) {
    const cv::Mat map(static_cast<int>(cpu.size(2)), static_cast<int>(cpu.size(3)), CV_32F, cpu[b][0].data_ptr<float>());
    if (cv::countNonZero(map > 0) == 0) continue;
    const cv::Mat fill = FillSparseDepth(map, fill_kind);
    std::memcpy(out[b][0].data_ptr<float>(), fill.ptr<float>(), fill.total() * sizeof(float));
  }
  return out.to(sparse.device(), sparse.scalar_type());
}

BBCNetOutput BBCNetImpl::ForwardAligned(const torch::Tensor& gray, const torch::Tensor& sparse, const torch::Tensor& fill) {
  const torch::Tensor image = (gray / 255.0 - options_.image_mean) / options_.image_std;
  torch::Tensor depth = sparse / options_.depth_norm;
  if (options_.mask_channel) depth = torch::cat({depth, (sparse > 0).to(sparse.dtype())}, 1);
  if (options_.input_fill != "none") {
    BBC_CHECK(fill.defined()) << "net.input_fill = " << options_.input_fill << ": ForwardAligned needs the fill";
    depth = torch::cat({depth, fill / options_.depth_norm}, 1);
  }
  torch::Tensor x = torch::cat({image_stem(image), depth_stem(depth)}, 1);
  std::vector<torch::Tensor> skips = {x};
  for (size_t s = 0; s < encoder->size(); ++s) {
    x = encoder[s]->as<torch::nn::Sequential>()->forward(x);
    skips.push_back(x);
  }
  // skips: stem, stage 0, …, stage S−1 (= x).
  const int stages = static_cast<int>(encoder->size());
  for (int s = 0; s < stages; ++s) {
    x = decoder[s]->as<DecoderStage>()->forward(x, skips[stages - 1 - s]);
  }
  BBCNetOutput out;
  out.bases = bases_out(bases_hidden(x));
  if (options_.fill_basis == "add") {
    using torch::indexing::Slice;
    out.bases = torch::cat({out.bases.index({Slice(), Slice(0, 1)}) + fill, out.bases.index({Slice(), Slice(1)})}, 1);
  } else if (options_.fill_basis == "scale") {
    out.bases = out.bases * fill;
  }
  FlopScope::Add(2 * bases_out->weight.numel() * x.size(0) * x.size(2) * x.size(3));
  if (options_.confidence_head) {
    out.confidence = torch::softplus(confidence_out(confidence_hidden(x)));
    FlopScope::Add(2 * confidence_out->weight.numel() * x.size(0) * x.size(2) * x.size(3));
  }
  return out;
}

BBCNetOutput BBCNetImpl::forward(const torch::Tensor& gray, const torch::Tensor& sparse) {
  CheckShape(gray, {-1, 1, -1, -1}, "BBCNet gray");
  CheckShape(sparse, {gray.size(0), 1, gray.size(2), gray.size(3)}, "BBCNet sparse");
  const int64_t stride = options_.Stride();
  const int64_t h = gray.size(2), w = gray.size(3);
  const int64_t pad_h = (stride - h % stride) % stride, pad_w = (stride - w % stride) % stride;
  torch::Tensor fill;
  if (options_.input_fill != "none") fill = InputFill(sparse, options_.input_fill);
  if (pad_h == 0 && pad_w == 0) return ForwardAligned(gray, sparse, fill);
  // Replicate the image and the fill into the padding; the padded sparse depth is empty.
  const torch::Tensor g = torch::replication_pad2d(gray, {0, pad_w, 0, pad_h});
  const torch::Tensor d = torch::constant_pad_nd(sparse, {0, pad_w, 0, pad_h}, 0.0);
  if (fill.defined()) fill = torch::replication_pad2d(fill, {0, pad_w, 0, pad_h});
  BBCNetOutput out = ForwardAligned(g, d, fill);
  using torch::indexing::Slice;
  out.bases = out.bases.index({Slice(), Slice(), Slice(0, h), Slice(0, w)});
  if (out.confidence.defined()) out.confidence = out.confidence.index({Slice(), Slice(), Slice(0, h), Slice(0, w)});
  return out;
}

}  // namespace bbc
