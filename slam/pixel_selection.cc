#include "slam/pixel_selection.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "common/check.h"

namespace bbc {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxPyramidLevels = 8;
constexpr int kMaxCellSizeIterations = 8;
// The adaptation stops once the count is this close to the target (fraction of it).
constexpr double kCountTolerance = 0.03;

// One level of the gradient pyramid: level l has pixels of 2^l x 2^l full-resolution pixels.
struct GradientLevel {
  int width = 0, height = 0;
  std::vector<float> gx, gy, magnitude;
  // Block threshold (already times level_threshold_factor^l) per pixel.
  std::vector<float> threshold;
  // Whether the footprint holds a full-resolution pixel that may be selected.
  std::vector<uint8_t> eligible;
};

// SplitMix64 finalizer: a well-mixed 64-bit hash.
uint64_t Mix(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The random unit direction of cell (cx, cy) of an nx x ny grid.
Eigen::Vector2f CellDirection(uint64_t seed, int cx, int cy, int nx, int ny) {
  uint64_t h = Mix(seed);
  h = Mix(h ^ static_cast<uint64_t>(cx));
  h = Mix(h ^ (static_cast<uint64_t>(cy) << 20));
  h = Mix(h ^ (static_cast<uint64_t>(nx) << 40) ^ static_cast<uint64_t>(ny));
  const double angle = 2.0 * kPi * static_cast<double>(h >> 11) * 0x1.0p-53;
  return Eigen::Vector2f(static_cast<float>(std::cos(angle)), static_cast<float>(std::sin(angle)));
}

// Per block the median gradient magnitude + offset, then averaged over the 3x3 neighbouring
// blocks that exist. Returned row-major, blocks_x x blocks_y.
std::vector<float> BlockThresholds(const GradientLevel& level0, const PixelSelectionOptions& options,
                                   int blocks_x, int blocks_y) {
  const int w = level0.width, h = level0.height, bs = options.block_size;
  std::vector<float> raw(static_cast<size_t>(blocks_x) * blocks_y);
  std::vector<float> values;
  for (int by = 0; by < blocks_y; ++by)
    for (int bx = 0; bx < blocks_x; ++bx) {
      values.clear();
      // Only pixels with a central difference (not on the image edge) vote.
      for (int y = std::max(1, by * bs); y < std::min(h - 1, (by + 1) * bs); ++y)
        for (int x = std::max(1, bx * bs); x < std::min(w - 1, (bx + 1) * bs); ++x)
          values.push_back(level0.magnitude[static_cast<size_t>(y) * w + x]);
      float median = 0.f;
      if (!values.empty()) {
        auto middle = values.begin() + values.size() / 2;
        std::nth_element(values.begin(), middle, values.end());
        median = *middle;
      }
      raw[static_cast<size_t>(by) * blocks_x + bx] = median + static_cast<float>(options.threshold_offset);
    }
  std::vector<float> smoothed(raw.size());
  for (int by = 0; by < blocks_y; ++by)
    for (int bx = 0; bx < blocks_x; ++bx) {
      double sum = 0;
      int count = 0;
      for (int ny = std::max(0, by - 1); ny <= std::min(blocks_y - 1, by + 1); ++ny)
        for (int nx = std::max(0, bx - 1); nx <= std::min(blocks_x - 1, bx + 1); ++nx) {
          sum += raw[static_cast<size_t>(ny) * blocks_x + nx];
          ++count;
        }
      smoothed[static_cast<size_t>(by) * blocks_x + bx] = static_cast<float>(sum / count);
    }
  return smoothed;
}

// Builds the gradient pyramid with thresholds and eligibility.
std::vector<GradientLevel> BuildPyramid(const cv::Mat& gray, const cv::Mat& confidence,
                                        const PixelSelectionOptions& options) {
  const int w = gray.cols, h = gray.rows;
  std::vector<GradientLevel> levels(1);
  GradientLevel& l0 = levels[0];
  l0.width = w;
  l0.height = h;
  const size_t n = static_cast<size_t>(w) * h;
  l0.gx.assign(n, 0.f);
  l0.gy.assign(n, 0.f);
  l0.magnitude.assign(n, 0.f);
  l0.eligible.assign(n, 0);
  for (int y = 1; y + 1 < h; ++y) {
    const uint8_t* up = gray.ptr<uint8_t>(y - 1);
    const uint8_t* row = gray.ptr<uint8_t>(y);
    const uint8_t* down = gray.ptr<uint8_t>(y + 1);
    for (int x = 1; x + 1 < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      const float gx = 0.5f * (static_cast<float>(row[x + 1]) - static_cast<float>(row[x - 1]));
      const float gy = 0.5f * (static_cast<float>(down[x]) - static_cast<float>(up[x]));
      l0.gx[i] = gx;
      l0.gy[i] = gy;
      l0.magnitude[i] = std::sqrt(gx * gx + gy * gy);
    }
  }
  const int b = options.border;
  for (int y = b; y < h - b; ++y) {
    const float* conf = confidence.empty() ? nullptr : confidence.ptr<float>(y);
    for (int x = b; x < w - b; ++x)
      if (conf == nullptr || conf[x] >= options.min_confidence) l0.eligible[static_cast<size_t>(y) * w + x] = 1;
  }

  const int bs = options.block_size;
  const int blocks_x = (w + bs - 1) / bs, blocks_y = (h + bs - 1) / bs;
  const std::vector<float> block_threshold = BlockThresholds(l0, options, blocks_x, blocks_y);
  // Threshold of a level-l pixel: that of the block holding its footprint's centre.
  auto set_thresholds = [&](GradientLevel& level, int l) {
    const float factor = static_cast<float>(std::pow(options.level_threshold_factor, l));
    const int scale = 1 << l;
    level.threshold.resize(static_cast<size_t>(level.width) * level.height);
    for (int y = 0; y < level.height; ++y)
      for (int x = 0; x < level.width; ++x) {
        const int fx = std::min(w - 1, x * scale + scale / 2), fy = std::min(h - 1, y * scale + scale / 2);
        level.threshold[static_cast<size_t>(y) * level.width + x] =
            factor * block_threshold[static_cast<size_t>(fy / bs) * blocks_x + fx / bs];
      }
  };
  set_thresholds(l0, 0);

  for (int l = 1; l < options.pyramid_levels; ++l) {
    const GradientLevel& fine = levels[l - 1];
    if (fine.width < 2 && fine.height < 2) break;
    GradientLevel coarse;
    coarse.width = (fine.width + 1) / 2;
    coarse.height = (fine.height + 1) / 2;
    const size_t cn = static_cast<size_t>(coarse.width) * coarse.height;
    coarse.gx.assign(cn, 0.f);
    coarse.gy.assign(cn, 0.f);
    coarse.magnitude.assign(cn, 0.f);
    coarse.eligible.assign(cn, 0);
    for (int y = 0; y < coarse.height; ++y)
      for (int x = 0; x < coarse.width; ++x) {
        float gx = 0, gy = 0;
        int count = 0;
        uint8_t eligible = 0;
        for (int fy = 2 * y; fy < std::min(fine.height, 2 * y + 2); ++fy)
          for (int fx = 2 * x; fx < std::min(fine.width, 2 * x + 2); ++fx) {
            const size_t i = static_cast<size_t>(fy) * fine.width + fx;
            gx += fine.gx[i];
            gy += fine.gy[i];
            eligible |= fine.eligible[i];
            ++count;
          }
        const size_t i = static_cast<size_t>(y) * coarse.width + x;
        coarse.gx[i] = gx / count;
        coarse.gy[i] = gy / count;
        coarse.magnitude[i] = std::sqrt(coarse.gx[i] * coarse.gx[i] + coarse.gy[i] * coarse.gy[i]);
        coarse.eligible[i] = eligible;
      }
    set_thresholds(coarse, l);
    levels.push_back(std::move(coarse));
  }
  return levels;
}

// The selectable area [x_begin, x_end) x [y_begin, y_end) (inside the border).
struct Region {
  int x_begin, x_end, y_begin, y_end;
};

// One pass with cells of about `cell_size` pixels: at most one pixel per cell.
std::vector<Eigen::Vector2i> SelectWithCellSize(const std::vector<GradientLevel>& levels, const Region& region,
                                                double cell_size, uint64_t seed) {
  const GradientLevel& l0 = levels[0];
  const int region_w = region.x_end - region.x_begin, region_h = region.y_end - region.y_begin;
  const int nx = std::max(1, static_cast<int>(std::lround(region_w / cell_size)));
  const int ny = std::max(1, static_cast<int>(std::lround(region_h / cell_size)));
  auto x_edge = [&](int k) { return region.x_begin + static_cast<int>(static_cast<int64_t>(k) * region_w / nx); };
  auto y_edge = [&](int k) { return region.y_begin + static_cast<int>(static_cast<int64_t>(k) * region_h / ny); };

  std::vector<Eigen::Vector2i> selected;
  for (int cy = 0; cy < ny; ++cy)
    for (int cx = 0; cx < nx; ++cx) {
      const int x0 = x_edge(cx), x1 = x_edge(cx + 1), y0 = y_edge(cy), y1 = y_edge(cy + 1);
      if (x0 >= x1 || y0 >= y1) continue;
      const Eigen::Vector2f d = CellDirection(seed, cx, cy, nx, ny);
      auto projected = [&](const GradientLevel& level, size_t i) {
        return std::abs(level.gx[i] * d.x() + level.gy[i] * d.y());
      };
      float best_score = -1.f;
      Eigen::Vector2i best_pixel = Eigen::Vector2i::Zero();
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          const size_t i = static_cast<size_t>(y) * l0.width + x;
          if (!l0.eligible[i] || !(l0.magnitude[i] > l0.threshold[i])) continue;
          const float score = projected(l0, i);
          if (score > best_score) {
            best_score = score;
            best_pixel = Eigen::Vector2i(x, y);
          }
        }
      // Flat cell: the coarser levels, whose pixels overlap the cell.
      for (size_t l = 1; best_score < 0 && l < levels.size(); ++l) {
        const GradientLevel& level = levels[l];
        for (int y = y0 >> l; y <= (y1 - 1) >> l; ++y)
          for (int x = x0 >> l; x <= (x1 - 1) >> l; ++x) {
            const size_t i = static_cast<size_t>(y) * level.width + x;
            if (!level.eligible[i] || !(level.magnitude[i] > level.threshold[i])) continue;
            const float score = projected(level, i);
            if (score <= best_score) continue;
            // The full-resolution pixel of the footprint, inside the cell, with the largest
            // projected gradient.
            float best_fine = -1.f;
            Eigen::Vector2i fine_pixel = Eigen::Vector2i::Zero();
            for (int fy = std::max(y0, y << l); fy < std::min(y1, (y + 1) << l); ++fy)
              for (int fx = std::max(x0, x << l); fx < std::min(x1, (x + 1) << l); ++fx) {
                const size_t fi = static_cast<size_t>(fy) * l0.width + fx;
                if (!l0.eligible[fi]) continue;
                const float fine_score = projected(l0, fi);
                if (fine_score > best_fine) {
                  best_fine = fine_score;
                  fine_pixel = Eigen::Vector2i(fx, fy);
                }
              }
            if (best_fine < 0) continue;
            best_score = score;
            best_pixel = fine_pixel;
          }
      }
      if (best_score >= 0) selected.push_back(best_pixel);
    }
  return selected;
}

}  // namespace

