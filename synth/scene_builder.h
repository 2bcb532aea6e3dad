#pragma once

// The scene generator's builder, internal to bbc_synth (not installed): the classic world's
// grammar here and in scene.cc, the randomized world's (synth/domain.h) in scene_domain.cc.

#include <string>

#include "synth/scene.h"

namespace bbc::synth::internal {

inline Eigen::Vector3f RandomColor(Rng& rng, float min_value, float max_value, float saturation) {
  const float value = static_cast<float>(rng.Uniform(min_value, max_value));
  Eigen::Vector3f hue(static_cast<float>(rng.Uniform()), static_cast<float>(rng.Uniform()),
                      static_cast<float>(rng.Uniform()));
  hue /= std::max(hue.maxCoeff(), 1e-3f);
  return (Eigen::Vector3f::Constant(1.0f - saturation) + saturation * hue) * value;
}

class SceneBuilder {
 public:
  SceneBuilder(uint64_t seed, const SceneOptions& options) : rng_(seed), options_(options) {
    scene_.seed = seed;
    scene_.name = "scene_" + std::to_string(seed);
  }

  Scene Build() {
    if (options_.domain.enabled) return BuildRandomized();
    const Eigen::Vector3d size(rng_.Uniform(options_.min_length, options_.max_length),
                               rng_.Uniform(options_.min_width, options_.max_width),
                               rng_.Uniform(options_.min_height, options_.max_height));
    scene_.room_size = size;
    AddRoom();
    AddLights();
    const int objects = rng_.UniformInt(options_.min_objects, options_.max_objects);
    for (int i = 0; i < objects; ++i) AddFurniture();
    const int posters = rng_.UniformInt(options_.min_posters, options_.max_posters);
    for (int i = 0; i < posters; ++i) AddPoster(i);
    return scene_;
  }

 private:
  // --- The randomized world (scene_domain.cc).
  Scene BuildRandomized();
  int DomainMaterial(bool large_surface);
  void AddShell(double beyond);
  void AddPartition(double thickness);
  void AddCornerBlock();
  void AddAlcove();
  void AddSlopedCeiling(double* low_ceiling);
  void AddBeams(double* low_ceiling);
  void AddDomainLights(int count, double power);
  void AddDomainFurniture();
  void AddBackRoomObjects(double beyond);
  // Small objects (books, cups, bottles, boxes, fruit) on the surface z = 0 of T_surface within
  // |x| <= half_x, |y| <= half_y, none taller than max_height; returns the tallest height.
  double AddClutter(const Eigen::Isometry3d& T_surface, double half_x, double half_y, double max_height,
                    const std::string& name);
  void AddThinLegChair(const Eigen::Isometry3d& T, double seat, double height, int material, const std::string& name);
  void AddDomainPoster(int index);
  bool FitsSolids(const Eigen::Vector2d& c, double r) const;
  // Fits() for a piece standing against a wall: its rectangle (half sizes along and away from
  // the wall, turned by yaw) inside the room, its enclosing circle clear of the others.
  bool FitsWall(const Eigen::Vector2d& c, double yaw, double half_along, double half_away) const;
  // Lights added by lamps (their power comes from the room's budget).
  std::vector<Eigen::Vector3d> lamp_lights_;
  // The shell's height (the room_size z is the lowest ceiling: beams, a slope).
  double shell_height_ = 0.0;

  int AddMaterial(TextureKind kind, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                  double scale) {
    Material m;
    m.kind = kind;
    m.color_a = a;
    m.color_b = b;
    m.scale = scale;
    m.seed = rng_.Next();
    scene_.materials.push_back(m);
    return static_cast<int>(scene_.materials.size()) - 1;
  }

  int RandomSurfaceMaterial(bool allow_low_texture) {
    if (options_.domain.enabled) return DomainMaterial(allow_low_texture);
    const int pick = rng_.UniformInt(allow_low_texture ? 0 : 1, 5);
    const Eigen::Vector3f a = RandomColor(rng_, 0.45f, 0.9f, 0.5f);
    const Eigen::Vector3f b = RandomColor(rng_, 0.1f, 0.5f, 0.6f);
    switch (pick) {
      case 0: return AddMaterial(TextureKind::kLowTexture, a, a, 1.0);
      case 1: return AddMaterial(TextureKind::kNoise, a, b, rng_.Uniform(0.05, 0.3));
      case 2: {
        const Eigen::Vector3f light(0.62f, 0.42f, 0.24f), dark(0.36f, 0.2f, 0.1f);
        const float tint = static_cast<float>(rng_.Uniform(0.7, 1.2));
        return AddMaterial(TextureKind::kWood, light * tint, dark * tint, rng_.Uniform(0.02, 0.06));
      }
      case 3: return AddMaterial(TextureKind::kTiles, a, b, rng_.Uniform(0.1, 0.4));
      case 4: return AddMaterial(TextureKind::kChecker, a, b, rng_.Uniform(0.05, 0.2));
      default: return AddMaterial(TextureKind::kNoise, a, b, rng_.Uniform(0.3, 0.8));
    }
  }

