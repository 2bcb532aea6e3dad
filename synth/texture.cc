#include "synth/texture.h"

#include <algorithm>
#include <cmath>

namespace bbc::synth {
namespace {

inline double Frac(double x) { return x - std::floor(x); }
inline float Smooth(float t) { return t * t * (3.0f - 2.0f * t); }

// Uniform in [0, 1) from a lattice point.
inline float LatticeValue(uint64_t seed, int64_t i, int64_t j) {
  const uint64_t h = HashCombine(HashCombine(seed, static_cast<uint64_t>(i)), static_cast<uint64_t>(j));
  return static_cast<float>(h >> 40) * (1.0f / 16777216.0f);
}

inline Eigen::Vector3f Mix(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float t) {
  return a + (b - a) * t;
}

// A saturated colour from a hash (posters).
Eigen::Vector3f PaletteColor(uint64_t h) {
  static const float kPalette[][3] = {{0.85f, 0.12f, 0.10f}, {0.10f, 0.35f, 0.80f},
                                      {0.95f, 0.80f, 0.10f}, {0.10f, 0.60f, 0.25f},
                                      {0.95f, 0.95f, 0.92f}, {0.05f, 0.05f, 0.06f},
                                      {0.90f, 0.45f, 0.10f}, {0.55f, 0.15f, 0.60f}};
  const float* c = kPalette[h % 8];
  return {c[0], c[1], c[2]};
}

Eigen::Vector3f Poster(const Material& m, double s, double t) {
  // The poster plane is cut into cells of `scale`; each cell holds one rectangle or disc
  // with sharp edges on a background, so edges are everywhere and nothing is blurred.
  const double u = s / m.scale, v = t / m.scale;
  const int64_t i = static_cast<int64_t>(std::floor(u)), j = static_cast<int64_t>(std::floor(v));
  const uint64_t h = HashCombine(HashCombine(m.seed ^ 0x9e3779b97f4a7c15ull, i), j);
  const double fu = Frac(u), fv = Frac(v);
  const Eigen::Vector3f background = PaletteColor(h >> 7);
  Eigen::Vector3f foreground = PaletteColor(h >> 13);
  if (foreground == background) foreground = Eigen::Vector3f::Ones() - background;
  const double a = 0.15 + 0.25 * ((h >> 20) & 255) / 255.0;  // size of the figure
  const double cu = 0.5 + (((h >> 28) & 255) / 255.0 - 0.5) * (1.0 - 2 * a) * 0.8;
  const double cv = 0.5 + (((h >> 36) & 255) / 255.0 - 0.5) * (1.0 - 2 * a) * 0.8;
  bool inside;
  if ((h >> 44) & 1) {
    inside = (fu - cu) * (fu - cu) + (fv - cv) * (fv - cv) < a * a;
  } else {
    inside = std::abs(fu - cu) < a && std::abs(fv - cv) < a * 0.7;
  }
  return inside ? foreground : background;
}

}  // namespace

float ValueNoise(uint64_t seed, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int64_t i = static_cast<int64_t>(fx), j = static_cast<int64_t>(fy);
  const float tx = Smooth(static_cast<float>(x - fx)), ty = Smooth(static_cast<float>(y - fy));
  const float v00 = LatticeValue(seed, i, j), v10 = LatticeValue(seed, i + 1, j);
  const float v01 = LatticeValue(seed, i, j + 1), v11 = LatticeValue(seed, i + 1, j + 1);
  const float a = v00 + (v10 - v00) * tx;
  const float b = v01 + (v11 - v01) * tx;
  return a + (b - a) * ty;
}

float FractalNoise(uint64_t seed, double x, double y, int octaves) {
  float sum = 0.0f, norm = 0.0f, amplitude = 1.0f;
  for (int o = 0; o < octaves; ++o) {
    sum += amplitude * ValueNoise(seed + 7919 * o, x, y);
    norm += amplitude;
    amplitude *= 0.5f;
    x *= 2.03;
    y *= 2.03;
  }
  return sum / norm;
}

Eigen::Vector3f EvaluateTexture(const Material& m, double s, double t) {
  switch (m.kind) {
    case TextureKind::kNoise: {
      const float n = FractalNoise(m.seed, s / m.scale, t / m.scale, 4);
      return Mix(m.color_a, m.color_b, std::clamp((n - 0.2f) * 1.6f, 0.0f, 1.0f));
    }
    case TextureKind::kWood: {
      const float warp = FractalNoise(m.seed, s / (4 * m.scale), t / m.scale, 3);
      const double ring = Frac(s / m.scale + 1.5 * warp);
      const float stripe = Smooth(static_cast<float>(std::abs(2.0 * ring - 1.0)));
      const float grain = 0.85f + 0.15f * ValueNoise(m.seed + 1, s * 40.0, t * 2.0);
      return Mix(m.color_a, m.color_b, stripe) * grain;
    }
    case TextureKind::kTiles: {
      const double u = s / m.scale, v = t / m.scale;
      const double fu = Frac(u), fv = Frac(v);
      const double grout = 0.04;
      if (fu < grout || fv < grout) return m.color_b * 0.5f;
      const float variation =
          LatticeValue(m.seed, static_cast<int64_t>(std::floor(u)), static_cast<int64_t>(std::floor(v)));
      return Mix(m.color_a, m.color_b, 0.35f * variation);
    }
    case TextureKind::kPoster:
      return Poster(m, s, t);
    case TextureKind::kLowTexture: {
      const float n = FractalNoise(m.seed, s / 2.0, t / 2.0, 2);
      return m.color_a * (0.96f + 0.04f * n);
    }
    case TextureKind::kFabric: {
      // Threads of period `scale` in s and t, each thread's brightness varying along it.
      const double ps = s / m.scale, pt = t / m.scale;
      const float warp = static_cast<float>(0.5 + 0.5 * std::sin(2 * M_PI * ps));
      const float weft = static_cast<float>(0.5 + 0.5 * std::sin(2 * M_PI * pt));
      const bool over = (static_cast<int64_t>(std::floor(ps)) + static_cast<int64_t>(std::floor(pt))) & 1;
      const float slub = ValueNoise(m.seed, over ? ps * 0.25 : pt * 0.25, over ? std::floor(pt) : std::floor(ps));
      const float thread = (over ? warp : weft) * (0.6f + 0.4f * slub);
      return Mix(m.color_b, m.color_a, 0.35f + 0.65f * thread);
    }
    case TextureKind::kPlaster: {
      const float n = FractalNoise(m.seed, s / m.scale, t / m.scale, 5);
      return Mix(m.color_a, m.color_b, std::clamp((n - 0.3f) * 1.2f, 0.0f, 1.0f) * 0.5f);
    }
    case TextureKind::kCarpet: {
      const float coarse = FractalNoise(m.seed, s / (8 * m.scale), t / (8 * m.scale), 3);
      const float fibre = LatticeValue(m.seed + 3, static_cast<int64_t>(std::floor(s / m.scale)),
                                       static_cast<int64_t>(std::floor(t / m.scale)));
      return Mix(m.color_a, m.color_b, std::clamp(0.6f * coarse + 0.4f * fibre, 0.0f, 1.0f));
    }
    case TextureKind::kPhoto: {
      // Domain-warped noise, posterized: regions with sharp boundaries, smooth shading inside
      // them, and colours from both materials and a third hue field.
      const double u = s / m.scale, v = t / m.scale;
      const double wu = u + 2.0 * FractalNoise(m.seed + 11, u * 0.5, v * 0.5, 3);
      const double wv = v + 2.0 * FractalNoise(m.seed + 12, u * 0.5, v * 0.5, 3);
      const float field = FractalNoise(m.seed, wu, wv, 4);
      const float level = std::floor(field * 5.0f) / 4.0f;
      const float shade = 0.75f + 0.25f * FractalNoise(m.seed + 13, u * 3.0, v * 3.0, 2);
      const Eigen::Vector3f hue(FractalNoise(m.seed + 21, wu * 0.3, wv * 0.3, 2),
                                FractalNoise(m.seed + 22, wu * 0.3, wv * 0.3, 2),
                                FractalNoise(m.seed + 23, wu * 0.3, wv * 0.3, 2));
      return Mix(Mix(m.color_a, m.color_b, level), hue, 0.4f) * shade;
    }
    case TextureKind::kBrick: {
      const double row = t / (0.5 * m.scale);
      const int64_t j = static_cast<int64_t>(std::floor(row));
      const double col = s / m.scale + ((j & 1) ? 0.5 : 0.0);
      const int64_t i = static_cast<int64_t>(std::floor(col));
      if (Frac(row) < 0.08 || Frac(col) < 0.04) return m.color_b * 0.4f + Eigen::Vector3f::Constant(0.35f);
      const float variation = LatticeValue(m.seed, i, j);
      const float grain = 0.9f + 0.1f * ValueNoise(m.seed + 5, s * 30.0, t * 30.0);
      return Mix(m.color_a, m.color_b, 0.5f * variation) * grain;
    }
    case TextureKind::kChecker: {
      const int64_t i = static_cast<int64_t>(std::floor(s / m.scale));
      const int64_t j = static_cast<int64_t>(std::floor(t / m.scale));
      return ((i + j) & 1) ? m.color_a : m.color_b;
    }
  }
  return m.color_a;
}

}  // namespace bbc::synth
