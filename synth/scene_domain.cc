// The randomized world's scene grammar (synth/domain.h; docs/design.md, "The training
// world"): rooms beyond boxes, furniture families with thin parts, clutter, many material
// families, lamps and soft shadows. Only the primitives of synth/scene.h are used, so the
// renderer, the GT mesh and every dataset writer serve this world unchanged.

#include <algorithm>
#include <cmath>

#include "synth/scene_builder.h"

namespace bbc::synth::internal {
namespace {

Eigen::Isometry3d Translate(double x, double y, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, z));
}

// An axis-aligned box shape from its corners.
Eigen::Isometry3d BoxFrame(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  return Eigen::Isometry3d(Eigen::Translation3d((lo + hi) / 2));
}

}  // namespace

int SceneBuilder::DomainMaterial(bool large_surface) {
  const DomainOptions& d = options_.domain;
  const double contrast = DrawIn(d.texture_contrast, rng_.Uniform());
  const double scale = DrawIn(d.texture_scale, rng_.Uniform());
  // Albedos down to 0.03 (dark surfaces are where a structured-light sensor loses depth).
  const Eigen::Vector3f a = RandomColor(rng_, 0.08f, 0.92f, static_cast<float>(rng_.Uniform(0.0, 0.8)));
  const Eigen::Vector3f b0 = RandomColor(rng_, 0.03f, 0.6f, static_cast<float>(rng_.Uniform(0.0, 0.8)));
  const Eigen::Vector3f b = a + static_cast<float>(contrast) * (b0 - a);
  if (large_surface && rng_.Uniform() < d.textureless_share) {
    return rng_.Uniform() < 0.5 ? AddMaterial(TextureKind::kLowTexture, a, a, 1.0)
                                : AddMaterial(TextureKind::kPlaster, a, a + 0.3f * (b0 - a), 0.05 * scale);
  }
  switch (rng_.UniformInt(0, 9)) {
    case 0: return AddMaterial(TextureKind::kNoise, a, b, rng_.Uniform(0.03, 0.4) * scale);
    case 1: {
      const Eigen::Vector3f light(0.62f, 0.42f, 0.24f), dark(0.36f, 0.2f, 0.1f);
      const float tint = static_cast<float>(rng_.Uniform(0.4, 1.3));
      return AddMaterial(TextureKind::kWood, light * tint, (light + static_cast<float>(contrast) * (dark - light)) * tint,
                         rng_.Uniform(0.015, 0.07) * scale);
    }
    case 2: return AddMaterial(TextureKind::kTiles, a, b, rng_.Uniform(0.08, 0.5) * scale);
    case 3: return AddMaterial(TextureKind::kChecker, a, b, rng_.Uniform(0.03, 0.25) * scale);
    case 4: return AddMaterial(TextureKind::kFabric, a, b, rng_.Uniform(0.002, 0.012) * scale);
    case 5: return AddMaterial(TextureKind::kPlaster, a, b, rng_.Uniform(0.02, 0.2) * scale);
    case 6: return AddMaterial(TextureKind::kCarpet, a, b, rng_.Uniform(0.002, 0.008) * scale);
    case 7: return AddMaterial(TextureKind::kPhoto, a, b, rng_.Uniform(0.05, 0.5) * scale);
    case 8: return AddMaterial(TextureKind::kBrick, a, b, rng_.Uniform(0.15, 0.3) * scale);
    default: return AddMaterial(TextureKind::kLowTexture, a, a, 1.0);
  }
}

bool SceneBuilder::FitsSolids(const Eigen::Vector2d& c, double r) const {
  for (const Eigen::AlignedBox3d& box : scene_.solids) {
    const Eigen::AlignedBox2d footprint(box.min().head<2>(), box.max().head<2>());
    if (footprint.exteriorDistance(c) < r + 0.05) return false;
  }
  return true;
}

bool SceneBuilder::FitsWall(const Eigen::Vector2d& c, double yaw, double half_along, double half_away) const {
  const Eigen::Vector3d& size = scene_.room_size;
  const Eigen::Rotation2Dd R(yaw);
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d corner = c + R * Eigen::Vector2d((k & 1 ? 1 : -1) * half_along, (k & 2 ? 1 : -1) * half_away);
    if (corner.x() < 0.003 || corner.y() < 0.003 || corner.x() > size.x() - 0.003 || corner.y() > size.y() - 0.003) {
      return false;
    }
  }
  const double r = std::hypot(half_along, half_away);
  if ((c - size.head<2>() / 2).norm() < r + 0.8) return false;
  for (const Footprint& f : scene_.footprints) {
    if ((c - f.center).norm() < r + f.radius + 0.05) return false;
  }
  return FitsSolids(c, std::max(half_along, half_away));
}

