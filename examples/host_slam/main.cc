// A host SLAM system with BBC-Net's dense mapping plugged in (docs/design.md, "The plug-in").
//
// The host plays a TUM RGB-D sequence with its own reader (tum_sequence.h): its poses are the
// sequence's ground truth (a real host would track), its map points are Shi–Tomasi corners
// with the sensor's depth, re-observed in later keyframes by projection. Per keyframe it hands
// image, pose and observations to bbc::DenseMapper, and runs its own bundle adjustment over
// the mapper's window: its reprojection factors and BBC-Net's depth-weight factors in one
// ceres::Problem (the paper's joint optimization). At the end it writes every keyframe's dense
// depth and the fused mesh. It links BBCNet::plugin only (no LibTorch, Open3D or image files
// in the plug-in), and says how many shared libraries and how much memory that costs before
// its first call.
//
//   host_slam <TUM sequence folder> <model.onnx> <output folder> [--check-failures]
//
// --check-failures: the host's network also fails on two keyframes (it throws, as an out-of-
// memory host would, and it returns NaN bases) and one keyframe has a map point at 1e39 m; the
// run checks that each is one catchable error and that the mapper goes on, and that calls
// after Finish are clear errors (plugin/dense_mapper.h, the contract).

#include <ceres/autodiff_cost_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/product_manifold.h>
#include <ceres/solver.h>
#include <fusion/fusion.h>
#include <plugin/dense_mapper.h>
#include <runtime/model.h>

#include <Eigen/Geometry>
#include <array>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <new>
#include <opencv2/imgproc.hpp>
#include <set>
#include <string>

#include "tum_sequence.h"

namespace {

namespace fs = std::filesystem;

// The host's reprojection factor on its own blocks: pose [t, q] of T_cam_world (Eigen's
// quaternion order x, y, z, w) and a world point, against an undistorted pixel.
struct Reprojection {
  double fx, fy, cx, cy, u, v;
  template <class T>
  bool operator()(const T* pose, const T* point, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(pose + 3);
    const Eigen::Matrix<T, 3, 1> c = q * Eigen::Map<const Eigen::Matrix<T, 3, 1>>(point) + Eigen::Map<const Eigen::Matrix<T, 3, 1>>(pose);
    residual[0] = T(fx) * c.x() / c.z() + T(cx) - T(u);
    residual[1] = T(fy) * c.y() / c.z() + T(cy) - T(v);
    return true;
  }
};

struct HostPoint {
  std::array<double, 3> x;
  // Keyframe id, the pixel as the camera sees it (distorted) and undistorted.
  std::vector<std::pair<int64_t, Eigen::Vector2d>> seen, seen_undistorted;
};

// Shared libraries mapped into this process and its resident memory (MB), from /proc/self.
std::pair<int, double> LoadedLibrariesAndResidentMb() {
  std::ifstream maps("/proc/self/maps");
  std::set<std::string> libraries;
  std::string line;
  while (std::getline(maps, line)) {
    const size_t slash = line.find('/');
    if (slash == std::string::npos) continue;
    const std::string path = line.substr(slash);
    if (path.find(".so") != std::string::npos) libraries.insert(path);
  }
  std::ifstream status("/proc/self/status");
  double kb = 0;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) kb = std::stod(line.substr(6));
  }
  return {static_cast<int>(libraries.size()), kb / 1024.0};
}

bool Inside(const fs::path& path, const fs::path& folder) {
  const fs::path p = fs::weakly_canonical(path), f = fs::weakly_canonical(folder);
  auto a = p.begin(), b = f.begin();
  for (; b != f.end() && a != p.end(); ++a, ++b) {
    if (*a != *b) return false;
  }
  return b == f.end();
}

}  // namespace

