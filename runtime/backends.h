#pragma once

// Internal to bbc_runtime and bbc_runtime_torchscript (not installed): what predictor.cc and
// the TorchScript backend share. No LibTorch here either.

#include <memory>
#include <string>

#include "runtime/predictor.h"

namespace bbc {

// The bbc.* metadata of info->metadata → ModelInfo's fields; throws bbc::Error naming
// info->path when a key is missing or invalid (predictor.cc).
void FillModelInfo(ModelInfo* info);

}  // namespace bbc

namespace onnx {
class ModelProto;
}

namespace bbc {

// The XNNPACK engine for a parsed, checked export (runtime/xnnpack_backend.cc, built with
// BBC_HAVE_XNNPACK); throws bbc::Error naming the node it does not run.
std::unique_ptr<Predictor> OpenXnnpack(const ModelInfo& info, const onnx::ModelProto& model);

}  // namespace bbc