Scene SceneBuilder::BuildRandomized() {
  const DomainOptions& d = options_.domain;
  const double length = DrawIn(d.room_length, rng_.Uniform());
  const double width = DrawIn(d.room_width, rng_.Uniform());
  shell_height_ = DrawIn(d.room_height, rng_.Uniform());
  scene_.room_size = {length, width, shell_height_};
  scene_.shadows = d.shadows;
  scene_.ambient = static_cast<float>(DrawIn(d.ambient, rng_.Uniform()));
  const bool doorway = rng_.Uniform() < d.doorway_share;
  const double beyond = doorway ? rng_.Uniform(1.5, 3.5) : 0.0;
  AddShell(beyond);
  if (doorway) AddPartition(rng_.Uniform(0.08, 0.2));
  if (rng_.Uniform() < d.l_shape_share) AddCornerBlock();
  if (rng_.Uniform() < d.alcove_share) AddAlcove();
  double low = shell_height_;
  if (rng_.Uniform() < d.sloped_ceiling_share) {
    AddSlopedCeiling(&low);
  } else if (rng_.Uniform() < d.beam_share) {
    AddBeams(&low);
  }
  // The camera and the furniture stay below the lowest ceiling.
  scene_.room_size.z() = low;
  const int objects = DrawIn(d.objects, rng_.Next());
  for (int i = 0; i < objects; ++i) AddDomainFurniture();
  if (doorway) AddBackRoomObjects(beyond);
  const int posters = rng_.UniformInt(1, 6);
  for (int i = 0; i < posters; ++i) AddDomainPoster(i);
  AddDomainLights(DrawIn(d.lights, rng_.Next()), DrawIn(d.light_power, rng_.Uniform()));
  return scene_;
}

void SceneBuilder::AddShell(double beyond) {
  const Eigen::Vector3d shell(scene_.room_size.x() + beyond, scene_.room_size.y(), shell_height_);
  Shape room;
  room.kind = ShapeKind::kRoom;
  room.name = "room";
  room.T_world_shape = Translate(shell.x() / 2, shell.y() / 2, shell.z() / 2);
  room.half_extent = shell / 2;
  // Walls share one material in half of the rooms (a painted room), else each its own.
  const int shared = DomainMaterial(true);
  for (int wall = 0; wall < 4; ++wall) room.material[wall] = rng_.Uniform() < 0.5 ? shared : DomainMaterial(true);
  const double floor_pick = rng_.Uniform();
  if (floor_pick < 0.3) {
    const float tint = static_cast<float>(rng_.Uniform(0.5, 1.2));
    room.material[4] = AddMaterial(TextureKind::kWood, Eigen::Vector3f(0.6f, 0.4f, 0.22f) * tint,
                                   Eigen::Vector3f(0.33f, 0.19f, 0.1f) * tint, rng_.Uniform(0.03, 0.1));
  } else if (floor_pick < 0.55) {
    room.material[4] = AddMaterial(TextureKind::kTiles, RandomColor(rng_, 0.3f, 0.85f, 0.3f),
                                   RandomColor(rng_, 0.1f, 0.5f, 0.3f), rng_.Uniform(0.2, 0.6));
  } else if (floor_pick < 0.8) {
    room.material[4] = AddMaterial(TextureKind::kCarpet, RandomColor(rng_, 0.1f, 0.7f, 0.5f),
                                   RandomColor(rng_, 0.05f, 0.5f, 0.5f), rng_.Uniform(0.002, 0.006));
  } else {
    room.material[4] = DomainMaterial(true);
  }
  room.material[5] = rng_.Uniform() < 0.8 ? AddMaterial(TextureKind::kLowTexture, RandomColor(rng_, 0.6f, 0.92f, 0.1f),
                                                        Eigen::Vector3f::Zero(), 1.0)
                                          : DomainMaterial(true);
  scene_.shapes.push_back(room);
}

void SceneBuilder::AddPartition(double thickness) {
  const Eigen::Vector3d& size = scene_.room_size;
  const double h = shell_height_;
  const double door = rng_.Uniform(0.8, std::min(1.6, size.y() - 0.8));
  const double y0 = rng_.Uniform(0.3, size.y() - door - 0.3);
  const double door_height = std::min(rng_.Uniform(1.9, 2.3), h - 0.15);
  const int material = scene_.shapes[0].material[1];  // the +x wall's: the partition is that wall
  const double x0 = size.x(), x1 = size.x() + thickness;
  const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> parts = {
      {{x0, 0, 0}, {x1, y0, h}}, {{x0, y0 + door, 0}, {x1, size.y(), h}}, {{x0, y0, door_height}, {x1, y0 + door, h}}};
  for (size_t k = 0; k < parts.size(); ++k) {
    const auto& [lo, hi] = parts[k];
    AddShape(ShapeKind::kBox, BoxFrame(lo, hi), (hi - lo) / 2, material, "partition_" + std::to_string(k));
  }
  // Half of the doors stand open into the other room.
  if (rng_.Uniform() < 0.5) {
    const double angle = rng_.Uniform(0.4, 1.6);
    // Hinged at (x1, y0), swung by −angle about z: the leaf turns into the room behind (+x).
    const Eigen::Isometry3d T = Translate(x1, y0, 0) * Eigen::AngleAxisd(-angle, Eigen::Vector3d::UnitZ());
    AddShape(ShapeKind::kBox, T * Translate(0.02, door / 2, door_height / 2), {0.02, door / 2 - 0.01, door_height / 2 - 0.01},
             DomainMaterial(false), "door");
  }
}

