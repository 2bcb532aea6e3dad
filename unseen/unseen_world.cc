#include "unseen/unseen_world.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <opencv2/core/utility.hpp>

#include "common/check.h"
#include "common/file_util.h"
#include "imageio/image_io.h"
#include "synth/mesh.h"

namespace bbc::unseen {
namespace {

using Vec3 = Eigen::Vector3f;
using Vec2 = Eigen::Vector2f;

// --- Random numbers: std::mt19937_64's raw output is specified by the standard (its
// distributions are not), so draws are the same on every standard library.
class Draw {
 public:
  explicit Draw(uint64_t seed) : engine_(seed) {}
  float U(float lo = 0.0f, float hi = 1.0f) {
    return lo + (hi - lo) * static_cast<float>((engine_() >> 11) * (1.0 / 9007199254740992.0));
  }
  int I(int lo, int hi) { return lo + static_cast<int>(engine_() % static_cast<uint64_t>(hi - lo + 1)); }
  bool Chance(float p) { return U() < p; }
  uint32_t Bits() { return static_cast<uint32_t>(engine_() >> 32); }

 private:
  std::mt19937_64 engine_;
};

// --- Solid (3-D) noise: gradient noise on an integer lattice with a PCG-style hash.
inline uint32_t Hash(int x, int y, int z, uint32_t seed) {
  uint32_t h = seed * 747796405u + 2891336453u;
  h ^= static_cast<uint32_t>(x) * 0x8da6b343u;
  h ^= static_cast<uint32_t>(y) * 0xd8163841u;
  h ^= static_cast<uint32_t>(z) * 0xcb1ab31fu;
  h = ((h >> ((h >> 28u) + 4u)) ^ h) * 277803737u;
  return (h >> 22u) ^ h;
}

inline float Fade(float t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }

inline float Grad(uint32_t h, float x, float y, float z) {
  switch (h & 15u) {
    case 0: return x + y;
    case 1: return -x + y;
    case 2: return x - y;
    case 3: return -x - y;
    case 4: return x + z;
    case 5: return -x + z;
    case 6: return x - z;
    case 7: return -x - z;
    case 8: return y + z;
    case 9: return -y + z;
    case 10: return y - z;
    case 11: return -y - z;
    case 12: return x + y;
    case 13: return -x + y;
    case 14: return -y + z;
    default: return -y - z;
  }
}

// In about [-1, 1].
float GradientNoise(const Vec3& p, uint32_t seed) {
  const int x0 = static_cast<int>(std::floor(p.x())), y0 = static_cast<int>(std::floor(p.y())),
            z0 = static_cast<int>(std::floor(p.z()));
  const float fx = p.x() - x0, fy = p.y() - y0, fz = p.z() - z0;
  const float u = Fade(fx), v = Fade(fy), w = Fade(fz);
  float corners[8];
  for (int k = 0; k < 8; ++k) {
    const int dx = k & 1, dy = (k >> 1) & 1, dz = (k >> 2) & 1;
    corners[k] = Grad(Hash(x0 + dx, y0 + dy, z0 + dz, seed), fx - dx, fy - dy, fz - dz);
  }
  const auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
  const float x00 = lerp(corners[0], corners[1], u), x10 = lerp(corners[2], corners[3], u);
  const float x01 = lerp(corners[4], corners[5], u), x11 = lerp(corners[6], corners[7], u);
  return lerp(lerp(x00, x10, v), lerp(x01, x11, v), w);
}

float Turbulence(const Vec3& p, uint32_t seed, int octaves) {
  float sum = 0.0f, amplitude = 1.0f, norm = 0.0f;
  Vec3 q = p;
  for (int o = 0; o < octaves; ++o) {
    sum += amplitude * std::abs(GradientNoise(q, seed + 101u * o));
    norm += amplitude;
    amplitude *= 0.5f;
    q *= 2.1f;
  }
  return sum / norm;
}

// Distance to the nearest jittered feature point of the unit lattice (cellular noise).
float Cellular(const Vec3& p, uint32_t seed) {
  const int x0 = static_cast<int>(std::floor(p.x())), y0 = static_cast<int>(std::floor(p.y())),
            z0 = static_cast<int>(std::floor(p.z()));
  float best = 10.0f;
  for (int dz = -1; dz <= 1; ++dz) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const uint32_t h = Hash(x0 + dx, y0 + dy, z0 + dz, seed);
        const Vec3 feature(x0 + dx + (h & 1023u) / 1023.0f, y0 + dy + ((h >> 10) & 1023u) / 1023.0f,
                           z0 + dz + ((h >> 20) & 1023u) / 1023.0f);
        best = std::min(best, (feature - p).norm());
      }
    }
  }
  return best;
}

float Frac(float x) { return x - std::floor(x); }

// The two coordinates of the plane most facing `normal` (planar patterns).
Vec2 PlaneCoordinates(const Vec3& p, const Vec3& normal) {
  const Vec3 a = normal.cwiseAbs();
  if (a.z() >= a.x() && a.z() >= a.y()) return {p.x(), p.y()};
  if (a.x() >= a.y()) return {p.y(), p.z()};
  return {p.x(), p.z()};
}

enum Pattern { kFlat, kMarble, kRings, kGranite, kStripes, kDots, kStucco, kGlyphs, kParquet, kPatternCount };

