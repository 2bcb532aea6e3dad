#pragma once

// What a SLAM run is set up from (docs/design.md, "SLAM integration"): the SLAM config file
// and an exported model. Used by `bbc slam`, `bbc ablate`, `bbc demo` and `bbc bench slam`.
// No LibTorch.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "slam_app/pipeline.h"

namespace bbc {

// configs/slam.yaml (one section, `slam`; kept apart from the training config so that an
// exported model does not carry SLAM settings) with `overrides` ("slam.optimizer.window=6").
// Throws bbc::Error naming the file and key.
SlamOptions LoadSlamOptions(const std::string& path, const std::vector<std::string>& overrides);

// The network side of a run: the exported model (ONNX or TorchScript; Model::Open on the
// runtime's `engine`), at its training scale — the base resize of the config it carries, as
// training and evaluation apply it; checked for images of `image_size`.
SlamRun NetworkRun(const std::string& model, cv::Size image_size, const std::string& engine = "auto");

}  // namespace bbc
