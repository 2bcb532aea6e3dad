#pragma once

// Trainer configuration (config section `train`), torch-free.

#include <string>

#include "common/options.h"

namespace bbc {

struct TrainOptions {
  // "adam" or "adamw".
  std::string optimizer = "adam";
  // Learning rate at the end of the warm-up.
  double learning_rate = 1e-3;
  // Weight decay (AdamW: decoupled).
  double weight_decay = 0.0;
  // Learning-rate schedule after the warm-up: "none", "step" (× gamma every step_epochs) or
  // "cosine" (to 0 at the last epoch).
  std::string schedule = "cosine";
  int step_epochs = 10;
  double gamma = 0.5;
  // Linear warm-up from 0, in epochs (may be fractional).
  double warmup_epochs = 0.0;
  int epochs = 20;
  int batch_size = 8;
  // Data-loading threads preparing batches ahead of the model (0 = in the training thread).
  int workers = 2;
  // Seeds the initialization, the epoch permutations and every sample's augmentation and
  // sparse points (deterministic for a given seed, whatever the worker count).
  int seed = 0;
  // "cpu" or "cuda:N" (when LibTorch was built with CUDA).
  std::string device = "cpu";
  // Gradient-norm clipping (0 = off).
  double grad_clip = 0.0;
  // Steps with a non-finite loss or gradient are skipped; past this many training stops.
  int max_nonfinite = 20;
  // Training samples per epoch (0 = the whole training split).
  int samples_per_epoch = 0;
  // Validation samples per epoch (0 = the whole validation split).
  int val_samples = 0;
  // Checkpoints kept besides best.pt.
  int keep_last = 3;
  // Training images that cannot be used (unreadable, NaN, too few sparse points) are
  // replaced by the next one; the first few are named in the log, and when more than this
  // share of an epoch's samples needed replacing training stops with an error.
  double max_rejected_share = 0.05;
  // Sample pictures (input, points, bases, confidence, depth, error) written per epoch.
  int sample_pictures = 2;
  // Pre-extracted FAST corners for the training split (bbc data extract-fast); "" = detect.
  std::string fast_cache;
  // A checkpoint whose weights a fresh run starts from (same net.*; the optimizer, schedule
  // and step start fresh; ignored by --resume): pre-train on the randomized stream, then
  // fine-tune on NYUv2 or ScanNet (docs/design.md, "The training world"). "" = random init.
  std::string init;

  void Visit(OptionsVisitor& v);
  std::string Validate() const;
};

struct EvalOptions {
  // Sparse protocols of the table: "random", "fast" or "all" (both).
  std::string protocol = "all";
  // "off", "on" or "both": without / with the paper's noise.
  std::string noise = "both";
  // Pixels with confidence above this form the confidence-masked metrics.
  double confidence_threshold = 0.5;
  // Images evaluated (0 = the whole split).
  int max_images = 0;
  // Seed of the evaluation's sparse points.
  int seed = 12345;
  // What the network is given (an input ablation; the fit always uses the real points):
  // "real", "zero" (an empty sparse map) or "shuffle" (the depths permuted among the points).
  std::string input = "real";
  // Where the bases are fitted: "input" (the paper's protocol: the network's own input
  // points) or "disjoint" (as many other points of the same protocol, never shown to the
  // network; a diagnostic of balanced training).
  std::string fit_points = "input";
  // Images that cannot be evaluated are skipped; the first few are named in the log, and
  // more than this share of the split is an error.
  double max_rejected_share = 0.05;

  void Visit(OptionsVisitor& v);
  std::string Validate() const;
};

}  // namespace bbc