int main(int argc, char** argv) {
  // Before the first call into BBC-Net: what linking the plug-in cost this process.
  const auto [libraries, resident_mb] = LoadedLibrariesAndResidentMb();
  std::printf("host_slam: before the first call: %d shared libraries loaded, %.1f MB resident\n", libraries, resident_mb);
  const bool check_failures = argc == 5 && std::strcmp(argv[4], "--check-failures") == 0;
  if (argc != 4 && !check_failures) {
    std::fprintf(stderr, "usage: host_slam <TUM sequence folder> <model.onnx> <output folder> [--check-failures]\n");
    return 2;
  }
  try {
    const std::string out = argv[3];
    // Written into a new folder only, never into the sequence: nothing of the user's is replaced.
    std::error_code ec;
    if (Inside(out, argv[1])) {
      std::fprintf(stderr, "host_slam: %s lies inside the sequence folder %s; give an output folder elsewhere\n", out.c_str(), argv[1]);
      return 2;
    }
    if (fs::exists(out, ec) && !fs::is_empty(out, ec)) {
      std::fprintf(stderr, "host_slam: %s exists and is not empty; give a new output folder\n", out.c_str());
      return 2;
    }
    const host::TumSequence sequence(argv[1]);
    if (sequence.size() < 2) throw std::runtime_error(std::string(argv[1]) + ": fewer than 2 frames");
    const bbc::HostCamera& camera = sequence.camera();
    const bbc::Undistorter undistort(camera);
    const bbc::PinholeCamera& K = camera.intrinsics;  // the undistorted pinhole camera

    // The exported network, with its input size and fit rule from its own metadata.
    const bbc::Model opened = bbc::Model::Open(argv[2]);
    int predictions = 0;
    const bbc::Model model = !check_failures ? opened : bbc::Model(
        [&predictions, predict = opened.predict()](int64_t id, const cv::Mat& gray, const cv::Mat& sparse) {
          ++predictions;  // (on the worker thread: only it touches the counter until Finish)
          if (predictions == 3) throw std::bad_alloc();
          bbc::BasisDepth b = predict(id, gray, sparse);
          if (predictions == 5) b.bases[0].at<float>(3, 3) = std::nanf("");
          return b;
        },
        opened.spec());

    fs::create_directories(out + "/depth");
    std::map<int64_t, std::array<double, 7>> poses;  // the host's pose blocks, [t, q]
    std::map<int64_t, HostPoint> points;             // the host's map points
    int written = 0;
    std::vector<int64_t> finals;
    bbc::DenseMapper::Callbacks callbacks;
    callbacks.on_final = [&](const bbc::FinalKeyframe& kf) {
      cv::Mat mm;
      kf.depth.convertTo(mm, CV_16U, 1000.0);
      host::WritePng16(out + "/depth/" + std::to_string(kf.id) + ".png", mm);
      finals.push_back(kf.id);
      ++written;
    };
    bbc::DenseMapperOptions options;  // configs/slam.yaml's values
    options.local_ba = false;         // the host's bundle adjustment carries the weight factors instead
    bbc::DenseMapper mapper(options, camera, model, callbacks);
    const auto pose_block = [&](int64_t id) { return poses.count(id) ? poses.at(id).data() : nullptr; };
    const auto point_block = [&](int64_t id) { return points.count(id) ? points.at(id).x.data() : nullptr; };
    const auto distorted = [&](const Eigen::Vector2d& uv) {  // an undistorted pixel as the camera sees it
      const Eigen::Vector2d d = undistort.Distort(Eigen::Vector2d((uv.x() - K.cx()) / K.fx(), (uv.y() - K.cy()) / K.fy()));
      return Eigen::Vector2d(K.fx() * d.x() + K.cx(), K.fy() * d.y() + K.cy());
    };

    int64_t next_point = 0;
    int keyframes = 0, factors = 0, refused = 0;
    std::map<int64_t, std::string> dropped;
    const auto process = [&] {
      try {
        return mapper.Process();
      } catch (const bbc::KeyframeDropped& e) {
        for (const auto& [id, why] : e.dropped()) dropped[id] = why;
        if (!check_failures) std::fprintf(stderr, "host_slam: %s\n", e.what());
        return 1;
      }
    };
    for (size_t i = 0; i < sequence.size(); i += 4) {  // a keyframe every fourth frame
      const host::Frame frame = sequence.Get(i);
      if (!frame.T_cam_world || frame.depth.empty()) continue;
      const int64_t id = static_cast<int64_t>(i);
      bbc::HostKeyframe kf;
      kf.id = id;
      kf.image = frame.image;
      kf.pose = *frame.T_cam_world;
      std::array<double, 7>& block = poses[id];
      Eigen::Map<Eigen::Vector3d>(block.data()) = kf.pose.translation();
      Eigen::Map<Eigen::Quaterniond>(block.data() + 3) = kf.pose.rotation();
      // Data association: earlier points that project where the sensor sees them.
      for (auto& [pid, p] : points) {
        const Eigen::Vector3d X(p.x[0], p.x[1], p.x[2]);
        const Eigen::Vector3d c = kf.pose * X;
        if (c.z() < 0.1) continue;
        const Eigen::Vector2d uv = K.Project(c), raw = distorted(uv);
        const int u = static_cast<int>(raw.x() + 0.5), v = static_cast<int>(raw.y() + 0.5);
        if (u < 0 || v < 0 || u >= frame.depth.cols || v >= frame.depth.rows) continue;
        const float z = frame.depth.at<float>(v, u);
        if (!(z > 0) || std::abs(z - c.z()) > 0.05 * c.z()) continue;
        kf.observations.push_back({pid, raw, X, z});
        p.seen.emplace_back(id, raw);
        p.seen_undistorted.emplace_back(id, uv);
      }
      // New points: corners with the sensor's depth.
      cv::Mat gray;
      cv::cvtColor(frame.image, gray, cv::COLOR_BGR2GRAY);
      std::vector<cv::Point2f> corners;
      cv::goodFeaturesToTrack(gray, corners, 150, 0.01, 12);
      for (const cv::Point2f& corner : corners) {
        const float z = frame.depth.at<float>(static_cast<int>(corner.y), static_cast<int>(corner.x));
        const Eigen::Vector2d raw(corner.x, corner.y);
        const std::optional<Eigen::Vector2d> uv = undistort.UndistortPixel(raw);
        if (!(z > 0.1f) || !uv) continue;
        const Eigen::Vector3d X = kf.pose.Inverse() * (z * K.Ray(*uv));
        HostPoint& p = points[next_point];
        p.x = {X.x(), X.y(), X.z()};
        p.seen.emplace_back(id, raw);
        p.seen_undistorted.emplace_back(id, *uv);
        kf.observations.push_back({next_point++, raw, X, z});
      }
      if (check_failures && keyframes == 6) {
        // A map point 1e39 m away (+inf as a float): one clear error, nothing changed.
        bbc::HostKeyframe far = kf;
        far.observations.front().position.z() = 1e39;
        try {
          mapper.AddKeyframe(far);
        } catch (const bbc::Error& e) {
          ++refused;
          std::printf("host_slam: refused as it should: %s\n", e.what());
        }
      }
      ++keyframes;
      if (!mapper.AddKeyframe(kf)) continue;  // too few map points: no dense depth
      if (process() == 0) continue;           // no new bases yet: the host goes on tracking

      // The host's bundle adjustment over the mapper's window: its reprojection factors and
      // BBC-Net's depth-weight factors in one problem; the window's oldest pose fixed (gauge).
      const std::vector<int64_t> window = mapper.WindowIds();
      if (window.empty()) continue;
      ceres::Problem problem;
      factors += mapper.AddFactorsToProblem(&problem, pose_block, point_block);
      for (auto& [pid, p] : points) {
        for (const auto& [k, uv] : p.seen_undistorted) {
          if (std::find(window.begin(), window.end(), k) == window.end()) continue;
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Reprojection, 2, 7, 3>(
                                       new Reprojection{K.fx(), K.fy(), K.cx(), K.cy(), uv.x(), uv.y()}),
                                   nullptr, poses.at(k).data(), p.x.data());
        }
      }
      for (const int64_t k : window) {
        double* b = poses.at(k).data();
        if (!problem.HasParameterBlock(b)) continue;
        problem.SetManifold(b, new ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::EigenQuaternionManifold>);
        if (k == window.front()) problem.SetParameterBlockConstant(b);
      }
      ceres::Solver::Options solver;
      solver.max_num_iterations = 5;
      solver.linear_solver_type = ceres::SPARSE_SCHUR;
      solver.logging_type = ceres::SILENT;
      ceres::Solver::Summary summary;
      ceres::Solve(solver, &problem, &summary);
      if (!summary.IsSolutionUsable()) {
        std::fprintf(stderr, "host_slam: keyframe %lld: bundle adjustment failed: %s\n", static_cast<long long>(id),
                     summary.message.c_str());
        return 1;
      }
      mapper.ReadHostBlocks(pose_block, point_block);
      // The points the host moved, for the keyframes to come.
      std::vector<bbc::HostMapPoint> moved;
      for (const auto& [pid, p] : points) moved.push_back({pid, Eigen::Vector3d(p.x[0], p.x[1], p.x[2]), p.seen, {}});
      mapper.SetMapPoints(moved);
    }
    try {
      mapper.Finish(/*global_ba=*/false);
    } catch (const bbc::KeyframeDropped& e) {
      for (const auto& [id, why] : e.dropped()) dropped[id] = why;
      if (!check_failures) std::fprintf(stderr, "host_slam: %s\n", e.what());
    }
    const bbc::Mesh mesh = mapper.ExtractMesh();
    if (!mesh.empty()) bbc::WriteMesh(out + "/mesh.ply", mesh);
    const bbc::DenseMapper::Stats s = mapper.stats();
    std::printf("host_slam: %d keyframes, %d dense, %d depths written, %d weight factors in the host's problems, "
                "%zu mesh triangles, inference queue full %d time(s)\n",
                keyframes, s.dense, written, factors, mesh.triangles.size(), s.blocked);
    if (check_failures) {
      // The contract: each failure once, the mapper going on, calls after Finish refused.
      int after_finish = 0;
      const auto refuses = [&](auto call) {
        try {
          call();
        } catch (const bbc::Error&) {
          ++after_finish;
        }
      };
      refuses([&] { mapper.GlobalBundleAdjust(true); });
      refuses([&] { mapper.LocalBundleAdjust(); });
      refuses([&] { mapper.AddKeyframe(bbc::HostKeyframe{1 << 30, sequence.Get(0).image, bbc::Pose(), {{0, {1, 1}, {0, 0, 1}, 0}}}); });
      mapper.Finish(true);  // idempotent
      int later = 0;
      for (const int64_t id : finals) later += !dropped.empty() && id > dropped.rbegin()->first;
      for (const auto& [id, why] : dropped) std::printf("host_slam: keyframe %lld dropped as it should: %s\n", static_cast<long long>(id), why.c_str());
      std::printf("host_slam: failures: %zu dropped, %d refused, %d calls after Finish refused, %d keyframes final after the last failure\n",
                  dropped.size(), refused, after_finish, later);
      const bool ok = dropped.size() == 2 && refused == 1 && after_finish == 3 && later >= 10 && s.failed == 2 &&
                      written == s.dense && s.dense == static_cast<int>(finals.size());
      if (!ok) {
        std::fprintf(stderr, "host_slam: the failure contract does not hold (%zu dropped, %d refused, %d after Finish, %d later, "
                     "%d failed, %d written, %d dense, %zu final)\n",
                     dropped.size(), refused, after_finish, later, s.failed, written, s.dense, finals.size());
      }
      return ok ? 0 : 1;
    }
    if (keyframes == 0) {
      std::fprintf(stderr, "host_slam: %s: no frame with a ground-truth pose and a depth image (this host takes its poses from "
                   "groundtruth.txt and its map points from the depth)\n", argv[1]);
      return 1;
    }
    if (s.dense == 0) {
      std::fprintf(stderr, "host_slam: no keyframe got a dense depth (%d keyframes: %d with too few map points, %d whose points "
                   "the network is not confident at, %d failed)\n", keyframes, s.skipped - s.unconfident, s.unconfident, s.failed);
      return 1;
    }
    if (mesh.empty()) {
      std::fprintf(stderr, "host_slam: the fused mesh is empty (%d dense keyframes)\n", s.dense);
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "host_slam: %s\n", e.what());
    return 1;
  }
}