Vec3 Albedo(const UnseenMaterial& m, const Vec3& p, const Vec3& normal) {
  const Vec3 q = p / m.scale;
  const auto mix = [&](float t) { return Vec3(m.color_a + (m.color_b - m.color_a) * std::clamp(t, 0.0f, 1.0f)); };
  switch (m.pattern) {
    case kMarble: {
      const float t = std::sin(6.2831853f * q.dot(m.axis) + 5.0f * Turbulence(q, m.seed, 4));
      return mix(std::pow(0.5f + 0.5f * t, 3.0f));
    }
    case kRings: {
      const Vec3 radial = q - q.dot(m.axis) * m.axis;
      return mix(Frac(radial.norm() * 1.7f + 0.8f * GradientNoise(q * 0.7f, m.seed)) * 0.9f);
    }
    case kGranite: {
      const float c = Cellular(q, m.seed);
      return mix(c < 0.35f ? 1.0f : 0.15f * (1.0f + GradientNoise(q * 3.0f, m.seed + 7)));
    }
    case kStripes: {
      const float t = Frac(q.dot(m.axis));
      return mix(t < 0.5f ? 0.0f : 1.0f);
    }
    case kDots: {
      const Vec3 f(Frac(q.x()) - 0.5f, Frac(q.y()) - 0.5f, Frac(q.z()) - 0.5f);
      return mix(f.norm() < 0.3f ? 1.0f : 0.0f);
    }
    case kStucco: return mix(0.5f * (1.0f - std::abs(GradientNoise(q * 1.5f, m.seed))) + 0.3f * Turbulence(q * 4.0f, m.seed, 2));
    case kGlyphs: {
      // Rows of short dark marks, like printed text or book spines.
      const Vec2 uv = PlaneCoordinates(q, normal);
      const float row = uv.y() * 3.0f;
      const int row_id = static_cast<int>(std::floor(row)), cell = static_cast<int>(std::floor(uv.x() * 9.0f));
      const uint32_t h = Hash(cell, row_id, 0, m.seed);
      const bool mark = Frac(row) > 0.25f && Frac(row) < 0.75f && (h & 3u) != 0 && Frac(uv.x() * 9.0f) < 0.7f;
      return mix(mark ? 1.0f : 0.0f);
    }
    case kParquet: {
      const Vec2 uv = PlaneCoordinates(q, normal);
      const int bx = static_cast<int>(std::floor(uv.x())), by = static_cast<int>(std::floor(uv.y()));
      const bool vertical = ((bx + by) & 1) != 0;
      const float along = vertical ? uv.y() : uv.x(), across = vertical ? uv.x() : uv.y();
      const float plank = std::floor(Frac(across) * 4.0f);
      const uint32_t h = Hash(bx, by, static_cast<int>(plank), m.seed);
      const bool seam = Frac(Frac(across) * 4.0f) < 0.06f || Frac(along) < 0.02f;
      return seam ? Vec3(m.color_b * 0.5f) : mix((h & 255u) / 255.0f * 0.6f);
    }
    default: return mix(0.1f * (1.0f + GradientNoise(q, m.seed)));
  }
}

Eigen::Matrix3f LookAt(const Vec3& eye, const Vec3& target, float roll) {
  const Vec3 z = (target - eye).normalized();
  Vec3 x = z.cross(Vec3::UnitZ());
  if (x.norm() < 1e-5f) x = Vec3::UnitX();
  x.normalize();
  const Vec3 y = z.cross(x);
  Eigen::Matrix3f R_world_cam;
  R_world_cam << x, y, z;
  return R_world_cam * Eigen::AngleAxisf(roll, Vec3::UnitZ()).toRotationMatrix();
}

}  // namespace

// --- The room grammar.
class RoomBuilder {
 public:
  RoomBuilder(UnseenRoom* room, uint64_t seed) : room_(room), draw_(seed) {}

  void Build() {
    MakeMaterials();
    MakeFloorPlan();
    MakeShell();
    MakeFixtures();
    const int objects = draw_.I(6, 13);
    for (int i = 0; i < objects; ++i) AddObject();
    MakeLights();
    MakePath();
    room_->geometry_ = std::make_unique<TriangleScene>(std::move(triangles_));
  }

 private:
  // --- Materials.
  int Material(int pattern, const Vec3& a, const Vec3& b, float scale, float specular = 0.0f) {
    UnseenMaterial m;
    m.pattern = pattern;
    m.color_a = a;
    m.color_b = b;
    m.scale = scale;
    m.axis = Vec3(draw_.U(-1, 1), draw_.U(-1, 1), draw_.U(-1, 1)).normalized();
    m.specular = specular;
    m.shininess = draw_.U(8, 80);
    m.seed = draw_.Bits();
    room_->materials_.push_back(m);
    return static_cast<int>(room_->materials_.size()) - 1;
  }
  Vec3 Colour(float lo, float hi) {
    // HSV-like: a hue on the colour wheel, a saturation, a value.
    const float h = draw_.U(0, 6), s = draw_.U(0.0f, 0.7f), v = draw_.U(lo, hi);
    const float c = v * s, x = c * (1 - std::abs(std::fmod(h, 2.0f) - 1)), m = v - c;
    Vec3 rgb = h < 1 ? Vec3(c, x, 0) : h < 2 ? Vec3(x, c, 0) : h < 3 ? Vec3(0, c, x) : h < 4 ? Vec3(0, x, c) : h < 5 ? Vec3(x, 0, c) : Vec3(c, 0, x);
    return rgb + Vec3::Constant(m);
  }
  int AnyMaterial(bool allow_flat) {
    const int pattern = draw_.I(allow_flat ? 0 : 1, kPatternCount - 1);
    const float scale = pattern == kGlyphs ? draw_.U(0.05f, 0.2f) : pattern == kParquet ? draw_.U(0.3f, 0.8f) : draw_.U(0.04f, 0.5f);
    return Material(pattern, Colour(0.2f, 0.95f), Colour(0.02f, 0.6f), scale, draw_.Chance(0.4f) ? draw_.U(0.05f, 0.5f) : 0.0f);
  }
  void MakeMaterials() {
    room_->sky_ = Vec3(draw_.U(0.12f, 0.3f), draw_.U(0.12f, 0.3f), draw_.U(0.15f, 0.35f));
    room_->ground_ = room_->sky_ * draw_.U(0.3f, 0.7f);
  }