void SceneBuilder::AddCornerBlock() {
  const Eigen::Vector3d& size = scene_.room_size;
  const double a = std::min(rng_.Uniform(0.25, 0.42) * size.x(), 0.5 * size.x() - 0.8);
  const double b = std::min(rng_.Uniform(0.25, 0.42) * size.y(), 0.5 * size.y() - 0.8);
  if (a < 0.4 || b < 0.4) return;
  const int corner = rng_.UniformInt(0, 3);
  const double x0 = corner & 1 ? size.x() - a : 0.0, y0 = corner & 2 ? size.y() - b : 0.0;
  const Eigen::Vector3d lo(x0, y0, 0), hi(x0 + a, y0 + b, shell_height_);
  Shape block;
  block.kind = ShapeKind::kBox;
  block.name = "corner_block";
  block.T_world_shape = BoxFrame(lo, hi);
  block.half_extent = (hi - lo) / 2;
  for (int face = 0; face < 6; ++face) block.material[face] = scene_.shapes[0].material[std::min(face, 3)];
  scene_.shapes.push_back(block);
  scene_.solids.emplace_back(lo, hi);
}

void SceneBuilder::AddAlcove() {
  const Eigen::Vector3d& size = scene_.room_size;
  const int wall = rng_.UniformInt(0, 3);
  const double along_length = wall % 2 == 0 ? size.x() : size.y();
  const double depth = rng_.Uniform(0.25, 0.7), opening = rng_.Uniform(0.8, 2.0), pier = rng_.Uniform(0.3, 1.0);
  if (along_length < opening + 2 * pier + 0.4) return;
  const double start = rng_.Uniform(pier + 0.1, along_length - opening - pier - 0.1);
  const int material = scene_.shapes[0].material[wall == 0 ? 2 : wall == 1 ? 1 : wall == 2 ? 3 : 0];
  for (const double a0 : {start - pier, start + opening}) {
    const double a1 = a0 + pier;
    Eigen::Vector3d lo, hi;
    switch (wall) {
      case 0: lo = {a0, 0, 0}; hi = {a1, depth, shell_height_}; break;
      case 1: lo = {size.x() - depth, a0, 0}; hi = {size.x(), a1, shell_height_}; break;
      case 2: lo = {a0, size.y() - depth, 0}; hi = {a1, size.y(), shell_height_}; break;
      default: lo = {0, a0, 0}; hi = {depth, a1, shell_height_}; break;
    }
    AddShape(ShapeKind::kBox, BoxFrame(lo, hi), (hi - lo) / 2, material, "alcove_pier");
    scene_.solids.emplace_back(lo, hi);
  }
}

void SceneBuilder::AddSlopedCeiling(double* low) {
  const double drop = std::min(rng_.Uniform(0.3, 1.3), shell_height_ - 2.3);
  if (drop < 0.2) return;
  const Eigen::Vector3d& size = scene_.room_size;
  const double span_x = scene_.shapes[0].half_extent.x() * 2;  // the shell, with a room behind a door
  const bool along_y = rng_.Uniform() < 0.5;  // slopes down from y = 0 to y = W, else from x = 0 on
  const double run = along_y ? size.y() : span_x, across = along_y ? span_x : size.y();
  const double angle = std::atan2(drop, run), slant = std::hypot(run, drop);
  // Local x across the slope, local y down it; the quad reaches 5 cm into the walls.
  Eigen::Isometry3d T = along_y ? Translate(span_x / 2, size.y() / 2, shell_height_ - drop / 2) *
                                      Eigen::AngleAxisd(-angle, Eigen::Vector3d::UnitX())
                                : Translate(span_x / 2, size.y() / 2, shell_height_ - drop / 2) *
                                      Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()) *
                                      Eigen::AngleAxisd(-angle, Eigen::Vector3d::UnitX());
  const int material = rng_.Uniform() < 0.6 ? scene_.shapes[0].material[5] : DomainMaterial(true);
  AddShape(ShapeKind::kQuad, T, {across / 2 + 0.05, slant / 2 + 0.05, 0}, material, "sloped_ceiling");
  *low = shell_height_ - drop;
}

void SceneBuilder::AddBeams(double* low) {
  const double depth = std::min(rng_.Uniform(0.12, 0.35), shell_height_ - 2.3);
  if (depth < 0.08) return;
  const Eigen::Vector3d& size = scene_.room_size;
  const bool along_y = rng_.Uniform() < 0.5;
  const int count = rng_.UniformInt(1, 3);
  const double beam = rng_.Uniform(0.12, 0.3);
  const int material = rng_.Uniform() < 0.5 ? scene_.shapes[0].material[5] : DomainMaterial(false);
  const double span = along_y ? size.x() : size.y();
  for (int k = 0; k < count; ++k) {
    const double at = span * (k + 0.5 + rng_.Uniform(-0.2, 0.2)) / count;
    const Eigen::Vector3d lo = along_y ? Eigen::Vector3d(at - beam / 2, 0, shell_height_ - depth)
                                       : Eigen::Vector3d(0, at - beam / 2, shell_height_ - depth);
    const Eigen::Vector3d hi = along_y ? Eigen::Vector3d(at + beam / 2, size.y(), shell_height_)
                                       : Eigen::Vector3d(size.x(), at + beam / 2, shell_height_);
    AddShape(ShapeKind::kBox, BoxFrame(lo, hi), (hi - lo) / 2, material, "beam_" + std::to_string(k));
    scene_.solids.emplace_back(lo, hi);
  }
  *low = shell_height_ - depth;
}

