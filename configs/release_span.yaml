# The span fine-tune (RESULTS.md, "Bases that leave room"; docs/design.md, "The span loss"):
# the released model (configs/release.yaml, models/bbcnet_randomized_checkpoint.pt) trained on
# for 150 more epochs with the span loss L_s beside the paper's three (loss.span_weight 1) at
# half the learning rate. Everything else is configs/release.yaml. Reproduce with
#   bbc train --config configs/release_span.yaml --out out/span/train
# (resume: add --resume out/span/train).

# The synthetic world the network trains on (synth/; docs/design.md, "The training world").
synth:
  scenes: 8              # bbc synth: rooms to write (the stream renders its own, unbounded)
  frames: 60             # frames per room (30 fps: 2 s of handheld motion)
  width: 240             # image width, pixels (the stream renders at this size; 240x180 -> 160x120 for the network)
  height: 180            # image height, pixels
  seed: 1                # world seed; room i uses a seed derived from (seed, i)
  focal_scale: 0.81      # classic world: fx = fy = focal_scale * width (the domain draws its own)
  fps: 30.0              # trajectory frame rate
  speed: 0.35            # walking speed, m/s
  fast_motion_share: 0.15  # share of frames in fast-motion bursts
  fast_motion_factor: 3.0  # speed-up inside a burst
  shake_deg: 0.8         # hand-shake amplitude, degrees
  image_noise: 1.0       # classic world: sensor noise of the 8-bit image, grey levels (sigma)
  depth_scale: 5000.0    # depth PNG value = metres * depth_scale (TUM's 5000: 0.2 mm steps)
  mesh_tolerance: 0.00025  # chord error of the tessellated GT mesh, metres
  preview_frames: 4      # frames shown in each scene's preview.png
  min_objects: 7         # classic world: furniture pieces per room, at least
  max_objects: 12        # and at most
  format_scale: 0.5      # real-format writers: the dataset's resolution times this (TUM 640x480 -> 320x240)
  val_every: 4           # real-format writers: every 4th scene is held out
  stream_test_frames: 120     # synth-stream: held-out frames (test split) of rooms never trained on
  stream_views_per_room: 2    # synth-stream: frames drawn from each streamed room
  stream_reuse: 4             # synth-stream: uses of each rendered view, each with its own augmentation and points (render ahead: 1.86x the samples/s of 1, BENCHMARKS.md; 1 = every frame a new view)
  stream_pool: 128            # synth-stream: views rendered ahead per pool (a view's uses are this many frames apart)
  # Domain randomization (synth/domain.h): every room, camera and sensor drawn from wide ranges.
  domain:
    enabled: true                  # false = the classic world (box rooms, one camera, exact depth)
    room_length: [3.0, 8.0]        # room size ranges, m
    room_width: [2.6, 6.0]
    room_height: [2.4, 3.4]
    l_shape_share: 0.35            # share of L-shaped rooms (a solid block fills a corner)
    alcove_share: 0.3              # rooms with an alcove framed by two wall piers
    doorway_share: 0.45            # rooms with a doorway into a second room behind
    sloped_ceiling_share: 0.25     # rooms whose ceiling slopes down towards one wall
    beam_share: 0.3                # rooms with beams across the ceiling
    objects: [6, 16]               # furniture pieces (a table with its chairs counts once)
    clutter_share: 0.7             # share of table tops / shelf boards with things on them
    clutter_items: [1, 6]          # books, cups, bottles, boxes, fruit per cluttered surface
    textureless_share: 0.3         # share of large surfaces without texture
    texture_contrast: [0.25, 1.0]  # contrast of a material's two colours
    texture_scale: [0.5, 2.0]      # pattern scale multiplier
    lights: [1, 4]                 # ceiling lights (lamps add their own)
    light_power: [2.5, 8.0]        # total light power of a room
    ambient: [0.06, 0.35]          # ambient light
    shadows: true                  # shadow rays (soft: the light's position jittered per pixel)
    light_radius: [0.02, 0.25]     # light sizes for the soft shadows, m
    focal_scale: [0.70, 0.95]      # stream camera: fx = fy = focal_scale * width (ICL 0.75, NYUv2 0.81, TUM 0.82, ScanNet 0.90)
    principal_jitter: 0.02         # stream camera: principal point offset, share of the size
    exposure: [0.55, 1.6]          # exposure
    white_balance: 0.12            # per-channel gain spread
    image_noise: [0.5, 5.0]        # sensor noise sigma, grey levels
    blur_share: 0.5                # frames with Gaussian blur (defocus, motion)
    blur_sigma: [0.3, 1.4]         # its sigma, px
    vignetting: [0.0, 0.45]        # brightness lost at the corners
    jpeg_share: 0.5                # frames compressed as JPEG
    jpeg_quality: [45, 95]         # their quality
    sensor_share: 0.8              # frames whose depth passes through the Kinect-like sensor model
    edge_hole_px: [0.5, 2.5]       # holes beside depth edges, px
    edge_ratio: 0.06               # relative depth jump that counts as an edge
    dark_albedo: [0.02, 0.07]      # no depth on surfaces darker than this albedo
    grazing_cos: [0.06, 0.2]       # no depth where |cos(normal, ray)| is below this
    min_depth: [0.3, 0.5]          # sensor range, m
    max_depth: [4.0, 9.0]
    quantization: true             # Kinect disparity quantization (1/8 px)
    depth_noise: true              # Kinect axial noise
    dropout_share: [0.0, 0.02]     # random small holes, share of the pixels

