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