void PixelSelectionOptions::Visit(OptionsVisitor& v) {
  v.Field("target_count", target_count);
  v.Field("block_size", block_size);
  v.Field("threshold_offset", threshold_offset);
  v.Field("pyramid_levels", pyramid_levels);
  v.Field("level_threshold_factor", level_threshold_factor);
  v.Field("border", border);
  v.Field("min_confidence", min_confidence);
}

std::string PixelSelectionOptions::Validate() const {
  return Validator("")
      .InRange("target_count", target_count, 1, 1000000)
      .InRange("block_size", block_size, 1, 4096)
      .InRange("threshold_offset", threshold_offset, 0.0, 1e4)
      .InRange("pyramid_levels", pyramid_levels, 1, kMaxPyramidLevels)
      .Require(level_threshold_factor > 0 && level_threshold_factor <= 1, "level_threshold_factor", level_threshold_factor,
               "must be in (0, 1]")
      .InRange("border", border, 0, 4096)
      .InRange("min_confidence", min_confidence, 0.0, 1e6)
      .message();
}

std::vector<Eigen::Vector2i> SelectPixels(const cv::Mat& gray, const PixelSelectionOptions& options,
                                          const cv::Mat& confidence) {
  BBC_CHECK(!gray.empty()) << "SelectPixels: empty gray image";
  BBC_CHECK_EQ(gray.type(), CV_8UC1) << "SelectPixels: gray image must be CV_8UC1";
  if (!confidence.empty()) {
    BBC_CHECK_EQ(confidence.type(), CV_32FC1) << "SelectPixels: confidence must be CV_32FC1";
    BBC_CHECK(confidence.size() == gray.size())
        << "SelectPixels: confidence is " << confidence.cols << "x" << confidence.rows << ", gray image "
        << gray.cols << "x" << gray.rows;
  }
  const std::string message = options.Validate();
  BBC_CHECK(message.empty()) << "SelectPixels: " << message;

  const Region region{options.border, gray.cols - options.border, options.border, gray.rows - options.border};
  if (region.x_begin >= region.x_end || region.y_begin >= region.y_end) return {};
  const std::vector<GradientLevel> levels = BuildPyramid(gray, confidence, options);

  // Adapts the cell size: the count n goes about as c^k (k = −2 for a textured image, flatter
  // where cells are empty), so each step solves n(c) = target on the last two passes in log-log.
  const double target = options.target_count;
  const double area = static_cast<double>(region.x_end - region.x_begin) * (region.y_end - region.y_begin);
  const double max_cell = std::max(region.x_end - region.x_begin, region.y_end - region.y_begin);
  double cell = std::clamp(std::sqrt(area / target), 1.0, max_cell);
  double prev_cell = 0, prev_count = 0;
  std::vector<Eigen::Vector2i> best;
  bool have_best = false;
  for (int iteration = 0; iteration < kMaxCellSizeIterations; ++iteration) {
    std::vector<Eigen::Vector2i> selected = SelectWithCellSize(levels, region, cell, options.seed);
    const double count = static_cast<double>(selected.size());
    if (!have_best || std::abs(count - target) < std::abs(static_cast<double>(best.size()) - target)) {
      best = std::move(selected);
      have_best = true;
    }
    // No pixel at all: every cell tried every level, so smaller cells find nothing either.
    if (count == 0 || std::abs(count - target) <= kCountTolerance * target) break;
    if (count < target && cell <= 1.0) break;
    double exponent = -2.0;
    if (prev_count > 0 && prev_cell != cell && prev_count != count)
      exponent = std::clamp(std::log(count / prev_count) / std::log(cell / prev_cell), -4.0, -0.5);
    const double step = std::clamp(std::pow(target / count, 1.0 / exponent), 0.5, 2.0);
    const double next = std::clamp(cell * step, 1.0, max_cell);
    if (next == cell) break;
    prev_cell = cell;
    prev_count = count;
    cell = next;
  }

  if (static_cast<int>(best.size()) > options.target_count) {
    // Partial Fisher–Yates with our own hash, so the subset is the same on every platform.
    const uint64_t subset_seed = Mix(options.seed ^ 0x5e1ec7ULL);
    for (size_t i = 0; i < static_cast<size_t>(options.target_count); ++i) {
      const size_t j = i + Mix(subset_seed ^ i) % (best.size() - i);
      std::swap(best[i], best[j]);
    }
    best.resize(options.target_count);
  }
  std::sort(best.begin(), best.end(), [](const Eigen::Vector2i& a, const Eigen::Vector2i& b) {
    return a.y() != b.y() ? a.y() < b.y() : a.x() < b.x();
  });
  return best;
}

}  // namespace bbc
