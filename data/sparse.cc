#include "data/sparse.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/features2d.hpp>

#include "common/check.h"
#include "common/random.h"

namespace bbc {

void SparseOptions::Visit(OptionsVisitor& v) {
  v.Field("protocol", protocol);
  v.Field("fast_points", fast_points);
  v.Field("random_points", random_points);
  v.Field("mixed_points", mixed_points);
  v.Field("random_share", random_share);
  v.Field("fast_threshold", fast_threshold);
  v.Field("min_distance", min_distance);
  v.Field("min_points", min_points);
  v.Field("noise", noise);
  v.Field("noise_share", noise_share);
  v.Field("noise_depth_min", noise_depth_min);
  v.Field("noise_depth_max", noise_depth_max);
  v.Field("noise_pixel_sigma", noise_pixel_sigma);
  v.Field("split", split);
  v.Field("fit_points", fit_points);
  v.Field("fit_includes_input", fit_includes_input);
}

std::string SparseOptions::Validate() const {
  return Validator("")
      .OneOf("protocol", protocol, {"fast", "random", "mixed", "fast_or_random"})
      .InRange("random_share", random_share, 0.0, 1.0)
      .InRange("fast_points", fast_points, 1, 100000)
      .InRange("random_points", random_points, 1, 1000000)
      .Require(mixed_points > fast_points && mixed_points <= 1000000, "mixed_points", mixed_points,
               "must be > fast_points")
      .InRange("fast_threshold", fast_threshold, 1, 255)
      .InRange("min_distance", min_distance, 0.0, 1000.0)
      .InRange("min_points", min_points, 1, 100000)
      .InRange("noise_share", noise_share, 0.0, 1.0)
      .InRange("noise_depth_min", noise_depth_min, 0.0, 10.0)
      .Require(noise_depth_max >= noise_depth_min && noise_depth_max <= 10.0, "noise_depth_max",
               noise_depth_max, "must be in [noise_depth_min, 10]")
      .InRange("noise_pixel_sigma", noise_pixel_sigma, 0.0, 100.0)
      .InRange("fit_points", fit_points, 1, 1000000)
      .message();
}

int SparseOptions::InputPoints() const {
  if (protocol == "random") return random_points;
  if (protocol == "mixed") return mixed_points;
  return fast_points;
}

std::vector<Corner> DetectFast(const cv::Mat& gray, int threshold, int max_corners) {
  BBC_CHECK_EQ(gray.type(), CV_8UC1) << "FAST needs an 8-bit grey image";
  std::vector<cv::KeyPoint> keypoints;
  cv::FAST(gray, keypoints, threshold, /*nonmaxSuppression=*/true);
  // Strongest first; ties broken by position so the order is deterministic.
  std::sort(keypoints.begin(), keypoints.end(), [](const cv::KeyPoint& a, const cv::KeyPoint& b) {
    if (a.response != b.response) return a.response > b.response;
    if (a.pt.y != b.pt.y) return a.pt.y < b.pt.y;
    return a.pt.x < b.pt.x;
  });
  std::vector<Corner> corners;
  for (const cv::KeyPoint& k : keypoints) {
    if (static_cast<int>(corners.size()) >= max_corners) break;
    corners.push_back({k.pt.x, k.pt.y, k.response});
  }
  return corners;
}

cv::Mat RasterizeSparse(const SparsePoints& points, cv::Size size) {
  cv::Mat map(size, CV_32F, cv::Scalar(0.0f));
  for (size_t i = 0; i < points.size(); ++i) {
    const int x = static_cast<int>(std::lround(points.uv[i].x()));
    const int y = static_cast<int>(std::lround(points.uv[i].y()));
    if (x < 0 || y < 0 || x >= size.width || y >= size.height) continue;
    float& cell = map.at<float>(y, x);
    if (cell == 0.0f) cell = points.depth[i];
  }
  return map;
}

namespace {

using Pixel = Eigen::Vector2i;

inline float DepthAt(const cv::Mat& depth, const Pixel& p) { return depth.at<float>(p.y(), p.x()); }

// Greedy selection with spatial spread: strongest first, at least `distance` apart; the
// distance halves until `count` are chosen or nothing is left. A grid of cells of the
// current distance makes each test look at 3×3 cells only.
std::vector<Pixel> SpreadSelect(const std::vector<Pixel>& candidates, int count, double distance,
                                cv::Size size) {
  std::vector<Pixel> chosen;
  std::vector<char> used(candidates.size(), 0);
  while (static_cast<int>(chosen.size()) < count && chosen.size() < candidates.size()) {
    const double cell = std::max(distance, 1.0);
    const int gw = static_cast<int>(size.width / cell) + 1, gh = static_cast<int>(size.height / cell) + 1;
    std::vector<std::vector<int>> grid(static_cast<size_t>(gw) * gh);
    const auto cell_of = [&](const Pixel& p) {
      return Eigen::Vector2i(static_cast<int>(p.x() / cell), static_cast<int>(p.y() / cell));
    };
    for (size_t k = 0; k < chosen.size(); ++k) {
      const Eigen::Vector2i c = cell_of(chosen[k]);
      grid[c.y() * gw + c.x()].push_back(static_cast<int>(k));
    }
    for (size_t i = 0; i < candidates.size() && static_cast<int>(chosen.size()) < count; ++i) {
      if (used[i]) continue;
      const Eigen::Vector2i c = cell_of(candidates[i]);
      bool far = true;
      for (int dy = -1; dy <= 1 && far; ++dy) {
        for (int dx = -1; dx <= 1 && far; ++dx) {
          const int x = c.x() + dx, y = c.y() + dy;
          if (x < 0 || y < 0 || x >= gw || y >= gh) continue;
          for (int k : grid[y * gw + x]) {
            if ((chosen[k] - candidates[i]).cast<double>().squaredNorm() < distance * distance) {
              far = false;
              break;
            }
          }
        }
      }
      if (far) {
        grid[c.y() * gw + c.x()].push_back(static_cast<int>(chosen.size()));
        chosen.push_back(candidates[i]);
        used[i] = 1;
      }
    }
    if (distance < 0.5) break;  // every remaining candidate passed
    distance *= 0.5;
  }
  return chosen;
}

std::vector<Pixel> FastPixels(const cv::Mat& gray, const cv::Mat& depth, const SparseOptions& options,
                              int count, const std::vector<Corner>* cached) {
  std::vector<Pixel> candidates;
  const auto collect = [&](const std::vector<Corner>& corners) {
    candidates.clear();
    for (const Corner& c : corners) {
      const Pixel p(static_cast<int>(std::lround(c.u)), static_cast<int>(std::lround(c.v)));
      if (p.x() < 0 || p.y() < 0 || p.x() >= depth.cols || p.y() >= depth.rows) continue;
      if (DepthAt(depth, p) > 0) candidates.push_back(p);
    }
  };
  if (cached != nullptr) {
    collect(*cached);
  } else {
    for (int threshold = options.fast_threshold;; threshold /= 2) {
      collect(DetectFast(gray, threshold, 20 * count));
      if (static_cast<int>(candidates.size()) >= 2 * count || threshold <= 5) break;
    }
  }
  // Rounded corners can collide; keep the first (strongest) of each pixel.
  std::vector<Pixel> unique;
  std::vector<char> seen(depth.total(), 0);
  for (const Pixel& p : candidates) {
    char& s = seen[static_cast<size_t>(p.y()) * depth.cols + p.x()];
    if (!s) unique.push_back(p);
    s = 1;
  }
  return SpreadSelect(unique, count, options.min_distance, depth.size());
}

// Exactly `count` distinct valid pixels not in `exclude`, uniformly.
std::vector<Pixel> RandomPixels(const cv::Mat& depth, int count, const std::vector<Pixel>& exclude,
                                Rng& rng, const std::string& source, const std::string& protocol) {
  std::vector<int> valid;
  std::vector<char> excluded(depth.total(), 0);
  for (const Pixel& p : exclude) excluded[p.y() * depth.cols + p.x()] = 1;
  for (int y = 0; y < depth.rows; ++y) {
    const float* row = depth.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      if (row[x] > 0 && !excluded[y * depth.cols + x]) valid.push_back(y * depth.cols + x);
    }
  }
  if (static_cast<int>(valid.size()) < count) {
    BBC_THROW() << source << ": only " << valid.size() << " valid depth pixels, protocol "
                << protocol << " needs " << count;
  }
  std::vector<Pixel> out;
  for (int i = 0; i < count; ++i) {
    const size_t j = i + rng.Next() % (valid.size() - i);  // partial Fisher–Yates
    std::swap(valid[i], valid[j]);
    out.emplace_back(valid[i] % depth.cols, valid[i] / depth.cols);
  }
  return out;
}

SparsePoints MakePoints(const std::vector<Pixel>& pixels, const cv::Mat& depth,
                        const SparseOptions& options, Rng& rng) {
  SparsePoints points;
  const size_t n = pixels.size();
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  size_t perturbed = 0;
  if (options.noise) {
    perturbed = static_cast<size_t>(std::lround(options.noise_share * n));
    for (size_t i = 0; i < perturbed; ++i) std::swap(order[i], order[i + rng.Next() % (n - i)]);
  }
  std::vector<uint8_t> is_perturbed(n, 0);
  for (size_t i = 0; i < perturbed; ++i) is_perturbed[order[i]] = 1;
  for (size_t i = 0; i < n; ++i) {
    const Pixel& p = pixels[i];
    float d = DepthAt(depth, p);
    Eigen::Vector2f uv = p.cast<float>();
    if (options.noise) {
      if (is_perturbed[i]) {
        const double magnitude = rng.Uniform(options.noise_depth_min, options.noise_depth_max);
        d *= static_cast<float>(1.0 + (rng.Next() & 1 ? magnitude : -magnitude));
        d = std::max(d, 1e-3f);
      }
      uv.x() += static_cast<float>(options.noise_pixel_sigma * rng.Normal());
      uv.y() += static_cast<float>(options.noise_pixel_sigma * rng.Normal());
      uv.x() = std::clamp(uv.x(), 0.0f, static_cast<float>(depth.cols - 1));
      uv.y() = std::clamp(uv.y(), 0.0f, static_cast<float>(depth.rows - 1));
    }
    points.uv.push_back(uv);
    points.depth.push_back(d);
    points.pixel.push_back(p);
    points.perturbed.push_back(is_perturbed[i]);
  }
  return points;
}

}  // namespace

