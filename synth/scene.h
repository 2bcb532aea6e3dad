#pragma once

// The synthetic indoor world: a room with furniture-like primitives, procedural
// materials and point lights. Everything is described in world coordinates with z up,
// floor at z = 0; lengths in metres. A Scene is plain data: tests build exact scenes by
// hand, GenerateScene() builds random ones from a seed.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "common/random.h"
#include "synth/domain.h"

namespace bbc::synth {

enum class TextureKind {
  kNoise,       // multi-octave value noise between two colours
  kWood,        // wood-like stripes with noisy rings
  kTiles,       // square tiles with grout and per-tile variation
  kPoster,      // flat-coloured rectangles and discs with sharp edges
  kLowTexture,  // nearly uniform, with faint low-frequency shading
  kChecker,     // checkerboard
  // The randomized world's families (synth/domain.h).
  kFabric,   // woven threads in two directions with slub noise
  kPlaster,  // fine, low-contrast fractal noise
  kCarpet,   // high-frequency fibre noise over a low-frequency pattern
  kPhoto,    // photo-like: warped colour fields posterized into regions with soft and sharp edges
  kBrick,    // offset brick rows with mortar and per-brick colour
};

const char* TextureKindName(TextureKind kind);

struct Material {
  TextureKind kind = TextureKind::kLowTexture;
  // Albedos in linear RGB, [0, 1].
  Eigen::Vector3f color_a{0.7f, 0.7f, 0.7f};
  Eigen::Vector3f color_b{0.4f, 0.4f, 0.4f};
  // Size of one pattern unit in metres (noise cell, stripe period, tile size, …).
  double scale = 0.2;
  // Seeds the pattern so two materials of the same kind differ.
  uint64_t seed = 0;
};

enum class ShapeKind {
  kRoom,      // axis-aligned box seen from inside (walls, floor, ceiling)
  kBox,       // box [-h, h] in its local frame
  kCylinder,  // radius r around local z, |z| <= h, with caps
  kSphere,    // radius r around the local origin
  kQuad,      // the rectangle |x| <= h.x, |y| <= h.y of local plane z = 0, two-sided
};

const char* ShapeKindName(ShapeKind kind);

struct Shape {
  ShapeKind kind = ShapeKind::kBox;
  // Local frame to world: x_world = T_world_shape * x_local.
  Eigen::Isometry3d T_world_shape = Eigen::Isometry3d::Identity();
  // Box / room / quad: half extents. Cylinder: (r, r, h). Sphere: (r, r, r).
  Eigen::Vector3d half_extent{0.5, 0.5, 0.5};
  // Material index per face. Box and room faces: −x, +x, −y, +y, −z, +z.
  // Cylinder: 0 side, 1 caps. Sphere and quad: 0.
  std::array<int, 6> material{{0, 0, 0, 0, 0, 0}};
  std::string name;

  // Bounding sphere in world coordinates (for fast ray rejection).
  Eigen::Vector3d BoundCenter() const { return T_world_shape.translation(); }
  double BoundRadius() const;
};

struct PointLight {
  Eigen::Vector3d position{0, 0, 2.5};
  // Linear RGB intensity at 1 m.
  Eigen::Vector3f intensity{1.0f, 1.0f, 1.0f};
  // Radius of the light for soft shadows (Scene::shadows): each pixel's shadow ray aims at a
  // point jittered over this sphere. 0 = a point (hard shadows).
  double radius = 0.0;
};

// Floor footprint of a piece of furniture, used to keep camera paths out of it.
struct Footprint {
  Eigen::Vector2d center{0, 0};
  double radius = 0.0;
  double top = 0.0;  // highest point (z) of the piece
};

struct Scene {
  std::string name;
  uint64_t seed = 0;
  // Room interior: [0, size.x] × [0, size.y] × [0, size.z].
  Eigen::Vector3d room_size{5, 4, 2.8};
  std::vector<Material> materials;
  // shapes[0] is the room when the scene was generated; hand-made scenes may omit it.
  std::vector<Shape> shapes;
  std::vector<PointLight> lights;
  std::vector<Footprint> footprints;
  // Uniform ambient light.
  float ambient = 0.25f;
  // Shadow rays to the lights (the classic world has none).
  bool shadows = false;
  // Solid blocks the camera stays out of (the corner of an L-shaped room, walls beside an
  // alcove, a partition with a doorway, beams), axis-aligned in world coordinates.
  std::vector<Eigen::AlignedBox3d> solids;

  // Whether a camera at `position` keeps `margin` metres from walls, floor, ceiling, every
  // solid block and every footprint (or is above it by `margin`).
  bool IsFree(const Eigen::Vector3d& position, double margin) const;
};

struct SceneOptions {
  // Room length (x), width (y), height (z) ranges, metres.
  double min_length = 4.0, max_length = 7.0;
  double min_width = 3.5, max_width = 6.0;
  double min_height = 2.5, max_height = 3.2;
  // Number of furniture pieces (a table counts once).
  int min_objects = 7, max_objects = 12;
  // Posters on the walls.
  int min_posters = 2, max_posters = 4;
  // The domain randomization (synth/domain.h); when enabled it replaces the ranges above.
  DomainOptions domain;
};

// A random room; identical for identical (seed, options).
Scene GenerateScene(uint64_t seed, const SceneOptions& options = SceneOptions());

// The seeding utilities live in common/random.h; the synthetic world uses them unqualified.
using ::bbc::HashCombine;
using ::bbc::Rng;

}  // namespace bbc::synth
