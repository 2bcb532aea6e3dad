# BBC-Net at paper scale (≈ 28.4 M parameters; the paper reports 28.59 M) for ScanNet.
# The dataset (docs/formats.md; docs/formats.md).
data:
  kind: scannet-sens      # dataset kind (or scannet-frames for exported scans)
  path: data/scannet/scans  # ScanNet's scans/ root (sceneXXXX_XX/sceneXXXX_XX.sens), or one scan
  split: all              # the trainer uses train for training and test for validation
  split_file: data/scannet/scannetv2_train.txt  # the scans to use, one id per line ("" = all in path)
  test_every: 10          # kinds without their own split: every 10th frame validates
  eval_crop: false        # NYUv2 protocol resize 240x320 + centre crop 228x304 (for bbc eval)
  association_tolerance: 0.02  # TUM rgb/depth association, s
  pose_tolerance: 0.02    # ground-truth interpolation tolerance, s
  intrinsics: []          # [fx, fy, cx, cy] override

# Training augmentation (sparse-to-dense on NYUv2's 640x480).
augment:
  enabled: true
  resize_height: 250      # first resize to this height (depth frames are 640x480)
  crop_width: 304         # random crop 304x228
  crop_height: 228
  rotation_deg: 5.0       # rotation in [-5, 5] degrees
  min_scale: 1.0          # zoom in [1, 1.5], depth / zoom
  max_scale: 1.5
  flip: true              # horizontal flip with probability 0.5
  brightness: 0.4         # colour jitter factors in [1 - x, 1 + x]
  contrast: 0.4
  saturation: 0.4

net:
  num_bases: 4            # depth bases N
  image_stem: 48          # stem channels of the grey image (early fusion)
  depth_stem: 16          # stem channels of sparse depth (+ validity mask)
  mask_channel: true      # feed the validity mask (sparse > 0) to the depth stem
  input_fill: none        # the paper's input; linear adds the Delaunay fill of the sparse input (RESULTS.md)
  encoder_blocks: [3, 4, 6, 3]          # ResNet-34 basic blocks per stage (stride 16)
  encoder_channels: [64, 128, 256, 512] # ResNet-34 widths
  decoder_channels: [448, 224, 112, 64] # U-Net decoder widths, deepest first
  head_channels: 64       # hidden width of the bases head (confidence head: half)
  confidence_head: true   # predict the confidence map (softplus)
  norm: batch             # batch or group (batch-independent; exact multi-process training)
  image_mean: 0.45        # grey normalization: (grey/255 - mean) / std
  image_std: 0.225
  depth_norm: 10.0        # sparse depth normalization: depth / depth_norm
fit:
  ridge: 1.0e-6           # λ = ridge * trace(BᵀB) / N
  underdetermined: ridge  # K < N: ridge solution ("error" to refuse)
  robust_iterations: 0    # IRLS Huber re-solves (0 = the paper's plain least squares)
  huber_relative: 0.05    # Huber δ = this × the point's depth
loss:
  depth_norm: l1          # L_d norm: l1 or l2
  reduction: mean         # L_d / L_c over valid pixels: mean, sum or norm
  confidence_weight: 2.0  # w_c (paper: 2)
  confidence_w0: 0.1      # w0 in L_c (paper: 0.1)
  confidence_scale: absolute  # the error in L_c: absolute (m, the paper), depth (relative) or batch (÷ the batch median)
  confidence_detach_error: true  # L_c trains only the confidence head
  balance_weight: 0.1     # w_b (paper: 0.1)
  balance_eps: 1.0e-9     # λmin clamp relative to λmax
sparse:
  protocol: fast          # training points: fast, random, mixed or fast_or_random
  fast_points: 125        # network-input points per image (paper: 125)
  random_points: 500      # points of the random protocol
  mixed_points: 500       # FAST + random up to this many (mixed protocol)
  random_share: 0.5       # fast_or_random: share of samples with random points
  fast_threshold: 20      # FAST threshold (lowered to 5 when too few corners)
  min_distance: 8.0       # minimum corner spacing, px
  min_points: 16          # fewer usable points is an error for that image
  noise: true             # the paper's noise: 5 % perturbed depths, 2 px coordinates
  noise_share: 0.05       # share of points with perturbed depth
  noise_depth_min: 0.1    # perturbed depth = d * (1 ± U(min, max))
  noise_depth_max: 0.5
  noise_pixel_sigma: 2.0  # coordinate noise, px
  split: true             # balanced training: disjoint input and fit sets
  fit_points: 125         # points of the fit set (with split)
  fit_includes_input: false  # with split: fit on input ∪ fit set

# The trainer.
train:
  optimizer: adam         # adam or adamw
  learning_rate: 0.001    # after warm-up
  weight_decay: 0.0
  schedule: cosine        # none, step or cosine
  step_epochs: 10         # step schedule: epochs between decays
  gamma: 0.5              # step schedule: decay factor
  warmup_epochs: 0.5      # linear warm-up
  epochs: 20
  batch_size: 8
  workers: 4              # data-loading threads
  seed: 0
  device: cpu             # or cuda:0 with a CUDA LibTorch
  grad_clip: 5.0          # gradient-norm clip (0 = off)
  max_nonfinite: 20       # skipped non-finite steps before training stops
  samples_per_epoch: 0    # 0 = the whole training split
  val_samples: 0          # validation images per epoch (0 = all)
  keep_last: 2            # step checkpoints kept besides best.pt
  max_rejected_share: 0.05  # unusable training images (named in the log) above this share of an epoch: an error
  sample_pictures: 2      # prediction pictures per epoch
  fast_cache: ""          # pre-extracted FAST corners (bbc data extract-fast)
  init: ""                # weights to start from (a checkpoint of the same net; e.g. pre-trained on the randomized stream)

# Evaluation of the trained model (the paper's table).
eval:
  protocol: all           # random, fast or all
  noise: both             # off, on or both
  confidence_threshold: 0.5  # confidence-masked metrics use C > this
  max_images: 0           # 0 = the whole validation split
  seed: 12345             # seed of the evaluation points
  input: real             # the network's sparse input: real, zero or shuffle (an ablation)
  fit_points: input       # fit to the input points (the protocol) or to disjoint ones
  max_rejected_share: 0.05  # unusable images (named in the log) above this share of the split: an error
