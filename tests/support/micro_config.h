#pragma once

// The training tests' micro network and data settings (64×48 synthetic frames, a few
// thousand parameters), shared by the trainer and distributed tests.

#include <string>
#include <vector>

#include "common/config.h"
#include "train/project_config.h"

namespace bbc::testing_support {

// configs/tiny.yaml shrunk to a micro network on `data` (native layout), batch `batch`,
// 2 epochs of 8 samples, no workers or pictures; `overrides` are applied on top.
inline ProjectConfig MicroConfig(const std::string& data, int batch, const std::vector<std::string>& overrides = {}) {
  ProjectConfig c;
  std::vector<std::string> all = {"net.encoder_channels=[8, 12, 16, 24]", "net.decoder_channels=[16, 12, 8, 8]",
                                  "net.image_stem=6", "net.depth_stem=2", "net.head_channels=8"};
  all.insert(all.end(), overrides.begin(), overrides.end());
  LoadOptions(std::string(BBC_SOURCE_DIR) + "/configs/tiny.yaml", all, c);
  c.data.kind = "native";
  c.data.path = data;
  c.data.test_every = 4;  // 9 training, 3 validation frames of 12
  c.augment.resize_height = 48;
  c.augment.crop_width = 48;
  c.augment.crop_height = 32;
  c.sparse.fast_points = 20;
  c.sparse.fit_points = 20;
  c.sparse.min_points = 4;
  c.train.batch_size = batch;
  c.train.epochs = 2;
  c.train.samples_per_epoch = 8;
  c.train.workers = 0;
  c.train.sample_pictures = 0;
  return c;
}

}  // namespace bbc::testing_support