  void AddRoom() {
    const Eigen::Vector3d& size = scene_.room_size;
    Shape room;
    room.kind = ShapeKind::kRoom;
    room.name = "room";
    room.T_world_shape = Eigen::Translation3d(size / 2) * Eigen::Isometry3d::Identity();
    room.half_extent = size / 2;
    for (int wall = 0; wall < 4; ++wall) {
      // One wall in three is deliberately low-texture (the hard case for FAST and the net).
      room.material[wall] = rng_.Uniform() < 0.35
                                ? AddMaterial(TextureKind::kLowTexture,
                                              RandomColor(rng_, 0.6f, 0.9f, 0.15f),
                                              Eigen::Vector3f::Zero(), 1.0)
                                : RandomSurfaceMaterial(false);
    }
    const Eigen::Vector3f floor_a = RandomColor(rng_, 0.4f, 0.8f, 0.4f);
    const Eigen::Vector3f floor_b = RandomColor(rng_, 0.1f, 0.4f, 0.4f);
    room.material[4] = rng_.Uniform() < 0.5
                           ? AddMaterial(TextureKind::kWood, {0.6f, 0.4f, 0.22f},
                                         {0.33f, 0.19f, 0.1f}, rng_.Uniform(0.03, 0.08))
                           : AddMaterial(TextureKind::kTiles, floor_a, floor_b,
                                         rng_.Uniform(0.3, 0.6));
    room.material[5] = AddMaterial(TextureKind::kLowTexture, {0.85f, 0.85f, 0.83f},
                                   Eigen::Vector3f::Zero(), 1.0);
    scene_.shapes.push_back(room);
  }

  void AddLights() {
    const Eigen::Vector3d& size = scene_.room_size;
    const int count = rng_.UniformInt(2, 3);
    for (int i = 0; i < count; ++i) {
      PointLight light;
      light.position = {rng_.Uniform(0.2, 0.8) * size.x(), rng_.Uniform(0.2, 0.8) * size.y(),
                        size.z() - 0.25};
      const float power = static_cast<float>(rng_.Uniform(3.0, 5.5) / count);
      light.intensity = Eigen::Vector3f(1.0f, static_cast<float>(rng_.Uniform(0.9, 1.0)),
                                        static_cast<float>(rng_.Uniform(0.8, 1.0))) *
                        power;
      scene_.lights.push_back(light);
    }
  }

  // Whether a footprint fits: inside the room, clear of the others and of the camera's
  // reserved centre disc.
  bool Fits(const Eigen::Vector2d& c, double r) const {
    const Eigen::Vector3d& size = scene_.room_size;
    if (c.x() - r < 0.02 || c.y() - r < 0.02 || c.x() + r > size.x() - 0.02 ||
        c.y() + r > size.y() - 0.02) {
      return false;
    }
    if ((c - size.head<2>() / 2).norm() < r + 0.8) return false;
    for (const Footprint& f : scene_.footprints) {
      if ((c - f.center).norm() < r + f.radius + 0.05) return false;
    }
    return FitsSolids(c, r);
  }

  static Eigen::Isometry3d Place(const Eigen::Vector3d& center, double yaw) {
    return Eigen::Translation3d(center) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  }

  void AddShape(ShapeKind kind, const Eigen::Isometry3d& T, const Eigen::Vector3d& half,
                int material, const std::string& name) {
    Shape s;
    s.kind = kind;
    s.T_world_shape = T;
    s.half_extent = half;
    s.material.fill(material);
    s.name = name;
    scene_.shapes.push_back(s);
  }

  // A random point along wall `wall` (0: y = 0, 1: x = L, 2: y = W, 3: x = 0), `inset` from
  // it, and the yaw that turns local +y away from the wall.
  void WallFrame(int wall, double along, double inset, Eigen::Vector2d* c, double* yaw) const {
    const Eigen::Vector3d& size = scene_.room_size;
    switch (wall) {
      case 0: *c = {along * size.x(), inset}; *yaw = 0.0; break;
      case 1: *c = {size.x() - inset, along * size.y()}; *yaw = M_PI / 2; break;
      case 2: *c = {along * size.x(), size.y() - inset}; *yaw = M_PI; break;
      default: *c = {inset, along * size.y()}; *yaw = -M_PI / 2; break;
    }
  }

