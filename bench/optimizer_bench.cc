#include "bench/benchmarks.h"

#include "bench/reference.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/pose.h"
#include "common/timer.h"
#include "runtime/basis_depth.h"
#include "slam/optimizer.h"
#include "synth/gt_bases.h"

namespace bbc {
namespace {

constexpr int kWidth = 96, kHeight = 72;

// The box room [0, 6] × [0, 5] × [0, 3] seen from inside: depth by ray casting.
const Eigen::Vector3d kRoomMin(0, 0, 0), kRoomMax(6, 5, 3);

double BoxDepth(const Pose& T_cam_world, const Eigen::Vector3d& ray_in_cam) {
  const Pose T_world_cam = T_cam_world.Inverse();
  const Eigen::Vector3d origin = T_world_cam.translation();
  const Eigen::Vector3d direction = T_world_cam.R() * ray_in_cam;
  double t = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(direction[a]) < 1e-12) continue;
    const double wall = direction[a] > 0 ? kRoomMax[a] : kRoomMin[a];
    t = std::min(t, (wall - origin[a]) / direction[a]);
  }
  return t;  // the ray has z = 1 in the camera, so t is the depth
}


struct Scene {
  PinholeCamera camera{75.0, 75.0, 47.5, 35.5, kWidth, kHeight};
  std::vector<Pose> T_cam_world;
  std::vector<std::unique_ptr<BasisDepth>> bases;
  std::vector<MapPoint> points;
};

// `n` keyframes on a circle of radius 0.8 m in the room, 1.7° apart, looking outwards at the
// walls; bases D · [1 + e_k, x̄, ȳ, x̄ȳ] (synth/gt_bases.h) with a per-keyframe 4 % error e_k; 30
// map points per keyframe (1 cm position noise) tracked over ±15 keyframes (0.3 px noise).
Scene MakeScene(int n, uint64_t seed) {
  Scene scene;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Vector3d centre(3.0, 2.5, 1.5);
  for (int k = 0; k < n; ++k) {
    const double angle = 0.03 * k;
    const Eigen::Vector3d position = centre + 0.8 * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.1 * std::sin(0.7 * k));
    const Eigen::Vector3d target = centre + 3.0 * Eigen::Vector3d(std::cos(angle + 0.5), std::sin(angle + 0.5), -0.1);
    const Pose T = Pose::LookAt(position, target);
    scene.T_cam_world.push_back(T);
    cv::Mat depth(kHeight, kWidth, CV_32FC1);
    for (int v = 0; v < kHeight; ++v)
      for (int u = 0; u < kWidth; ++u) depth.at<float>(v, u) = static_cast<float>(BoxDepth(T, scene.camera.Ray(Eigen::Vector2d(u, v))));
    auto bd = std::make_unique<BasisDepth>();
    bd->bases = synth::GroundTruthBases(depth, 0.04, 0.9 * k, 1.7 * k);
    scene.bases.push_back(std::move(bd));
  }
  std::uniform_real_distribution<double> uniform_u(1, kWidth - 2), uniform_v(1, kHeight - 2);
  for (int k = 0; k < n; ++k) {
    for (int i = 0; i < 30; ++i) {
      const Eigen::Vector2d uv(uniform_u(rng), uniform_v(rng));
      const Eigen::Vector3d point_true =
          scene.T_cam_world[k].Inverse() * scene.camera.Unproject(uv, BoxDepth(scene.T_cam_world[k], scene.camera.Ray(uv)));
      MapPoint point;
      point.position = point_true + 0.01 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
      for (int j = std::max(0, k - 15); j < std::min(n, k + 16); ++j) {
        const Eigen::Vector3d in_j = scene.T_cam_world[j] * point_true;
        if (in_j.z() < 0.1) continue;
        const Eigen::Vector2d pixel = scene.camera.Project(in_j) + 0.3 * Eigen::Vector2d(normal(rng), normal(rng));
        if (scene.camera.Contains(pixel)) point.observations.emplace_back(j, pixel);
      }
      scene.points.push_back(point);
    }
  }
  return scene;
}

