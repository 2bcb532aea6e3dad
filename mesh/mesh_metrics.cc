#include <algorithm>
#include <cmath>
#include <open3d/geometry/KDTreeFlann.h>
#include <random>

#include "common/check.h"
#include "mesh/mesh.h"

namespace bbc {
namespace {

// A double uniform in [0, 1) from 53 random bits: the same on every standard library
// (std::uniform_real_distribution is not specified bit for bit).
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// `count` points uniformly distributed over the surface: a triangle with probability
// proportional to its area, then a uniform point in it (square-root barycentric trick).
Eigen::Matrix3Xd SampleSurface(const Mesh& mesh, int count, uint64_t seed, const char* what) {
  std::vector<double> cumulative_area;
  cumulative_area.reserve(mesh.triangles.size());
  double total = 0.0;
  const int n = static_cast<int>(mesh.vertices.size());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    if (t.minCoeff() < 0 || t.maxCoeff() >= n) {
      BBC_THROW() << "CompareMeshes: " << what << " triangle indexes past " << n << " vertices";
    }
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    total += 0.5 * (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
    cumulative_area.push_back(total);
  }
  if (!(total > 0.0) || !std::isfinite(total)) {
    BBC_THROW() << "CompareMeshes: the " << what << " mesh has no surface area";
  }
  std::mt19937_64 rng(seed);
  Eigen::Matrix3Xd points(3, count);
  for (int i = 0; i < count; ++i) {
    const double pick = Uniform01(rng) * total;
    const size_t k = std::min<size_t>(
        std::upper_bound(cumulative_area.begin(), cumulative_area.end(), pick) -
            cumulative_area.begin(),
        cumulative_area.size() - 1);
    const Eigen::Vector3i& t = mesh.triangles[k];
    const double r1 = std::sqrt(Uniform01(rng)), r2 = Uniform01(rng);
    points.col(i) = (1.0 - r1) * mesh.vertices[t[0]] + r1 * (1.0 - r2) * mesh.vertices[t[1]] +
                    r1 * r2 * mesh.vertices[t[2]];
  }
  return points;
}

// Distance from each column of `query` to its nearest column of `reference`.
std::vector<double> NearestDistances(const Eigen::Matrix3Xd& query,
                                     const Eigen::Matrix3Xd& reference) {
  const Eigen::MatrixXd data = reference;
  const open3d::geometry::KDTreeFlann tree(data);
  std::vector<double> distances(query.cols());
  std::vector<int> index(1);
  std::vector<double> distance2(1);
  for (Eigen::Index i = 0; i < query.cols(); ++i) {
    const Eigen::Vector3d q = query.col(i);
    if (tree.SearchKNN(q, 1, index, distance2) < 1) BBC_THROW() << "CompareMeshes: k-d tree failed";
    distances[i] = std::sqrt(distance2[0]);
  }
  return distances;
}

}  // namespace

MeshMetrics CompareMeshes(const Mesh& estimate, const Mesh& ground_truth, double threshold,
                          int samples, uint64_t seed,
                          const std::function<bool(const Eigen::Vector3d&)>& ground_truth_visible) {
  if (estimate.empty()) BBC_THROW() << "CompareMeshes: the estimated mesh is empty";
  if (ground_truth.empty()) BBC_THROW() << "CompareMeshes: the ground-truth mesh is empty";
  if (samples < 1) BBC_THROW() << "CompareMeshes: samples = " << samples << ": must be > 0";
  if (!(threshold > 0.0)) {
    BBC_THROW() << "CompareMeshes: threshold = " << threshold << ": must be > 0";
  }
  const Eigen::Matrix3Xd estimate_points = SampleSurface(estimate, samples, seed, "estimated");
  // An independent stream for the ground truth (SplitMix64's increment).
  const Eigen::Matrix3Xd all_truth_points =
      SampleSurface(ground_truth, samples, seed + 0x9E3779B97F4A7C15ull, "ground-truth");
  Eigen::Matrix3Xd truth_points = all_truth_points;
  if (ground_truth_visible) {
    Eigen::Index kept = 0;
    for (Eigen::Index i = 0; i < all_truth_points.cols(); ++i) {
      const Eigen::Vector3d p = all_truth_points.col(i);
      if (ground_truth_visible(p)) truth_points.col(kept++) = p;
    }
    truth_points.conservativeResize(3, kept);
  }
  if (truth_points.cols() == 0) BBC_THROW() << "CompareMeshes: no ground-truth sample is visible";

  // Accuracy against the whole ground truth: an estimated surface is right wherever the true
  // one is, seen or not. Completion only over what was seen.
  const std::vector<double> to_truth = NearestDistances(estimate_points, all_truth_points);
  const std::vector<double> to_estimate = NearestDistances(truth_points, estimate_points);

  MeshMetrics metrics;
  metrics.threshold = threshold;
  metrics.estimate_samples = static_cast<int>(estimate_points.cols());
  metrics.ground_truth_samples = static_cast<int>(truth_points.cols());
  auto summarize = [threshold](const std::vector<double>& d, double& mean, double& share) {
    double sum = 0.0;
    size_t within = 0;
    for (double x : d) {
      sum += x;
      within += x < threshold;
    }
    mean = sum / static_cast<double>(d.size());
    share = static_cast<double>(within) / static_cast<double>(d.size());
  };
  summarize(to_truth, metrics.accuracy, metrics.precision);
  summarize(to_estimate, metrics.completion, metrics.recall);
  const double pr = metrics.precision + metrics.recall;
  metrics.fscore = pr > 0.0 ? 2.0 * metrics.precision * metrics.recall / pr : 0.0;
  return metrics;
}

}  // namespace bbc