void SceneBuilder::AddDomainLights(int count, double power) {
  const Eigen::Vector3d& size = scene_.room_size;
  const DomainOptions& d = options_.domain;
  std::vector<Eigen::Vector3d> positions = lamp_lights_;
  for (int i = 0; i < count; ++i) {
    Eigen::Vector3d p;
    for (int attempt = 0; attempt < 20; ++attempt) {
      p = {rng_.Uniform(0.15, 0.85) * size.x(), rng_.Uniform(0.15, 0.85) * size.y(),
           size.z() - rng_.Uniform(0.1, 0.45)};
      bool inside_solid = false;
      for (const Eigen::AlignedBox3d& box : scene_.solids) inside_solid |= box.exteriorDistance(p) < 0.05;
      if (!inside_solid) break;
    }
    positions.push_back(p);
  }
  for (const Eigen::Vector3d& p : positions) {
    PointLight light;
    light.position = p;
    const float share = static_cast<float>(power / positions.size() * rng_.Uniform(0.6, 1.4));
    // Warm to neutral white.
    light.intensity = Eigen::Vector3f(1.0f, static_cast<float>(rng_.Uniform(0.82, 1.0)),
                                      static_cast<float>(rng_.Uniform(0.6, 1.0))) * share;
    light.radius = DrawIn(d.light_radius, rng_.Uniform());
    scene_.lights.push_back(light);
  }
}

double SceneBuilder::AddClutter(const Eigen::Isometry3d& T_surface, double half_x, double half_y, double max_height,
                                const std::string& name) {
  const DomainOptions& d = options_.domain;
  if (half_x < 0.05 || half_y < 0.05 || max_height < 0.04 || rng_.Uniform() >= d.clutter_share) return 0.0;
  const int count = DrawIn(d.clutter_items, rng_.Next());
  double tallest = 0.0;
  for (int i = 0; i < count; ++i) {
    const std::string id = name + "_clutter" + std::to_string(i);
    const int kind = rng_.UniformInt(0, 4);
    const double x = rng_.Uniform(-half_x + 0.04, half_x - 0.04), y = rng_.Uniform(-half_y + 0.04, half_y - 0.04);
    const double yaw = rng_.Uniform(0, M_PI);
    const int material = rng_.Uniform() < 0.5 ? DomainMaterial(false)
                                              : AddMaterial(TextureKind::kLowTexture, RandomColor(rng_, 0.05f, 0.95f, 0.9f),
                                                            Eigen::Vector3f::Zero(), 1.0);
    double height = 0.0;
    switch (kind) {
      case 0: {  // a book standing or lying
        const bool standing = rng_.Uniform() < 0.5;
        const Eigen::Vector3d half = standing ? Eigen::Vector3d(rng_.Uniform(0.01, 0.03), rng_.Uniform(0.07, 0.13),
                                                                 std::min(rng_.Uniform(0.09, 0.15), max_height / 2))
                                              : Eigen::Vector3d(rng_.Uniform(0.07, 0.14), rng_.Uniform(0.1, 0.16),
                                                                std::min(rng_.Uniform(0.01, 0.03), max_height / 2));
        AddShape(ShapeKind::kBox, T_surface * Translate(x, y, half.z()) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()),
                 half, material, id);
        height = 2 * half.z();
        break;
      }
      case 1:    // a cup
      case 2: {  // a bottle or vase
        const double r = kind == 1 ? rng_.Uniform(0.03, 0.05) : rng_.Uniform(0.025, 0.07);
        const double h = std::min(kind == 1 ? rng_.Uniform(0.04, 0.06) : rng_.Uniform(0.08, 0.17), max_height / 2);
        AddShape(ShapeKind::kCylinder, T_surface * Translate(x, y, h), {r, r, h}, material, id);
        height = 2 * h;
        break;
      }
      case 3: {  // fruit, a ball
        const double r = std::min(rng_.Uniform(0.025, 0.07), max_height / 2);
        AddShape(ShapeKind::kSphere, T_surface * Translate(x, y, r), {r, r, r}, material, id);
        height = 2 * r;
        break;
      }
      default: {  // a box
        const Eigen::Vector3d half(rng_.Uniform(0.03, 0.12), rng_.Uniform(0.03, 0.12),
                                   std::min(rng_.Uniform(0.02, 0.1), max_height / 2));
        AddShape(ShapeKind::kBox, T_surface * Translate(x, y, half.z()) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()),
                 half, material, id);
        height = 2 * half.z();
        break;
      }
    }
    tallest = std::max(tallest, height);
  }
  return tallest;
}