  void AddFurniture() { AddFurnitureOfKind(rng_.UniformInt(0, 6)); }

  // The classic world's furniture: 0 shelf, 1 table, 2 chair, 3 crates, 4 column, 5 ball, 6 board.
  void AddFurnitureOfKind(int kind) {
    const Eigen::Vector3d& size = scene_.room_size;
    const int id = static_cast<int>(scene_.footprints.size());
    for (int attempt = 0; attempt < 60; ++attempt) {
      Eigen::Vector2d c;
      double yaw = rng_.Uniform(0, M_PI);
      switch (kind) {
        case 0: {  // shelf / cabinet against a wall
          const double w = rng_.Uniform(0.6, 1.6), d = rng_.Uniform(0.3, 0.5);
          const double h = rng_.Uniform(0.9, std::min(2.1, size.z() - 0.3));
          WallFrame(rng_.UniformInt(0, 3), rng_.Uniform(0.15, 0.85), d / 2 + 0.01, &c, &yaw);
          const double r = 0.5 * std::hypot(w, d);
          if (!Fits(c, r)) continue;
          AddShape(ShapeKind::kBox, Place({c.x(), c.y(), h / 2}, yaw), {w / 2, d / 2, h / 2},
                   RandomSurfaceMaterial(true), "shelf_" + std::to_string(id));
          scene_.footprints.push_back({c, r, h});
          return;
        }
        case 1: {  // table: top and four legs, sometimes something on it
          const double w = rng_.Uniform(0.8, 1.6), d = rng_.Uniform(0.6, 1.0);
          const double h = rng_.Uniform(0.7, 0.78), leg = rng_.Uniform(0.025, 0.04);
          c = {rng_.Uniform(0.5, size.x() - 0.5), rng_.Uniform(0.5, size.y() - 0.5)};
          const double r = 0.5 * std::hypot(w, d);
          if (!Fits(c, r)) continue;
          const int material = RandomSurfaceMaterial(false);
          const std::string name = "table_" + std::to_string(id);
          AddShape(ShapeKind::kBox, Place({c.x(), c.y(), h - 0.02}, yaw), {w / 2, d / 2, 0.02},
                   material, name + "_top");
          const int leg_material = RandomSurfaceMaterial(true);
          for (int k = 0; k < 4; ++k) {
            const Eigen::Vector3d corner((k & 1 ? 1 : -1) * (w / 2 - 0.06),
                                         (k & 2 ? 1 : -1) * (d / 2 - 0.06), 0.0);
            const Eigen::Vector3d at = Place({c.x(), c.y(), 0}, yaw) * corner;
            AddShape(ShapeKind::kCylinder, Place({at.x(), at.y(), (h - 0.04) / 2}, 0),
                     {leg, leg, (h - 0.04) / 2}, leg_material, name + "_leg" + std::to_string(k));
          }
          double top = h;
          if (rng_.Uniform() < 0.6) {
            const double ball = rng_.Uniform(0.08, 0.18);
            AddShape(ShapeKind::kSphere, Place({c.x(), c.y(), h + ball}, 0), {ball, ball, ball},
                     RandomSurfaceMaterial(false), name + "_ball");
            top = h + 2 * ball;
          }
          scene_.footprints.push_back({c, r, top});
          return;
        }
        case 2: {  // chair: seat block and back rest
          const double s = rng_.Uniform(0.4, 0.5), h = rng_.Uniform(0.42, 0.48);
          c = {rng_.Uniform(0.4, size.x() - 0.4), rng_.Uniform(0.4, size.y() - 0.4)};
          const double r = 0.75 * s;
          if (!Fits(c, r)) continue;
          const int material = RandomSurfaceMaterial(true);
          const Eigen::Isometry3d T = Place({c.x(), c.y(), 0}, yaw);
          AddShape(ShapeKind::kBox, T * Eigen::Translation3d(0, 0, h / 2), {s / 2, s / 2, h / 2},
                   material, "chair_" + std::to_string(id) + "_seat");
          AddShape(ShapeKind::kBox, T * Eigen::Translation3d(0, s / 2 - 0.03, h + 0.25),
                   {s / 2, 0.03, 0.25}, material, "chair_" + std::to_string(id) + "_back");
          scene_.footprints.push_back({c, r, h + 0.5});
          return;
        }
        case 3: {  // crates, sometimes stacked, at any yaw
          const Eigen::Vector3d half(rng_.Uniform(0.15, 0.4), rng_.Uniform(0.15, 0.4),
                                     rng_.Uniform(0.15, 0.4));
          c = {rng_.Uniform(0.4, size.x() - 0.4), rng_.Uniform(0.4, size.y() - 0.4)};
          const double r = half.head<2>().norm();
          if (!Fits(c, r)) continue;
          AddShape(ShapeKind::kBox, Place({c.x(), c.y(), half.z()}, yaw), half,
                   RandomSurfaceMaterial(false), "crate_" + std::to_string(id));
          double top = 2 * half.z();
          if (rng_.Uniform() < 0.4) {
            const Eigen::Vector3d upper = half * rng_.Uniform(0.5, 0.9);
            AddShape(ShapeKind::kBox, Place({c.x(), c.y(), top + upper.z()}, yaw + rng_.Uniform(-0.6, 0.6)),
                     upper, RandomSurfaceMaterial(false), "crate_" + std::to_string(id) + "_top");
            top += 2 * upper.z();
          }
          scene_.footprints.push_back({c, r, top});
          return;
        }
        case 4: {  // column / bin
          const double r = rng_.Uniform(0.1, 0.35), h = rng_.Uniform(0.3, 1.3);
          c = {rng_.Uniform(0.4, size.x() - 0.4), rng_.Uniform(0.4, size.y() - 0.4)};
          if (!Fits(c, r)) continue;
          AddShape(ShapeKind::kCylinder, Place({c.x(), c.y(), h / 2}, yaw), {r, r, h / 2},
                   RandomSurfaceMaterial(true), "cylinder_" + std::to_string(id));
          scene_.footprints.push_back({c, r, h});
          return;
        }
        case 5: {  // ball on the floor
          const double r = rng_.Uniform(0.12, 0.4);
          c = {rng_.Uniform(0.4, size.x() - 0.4), rng_.Uniform(0.4, size.y() - 0.4)};
          if (!Fits(c, r)) continue;
          AddShape(ShapeKind::kSphere, Place({c.x(), c.y(), r}, yaw), {r, r, r},
                   RandomSurfaceMaterial(false), "sphere_" + std::to_string(id));
          scene_.footprints.push_back({c, r, 2 * r});
          return;
        }
        default: {  // slanted board leaning against a wall
          const double w = rng_.Uniform(0.5, 1.0), len = rng_.Uniform(1.0, std::min(1.8, size.z() - 0.4));
          const double tilt = rng_.Uniform(60.0, 78.0) * M_PI / 180.0;  // from the floor
          const double reach = len * std::cos(tilt);
          WallFrame(rng_.UniformInt(0, 3), rng_.Uniform(0.15, 0.85), reach / 2 + 0.01, &c, &yaw);
          const double r = 0.5 * std::max(w, reach) + 0.05;
          if (!Fits(c, r)) continue;
          // Local x along the wall, local y up the board towards the wall, z its normal.
          const Eigen::Isometry3d T = Place({c.x(), c.y(), len * std::sin(tilt) / 2}, yaw) *
                                      Eigen::AngleAxisd(M_PI / 2 - tilt, Eigen::Vector3d::UnitX()) *
                                      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX());
          AddShape(ShapeKind::kQuad, T, {w / 2, len / 2, 0}, RandomSurfaceMaterial(false),
                   "board_" + std::to_string(id));
          scene_.footprints.push_back({c, r, len * std::sin(tilt)});
          return;
        }
      }
    }
  }

