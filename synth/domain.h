#pragma once

// Domain randomization of the synthetic world (docs/design.md, "The training world"): every
// room, camera and sensor is drawn from wide distributions so that a network trained on it
// transfers to rooms, cameras and depth sensors it never saw. Off (`enabled: false`) the
// world is the classic one (box rooms, one camera, exact depth) and nothing here applies.
//
// Three groups, applied at three places:
//   - the scene (room shapes, furniture families, clutter, materials, lights, shadows):
//     GenerateScene (synth/scene.h), so every writer and the stream see the same rooms;
//   - the camera (intrinsics range, exposure, white balance, noise, blur, vignetting, JPEG):
//     the image a frame's camera makes (ApplyCameraEffects, synth/sensor.h); the intrinsics
//     range only where a frame chooses its camera (the stream: data.kind synth-stream), the
//     dataset formats keep their sensor's camera;
//   - the depth sensor (Kinect-like holes at depth edges, on dark and grazing surfaces, out
//     of range, disparity quantization, axial noise): ApplyDepthSensor (synth/sensor.h).
//
// Ranges are [min, max] pairs; every draw is a function of a seed.

#include <string>
#include <vector>

#include "common/options.h"

namespace bbc::synth {

struct DomainOptions {
  // Draw rooms, cameras and sensors from the distributions below (false = the classic world).
  bool enabled = false;

  // --- Rooms. Shares are probabilities per room.
  // Room length (x), width (y), height (z), metres.
  std::vector<double> room_length{3.0, 8.0};
  std::vector<double> room_width{2.6, 6.0};
  std::vector<double> room_height{2.4, 3.4};
  // An L-shaped room (a solid block fills one corner).
  double l_shape_share = 0.35;
  // Alcoves: a wall recess framed by two solid wall blocks.
  double alcove_share = 0.3;
  // A doorway in one wall into a second room behind it.
  double doorway_share = 0.45;
  // A ceiling sloping down towards one wall.
  double sloped_ceiling_share = 0.25;
  // Beams across the ceiling.
  double beam_share = 0.3;
  // Furniture pieces per room (a table with its chairs and clutter counts once).
  std::vector<int> objects{6, 16};
  // Share of supporting surfaces (table tops, shelf boards) that carry clutter, and the items
  // on one.
  double clutter_share = 0.7;
  std::vector<int> clutter_items{1, 6};

  // --- Materials.
  // Share of large surfaces (walls, furniture) without texture.
  double textureless_share = 0.3;
  // Contrast of a texture's two colours, 0 = flat, 1 = as drawn.
  std::vector<double> texture_contrast{0.25, 1.0};
  // Pattern scale multiplier (the unit of each material family is multiplied by this).
  std::vector<double> texture_scale{0.5, 2.0};

  // --- Lights.
  std::vector<int> lights{1, 4};
  // Total point-light power of a room (linear RGB at 1 m).
  std::vector<double> light_power{2.5, 8.0};
  std::vector<double> ambient{0.06, 0.35};
  // Shadow rays to every light, with the light's position jittered per pixel over its radius
  // (soft shadows) in [min, max] metres.
  bool shadows = true;
  std::vector<double> light_radius{0.02, 0.25};

  // --- Camera (the image).
  // fx = fy = focal_scale × width (NYUv2 0.81, TUM 0.82, ICL-NUIM 0.75, ScanNet depth 0.90).
  std::vector<double> focal_scale{0.70, 0.95};
  // Principal point offset from the centre, as a share of the width / height.
  double principal_jitter = 0.02;
  // Camera height above the floor range and the look-down angle offset are the path's own.
  std::vector<double> exposure{0.55, 1.6};
  // Per-channel gain spread (white balance), ± this.
  double white_balance = 0.12;
  // Sensor noise σ, grey levels.
  std::vector<double> image_noise{0.5, 5.0};
  // Gaussian blur σ in pixels (defocus / motion), applied to a share of the frames.
  double blur_share = 0.5;
  std::vector<double> blur_sigma{0.3, 1.4};
  // Vignetting: brightness falls by this share at the image corners.
  std::vector<double> vignetting{0.0, 0.45};
  // JPEG compression of a share of the frames, quality range.
  double jpeg_share = 0.5;
  std::vector<int> jpeg_quality{45, 95};

  // --- Depth sensor (what a real dataset's ground truth is).
  // Share of frames whose depth passes through the sensor model (the rest are exact).
  double sensor_share = 0.8;
  // Holes beside depth edges: the farther pixels within this many pixels of a jump.
  std::vector<double> edge_hole_px{0.5, 2.5};
  // Relative depth jump that counts as an edge.
  double edge_ratio = 0.06;
  // No return from surfaces darker than this albedo (luminance), per frame in the range.
  std::vector<double> dark_albedo{0.02, 0.07};
  // No return where |cos| between the surface normal and the ray is below this.
  std::vector<double> grazing_cos{0.06, 0.2};
  // Valid depth range, metres.
  std::vector<double> min_depth{0.3, 0.5};
  std::vector<double> max_depth{4.0, 9.0};
  // Kinect-like disparity quantization (1/8 px at focal × baseline = 43.5 px·m of a 640 px
  // image) and axial noise σ(z) = 0.0012 + 0.0019 (z − 0.4)² m (Nguyen et al., 2012).
  bool quantization = true;
  bool depth_noise = true;
  // Random small dropouts, share of the pixels.
  std::vector<double> dropout_share{0.0, 0.02};

  void Visit(OptionsVisitor& v);
  // "" when valid, else e.g. "focal_scale = [0.9, 0.7]: must be [min, max] with …" (keys
  // bare, the holder adds "synth.domain.": common/options.h).
  std::string Validate() const;
};

// One frame's draws of the camera and sensor groups (a function of the seed).
struct FrameEffects {
  double exposure = 1.0;
  double gain[3] = {1.0, 1.0, 1.0};  // B, G, R
  double image_noise = 1.0;
  double blur_sigma = 0.0;  // 0 = none
  double vignetting = 0.0;
  int jpeg_quality = 0;  // 0 = none
  bool sensor = false;   // the depth passes through the sensor model
  double edge_hole_px = 0.0;
  double dark_albedo = 0.0;
  double grazing_cos = 0.0;
  double min_depth = 0.0, max_depth = 0.0;
  double dropout_share = 0.0;
};
FrameEffects DrawFrameEffects(const DomainOptions& options, uint64_t seed);

// A uniform draw in the range [v[0], v[1]].
double DrawIn(const std::vector<double>& range, double u01);
int DrawIn(const std::vector<int>& range, uint64_t bits);

}  // namespace bbc::synth