void SceneBuilder::AddThinLegChair(const Eigen::Isometry3d& T, double seat, double height, int material,
                                   const std::string& name) {
  const double leg = rng_.Uniform(0.01, 0.022), slab = 0.022;
  AddShape(ShapeKind::kBox, T * Translate(0, 0, height - slab / 2), {seat / 2, seat / 2, slab / 2}, material,
           name + "_seat");
  const int leg_material = rng_.Uniform() < 0.5 ? material : DomainMaterial(false);
  for (int k = 0; k < 4; ++k) {
    const double x = (k & 1 ? 1 : -1) * (seat / 2 - 0.03), y = (k & 2 ? 1 : -1) * (seat / 2 - 0.03);
    AddShape(ShapeKind::kCylinder, T * Translate(x, y, (height - slab) / 2), {leg, leg, (height - slab) / 2},
             leg_material, name + "_leg" + std::to_string(k));
  }
  // The back: two posts and a board.
  const double back = rng_.Uniform(0.3, 0.5);
  for (int k = 0; k < 2; ++k) {
    AddShape(ShapeKind::kCylinder, T * Translate((k ? 1 : -1) * (seat / 2 - 0.03), seat / 2 - 0.02, height + back / 2),
             {leg, leg, back / 2}, leg_material, name + "_post" + std::to_string(k));
  }
  const double board = rng_.Uniform(0.06, back / 2);
  AddShape(ShapeKind::kBox, T * Translate(0, seat / 2 - 0.02, height + back - board), {seat / 2, 0.012, board},
           material, name + "_back");
}