std::vector<Eigen::Vector2d> RandomSamples(int count, std::mt19937_64& rng) {
  std::vector<int> pixels(kWidth * kHeight);
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<int>(i);
  std::shuffle(pixels.begin(), pixels.end(), rng);
  std::vector<Eigen::Vector2d> samples;
  for (int i = 0; i < count && i < static_cast<int>(pixels.size()); ++i) samples.emplace_back(pixels[i] % kWidth, pixels[i] / kWidth);
  return samples;
}

OptimizerOptions BenchOptions(int window, bool marginalize) {
  OptimizerOptions options;
  options.window = window;
  options.marginalize = marginalize;
  options.relative_sigma = 0.3;
  options.sparse_sigma = 0.05;
  options.reprojection_sigma_px = 0.5;
  options.max_iterations = 10;
  options.num_threads = 1;
  return options;
}

Keyframe MakeKeyframe(const Scene& scene, int k, const Pose& T, int samples, std::mt19937_64& rng) {
  Keyframe kf;
  kf.id = k;
  kf.T_cam_world = T;
  kf.basis_depth = scene.bases[k].get();
  kf.camera = scene.camera;
  kf.weights = Eigen::Vector4d(1, 0, 0, 0);
  kf.samples = RandomSamples(samples, rng);
  return kf;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

Json MeasureLba(const Scene& scene, const std::string& solver, int window, int samples, int repeats, int max_neighbours = 0) {
  std::vector<double> lba_ms, add_ms;
  int residuals = 0, iterations = 0;
  const int n = window + 8;
  for (int r = 0; r < repeats; ++r) {
    std::mt19937_64 rng(100 + r);
    OptimizerOptions bench_options = BenchOptions(window, true);
    bench_options.max_neighbours = max_neighbours;
    bench_options.lba_solver = solver;
    DepthWeightOptimizer optimizer(bench_options);
    optimizer.SetMapPoints(scene.points);
    for (int k = 0; k < n; ++k) {
      const Keyframe kf = MakeKeyframe(scene, k, scene.T_cam_world[k], samples, rng);
      Timer add_timer;
      optimizer.AddKeyframe(kf);
      const double add = add_timer.ElapsedMs();
      optimizer.FitWeightsToPoints(k);
      const SolveSummary s = optimizer.LocalBundleAdjust();
      if (k >= window) {
        lba_ms.push_back(1e3 * s.seconds);
        add_ms.push_back(add);
        residuals = s.residuals;
        iterations = s.iterations;
      }
    }
  }
  Json row;
  row["kind"] = "lba";
  row["solver"] = solver;
  row["window"] = window;
  row["samples_per_keyframe"] = samples;
  row["max_neighbours"] = max_neighbours;
  row["lba_ms_per_keyframe"] = Median(lba_ms);
  row["marginalize_ms_per_keyframe"] = Median(add_ms);
  row["total_ms_per_keyframe"] = Median(lba_ms) + Median(add_ms);
  row["residuals"] = residuals;
  row["iterations"] = iterations;
  std::printf("LBA  %-5s window %2d, %4d samples, neighbours %s: %7.2f ms/keyframe solve + %6.2f ms marginalization (%d residuals, %d iterations)\n",
              solver.c_str(), window, samples, max_neighbours ? std::to_string(max_neighbours).c_str() : "all", Median(lba_ms), Median(add_ms),
              residuals, iterations);
  return row;
}

Json MeasureGba(const Scene& scene, int n, bool marginalize, int repeats) {
  std::vector<double> solve_ms, marginalize_ms;
  SolveSummary last;
  for (int r = 0; r < repeats; ++r) {
    std::mt19937_64 rng(200 + r);
    std::normal_distribution<double> normal(0.0, 1.0);
    DepthWeightOptimizer optimizer(BenchOptions(8, marginalize));
    std::vector<MapPoint> points;
    for (const MapPoint& p : scene.points) {
      MapPoint q;
      q.position = p.position;
      for (const auto& obs : p.observations) {
        if (obs.first < n) q.observations.push_back(obs);
      }
      if (!q.observations.empty()) points.push_back(q);
    }
    optimizer.SetMapPoints(points);
    Timer add_timer;
    for (int k = 0; k < n; ++k) {
      Pose T = scene.T_cam_world[k];
      if (k > 0) {
        const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
        T = Pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.005, axis)), 0.01 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng))) * T;
      }
      optimizer.AddKeyframe(MakeKeyframe(scene, k, T, 200, rng));
      optimizer.FitWeightsToPoints(k);
    }
    marginalize_ms.push_back(add_timer.ElapsedMs());
    last = optimizer.GlobalBundleAdjust(true);
    solve_ms.push_back(1e3 * last.seconds);
  }
  Json row;
  row["kind"] = "gba";
  row["keyframes"] = n;
  row["mode"] = marginalize ? "marginalized" : "batch";
  row["solved_keyframes"] = marginalize ? std::min(n, 8) : n;
  row["solve_ms"] = Median(solve_ms);
  row["insert_ms_total"] = Median(marginalize_ms);
  row["residuals"] = last.residuals;
  row["iterations"] = last.iterations;
  row["ok"] = last.ok;
  std::printf("GBA  %3d keyframes, %-12s: %9.1f ms solve (%d residuals, %d iterations), inserting %8.1f ms\n", n,
              marginalize ? "marginalized" : "batch", Median(solve_ms), last.residuals, last.iterations, Median(marginalize_ms));
  return row;
}

}  // namespace