# The dataset read for training and validation: the stream of the world above (its test
# split is the validation set). bbc eval / the real formats: see README "Configuration".
data:
  kind: synth-stream      # rooms rendered on the fly in the data-loading threads
  path: ""                # none for the stream
  split: all              # train uses the training stream, validation its held-out rooms (set by the trainer)
  split_file: ""          # nyu-mat only
  test_every: 10          # kinds without their own split
  eval_crop: false        # NYUv2 protocol crop
  association_tolerance: 0.02  # TUM only
  pose_tolerance: 0.02    # TUM/EuRoC only
  intrinsics: []          # override [fx, fy, cx, cy]

# Training augmentation (sparse-to-dense): the stream's 240x180 frames resized to 160x120
# (as sparse-to-dense's 480 -> 250 for NYUv2), zoom, crop. Evaluation and validation resize
# every dataset (the unseen world's and the real 640x480 frames too) to the same 120 px
# height, the training scale, and keep the whole frame.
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
  fill_basis: add         # the first basis = that fill + a learned correction (none = the paper's bases; RESULTS.md)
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
  confidence_w0: 4.5      # w0 in L_c, × the batch's median error: C > 0.5 where |e| < 2 × the median (RESULTS.md)
  confidence_scale: batch # what w0 is relative to: absolute (m, the paper), depth (× D_gt) or batch (× the batch's median |e|)
  confidence_detach_error: true  # L_c trains only the confidence head
  balance_weight: 0.1     # w_b (paper: 0.1)
  balance_eps: 1.0e-9     # λmin clamp relative to λmax
  span_weight: 1.0        # w_s of the span loss L_s (the best fit of the bases to D_gt; 0 = the paper's losses)
  span_ridge: 1.0e-6      # its ridge, relative to trace(BᵀB) / N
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
  learning_rate: 0.001    # after warm-up (half the release's: a fine-tune)
  weight_decay: 0.0
  schedule: cosine        # none, step or cosine
  step_epochs: 10         # step schedule: epochs between decays
  gamma: 0.5              # step schedule: decay factor
  warmup_epochs: 0.5      # linear warm-up
  epochs: 150             # 150 epochs of samples_per_epoch stream frames on top of the release's 240
  batch_size: 8
  workers: 2              # data-loading threads
  seed: 0
  device: cpu             # or cuda:0 with a CUDA LibTorch
  grad_clip: 5.0          # gradient-norm clip (0 = off)
  max_nonfinite: 20       # skipped non-finite steps before training stops
  samples_per_epoch: 360  # frames per epoch (the stream has no end: required); 45 steps of 8
  val_samples: 40         # validation images per epoch
  keep_last: 2            # step checkpoints kept besides best.pt
  max_rejected_share: 0.3   # unusable training images (too few FAST corners on a bare wall: replaced) above this share of an epoch: an error
  sample_pictures: 2      # prediction pictures per epoch
  fast_cache: ""          # pre-extracted FAST corners (bbc data extract-fast)
  init: models/bbcnet_randomized_checkpoint.pt  # the released model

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