void SceneBuilder::AddDomainFurniture() {
  const Eigen::Vector3d& size = scene_.room_size;
  const int kind = rng_.UniformInt(0, 12);
  const std::string id = std::to_string(scene_.footprints.size());
  // The classic families: crates, a column, a ball, a board.
  if (kind >= 9) return AddFurnitureOfKind(kind - 6);
  for (int attempt = 0; attempt < 60; ++attempt) {
    Eigen::Vector2d c;
    double yaw = rng_.Uniform(0, 2 * M_PI);
    switch (kind) {
      case 0: {  // open shelf against a wall, objects on its boards
        const double w = rng_.Uniform(0.5, 1.8), depth = rng_.Uniform(0.25, 0.45);
        const double h = rng_.Uniform(0.6, std::min(2.2, size.z() - 0.2)), t = rng_.Uniform(0.015, 0.03);
        WallFrame(rng_.UniformInt(0, 3), rng_.Uniform(0.1, 0.9), depth / 2 + 0.01, &c, &yaw);
        const double r = 0.5 * std::hypot(w, depth);
        if (!FitsWall(c, yaw, w / 2, depth / 2)) continue;
        const Eigen::Isometry3d T = Place({c.x(), c.y(), 0}, yaw);
        const int material = RandomSurfaceMaterial(false);
        const std::string name = "shelf_" + id;
        for (int side = 0; side < 2; ++side) {
          AddShape(ShapeKind::kBox, T * Translate((side ? 1 : -1) * (w / 2 - t / 2), 0, h / 2), {t / 2, depth / 2, h / 2},
                   material, name + "_side" + std::to_string(side));
        }
        if (rng_.Uniform() < 0.6) {
          AddShape(ShapeKind::kBox, T * Translate(0, -depth / 2 + t / 2, h / 2), {w / 2, t / 2, h / 2},
                   RandomSurfaceMaterial(true), name + "_back");
        }
        const int boards = rng_.UniformInt(2, 5);
        for (int k = 0; k <= boards; ++k) {
          const double z = std::max(0.03, h * k / boards - t / 2);
          AddShape(ShapeKind::kBox, T * Translate(0, 0, z), {w / 2 - t, depth / 2, t / 2}, material,
                   name + "_board" + std::to_string(k));
          const double gap = k < boards ? h / boards - t : 0.4;
          AddClutter(T * Translate(0, 0, z + t / 2), w / 2 - t - 0.02, depth / 2 - 0.02, gap - 0.02,
                     name + "_board" + std::to_string(k));
        }
        scene_.footprints.push_back({c, r, h + 0.4});
        return;
      }
      case 1:    // table with thin legs, clutter, chairs around it
      case 2: {  // desk against a wall with a monitor and a keyboard
        const bool desk = kind == 2;
        const double w = rng_.Uniform(0.8, 1.8), depth = rng_.Uniform(0.55, 1.0);
        const double h = rng_.Uniform(0.68, 0.78), top = rng_.Uniform(0.02, 0.05);
        const int chairs = desk ? rng_.UniformInt(0, 1) : rng_.UniformInt(0, 3);
        if (desk) {
          WallFrame(rng_.UniformInt(0, 3), rng_.Uniform(0.15, 0.85), depth / 2 + 0.02, &c, &yaw);
        } else {
          c = {rng_.Uniform(0.6, size.x() - 0.6), rng_.Uniform(0.6, size.y() - 0.6)};
        }
        const double r = 0.5 * std::hypot(w, depth) + (chairs > 0 ? 0.45 : 0.0);
        // A desk's chair stands on the room side, inside the footprint circle r.
        if (desk ? !FitsWall(c, yaw, w / 2, depth / 2) : !Fits(c, r)) continue;
        const Eigen::Isometry3d T = Place({c.x(), c.y(), 0}, yaw);
        const std::string name = (desk ? "desk_" : "table_") + id;
        const int material = RandomSurfaceMaterial(false);
        AddShape(ShapeKind::kBox, T * Translate(0, 0, h - top / 2), {w / 2, depth / 2, top / 2}, material, name + "_top");
        const int leg_material = rng_.Uniform() < 0.5 ? material : RandomSurfaceMaterial(true);
        const double leg = rng_.Uniform(0.012, 0.04);
        const bool round_legs = rng_.Uniform() < 0.6;
        for (int k = 0; k < 4; ++k) {
          const double x = (k & 1 ? 1 : -1) * (w / 2 - 0.05), y = (k & 2 ? 1 : -1) * (depth / 2 - 0.05);
          if (round_legs) {
            AddShape(ShapeKind::kCylinder, T * Translate(x, y, (h - top) / 2), {leg, leg, (h - top) / 2}, leg_material,
                     name + "_leg" + std::to_string(k));
          } else {
            AddShape(ShapeKind::kBox, T * Translate(x, y, (h - top) / 2), {leg, leg, (h - top) / 2}, leg_material,
                     name + "_leg" + std::to_string(k));
          }
        }
        double above = 0.0;
        const Eigen::Isometry3d T_top = T * Translate(0, 0, h);
        if (desk) {
          // A monitor towards the wall (local −y), a keyboard in front of it.
          const double mw = rng_.Uniform(0.2, 0.35), mh = rng_.Uniform(0.15, 0.25);
          AddShape(ShapeKind::kBox, T_top * Translate(0, -depth / 4, 0.12 + mh), {mw, 0.015, mh},
                   AddMaterial(TextureKind::kLowTexture, RandomColor(rng_, 0.02f, 0.2f, 0.1f), Eigen::Vector3f::Zero(), 1.0),
                   name + "_monitor");
          AddShape(ShapeKind::kCylinder, T_top * Translate(0, -depth / 4 - 0.03, 0.06), {0.02, 0.02, 0.06},
                   leg_material, name + "_stand");
          AddShape(ShapeKind::kBox, T_top * Translate(rng_.Uniform(-0.1, 0.1), depth / 8, 0.012), {0.22, 0.07, 0.012},
                   AddMaterial(TextureKind::kTiles, RandomColor(rng_, 0.05f, 0.9f, 0.1f),
                               RandomColor(rng_, 0.02f, 0.5f, 0.1f), 0.018),
                   name + "_keyboard");
          above = 0.12 + 2 * mh;
          AddClutter(T_top * Translate(0, depth / 4, 0), w / 2 - 0.05, depth / 4 - 0.02, 0.35, name);
        } else {
          above = AddClutter(T_top, w / 2 - 0.05, depth / 2 - 0.05, 0.4, name);
        }
        const int chair_material = RandomSurfaceMaterial(false);
        for (int k = 0; k < chairs; ++k) {
          // Beside a long side, facing the table (its back away from it).
          const double side = desk ? 1.0 : (k % 2 ? -1.0 : 1.0);
          const double x = desk ? 0.0 : rng_.Uniform(-w / 3, w / 3);
          const Eigen::Isometry3d T_chair =
              T * Translate(x, side * (depth / 2 + 0.2), 0) *
              Eigen::AngleAxisd((side > 0 ? 0.0 : M_PI) + rng_.Uniform(-0.4, 0.4), Eigen::Vector3d::UnitZ());
          AddThinLegChair(T_chair, rng_.Uniform(0.38, 0.48), rng_.Uniform(0.42, 0.48), chair_material,
                          name + "_chair" + std::to_string(k));
        }
        scene_.footprints.push_back({c, r, std::max(h + above, chairs > 0 ? 0.95 : 0.0)});
        return;
      }
      case 3: {  // chair with thin legs on its own
        const double seat = rng_.Uniform(0.38, 0.5), h = rng_.Uniform(0.42, 0.5);
        c = {rng_.Uniform(0.4, size.x() - 0.4), rng_.Uniform(0.4, size.y() - 0.4)};
        const double r = 0.75 * seat;
        if (!Fits(c, r)) continue;
        AddThinLegChair(Place({c.x(), c.y(), 0}, yaw), seat, h, RandomSurfaceMaterial(false), "chair_" + id);
        scene_.footprints.push_back({c, r, h + 0.5});
        return;
      }
      case 4: {  // sofa against a wall: base, back, rounded arms, cushions
        const double w = rng_.Uniform(1.2, 2.4), depth = rng_.Uniform(0.75, 1.0), seat = rng_.Uniform(0.38, 0.48);
        WallFrame(rng_.UniformInt(0, 3), rng_.Uniform(0.2, 0.8), depth / 2 + 0.03, &c, &yaw);
        const double r = 0.5 * std::hypot(w, depth);
        if (!FitsWall(c, yaw, w / 2, depth / 2)) continue;
        const Eigen::Isometry3d T = Place({c.x(), c.y(), 0}, yaw);
        const std::string name = "sofa_" + id;
        const int material = DomainMaterial(false);
        const double back_t = rng_.Uniform(0.15, 0.25), back_h = rng_.Uniform(0.35, 0.55);
        AddShape(ShapeKind::kBox, T * Translate(0, 0, seat / 2), {w / 2, depth / 2, seat / 2}, material, name + "_base");
        AddShape(ShapeKind::kBox, T * Translate(0, -depth / 2 + back_t / 2, seat + back_h / 2),
                 {w / 2, back_t / 2, back_h / 2}, material, name + "_back");
        const double arm = rng_.Uniform(0.08, 0.14);
        for (int k = 0; k < 2; ++k) {
          // An arm: a cylinder lying front to back on top of the base's ends.
          AddShape(ShapeKind::kCylinder,
                   T * Translate((k ? 1 : -1) * (w / 2 - arm), 0, seat + arm * 0.6) *
                       Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()),
                   {arm, arm, depth / 2}, material, name + "_arm" + std::to_string(k));
        }
        const int cushions = rng_.UniformInt(0, 3);
        for (int k = 0; k < cushions; ++k) {
          const double cr = rng_.Uniform(0.08, 0.14);
          AddShape(ShapeKind::kCylinder,
                   T * Translate(rng_.Uniform(-w / 2 + 0.3, w / 2 - 0.3), -depth / 2 + back_t + cr, seat + cr) *
                       Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()),
                   {cr, cr, rng_.Uniform(0.15, 0.25)}, DomainMaterial(false), name + "_cushion" + std::to_string(k));
        }
        scene_.footprints.push_back({c, r, seat + back_h});
        return;
      }
      case 5: {  // floor lamp: base, thin pole, shade, and a light under the shade
        const double pole = rng_.Uniform(1.1, std::min(1.8, size.z() - 0.5)), shade = rng_.Uniform(0.1, 0.25);
        c = {rng_.Uniform(0.3, size.x() - 0.3), rng_.Uniform(0.3, size.y() - 0.3)};
        if (!Fits(c, shade)) continue;
        const std::string name = "lamp_" + id;
        const int metal = RandomSurfaceMaterial(false);
        AddShape(ShapeKind::kCylinder, Translate(c.x(), c.y(), 0.012), {0.14, 0.14, 0.012}, metal, name + "_base");
        const double pr = rng_.Uniform(0.008, 0.02);
        AddShape(ShapeKind::kCylinder, Translate(c.x(), c.y(), pole / 2), {pr, pr, pole / 2}, metal, name + "_pole");
        const int shade_material = AddMaterial(TextureKind::kFabric, RandomColor(rng_, 0.5f, 0.95f, 0.4f),
                                               RandomColor(rng_, 0.4f, 0.8f, 0.4f), 0.004);
        const double sh = rng_.Uniform(0.08, 0.16);
        if (rng_.Uniform() < 0.7) {
          AddShape(ShapeKind::kCylinder, Translate(c.x(), c.y(), pole + sh), {shade, shade, sh}, shade_material, name + "_shade");
        } else {
          AddShape(ShapeKind::kSphere, Translate(c.x(), c.y(), pole + shade), {shade, shade, shade}, shade_material,
                   name + "_shade");
        }
        lamp_lights_.emplace_back(c.x(), c.y(), pole - 0.05);
        scene_.footprints.push_back({c, std::max(shade, 0.14), pole + 2 * shade});
        return;
      }
      case 6: {  // bed: base, mattress, pillows
        const double w = rng_.Uniform(0.9, 1.8), len = rng_.Uniform(1.9, 2.1), h = rng_.Uniform(0.3, 0.45);
        WallFrame(rng_.UniformInt(0, 3), rng_.Uniform(0.25, 0.75), len / 2 + 0.02, &c, &yaw);
        const double r = 0.5 * std::hypot(w, len);
        if (!FitsWall(c, yaw, w / 2, len / 2)) continue;
        const Eigen::Isometry3d T = Place({c.x(), c.y(), 0}, yaw);
        const std::string name = "bed_" + id;
        AddShape(ShapeKind::kBox, T * Translate(0, 0, h / 2), {w / 2, len / 2, h / 2}, RandomSurfaceMaterial(false),
                 name + "_base");
        const double m = rng_.Uniform(0.12, 0.22);
        AddShape(ShapeKind::kBox, T * Translate(0, 0.02, h + m / 2), {w / 2 - 0.03, len / 2 - 0.04, m / 2},
                 DomainMaterial(false), name + "_mattress");
        const int pillows = w > 1.3 ? 2 : 1;
        for (int k = 0; k < pillows; ++k) {
          const double x = pillows == 1 ? 0.0 : (k ? 1 : -1) * w / 4;
          AddShape(ShapeKind::kCylinder,
                   T * Translate(x, -len / 2 + 0.25, h + m + 0.07) * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()),
                   {0.07, 0.07, std::min(0.3, w / 2 / pillows)}, DomainMaterial(false), name + "_pillow" + std::to_string(k));
        }
        scene_.footprints.push_back({c, r, h + m + 0.15});
        return;
      }
      case 7: {  // plant: pot and foliage
        const double pot = rng_.Uniform(0.1, 0.22), ph = rng_.Uniform(0.15, 0.4);
        c = {rng_.Uniform(0.3, size.x() - 0.3), rng_.Uniform(0.3, size.y() - 0.3)};
        const double r = pot * 2.2;
        if (!Fits(c, r)) continue;
        const std::string name = "plant_" + id;
        AddShape(ShapeKind::kCylinder, Translate(c.x(), c.y(), ph / 2), {pot, pot, ph / 2}, RandomSurfaceMaterial(false),
                 name + "_pot");
        const int leaves = AddMaterial(TextureKind::kNoise, Eigen::Vector3f(0.1f, 0.45f, 0.12f) * static_cast<float>(rng_.Uniform(0.5, 1.2)),
                                       Eigen::Vector3f(0.03f, 0.15f, 0.04f), rng_.Uniform(0.01, 0.04));
        double top = ph;
        const int blobs = rng_.UniformInt(1, 3);
        for (int k = 0; k < blobs; ++k) {
          const double br = rng_.Uniform(1.0, 2.0) * pot;
          const Eigen::Vector3d at(c.x() + rng_.Uniform(-0.5, 0.5) * pot, c.y() + rng_.Uniform(-0.5, 0.5) * pot,
                                   ph + br * rng_.Uniform(0.7, 1.5));
          AddShape(ShapeKind::kSphere, Translate(at.x(), at.y(), at.z()), {br, br, br}, leaves, name + "_leaves" + std::to_string(k));
          top = std::max(top, at.z() + br);
        }
        scene_.footprints.push_back({c, r, top});
        return;
      }
      default: {  // cabinet with things on it
        const double w = rng_.Uniform(0.4, 1.4), depth = rng_.Uniform(0.3, 0.6), h = rng_.Uniform(0.4, 1.2);
        WallFrame(rng_.UniformInt(0, 3), rng_.Uniform(0.1, 0.9), depth / 2 + 0.01, &c, &yaw);
        const double r = 0.5 * std::hypot(w, depth);
        if (!FitsWall(c, yaw, w / 2, depth / 2)) continue;
        const Eigen::Isometry3d T = Place({c.x(), c.y(), 0}, yaw);
        AddShape(ShapeKind::kBox, T * Translate(0, 0, h / 2), {w / 2, depth / 2, h / 2}, RandomSurfaceMaterial(true),
                 "cabinet_" + id);
        const double above = AddClutter(T * Translate(0, 0, h), w / 2 - 0.03, depth / 2 - 0.03, 0.4, "cabinet_" + id);
        scene_.footprints.push_back({c, r, h + above});
        return;
      }
    }
  }
}

