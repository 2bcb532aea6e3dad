# The classic world's demo recipe (bbc demo before domain randomization; RESULTS.md's first study,
# scripts/results.sh and scripts/recipe_path.sh): render the classic synthetic world (box rooms,
# one camera, exact depth) in the sparse-to-dense NYUv2 h5 layout, train the tiny BBC-Net on
# it, evaluate it on the held-out scenes. configs/demo.yaml is the randomized world's recipe.
# Every key is listed with its meaning; override any with --set section.key=value.

# The synthetic indoor world (data/synth_*; docs/formats.md).
synth:
  scenes: 8              # rooms to generate (every 4th is held out for validation)
  frames: 60             # frames per room (30 fps: 2 s of handheld motion)
  width: 320             # image width, pixels
  height: 240            # image height, pixels
  seed: 1                # dataset seed; scene i uses a seed derived from (seed, i)
  focal_scale: 0.81      # fx = fy = focal_scale * width (NYUv2's Kinect ≈ 0.81)
  fps: 30.0              # trajectory frame rate
  speed: 0.35            # walking speed, m/s
  fast_motion_share: 0.15  # share of frames in fast-motion bursts
  fast_motion_factor: 3.0  # speed-up inside a burst
  shake_deg: 0.8         # hand-shake amplitude, degrees
  image_noise: 1.0       # sensor noise of the 8-bit image, grey levels (sigma)
  depth_scale: 5000.0    # depth PNG value = metres * depth_scale (TUM's 5000: 0.2 mm steps)
  mesh_tolerance: 0.00025  # chord error of the tessellated GT mesh, metres
  preview_frames: 4      # frames shown in each scene's preview.png
  min_objects: 7         # furniture pieces per room, at least
  max_objects: 12        # and at most
  format_scale: 0.5      # real-format writers: NYUv2's 640x480 times this (320x240)
  val_every: 4           # every 4th scene goes to val/official

# The dataset read for training and validation (bbc demo points path at its own output).
data:
  kind: nyu-h5            # the sparse-to-dense tree written above
  path: out/classic/synth # the nyu-h5 tree written by: bbc synth --format nyu-h5 --config configs/classic.yaml
  split: all              # train uses train/, validation val/ (set by the trainer)
  split_file: ""          # nyu-mat only
  test_every: 10          # kinds without their own split
  eval_crop: false        # NYUv2 protocol crop (the demo trains at 320x240 scale)
  association_tolerance: 0.02  # TUM only
  pose_tolerance: 0.02    # TUM/EuRoC only
  intrinsics: []          # override [fx, fy, cx, cy]

# Training augmentation (sparse-to-dense), scaled to the demo's 320x240 images: ×0.5 to
# 160x120 (as sparse-to-dense's 480 -> 250 for NYUv2), zoom, crop. Evaluation and validation
# resize to the same 120 px height (the training scale) and keep the whole frame.
augment:
  enabled: true
  resize_height: 120      # first resize to this height (and the evaluation scale)
  crop_width: 160         # random crop (multiple of the network stride 16)
  crop_height: 112
  rotation_deg: 5.0
  min_scale: 1.0          # zoom in [1, 1.5], depth / zoom
  max_scale: 1.5
  flip: true
  brightness: 0.4         # colour jitter
  contrast: 0.4
  saturation: 0.4

net:
  num_bases: 4            # depth bases N
  image_stem: 12          # stem channels of the grey image
  depth_stem: 4           # stem channels of sparse depth (+ validity mask)
  mask_channel: true      # feed the validity mask (sparse > 0) to the depth stem
  input_fill: linear      # + the linear (Delaunay) fill of the sparse input (none = the paper's input)
  encoder_blocks: [1, 1, 1, 1]        # basic blocks per encoder stage (network stride 16)
  encoder_channels: [24, 48, 96, 128] # encoder stage widths
  decoder_channels: [96, 48, 24, 16]  # decoder stage widths, deepest first
  head_channels: 16       # hidden width of the bases head (confidence head: half)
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
  split: false            # balanced training (disjoint input and fit sets) hurts here: RESULTS.md
  fit_points: 125         # points of the fit set (with split)
  fit_includes_input: false  # with split: fit on input ∪ fit set

# The trainer.
train:
  optimizer: adam         # adam or adamw
  learning_rate: 0.002    # after warm-up
  weight_decay: 0.0
  schedule: cosine        # none, step or cosine
  step_epochs: 10         # step schedule: epochs between decays
  gamma: 0.5              # step schedule: decay factor
  warmup_epochs: 0.5      # linear warm-up
  epochs: 25              # 25 × 45 = 1125 steps on the demo's 360 training frames
  batch_size: 8
  workers: 2              # data-loading threads
  seed: 0
  device: cpu             # or cuda:0 with a CUDA LibTorch
  grad_clip: 5.0          # gradient-norm clip (0 = off)
  max_nonfinite: 20       # skipped non-finite steps before training stops
  samples_per_epoch: 0    # 0 = the whole training split
  val_samples: 40         # validation images per epoch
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