Json RunOptimizerBenchmark(const OptimizerBenchmarkOptions& options) {
  const int repeats = std::max(1, options.repeats);
  Json result;
  const double reference_before = ReferenceWorkloadMs();
  Json lba = Json::array();
  if (options.part != "gba") {
    const Scene scene = MakeScene(20, 1);
    for (const std::string solver : {"dense", "ceres"}) {
      for (const auto& [window, samples] : std::vector<std::pair<int, int>>{{8, 500}, {8, 1000}, {8, 2000}, {12, 500}, {12, 2000}}) {
        lba.push_back(MeasureLba(scene, solver, window, samples, repeats));
      }
      for (const int neighbours : {2, 3, 4}) lba.push_back(MeasureLba(scene, solver, 8, 1000, repeats, neighbours));
    }
  }
  Json gba = Json::array();
  double batch_200 = 0, marginalized_200 = 0;
  if (options.part != "lba") {
    const Scene scene = MakeScene(200, 2);
    for (int n : {10, 50, 200}) {
      for (bool marginalize : {false, true}) {
        const Json row = MeasureGba(scene, n, marginalize, n == 200 ? 1 : repeats);
        if (n == 200) (marginalize ? marginalized_200 : batch_200) = row["solve_ms"].get<double>();
        gba.push_back(row);
      }
    }
  }
  result["threads"] = 1;
  result["image"] = std::to_string(kWidth) + "x" + std::to_string(kHeight);
  result["num_bases"] = 4;
  // Each dense LBA row against Ceres on the same problem (same window, samples, neighbours),
  // solve plus marginalization.
  for (Json& row : lba) {
    if (row["solver"] != "dense") continue;
    for (const Json& other : lba) {
      if (other["solver"] == "ceres" && other["window"] == row["window"] && other["samples_per_keyframe"] == row["samples_per_keyframe"] &&
          other["max_neighbours"] == row["max_neighbours"]) {
        row["vs_ceres"] = row["total_ms_per_keyframe"].get<double>() / other["total_ms_per_keyframe"].get<double>();
      }
    }
  }
  result["lba"] = lba;
  result["gba"] = gba;
  // Every time also in multiples of the reference workload timed in this run.
  result["reference"] = ReferenceRecord(reference_before, ReferenceWorkloadMs());
  AddReferenceRatios(result["lba"], result["reference"]["ms"].get<double>());
  AddReferenceRatios(result["gba"], result["reference"]["ms"].get<double>());
  if (marginalized_200 > 0) {
    result["gba_speedup_at_200"] = batch_200 / marginalized_200;
    std::printf("GBA speed-up of the marginalized solve at 200 keyframes: %.1fx\n", batch_200 / marginalized_200);
  }
  return result;
}

}  // namespace bbc
