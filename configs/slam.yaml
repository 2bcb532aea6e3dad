# The SLAM integration demo (bbc slam; slam_app/pipeline.h, docs/design.md "SLAM integration").
# Every key is listed with its meaning; override any with --set slam.section.key=value.
slam:
  # The bundled front end (frontend/odometry.h).
  frontend:
    mode: rgbd              # rgbd (map points from the sensor depth), mono (two-view initialization, free scale) or gt-pose (ground-truth poses, triangulated points)
    tracker:
      max_features: 300     # tracks kept at once
      min_distance: 8.0     # new corners keep this distance from every track, px
      fast_threshold: 8     # FAST threshold (lowered when too few corners; 20 lost tracking often on the synthetic rooms)
      klt_window: 21        # KLT window side, px
      klt_levels: 3         # KLT pyramid levels
      max_forward_backward_px: 1.0  # forward-backward check
      border: 8             # tracks this close to the border are dropped, px
    min_inliers: 20         # fewer PnP inliers (or tracks) than this: tracking lost
    max_init_frames: 30     # tracking starts at the first frame with min_inliers usable corners, among these many
    dense_fallback: true    # rgbd: a frame the features cannot track is aligned densely (RGB-D odometry) to the previous one
    ransac_px: 2.0          # RANSAC reprojection threshold, px
    keyframe_translation: 0.08   # a keyframe after this much motion, m
    keyframe_rotation_deg: 8.0   # or this much rotation
    keyframe_tracked_ratio: 0.6  # or when fewer map points than this share of the last keyframe's are tracked
    keyframe_max_gap: 10    # or after this many frames
    min_depth: 0.1          # map points outside [min_depth, max_depth] are not made, m
    max_depth: 10.0
    depth_edge_ratio: 1.05  # rgbd: no point where the 3x3 sensor depth has a hole or spans more than this ratio
    min_parallax_deg: 3.0   # gt-pose and mono: least parallax of a triangulation
    realign_px: 3.0         # every frame's tracks re-tracked in one step from the last keyframe's image, moving at most this far, px (0 = off: the frame-to-frame chain drifts)
    mono_init_parallax_deg: 6.0  # mono: least median parallax of the initialization (smaller: bas-relief maps)
    mono_scene_depth: 2.5   # mono: the initial points' median depth (sets the free scale), m
    local_ba_window: 5      # mono: local bundle adjustment over this many keyframes (0 = off)
    local_ba_iterations: 10 # mono: its iterations
  # The depth-weight optimizer (slam/optimizer.h; paper §4).
  optimizer:
    window: 8               # keyframes in the LBA window
    relative_sigma: 0.3     # relative depth residual sigma, m (0.05 outweighs the map points: docs/design.md)
    sparse_sigma: 0.05      # sparse depth residual sigma, m
    reprojection_sigma_px: 0.15 # GBA reprojection sigma, network px (about the re-tracked tracks' error; 1.0: GBA's poses follow the network's depth errors; docs/design.md)
    prior_information: 1.0  # prior on every solved weight block
    robust_loss: huber      # huber, cauchy or none
    huber_delta: 2.0        # robust loss scale, in sigmas
    min_confidence: 0.5     # confidence masking of the outputs, the fit points, the sparse factors and the relative factors of GBA (the paper's)
    lba_min_confidence: 0.0 # LBA's relative factors' pixels need this confidence (-1: min_confidence; 0.5 took 0-16 % of the bases' room in gt-pose, 0 took up to 60 %: docs/design.md, "The bases' room")
    relative_gate: 0.3      # relative factors with larger residuals are not made, m (GBA, marginalization, a host's problem)
    lba_relative_gate: 1.0  # the same for LBA's, whose poses are constant (0.3 dropped the views' real disagreements where the network is unsure: docs/design.md, "The bases' room")
    gba_weight_pass: true   # after GBA, the window's weights solved again with LBA's rows and GBA's poses held (GBA's own rows stay confident)
    max_cell_depth_ratio: 1.05  # depth-edge test of a relative factor's bilinear cell
    min_overlap: 0.2        # least overlap of a keyframe pair for relative factors
    overlap_probes: 64      # samples that estimate the overlap
    max_neighbours: 2       # relative factors to this many best neighbours (0 = all; 2 halves LBA's cost, same results: docs/design.md)
    scale_anchor_sigma: 0.0 # GBA scale anchor (0 = off)
    scale_anchor_keyframes: 2
    point_prior_sigma: 0.05 # GBA prior on each map point's front-end position, m
    sensor_depth_sigma: 0.0015 # rgbd: GBA sensor depth factor per map-point view, sigma at 1 m (x depth^2, a Kinect's axial noise), m (0 = none)
    max_iterations: 10      # per solve
    num_threads: 1          # Ceres threads
    function_tolerance: 1.0e-6
    lba_solver: dense       # dense or ceres
    marginalize: true       # marginalize keyframes leaving the window, GBA then solves the last window (memory flat); false: drop them from LBA, keep every keyframe and run the batch GBA over all at the end (better trajectories on most measured sequences, ~0.6 MB a keyframe: docs/design.md)
    max_prior_points: 48    # map points the marginal prior keeps
  # Samples of the relative depth factors per keyframe (slam/pixel_selection.h).
  pixels:
    target_count: 500       # wanted samples
    block_size: 32          # gradient-threshold blocks, px
    threshold_offset: 7.0   # threshold over the block's median gradient, grey levels
    pyramid_levels: 3
    level_threshold_factor: 0.75
    border: 4
    min_confidence: 0.0     # samples need at least this confidence (0: the relative factors also where the network is unsure)
  # TSDF fusion of the final depths (mesh/tsdf_fusion.cc: 7 bytes a voxel; marching cubes on Open3D's tables).
  fusion:
    voxel_size: 0.02        # m
    truncation: 0.08        # m
    max_depth: 6.0          # depths beyond are not fused, m
    block_voxels: 8         # voxels per block side (4, 8, 16 or 32)
    weighting: support      # threshold: confident pixels only; confidence: every pixel weighted by min(C, 1); support: confident pixels weight 1, the others min(C, 1) x exp(-d^2 / 2 support_px^2), d the distance to the nearest map point the fit used
    min_weight: 0.05        # with confidence or support weighting, pixels below this weight are not fused
    support_px: 8.0         # support weighting's fall-off, network pixels
  min_sparse_points: 16     # keyframes with fewer map-point depths get no dense depth
  global_ba: true           # GBA (poses, weights, map points) at the end (not in gt-pose)
  mono_point_prior_sigma: 0.01  # mono: GBA's map-point prior sigma (map units) instead of optimizer.point_prior_sigma (docs/design.md)
  inference_queue: 4        # keyframes that may wait for the network (a full queue blocks the tracker)
  local_ba: true            # our LBA after each keyframe's fit (a host SLAM may put the factors in its own BA instead)
  max_frames: 0             # frames read (0 = all)
  report_keyframes: 6       # keyframes in the report's strip
  mesh_threshold: 0.05      # mesh F-score threshold, m (NICE-SLAM: 5 cm)
  mesh_samples: 100000      # points sampled per mesh for its metrics