void SceneBuilder::AddBackRoomObjects(double beyond) {
  const Eigen::Vector3d& size = scene_.room_size;
  const double x0 = scene_.shapes[0].half_extent.x() * 2 - beyond;
  const int count = rng_.UniformInt(1, 4);
  for (int k = 0; k < count; ++k) {
    const Eigen::Vector3d half(rng_.Uniform(0.15, 0.5), rng_.Uniform(0.15, 0.5), rng_.Uniform(0.2, 0.9));
    const double x = rng_.Uniform(x0 + 0.3 + half.x(), std::max(x0 + 0.3 + half.x(), x0 + beyond - half.x() - 0.05));
    const double y = rng_.Uniform(half.y() + 0.05, size.y() - half.y() - 0.05);
    AddShape(ShapeKind::kBox, Translate(x, y, half.z()) * Eigen::AngleAxisd(rng_.Uniform(0, M_PI), Eigen::Vector3d::UnitZ()),
             half, RandomSurfaceMaterial(false), "back_room_" + std::to_string(k));
  }
  lamp_lights_.emplace_back(x0 + beyond / 2, size.y() / 2, size.z() - 0.3);
}

void SceneBuilder::AddDomainPoster(int index) {
  const double w = rng_.Uniform(0.25, 1.5), h = rng_.Uniform(0.2, 1.1);
  const Eigen::Isometry3d T = PosterFrame(index, h, 0.15, 0.85, 0.5, 0.2);
  const double pick = rng_.Uniform();
  const int material = pick < 0.4 ? AddMaterial(TextureKind::kPoster, Eigen::Vector3f::Ones(), Eigen::Vector3f::Zero(),
                                                rng_.Uniform(0.05, 0.4))
                       : pick < 0.85 ? AddMaterial(TextureKind::kPhoto, RandomColor(rng_, 0.2f, 0.95f, 0.7f),
                                                   RandomColor(rng_, 0.02f, 0.6f, 0.7f), rng_.Uniform(0.03, 0.3))
                                     : DomainMaterial(false);
  AddShape(ShapeKind::kQuad, T, {w / 2, h / 2, 0}, material, "poster_" + std::to_string(index));
}

}  // namespace bbc::synth::internal
