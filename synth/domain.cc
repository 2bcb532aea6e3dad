#include "synth/domain.h"

#include <algorithm>
#include <cmath>

#include "common/random.h"

namespace bbc::synth {

void DomainOptions::Visit(OptionsVisitor& v) {
  v.Field("enabled", enabled);
  v.Field("room_length", room_length);
  v.Field("room_width", room_width);
  v.Field("room_height", room_height);
  v.Field("l_shape_share", l_shape_share);
  v.Field("alcove_share", alcove_share);
  v.Field("doorway_share", doorway_share);
  v.Field("sloped_ceiling_share", sloped_ceiling_share);
  v.Field("beam_share", beam_share);
  v.Field("objects", objects);
  v.Field("clutter_share", clutter_share);
  v.Field("clutter_items", clutter_items);
  v.Field("textureless_share", textureless_share);
  v.Field("texture_contrast", texture_contrast);
  v.Field("texture_scale", texture_scale);
  v.Field("lights", lights);
  v.Field("light_power", light_power);
  v.Field("ambient", ambient);
  v.Field("shadows", shadows);
  v.Field("light_radius", light_radius);
  v.Field("focal_scale", focal_scale);
  v.Field("principal_jitter", principal_jitter);
  v.Field("exposure", exposure);
  v.Field("white_balance", white_balance);
  v.Field("image_noise", image_noise);
  v.Field("blur_share", blur_share);
  v.Field("blur_sigma", blur_sigma);
  v.Field("vignetting", vignetting);
  v.Field("jpeg_share", jpeg_share);
  v.Field("jpeg_quality", jpeg_quality);
  v.Field("sensor_share", sensor_share);
  v.Field("edge_hole_px", edge_hole_px);
  v.Field("edge_ratio", edge_ratio);
  v.Field("dark_albedo", dark_albedo);
  v.Field("grazing_cos", grazing_cos);
  v.Field("min_depth", min_depth);
  v.Field("max_depth", max_depth);
  v.Field("quantization", quantization);
  v.Field("depth_noise", depth_noise);
  v.Field("dropout_share", dropout_share);
}

std::string DomainOptions::Validate() const {
  return Validator("")
      .Interval("room_length", room_length, 2.0, 20.0)
      .Interval("room_width", room_width, 2.0, 20.0)
      .Interval("room_height", room_height, 2.2, 6.0)
      .InRange("l_shape_share", l_shape_share, 0.0, 1.0)
      .InRange("alcove_share", alcove_share, 0.0, 1.0)
      .InRange("doorway_share", doorway_share, 0.0, 1.0)
      .InRange("sloped_ceiling_share", sloped_ceiling_share, 0.0, 1.0)
      .InRange("beam_share", beam_share, 0.0, 1.0)
      .Interval("objects", objects, 0, 40)
      .InRange("clutter_share", clutter_share, 0.0, 1.0)
      .Interval("clutter_items", clutter_items, 0, 20)
      .InRange("textureless_share", textureless_share, 0.0, 1.0)
      .Interval("texture_contrast", texture_contrast, 0.0, 1.0)
      .Interval("texture_scale", texture_scale, 0.05, 20.0)
      .Interval("lights", lights, 1, 8)
      .Interval("light_power", light_power, 0.01, 100.0)
      .Interval("ambient", ambient, 0.0, 2.0)
      .Interval("light_radius", light_radius, 0.0, 1.0)
      .Interval("focal_scale", focal_scale, 0.2, 3.0)
      .InRange("principal_jitter", principal_jitter, 0.0, 0.2)
      .Interval("exposure", exposure, 0.05, 20.0)
      .InRange("white_balance", white_balance, 0.0, 0.5)
      .Interval("image_noise", image_noise, 0.0, 50.0)
      .InRange("blur_share", blur_share, 0.0, 1.0)
      .Interval("blur_sigma", blur_sigma, 0.0, 10.0)
      .Interval("vignetting", vignetting, 0.0, 0.95)
      .InRange("jpeg_share", jpeg_share, 0.0, 1.0)
      .Interval("jpeg_quality", jpeg_quality, 5, 100)
      .InRange("sensor_share", sensor_share, 0.0, 1.0)
      .Interval("edge_hole_px", edge_hole_px, 0.0, 10.0)
      .InRange("edge_ratio", edge_ratio, 0.001, 1.0)
      .Interval("dark_albedo", dark_albedo, 0.0, 1.0)
      .Interval("grazing_cos", grazing_cos, 0.0, 1.0)
      .Interval("min_depth", min_depth, 0.0, 5.0)
      .Interval("max_depth", max_depth, 0.5, 100.0)
      .Require(min_depth.size() != 2 || max_depth.size() != 2 || min_depth[1] < max_depth[0], "max_depth",
               max_depth.empty() ? 0.0 : max_depth[0], "must start above min_depth's upper end")
      .Interval("dropout_share", dropout_share, 0.0, 0.5)
      .message();
}

double DrawIn(const std::vector<double>& range, double u01) { return range[0] + (range[1] - range[0]) * u01; }

int DrawIn(const std::vector<int>& range, uint64_t bits) {
  return range[0] + static_cast<int>(bits % static_cast<uint64_t>(range[1] - range[0] + 1));
}

FrameEffects DrawFrameEffects(const DomainOptions& o, uint64_t seed) {
  FrameEffects e;
  Rng rng(HashCombine(seed, 0xeffec7));
  e.exposure = DrawIn(o.exposure, rng.Uniform());
  for (double& g : e.gain) g = 1.0 + o.white_balance * rng.Uniform(-1.0, 1.0);
  e.image_noise = DrawIn(o.image_noise, rng.Uniform());
  e.blur_sigma = rng.Uniform() < o.blur_share ? DrawIn(o.blur_sigma, rng.Uniform()) : 0.0;
  e.vignetting = DrawIn(o.vignetting, rng.Uniform());
  e.jpeg_quality = rng.Uniform() < o.jpeg_share ? DrawIn(o.jpeg_quality, rng.Next()) : 0;
  e.sensor = rng.Uniform() < o.sensor_share;
  e.edge_hole_px = DrawIn(o.edge_hole_px, rng.Uniform());
  e.dark_albedo = DrawIn(o.dark_albedo, rng.Uniform());
  e.grazing_cos = DrawIn(o.grazing_cos, rng.Uniform());
  e.min_depth = DrawIn(o.min_depth, rng.Uniform());
  e.max_depth = DrawIn(o.max_depth, rng.Uniform());
  e.dropout_share = DrawIn(o.dropout_share, rng.Uniform());
  return e;
}

}  // namespace bbc::synth