  // --- Geometry helpers.
  void Tri(const Vec3& a, const Vec3& b, const Vec3& c, int material) { triangles_.push_back({a, b, c, material}); }
  void Quad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, int material) {
    Tri(a, b, c, material);
    Tri(a, c, d, material);
  }
  // Box of half sizes `half` at `center`, turned by `yaw` about z.
  void Box(const Vec3& center, const Vec3& half, float yaw, int material) {
    const Eigen::Matrix3f R = Eigen::AngleAxisf(yaw, Vec3::UnitZ()).toRotationMatrix();
    Vec3 p[8];
    for (int k = 0; k < 8; ++k) {
      p[k] = center + R * Vec3((k & 1 ? 1 : -1) * half.x(), (k & 2 ? 1 : -1) * half.y(), (k & 4 ? 1 : -1) * half.z());
    }
    const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& f : faces) Quad(p[f[0]], p[f[1]], p[f[2]], p[f[3]], material);
  }
  // A surface of revolution about the vertical line through `base`: profile (radius, height).
  void Lathe(const Vec3& base, const std::vector<Vec2>& profile, int segments, int material) {
    for (int s = 0; s < segments; ++s) {
      const float a0 = 6.2831853f * s / segments, a1 = 6.2831853f * (s + 1) / segments;
      for (size_t k = 0; k + 1 < profile.size(); ++k) {
        const auto at = [&](float a, const Vec2& rz) { return Vec3(base + Vec3(rz.x() * std::cos(a), rz.x() * std::sin(a), rz.y())); };
        Quad(at(a0, profile[k]), at(a1, profile[k]), at(a1, profile[k + 1]), at(a0, profile[k + 1]), material);
      }
    }
  }
  // A vertical prism over a convex polygon (world xy), from z0 to z1, with both caps.
  void Prism(const std::vector<Vec2>& polygon, float z0, float z1, int material) {
    const size_t n = polygon.size();
    Vec2 c = Vec2::Zero();
    for (const Vec2& p : polygon) c += p / static_cast<float>(n);
    for (size_t k = 0; k < n; ++k) {
      const Vec2 &a = polygon[k], &b = polygon[(k + 1) % n];
      Quad({a.x(), a.y(), z0}, {b.x(), b.y(), z0}, {b.x(), b.y(), z1}, {a.x(), a.y(), z1}, material);
      Tri({c.x(), c.y(), z1}, {a.x(), a.y(), z1}, {b.x(), b.y(), z1}, material);
      Tri({c.x(), c.y(), z0}, {b.x(), b.y(), z0}, {a.x(), a.y(), z0}, material);
    }
  }
  void Torus(const Vec3& center, float major, float minor, int material) {
    const int n = 28, m = 12;
    const auto at = [&](int i, int j) {
      const float u = 6.2831853f * i / n, v = 6.2831853f * j / m;
      return Vec3(center + Vec3((major + minor * std::cos(v)) * std::cos(u), (major + minor * std::cos(v)) * std::sin(u), minor * std::sin(v)));
    };
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < m; ++j) Quad(at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1), material);
    }
  }
  std::vector<Vec2> RegularPolygon(const Vec2& c, float r, int n, float phase) {
    std::vector<Vec2> p;
    for (int k = 0; k < n; ++k) {
      const float a = phase + 6.2831853f * k / n;
      p.emplace_back(c + r * Vec2(std::cos(a), std::sin(a)));
    }
    return p;
  }

  // --- Floor plan: a convex polygon around the origin with angled walls.
  void MakeFloorPlan() {
    const int n = draw_.I(5, 8);
    const float radius = draw_.U(2.2f, 3.6f), stretch = draw_.U(0.75f, 1.35f);
    std::vector<Vec2> points;
    for (int k = 0; k < n; ++k) {
      const float a = 6.2831853f * (k + draw_.U(-0.25f, 0.25f)) / n;
      const float r = radius * draw_.U(0.85f, 1.2f);
      points.emplace_back(r * std::cos(a) * stretch, r * std::sin(a) / stretch);
    }
    // Convex hull (monotone chain), counter-clockwise.
    std::sort(points.begin(), points.end(), [](const Vec2& a, const Vec2& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
    const auto cross = [](const Vec2& o, const Vec2& a, const Vec2& b) { return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x(); };
    std::vector<Vec2> hull;
    for (int pass = 0; pass < 2; ++pass) {
      const size_t start = hull.size();
      for (const Vec2& p : points) {
        while (hull.size() >= start + 2 && cross(hull[hull.size() - 2], hull.back(), p) <= 0) hull.pop_back();
        hull.push_back(p);
      }
      hull.pop_back();
      std::reverse(points.begin(), points.end());
    }
    floor_ = hull;
    height_ = draw_.U(2.4f, 3.3f);
    inradius_ = 1e9f;
    for (size_t k = 0; k < floor_.size(); ++k) inradius_ = std::min(inradius_, WallDistance(Vec2::Zero(), k));
  }
  // Distance from p to the line of wall k (positive inside).
  float WallDistance(const Vec2& p, size_t k) const {
    const Vec2 &a = floor_[k], &b = floor_[(k + 1) % floor_.size()];
    const Vec2 d = (b - a).normalized();
    return (p - a).x() * (-d.y()) + (p - a).y() * d.x();
  }
  bool Inside(const Vec2& p, float margin) const {
    for (size_t k = 0; k < floor_.size(); ++k) {
      if (WallDistance(p, k) < margin) return false;
    }
    return true;
  }

  void MakeShell() {
    const int wall = AnyMaterial(true), wainscot = AnyMaterial(true);
    const bool has_wainscot = draw_.Chance(0.5f);
    const float band = draw_.U(0.7f, 1.1f);
    const int floor_material = draw_.Chance(0.5f) ? Material(kParquet, Colour(0.3f, 0.7f), Colour(0.1f, 0.4f), draw_.U(0.4f, 0.9f), 0.2f)
                                                  : AnyMaterial(false);
    const int ceiling = Material(draw_.Chance(0.5f) ? kStucco : kFlat, Colour(0.7f, 0.95f), Colour(0.6f, 0.8f), draw_.U(0.1f, 0.4f));
    const int skirting = Material(kFlat, Colour(0.05f, 0.95f), Colour(0.05f, 0.9f), 1.0f, 0.3f);
    const size_t n = floor_.size();
    for (size_t k = 0; k < n; ++k) {
      const Vec2 &a = floor_[k], &b = floor_[(k + 1) % n];
      const float split = has_wainscot ? band : 0.0f;
      if (has_wainscot) Quad({a.x(), a.y(), 0}, {b.x(), b.y(), 0}, {b.x(), b.y(), split}, {a.x(), a.y(), split}, wainscot);
      Quad({a.x(), a.y(), split}, {b.x(), b.y(), split}, {b.x(), b.y(), height_}, {a.x(), a.y(), height_}, wall);
      // Skirting: a strip 1.5 cm into the room.
      const Vec2 d = (b - a).normalized(), in(-d.y(), d.x());
      const Vec2 sa = a + 0.015f * in, sb = b + 0.015f * in;
      Quad({sa.x(), sa.y(), 0}, {sb.x(), sb.y(), 0}, {sb.x(), sb.y(), 0.09f}, {sa.x(), sa.y(), 0.09f}, skirting);
    }
    Vec2 c = Vec2::Zero();
    for (const Vec2& p : floor_) c += p / static_cast<float>(n);
    for (size_t k = 0; k < n; ++k) {
      const Vec2 &a = floor_[k], &b = floor_[(k + 1) % n];
      Tri({c.x(), c.y(), 0}, {a.x(), a.y(), 0}, {b.x(), b.y(), 0}, floor_material);
      Tri({c.x(), c.y(), height_}, {b.x(), b.y(), height_}, {a.x(), a.y(), height_}, ceiling);
    }
  }

  // Windows (emissive, with a light inside), doors, columns and a platform.
  void MakeFixtures() {
    const size_t n = floor_.size();
    for (size_t k = 0; k < n; ++k) {
      const Vec2 &a = floor_[k], &b = floor_[(k + 1) % n];
      const float length = (b - a).norm();
      const Vec2 d = (b - a) / length, in(-d.y(), d.x());
      if (length < 1.6f) continue;
      const float pick = draw_.U();
      if (pick < 0.35f) {
        const float w = draw_.U(0.7f, std::min(1.8f, length - 0.6f)), at = draw_.U(0.3f, length - w - 0.3f);
        const float z0 = draw_.U(0.8f, 1.1f), z1 = std::min(height_ - 0.25f, z0 + draw_.U(0.9f, 1.5f));
        const Vec2 p0 = a + at * d + 0.006f * in, p1 = p0 + w * d;
        UnseenMaterial glass;
        glass.emissive = true;
        glass.color_a = Vec3(draw_.U(0.7f, 1.0f), draw_.U(0.8f, 1.0f), draw_.U(0.85f, 1.0f));
        room_->materials_.push_back(glass);
        Quad({p0.x(), p0.y(), z0}, {p1.x(), p1.y(), z0}, {p1.x(), p1.y(), z1}, {p0.x(), p0.y(), z1},
             static_cast<int>(room_->materials_.size()) - 1);
        const int frame = Material(kFlat, Colour(0.5f, 0.95f), Colour(0.4f, 0.9f), 1.0f, 0.2f);
        const Vec2 mid = (p0 + p1) / 2;
        const float yaw = std::atan2(d.y(), d.x());
        Box({mid.x(), mid.y(), z0 - 0.03f}, {w / 2 + 0.05f, 0.06f, 0.03f}, yaw, frame);
        Box({mid.x(), mid.y(), z1 + 0.03f}, {w / 2 + 0.05f, 0.04f, 0.03f}, yaw, frame);
        // Daylight: a bright, bluish light just inside the window.
        const Vec2 l = mid + 0.5f * in;
        room_->lights_.push_back({Vec3(l.x(), l.y(), (z0 + z1) / 2), Vec3(1.6f, 1.75f, 2.0f) * draw_.U(0.5f, 1.3f)});
      } else if (pick < 0.6f) {
        const float w = draw_.U(0.8f, 1.0f), at = draw_.U(0.2f, length - w - 0.2f);
        const Vec2 p0 = a + at * d + 0.006f * in, p1 = p0 + w * d;
        const int door = draw_.Chance(0.5f) ? Material(kRings, Colour(0.3f, 0.6f), Colour(0.1f, 0.3f), draw_.U(0.01f, 0.04f), 0.2f)
                                            : Material(kFlat, Colour(0.05f, 0.9f), Colour(0.05f, 0.9f), 1.0f, 0.3f);
        Quad({p0.x(), p0.y(), 0}, {p1.x(), p1.y(), 0}, {p1.x(), p1.y(), 2.05f}, {p0.x(), p0.y(), 2.05f}, door);
      }
    }
    const int columns = draw_.I(0, 2);
    for (int c = 0; c < columns; ++c) {
      const size_t k = static_cast<size_t>(draw_.I(0, static_cast<int>(n) - 1));
      const Vec2 &a = floor_[k], &b = floor_[(k + 1) % n];
      const Vec2 d = (b - a).normalized(), in(-d.y(), d.x());
      const float r = draw_.U(0.12f, 0.3f);
      const Vec2 at = a + draw_.U(0.2f, 0.8f) * (b - a) + (r + 0.02f) * in;
      Prism(RegularPolygon(at, r, draw_.Chance(0.5f) ? 8 : 4, draw_.U(0, 1)), 0, height_, AnyMaterial(true));
      taken_.push_back({at, r + 0.05f});
    }
    if (draw_.Chance(0.35f)) {
      // A platform along one wall: a low prism between the wall and a parallel line.
      const size_t k = static_cast<size_t>(draw_.I(0, static_cast<int>(n) - 1));
      const Vec2 &a = floor_[k], &b = floor_[(k + 1) % n];
      const Vec2 d = (b - a).normalized(), in(-d.y(), d.x());
      const float depth = draw_.U(0.5f, 0.9f), h = draw_.U(0.12f, 0.35f);
      const Vec2 a1 = a + 0.15f * d, b1 = b - 0.15f * d;
      Prism({a1 + 0.01f * in, b1 + 0.01f * in, b1 + depth * in, a1 + depth * in}, 0, h, AnyMaterial(false));
      platform_ = {k, depth, h};
    }
  }

  // --- Objects.
  // A free spot for a footprint of radius r; against a wall (with its yaw) or free-standing.
  bool Spot(float r, bool against_wall, Vec2* at, float* yaw) {
    for (int attempt = 0; attempt < 80; ++attempt) {
      if (against_wall) {
        const size_t k = static_cast<size_t>(draw_.I(0, static_cast<int>(floor_.size()) - 1));
        const Vec2 &a = floor_[k], &b = floor_[(k + 1) % floor_.size()];
        const Vec2 d = (b - a).normalized(), in(-d.y(), d.x());
        *at = a + draw_.U(0.15f, 0.85f) * (b - a) + (r + 0.03f) * in;
        *yaw = std::atan2(d.y(), d.x());
      } else {
        const float ang = draw_.U(0, 6.2831853f), dist = draw_.U(0.3f, 1.0f) * (inradius_ + 0.5f);
        *at = dist * Vec2(std::cos(ang), std::sin(ang));
        *yaw = draw_.U(0, 6.2831853f);
      }
      if (!Inside(*at, r + 0.02f) || at->norm() < FreeRadius() + 0.45f + r) continue;
      if (platform_.depth > 0 && WallDistance(*at, platform_.wall) < platform_.depth + r) continue;
      bool clear = true;
      for (const auto& [c, rc] : taken_) clear = clear && (c - *at).norm() > r + rc;
      if (!clear) continue;
      taken_.push_back({*at, r});
      return true;
    }
    return false;
  }
  float FreeRadius() const { return std::max(0.25f, inradius_ - 1.5f); }

  void AddObject() {
    Vec2 at;
    float yaw;
    switch (draw_.I(0, 10)) {
      case 0: {  // pedestal table with a vase or a bowl
        const float r = draw_.U(0.35f, 0.6f), h = draw_.U(0.65f, 0.78f);
        if (!Spot(r, false, &at, &yaw)) return;
        const int m = AnyMaterial(false);
        Lathe({at.x(), at.y(), 0}, {{0.0f, 0.0f}, {0.25f, 0.0f}, {0.25f, 0.03f}, {0.045f, 0.06f}, {0.035f, h - 0.05f},
                                    {0.1f, h - 0.03f}, {r, h - 0.03f}, {r, h}, {0.0f, h}}, 24, m);
        AddVessel({at.x() + draw_.U(-0.1f, 0.1f), at.y() + draw_.U(-0.1f, 0.1f), h});
        return;
      }
      case 1: {  // stool
        const float r = draw_.U(0.15f, 0.22f), h = draw_.U(0.4f, 0.7f);
        if (!Spot(r + 0.05f, false, &at, &yaw)) return;
        Lathe({at.x(), at.y(), 0}, {{0.0f, 0.0f}, {r + 0.05f, 0.0f}, {0.03f, h * 0.6f}, {0.03f, h - 0.05f}, {r, h - 0.04f}, {r, h}, {0.0f, h}},
              18, AnyMaterial(false));
        return;
      }
      case 2: {  // armchair
        const float w = draw_.U(0.7f, 0.95f), dpt = draw_.U(0.7f, 0.9f);
        if (!Spot(0.5f * std::hypot(w, dpt), draw_.Chance(0.5f), &at, &yaw)) return;
        const int m = AnyMaterial(false);
        const Eigen::Matrix3f R = Eigen::AngleAxisf(yaw, Vec3::UnitZ()).toRotationMatrix();
        const auto local = [&](float x, float y, float z) { return Vec3(Vec3(at.x(), at.y(), 0) + R * Vec3(x, y, z)); };
        Box(local(0, 0, 0.2f), {w / 2, dpt / 2, 0.2f}, yaw, m);
        Box(local(0, -dpt / 2 + 0.1f, 0.6f), {w / 2, 0.1f, 0.3f}, yaw, m);
        for (const float s : {-1.0f, 1.0f}) Box(local(s * (w / 2 - 0.08f), 0.05f, 0.5f), {0.08f, dpt / 2 - 0.05f, 0.1f}, yaw, m);
        return;
      }
      case 3: {  // bookcase full of books
        const float w = draw_.U(0.8f, 2.0f), dpt = draw_.U(0.25f, 0.4f), h = draw_.U(1.0f, std::min(2.3f, height_ - 0.2f));
        if (!Spot(0.5f * std::hypot(w, dpt), true, &at, &yaw)) return;
        const int frame = AnyMaterial(true);
        const Eigen::Matrix3f R = Eigen::AngleAxisf(yaw, Vec3::UnitZ()).toRotationMatrix();
        const auto local = [&](float x, float y, float z) { return Vec3(Vec3(at.x(), at.y(), 0) + R * Vec3(x, y, z)); };
        Box(local(0, -dpt / 2 + 0.01f, h / 2), {w / 2, 0.01f, h / 2}, yaw, frame);
        for (const float s : {-1.0f, 1.0f}) Box(local(s * (w / 2 - 0.01f), 0, h / 2), {0.01f, dpt / 2, h / 2}, yaw, frame);
        const int shelves = std::max(2, static_cast<int>(h / 0.35f));
        for (int k = 0; k <= shelves; ++k) {
          const float z = h * k / shelves;
          Box(local(0, 0, z + 0.01f), {w / 2, dpt / 2, 0.01f}, yaw, frame);
          if (k == shelves) break;
          float x = -w / 2 + 0.03f;
          while (x < w / 2 - 0.06f) {
            const float t = draw_.U(0.015f, 0.045f), bh = draw_.U(0.6f, 0.95f) * (h / shelves - 0.03f);
            if (draw_.Chance(0.85f)) {
              const int book = Material(draw_.Chance(0.5f) ? kGlyphs : kFlat, Colour(0.05f, 0.9f), Colour(0.5f, 0.95f), draw_.U(0.03f, 0.08f));
              Box(local(x + t, draw_.U(-0.02f, 0.02f), z + 0.02f + bh / 2), {t, dpt / 2 - 0.04f, bh / 2}, yaw, book);
            }
            x += 2 * t + 0.003f;
          }
        }
        return;
      }
      case 4: {  // sculpture on a plinth: pyramid or torus
        const float r = draw_.U(0.2f, 0.35f), h = draw_.U(0.5f, 1.0f);
        if (!Spot(r, false, &at, &yaw)) return;
        Box({at.x(), at.y(), h / 2}, {r, r, h / 2}, yaw, AnyMaterial(true));
        const int m = Material(draw_.Chance(0.5f) ? kMarble : kGranite, Colour(0.5f, 0.95f), Colour(0.05f, 0.5f), draw_.U(0.05f, 0.3f), 0.5f);
        if (draw_.Chance(0.5f)) {
          const Vec3 top(at.x(), at.y(), h + draw_.U(0.25f, 0.6f));
          const std::vector<Vec2> base = RegularPolygon(at, r * 0.9f, draw_.I(3, 4), yaw);
          for (size_t k = 0; k < base.size(); ++k) {
            const Vec2 &a = base[k], &b = base[(k + 1) % base.size()];
            Tri({a.x(), a.y(), h}, {b.x(), b.y(), h}, top, m);
          }
        } else {
          const float major = r * 0.7f, minor = draw_.U(0.03f, 0.08f);
          Torus({at.x(), at.y(), h + minor}, major, minor, m);
        }
        return;
      }
      case 5: {  // desk with a trapezoid top, box legs and a lamp
        const float w = draw_.U(1.0f, 1.6f), dpt = draw_.U(0.55f, 0.8f), h = draw_.U(0.72f, 0.78f);
        if (!Spot(0.5f * std::hypot(w, dpt), true, &at, &yaw)) return;
        const Eigen::Matrix3f R = Eigen::AngleAxisf(yaw, Vec3::UnitZ()).toRotationMatrix();
        const auto local2 = [&](float x, float y) { return Vec2(at + (R * Vec3(x, y, 0)).head<2>()); };
        const float narrow = draw_.U(0.75f, 1.0f);
        Prism({local2(-w / 2, -dpt / 2), local2(w / 2, -dpt / 2), local2(narrow * w / 2, dpt / 2), local2(-narrow * w / 2, dpt / 2)},
              h - 0.04f, h, AnyMaterial(false));
        const int legs = AnyMaterial(true);
        for (const float sx : {-1.0f, 1.0f}) {
          for (const float sy : {-1.0f, 1.0f}) {
            const Vec2 p = local2(sx * (narrow * w / 2 - 0.06f), sy * (dpt / 2 - 0.06f));
            Box({p.x(), p.y(), (h - 0.04f) / 2}, {0.025f, 0.025f, (h - 0.04f) / 2}, yaw, legs);
          }
        }
        const Vec2 lamp = local2(draw_.U(-w / 3, w / 3), -dpt / 4);
        Lathe({lamp.x(), lamp.y(), h}, {{0.0f, 0.0f}, {0.08f, 0.0f}, {0.01f, 0.03f}, {0.01f, 0.35f}, {0.14f, 0.3f}, {0.05f, 0.45f}, {0.0f, 0.45f}},
              16, AnyMaterial(false));
        room_->lights_.push_back({Vec3(lamp.x(), lamp.y(), h + 0.28f), Vec3(0.35f, 0.3f, 0.22f)});
        AddVessel({lamp.x() + 0.3f, lamp.y(), h});
        return;
      }
      case 6: {  // rug: a flat polygon on the floor
        const float r = draw_.U(0.5f, 1.1f);
        if (!Spot(0.2f, false, &at, &yaw)) return;
        Prism(RegularPolygon(at, r, draw_.Chance(0.5f) ? 24 : 4, yaw), 0.0f, 0.008f,
              Material(draw_.Chance(0.5f) ? kStripes : kDots, Colour(0.1f, 0.8f), Colour(0.05f, 0.7f), draw_.U(0.05f, 0.2f)));
        taken_.pop_back();  // others may stand on a rug
        return;
      }
      case 7: {  // curtain: a wavy strip along a wall
        const float w = draw_.U(0.8f, 1.8f);
        if (!Spot(0.12f, true, &at, &yaw)) return;
        const Vec2 d(std::cos(yaw), std::sin(yaw)), in(-d.y(), d.x());
        const int m = Material(draw_.Chance(0.5f) ? kStripes : kFlat, Colour(0.2f, 0.9f), Colour(0.1f, 0.7f), draw_.U(0.05f, 0.2f));
        const int folds = static_cast<int>(w / 0.12f);
        const float top = height_ - 0.1f;
        for (int k = 0; k < 4 * folds; ++k) {
          const float s0 = -w / 2 + w * k / (4 * folds), s1 = -w / 2 + w * (k + 1) / (4 * folds);
          const float o0 = 0.05f * std::sin(6.2831853f * k / 4), o1 = 0.05f * std::sin(6.2831853f * (k + 1) / 4);
          const Vec2 p0 = at + s0 * d + o0 * in, p1 = at + s1 * d + o1 * in;
          Quad({p0.x(), p0.y(), 0.02f}, {p1.x(), p1.y(), 0.02f}, {p1.x(), p1.y(), top}, {p0.x(), p0.y(), top}, m);
        }
        return;
      }
      case 8: {  // floor lamp with a conical shade and its light
        if (!Spot(0.25f, false, &at, &yaw)) return;
        const float h = draw_.U(1.3f, std::min(1.8f, height_ - 0.4f));
        Lathe({at.x(), at.y(), 0}, {{0.0f, 0.0f}, {0.16f, 0.0f}, {0.16f, 0.02f}, {0.015f, 0.03f}, {0.015f, h - 0.2f}, {0.22f, h - 0.25f},
                                    {0.1f, h}, {0.0f, h}},
              20, AnyMaterial(false));
        room_->lights_.push_back({Vec3(at.x(), at.y(), h - 0.32f), Vec3(0.8f, 0.7f, 0.5f) * draw_.U(0.6f, 1.4f)});
        return;
      }
      case 9: {  // a pile of boxes
        const float r = draw_.U(0.25f, 0.5f);
        if (!Spot(r, draw_.Chance(0.5f), &at, &yaw)) return;
        float z = 0.0f;
        const int count = draw_.I(1, 3);
        for (int k = 0; k < count; ++k) {
          const Vec3 half(draw_.U(0.6f, 1.0f) * r * 0.7f, draw_.U(0.6f, 1.0f) * r * 0.7f, draw_.U(0.1f, 0.3f));
          Box({at.x(), at.y(), z + half.z()}, half, yaw + draw_.U(-0.5f, 0.5f), AnyMaterial(false));
          z += 2 * half.z();
        }
        return;
      }
      default: {  // potted plant: a pot and a ball of leaves
        const float r = draw_.U(0.12f, 0.25f), h = draw_.U(0.25f, 0.5f);
        if (!Spot(r * 2.0f, false, &at, &yaw)) return;
        Lathe({at.x(), at.y(), 0}, {{0.0f, 0.0f}, {r * 0.7f, 0.0f}, {r, h}, {0.0f, h}}, 16, AnyMaterial(false));
        const float br = r * draw_.U(1.3f, 2.0f);
        std::vector<Vec2> ball;
        for (int k = 0; k <= 10; ++k) {
          const float a = -1.5707963f + 3.1415926f * k / 10;
          ball.emplace_back(br * std::cos(a), br + br * std::sin(a));
        }
        Lathe({at.x(), at.y(), h - 0.05f}, ball, 14, Material(kGranite, Vec3(0.15f, 0.5f, 0.12f) * draw_.U(0.6f, 1.2f), Vec3(0.03f, 0.15f, 0.04f), 0.04f));
        return;
      }
    }
  }
  // A vase or a bowl standing at `base`.
  void AddVessel(const Vec3& base) {
    const int m = Material(draw_.Chance(0.5f) ? kFlat : kMarble, Colour(0.1f, 0.95f), Colour(0.1f, 0.7f), 0.05f, 0.6f);
    if (draw_.Chance(0.5f)) {
      const float r = draw_.U(0.05f, 0.1f), h = draw_.U(0.15f, 0.35f);
      Lathe(base, {{0.0f, 0.0f}, {r * 0.6f, 0.0f}, {r, h * 0.35f}, {r * 0.4f, h * 0.85f}, {r * 0.5f, h}, {0.0f, h}}, 16, m);
    } else {
      const float r = draw_.U(0.08f, 0.16f);
      Lathe(base, {{0.0f, 0.0f}, {r * 0.4f, 0.0f}, {r, r * 0.5f}, {r * 0.95f, r * 0.55f}, {0.0f, 0.05f}}, 18, m);
    }
  }

  void MakeLights() {
    const int count = draw_.I(1, 3);
    for (int k = 0; k < count; ++k) {
      const float a = draw_.U(0, 6.2831853f), r = draw_.U(0.0f, 0.6f) * inradius_;
      room_->lights_.push_back({Vec3(r * std::cos(a), r * std::sin(a), height_ - draw_.U(0.2f, 0.5f)),
                                Vec3::Constant(draw_.U(2.0f, 5.0f) / count).cwiseProduct(Vec3(1.0f, draw_.U(0.9f, 1.0f), draw_.U(0.8f, 1.0f)))});
    }
  }

  void MakePath() {
    room_->center_ = Vec2::Zero();
    room_->free_radius_ = FreeRadius();
    room_->height_ = std::min(draw_.U(1.1f, 1.7f), height_ - 0.6f);
    for (int k = 0; k < 6; ++k) {
      room_->freq_[k] = draw_.U(0.15f, 0.45f);
      room_->phase_[k] = draw_.U(0, 6.2831853f);
    }
  }

  struct Platform {
    size_t wall = 0;
    float depth = 0.0f, height = 0.0f;
  };

  UnseenRoom* room_;
  Draw draw_;
  std::vector<Triangle> triangles_;
  std::vector<Vec2> floor_;
  float height_ = 2.6f, inradius_ = 1.0f;
  std::vector<std::pair<Vec2, float>> taken_;
  Platform platform_;
};

std::string UnseenOptions::Validate() const {
  return Validator("")
      .InRange("sequences", sequences, 1, 1000)
      .InRange("frames", frames, 2, 100000)
      .AtLeast("seed", seed, 0)
      .InRange("scale", scale, 0.05, 2.0)
      .message();
}

UnseenRoom::UnseenRoom(uint64_t seed) : seed_(seed) { RoomBuilder(this, seed).Build(); }

Pose UnseenRoom::PoseAt(double time) const {
  const auto wave = [&](int k, double scale) { return std::sin(freq_[k] * scale * time + phase_[k]); };
  const float r = free_radius_;
  const Vec3 eye(center_.x() + r * static_cast<float>(0.65 * wave(0, 1.0) + 0.35 * wave(1, 2.3)),
                 center_.y() + r * static_cast<float>(0.65 * wave(2, 1.0) + 0.35 * wave(3, 1.7)),
                 height_ + 0.12f * static_cast<float>(wave(4, 1.0)));
  // The target sweeps around the room at ~0.35 rad/s, lower than the eye.
  const double heading = phase_[5] + 0.35 * time + 0.4 * wave(5, 1.3);
  const Vec3 target(center_.x() + 2.5f * static_cast<float>(std::cos(heading)), center_.y() + 2.5f * static_cast<float>(std::sin(heading)),
                    0.55f + 0.25f * static_cast<float>(wave(1, 0.7)));
  const Eigen::Matrix3f R_world_cam = LookAt(eye, target, 0.03f * static_cast<float>(wave(3, 2.0)));
  const Pose T_world_cam(Eigen::Quaterniond(R_world_cam.cast<double>()), eye.cast<double>());
  return T_world_cam.Inverse();
}

void UnseenRoom::Render(const PinholeCamera& camera, double time, cv::Mat* bgr, cv::Mat* depth) const {
  const Pose T_world_cam = PoseAt(time).Inverse();
  const Eigen::Matrix3f R = T_world_cam.R().cast<float>();
  const Vec3 origin = T_world_cam.translation().cast<float>();
  const int w = camera.width(), h = camera.height();
  bgr->create(h, w, CV_8UC3);
  depth->create(h, w, CV_32FC1);
  const uint32_t noise_seed = static_cast<uint32_t>(seed_ ^ static_cast<uint64_t>(time * 1000.0));
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      cv::Vec3b* out = bgr->ptr<cv::Vec3b>(v);
      float* z = depth->ptr<float>(v);
      for (int u = 0; u < w; ++u) {
        const Vec3 direction = R * camera.Ray(Eigen::Vector2d(u, v)).cast<float>();  // z_cam = 1: t is depth
        RayHit hit;
        Vec3 radiance = Vec3::Zero();
        if (geometry_->Intersect(origin, direction, &hit, 1e-3f)) {
          z[u] = hit.t;
          const Triangle& tri = geometry_->triangles()[hit.triangle];
          const UnseenMaterial& m = materials_[tri.material];
          const Vec3 p = origin + hit.t * direction;
          if (m.emissive) {
            radiance = m.color_a;
          } else {
            const Vec3 albedo = Albedo(m, p, hit.normal);
            Vec3 diffuse = ground_ + (sky_ - ground_) * (0.5f + 0.5f * hit.normal.z());
            Vec3 specular = Vec3::Zero();
            const Vec3 view = -direction.normalized();
            for (const UnseenLight& light : lights_) {
              const Vec3 to_light = light.position - p;
              const float d2 = to_light.squaredNorm();
              const Vec3 l = to_light / std::sqrt(d2);
              const float cosine = hit.normal.dot(l);
              if (cosine <= 0 || geometry_->Occluded(p + 1e-3f * hit.normal, to_light, 1e-3f, 0.999f)) continue;
              diffuse += light.intensity * (cosine / d2);
              if (m.specular > 0) {
                const float nh = std::max(0.0f, hit.normal.dot((l + view).normalized()));
                specular += light.intensity * (m.specular * std::pow(nh, m.shininess) / d2);
              }
            }
            radiance = albedo.cwiseProduct(diffuse) + specular;
          }
        } else {
          z[u] = 0.0f;
        }
        // Filmic-like tone curve x / (1 + x) after an exposure of 1.6, then gamma 2.2, noise σ ≈ 1.2.
        const uint32_t hn = Hash(u, v, 7, noise_seed);
        const float noise = 1.2f * (((hn & 0xffff) + ((hn >> 16) & 0xffff)) / 65535.0f - 1.0f) * 1.7320508f;
        cv::Vec3b px;
        for (int c = 0; c < 3; ++c) {
          const float x = 1.6f * radiance[2 - c];
          const float toned = std::pow(x / (1.0f + x), 1.0f / 2.2f);
          px[c] = cv::saturate_cast<uchar>(255.0f * toned + noise);
        }
        out[u] = px;
      }
    }
  });
}

