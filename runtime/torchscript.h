#pragma once

// BBCNet::runtime_torchscript: the runtime's TorchScript backend (model.pt). It links LibTorch
// (privately: no LibTorch header here); BBCNet::runtime alone opens ONNX exports only, so a
// SLAM process without LibTorch stays small (docs/design.md, "The SLAM side without LibTorch").

namespace bbc {

// Lets Predictor::Open() open TorchScript exports from now on (idempotent, thread-safe).
void EnableTorchScriptModels();

}  // namespace bbc