  // The frame of poster `index` of height h on a random wall: its centre drawn along the wall
  // in [along_lo, along_hi] and between `bottom` + h/2 and `top_margin` + h/2 under the
  // ceiling; the quad's normal (local z) points into the room, the wall frame's +y.
  Eigen::Isometry3d PosterFrame(int index, double h, double along_lo, double along_hi, double bottom,
                                double top_margin) {
    Eigen::Vector2d c;
    double yaw;
    WallFrame(rng_.UniformInt(0, 3), rng_.Uniform(along_lo, along_hi), 0.004 + 0.002 * index, &c, &yaw);
    const double z = rng_.Uniform(bottom + h / 2, std::max(bottom + h / 2, scene_.room_size.z() - top_margin - h / 2));
    return Place({c.x(), c.y(), z}, yaw) * Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX());
  }

  void AddPoster(int index) {
    const double w = rng_.Uniform(0.4, 1.2), h = rng_.Uniform(0.3, 0.9);
    const Eigen::Isometry3d T = PosterFrame(index, h, 0.2, 0.8, 1.0, 0.3);
    const int material = AddMaterial(TextureKind::kPoster, Eigen::Vector3f::Ones(),
                                     Eigen::Vector3f::Zero(), rng_.Uniform(0.12, 0.3));
    AddShape(ShapeKind::kQuad, T, {w / 2, h / 2, 0}, material, "poster_" + std::to_string(index));
  }

  Rng rng_;
  const SceneOptions& options_;
  Scene scene_;
};

}  // namespace bbc::synth::internal