PinholeCamera UnseenCamera(double scale) {
  const PinholeCamera tum(535.4, 539.2, 320.1, 247.6, 640, 480);
  if (scale == 1.0) return tum;
  return tum.Resized(std::max(8, static_cast<int>(std::lround(640 * scale))),
                     std::max(8, static_cast<int>(std::lround(480 * scale))));
}

void WriteUnseenTum(const UnseenOptions& options, const std::string& folder, ProgressBar& progress) {
  const std::string invalid = options.Validate();
  if (!invalid.empty()) throw Error(InSection("unseen", invalid));
  const PinholeCamera camera = UnseenCamera(options.scale);
  for (int i = 0; i < options.sequences; ++i) {
    char name[64];
    std::snprintf(name, sizeof(name), "rgbd_dataset_freiburg3_unseen_%04d", i);
    const std::string dir = folder + "/" + name;
    CreateDirectories(dir + "/rgb");
    CreateDirectories(dir + "/depth");
    // Seeds of the unseen world never meet the training world's: another derivation.
    const uint64_t seed = (static_cast<uint64_t>(options.seed) << 20) ^ (0x5eed0000ull + static_cast<uint64_t>(i) * 0x9e37ull);
    const UnseenRoom room(seed);
    const double start = 1500000000.0 + 1000.0 * i;
    std::string rgb_list = "# color images\n# timestamp filename\n", depth_list = "# depth maps\n# timestamp filename\n";
    std::string gt = "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
    std::vector<cv::Mat> preview;
    for (int f = 0; f < options.frames; ++f) {
      const double time = f / 30.0;
      char stamp[32];
      std::snprintf(stamp, sizeof(stamp), "%.6f", start + time);
      cv::Mat bgr, depth;
      room.Render(camera, time, &bgr, &depth);
      WriteImage(dir + "/rgb/" + stamp + ".png", bgr);
      WriteDepthPng(dir + "/depth/" + stamp + ".png", depth, 5000.0);
      rgb_list += std::string(stamp) + " rgb/" + stamp + ".png\n";
      depth_list += std::string(stamp) + " depth/" + stamp + ".png\n";
      gt += ToTumLine({start + time, room.PoseAt(time)}) + "\n";
      if (f % std::max(1, options.frames / 4) == 0 && preview.size() < 8) {
        preview.push_back(bgr);
        preview.push_back(ColorizeDepth(depth, 0.3, 8.0));
      }
      progress.Advance();
    }
    WriteFileAtomic(dir + "/rgb.txt", rgb_list);
    WriteFileAtomic(dir + "/depth.txt", depth_list);
    WriteFileAtomic(dir + "/groundtruth.txt", gt);
    WriteImage(dir + "/preview.png", MakeMontage(preview, 2));
    // The ground-truth surface, as the synthetic TUM writer adds it (docs/formats.md).
    synth::TriangleMesh mesh;
    for (const Triangle& t : room.geometry().triangles()) {
      const int base = static_cast<int>(mesh.vertices.size());
      for (const Vec3& p : {t.a, t.b, t.c}) {
        mesh.vertices.push_back(p);
        mesh.colors.emplace_back(200, 200, 200);
      }
      mesh.triangles.emplace_back(base, base + 1, base + 2);
    }
    synth::WritePly(dir + "/mesh.ply", mesh);
  }
}

std::string WriteUnseenDataset(const UnseenOptions& options, const std::string& out, bool overwrite) {
  const std::string invalid = options.Validate();
  if (!invalid.empty()) throw Error(InSection("unseen", invalid));
  StagingDir staging(out, overwrite);
  {
    ProgressBar progress("synth unseen", static_cast<int64_t>(options.sequences) * options.frames, "frames");
    WriteUnseenTum(options, staging.path(), progress);
  }
  staging.Commit();
  return staging.final_path() + "/rgbd_dataset_freiburg3_unseen_0000";
}

}  // namespace bbc::unseen
