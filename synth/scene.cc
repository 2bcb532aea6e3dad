#include "synth/scene.h"

#include <algorithm>
#include <cmath>

#include "common/check.h"
#include "synth/scene_builder.h"

namespace bbc::synth {

const char* TextureKindName(TextureKind kind) {
  switch (kind) {
    case TextureKind::kNoise: return "noise";
    case TextureKind::kWood: return "wood";
    case TextureKind::kTiles: return "tiles";
    case TextureKind::kPoster: return "poster";
    case TextureKind::kLowTexture: return "low_texture";
    case TextureKind::kChecker: return "checker";
    case TextureKind::kFabric: return "fabric";
    case TextureKind::kPlaster: return "plaster";
    case TextureKind::kCarpet: return "carpet";
    case TextureKind::kPhoto: return "photo";
    case TextureKind::kBrick: return "brick";
  }
  return "?";
}

const char* ShapeKindName(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::kRoom: return "room";
    case ShapeKind::kBox: return "box";
    case ShapeKind::kCylinder: return "cylinder";
    case ShapeKind::kSphere: return "sphere";
    case ShapeKind::kQuad: return "quad";
  }
  return "?";
}

double Shape::BoundRadius() const {
  switch (kind) {
    case ShapeKind::kRoom:
    case ShapeKind::kBox: return half_extent.norm();
    case ShapeKind::kCylinder: return std::hypot(half_extent.x(), half_extent.z());
    case ShapeKind::kSphere: return half_extent.x();
    case ShapeKind::kQuad: return std::hypot(half_extent.x(), half_extent.y());
  }
  return 0.0;
}

bool Scene::IsFree(const Eigen::Vector3d& p, double margin) const {
  if (p.x() < margin || p.y() < margin || p.z() < margin || p.x() > room_size.x() - margin ||
      p.y() > room_size.y() - margin || p.z() > room_size.z() - margin) {
    return false;
  }
  for (const Footprint& f : footprints) {
    if ((p.head<2>() - f.center).norm() < f.radius + margin && p.z() < f.top + margin) return false;
  }
  for (const Eigen::AlignedBox3d& box : solids) {
    if (box.exteriorDistance(p) < margin) return false;
  }
  return true;
}

Scene GenerateScene(uint64_t seed, const SceneOptions& options) {
  return internal::SceneBuilder(seed, options).Build();
}

}  // namespace bbc::synth