SparseSample SampleSparse(const cv::Mat& gray, const cv::Mat& depth, const SparseOptions& options,
                          uint64_t seed, const std::vector<Corner>* corners, const std::string& source) {
  BBC_CHECK_EQ(depth.type(), CV_32FC1) << source;
  if (!(gray.size() == depth.size())) BBC_THROW() << source << ": image and depth sizes differ";
  if (options.protocol == "fast_or_random") {
    // One draw of its own stream picks the protocol; the chosen one then runs as usual.
    Rng pick(HashCombine(seed, 0x5eedfa57u));
    SparseOptions chosen = options;
    chosen.protocol = pick.Uniform() < options.random_share ? "random" : "fast";
    return SampleSparse(gray, depth, chosen, seed, chosen.protocol == "fast" ? corners : nullptr, source);
  }
  Rng rng(seed);
  const int input = options.InputPoints();
  const int total = input + (options.split ? options.fit_points : 0);
  std::vector<Pixel> pixels;
  if (options.protocol == "random") {
    pixels = RandomPixels(depth, total, {}, rng, source, "random");
  } else {
    const int fast = options.protocol == "fast" ? total : options.fast_points;
    pixels = FastPixels(gray, depth, options, fast, corners);
    if (options.protocol == "mixed") {
      const std::vector<Pixel> extra = RandomPixels(
          depth, total - static_cast<int>(pixels.size()), pixels, rng, source, "mixed");
      pixels.insert(pixels.end(), extra.begin(), extra.end());
    }
  }
  const int min_total = options.min_points * (options.split ? 2 : 1);
  if (static_cast<int>(pixels.size()) < min_total) {
    BBC_THROW() << source << ": too few sparse points (" << pixels.size() << " usable, at least "
                << min_total << " needed: sparse.min_points)";
  }
  SparseSample sample;
  if (!options.split) {
    sample.input = MakePoints(pixels, depth, options, rng);
    sample.fit = sample.input;
    return sample;
  }
  // Random disjoint split, proportional when fewer points than asked were found.
  for (size_t i = 0; i + 1 < pixels.size(); ++i) std::swap(pixels[i], pixels[i + rng.Next() % (pixels.size() - i)]);
  const size_t n_input = std::clamp<size_t>(
      static_cast<size_t>(std::lround(static_cast<double>(pixels.size()) * input / total)),
      options.min_points, pixels.size() - options.min_points);
  sample.input = MakePoints({pixels.begin(), pixels.begin() + n_input}, depth, options, rng);
  sample.fit = MakePoints({pixels.begin() + n_input, pixels.end()}, depth, options, rng);
  if (options.fit_includes_input) {
    SparsePoints both = sample.input;
    both.uv.insert(both.uv.end(), sample.fit.uv.begin(), sample.fit.uv.end());
    both.depth.insert(both.depth.end(), sample.fit.depth.begin(), sample.fit.depth.end());
    both.pixel.insert(both.pixel.end(), sample.fit.pixel.begin(), sample.fit.pixel.end());
    both.perturbed.insert(both.perturbed.end(), sample.fit.perturbed.begin(), sample.fit.perturbed.end());
    sample.fit = std::move(both);
  }
  return sample;
}

}  // namespace bbc
