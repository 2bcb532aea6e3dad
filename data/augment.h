#pragma once

// Training augmentation as sparse-to-dense does it (Ma & Karaman 2018): a base resize,
// rotation ±5°, scale s ∈ [1, 1.5] with depth / s, a crop (random here, where
// sparse-to-dense centre-crops), a horizontal flip and colour jitter, applied as one affine warp to the image, the depth (nearest neighbour), the FAST
// corners and the intrinsics, so all four stay consistent.

#include <cstdint>
#include <string>
#include <vector>

#include "common/options.h"
#include "data/frame.h"
#include "data/sparse.h"

namespace bbc {

struct AugmentOptions {
  // Off: only the base resize and a centre crop, without randomness. (The NYUv2
  // evaluation protocol is the reader's data.eval_crop: 240-px resize, centre 228×304.)
  bool enabled = true;
  // The image is first resized to this height (sparse-to-dense: 250 for NYUv2's 480;
  // 0 = keep the size).
  int resize_height = 250;
  // Output crop (sparse-to-dense: 304 × 228); 0 = the resized size.
  int crop_width = 304;
  int crop_height = 228;
  // Uniform rotation in [−rotation_deg, rotation_deg].
  double rotation_deg = 5.0;
  // Uniform zoom in [min_scale, max_scale]; depth is divided by it.
  double min_scale = 1.0;
  double max_scale = 1.5;
  // Horizontal flip with probability 0.5.
  bool flip = true;
  // Colour jitter factors, uniform in [1 − x, 1 + x] (torchvision's ColorJitter(0.4, 0.4, 0.4)).
  double brightness = 0.4;
  double contrast = 0.4;
  double saturation = 0.4;

  void Visit(OptionsVisitor& v);
  std::string Validate() const;
};

// The size an image of `image` size has after the base resize (resize_height, aspect kept;
// the whole image when resize_height is 0): the scale the network is trained and evaluated
// at, and the input size a SLAM system should give it.
cv::Size BaseResizeSize(const AugmentOptions& options, cv::Size image);

// Augments `frame` in place (image, depth, camera) and moves `corners` with it (those that
// leave the image are dropped; may be null). Deterministic by seed. With options.enabled
// false: the base resize and a centre crop only.
void Augment(const AugmentOptions& options, uint64_t seed, Frame* frame,
             std::vector<Corner>* corners);

}  // namespace bbc
