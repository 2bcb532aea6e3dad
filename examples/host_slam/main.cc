// A host SLAM system with BBC-Net's dense mapping plugged in (docs/design.md, "The plug-in").
//
// The host plays a TUM RGB-D sequence: its poses are the sequence's ground truth (a real host
// would track), its map points are Shi–Tomasi corners with the sensor's depth, re-observed in
// later keyframes by projection. Per keyframe it hands image, pose and observations to
// bbc::DenseMapper, and runs its own bundle adjustment over the mapper's window: its
// reprojection factors and BBC-Net's depth-weight factors in one ceres::Problem (the paper's
// joint optimization). At the end it writes every keyframe's dense depth and the fused mesh.
//
//   host_slam <TUM sequence folder> <model.onnx> <output folder>

#include <ceres/autodiff_cost_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/product_manifold.h>
#include <ceres/solver.h>
#include <data/dataset.h>
#include <mapping/dense_mapper.h>
#include <mapping/slam_setup.h>

#include <Eigen/Geometry>
#include <array>
#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace {

// The host's reprojection factor on its own blocks: pose [t, q] of T_cam_world (Eigen's
// quaternion order x, y, z, w) and a world point.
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
  std::vector<std::pair<int64_t, Eigen::Vector2d>> seen;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: host_slam <TUM sequence folder> <model.onnx> <output folder>\n");
    return 2;
  }
  try {
    const std::string out = argv[3];
    // Written into a new folder only: nothing of the user's is replaced.
    std::error_code ec;
    if (std::filesystem::exists(out, ec) && !std::filesystem::is_empty(out, ec)) {
      std::fprintf(stderr, "host_slam: %s exists and is not empty; give a new output folder\n", out.c_str());
      return 2;
    }
    std::filesystem::create_directories(out + "/depth");
    bbc::DatasetOptions data;
    data.kind = "tum";
    data.path = argv[1];
    const std::unique_ptr<bbc::Dataset> sequence = bbc::OpenDataset(data);
    const bbc::Frame first = sequence->Get(0);
    const bbc::PinholeCamera camera = first.camera;
    // The exported network on the mapper's worker thread, at its training scale.
    const bbc::SlamRun network = bbc::NetworkRun(argv[2], cv::Size(camera.width(), camera.height()));

    std::map<int64_t, std::array<double, 7>> poses;  // the host's pose blocks, [t, q]
    std::map<int64_t, HostPoint> points;             // the host's map points
    int written = 0;
    bbc::DenseMapper::Callbacks callbacks;
    callbacks.on_final = [&](const bbc::FinalKeyframe& kf) {
      cv::Mat mm;
      kf.depth.convertTo(mm, CV_16U, 1000.0);
      cv::imwrite(out + "/depth/" + std::to_string(kf.id) + ".png", mm);
      ++written;
    };
    bbc::DenseMapperOptions options;
    options.local_ba = false;  // the host's bundle adjustment carries the weight factors instead
    bbc::DenseMapper mapper(options, camera, network.network_size, network.predict, callbacks);
    const auto pose_block = [&](int64_t id) { return poses.count(id) ? poses.at(id).data() : nullptr; };
    const auto point_block = [&](int64_t id) { return points.count(id) ? points.at(id).x.data() : nullptr; };

    int64_t next_point = 0;
    int keyframes = 0, factors = 0;
    for (size_t i = 0; i < sequence->size(); i += 4) {  // a keyframe every fourth frame
      const bbc::Frame frame = sequence->Get(i);
      if (!frame.T_cam_world || frame.depth.empty()) continue;
      const int64_t id = static_cast<int64_t>(i);
      bbc::HostKeyframe kf;
      kf.id = id;
      kf.image = frame.image;
      kf.T_cam_world = *frame.T_cam_world;
      std::array<double, 7>& block = poses[id];
      Eigen::Map<Eigen::Vector3d>(block.data()) = kf.T_cam_world.translation();
      Eigen::Map<Eigen::Quaterniond>(block.data() + 3) = kf.T_cam_world.rotation();
      // Data association: earlier points that project where the sensor sees them.
      for (auto& [pid, p] : points) {
        const Eigen::Vector3d X(p.x[0], p.x[1], p.x[2]);
        const Eigen::Vector3d c = kf.T_cam_world * X;
        if (c.z() < 0.1) continue;
        const Eigen::Vector2d uv = camera.Project(c);
        const int u = static_cast<int>(uv.x() + 0.5), v = static_cast<int>(uv.y() + 0.5);
        if (u < 0 || v < 0 || u >= frame.depth.cols || v >= frame.depth.rows) continue;
        const float z = frame.depth.at<float>(v, u);
        if (!(z > 0) || std::abs(z - c.z()) > 0.05 * c.z()) continue;
        kf.observations.push_back({pid, uv, X});
        p.seen.emplace_back(id, uv);
      }
      // New points: corners with the sensor's depth.
      cv::Mat gray;
      if (frame.image.channels() == 3) cv::cvtColor(frame.image, gray, cv::COLOR_BGR2GRAY);
      else gray = frame.image;
      std::vector<cv::Point2f> corners;
      cv::goodFeaturesToTrack(gray, corners, 150, 0.01, 12);
      for (const cv::Point2f& corner : corners) {
        const float z = frame.depth.at<float>(static_cast<int>(corner.y), static_cast<int>(corner.x));
        if (!(z > 0.1f)) continue;
        const Eigen::Vector2d uv(corner.x, corner.y);
        const Eigen::Vector3d X = kf.T_cam_world.Inverse() * (z * camera.Ray(uv));
        HostPoint& p = points[next_point];
        p.x = {X.x(), X.y(), X.z()};
        p.seen.emplace_back(id, uv);
        kf.observations.push_back({next_point++, uv, X});
      }
      ++keyframes;
      if (!mapper.AddKeyframe(kf)) continue;  // too few map points: no dense depth
      if (mapper.Process() == 0) continue;    // no new bases yet: the host goes on tracking

      // The host's bundle adjustment over the mapper's window: its reprojection factors and
      // BBC-Net's depth-weight factors in one problem; the window's oldest pose fixed (gauge).
      const std::vector<int64_t> window = mapper.optimizer().window_ids();
      ceres::Problem problem;
      factors += mapper.AddFactorsToProblem(&problem, pose_block, point_block);
      for (auto& [pid, p] : points) {
        for (const auto& [k, uv] : p.seen) {
          if (std::find(window.begin(), window.end(), k) == window.end()) continue;
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Reprojection, 2, 7, 3>(
                                       new Reprojection{camera.fx(), camera.fy(), camera.cx(), camera.cy(), uv.x(), uv.y()}),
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
      for (const auto& [pid, p] : points) moved.push_back({pid, Eigen::Vector3d(p.x[0], p.x[1], p.x[2]), p.seen});
      mapper.SetMapPoints(moved);
    }
    mapper.Finish(/*global_ba=*/false);
    const bbc::Mesh mesh = mapper.ExtractMesh();
    if (!mesh.empty()) bbc::WriteMesh(out + "/mesh.ply", mesh);
    const bbc::DenseMapper::Stats& s = mapper.stats();
    std::printf("host_slam: %d keyframes, %d dense, %d depths written, %d weight factors in the host's problems, "
                "%zu mesh triangles, inference queue full %d time(s)\n",
                keyframes, s.dense, written, factors, mesh.triangles.size(), s.blocked);
    return s.dense > 0 && written == s.dense && !mesh.empty() && factors > 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "host_slam: %s\n", e.what());
    return 1;
  }
}
