// The bundled visual odometry (frontend/odometry.h) on short rendered sequences of the
// synthetic world (160×120): rgbd poses within 2 cm APE of the ground truth, gt-pose
// triangulated points on the rendered surface, recovery from a cut to another room (lost
// once, a new segment, tracking resumes), and clean errors naming the frame for a
// textureless start, missing depth or pose, and wrong inputs.

#include "frontend/odometry.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "common/check.h"
#include "common/trajectory_metrics.h"
#include "synth/world.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ErrorOf;
using testing_support::ThrowsErrorWith;

constexpr double kPi = 3.14159265358979323846;

struct Clip {
  PinholeCamera camera;
  std::vector<cv::Mat> gray, depth;
  std::vector<Pose> T_cam_world;
};

synth::SynthOptions SmallSynth() {
  synth::SynthOptions o;
  o.frames = 60;
  o.width = 160;
  o.height = 120;
  return o;
}

// Frames 0 … count − 1 of scene `scene` at 30 frames/s, rendered at 3× and area-averaged
// down: the renderer samples one ray per pixel, and at 160×120 its sub-pixel texture lines
// flicker from frame to frame (KLT then drifts by pixels); a real sensor integrates over the
// pixel. The depth is the 3× render's sample at each pixel's centre (exact for an odd factor).
Clip RenderClip(int scene, int count) {
  constexpr int kFactor = 3;
  const synth::SynthOptions o = SmallSynth();
  const synth::SynthSequence seq(o, scene, 30.0);
  Clip clip;
  clip.camera = o.Camera();
  const PinholeCamera fine = clip.camera.Resized(o.width * kFactor, o.height * kFactor);
  for (int i = 0; i < count; ++i) {
    const double t = i / 30.0;
    const synth::RenderedFrame f = seq.Render(fine, t, static_cast<uint64_t>(i));
    cv::Mat bgr, depth(o.height, o.width, CV_32F);
    cv::resize(f.bgr, bgr, cv::Size(o.width, o.height), 0, 0, cv::INTER_AREA);
    for (int y = 0; y < o.height; ++y) {
      for (int x = 0; x < o.width; ++x) depth.at<float>(y, x) = f.depth.at<float>(kFactor * y + 1, kFactor * x + 1);
    }
    cv::Mat gray;
    cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
    clip.gray.push_back(gray);
    clip.depth.push_back(depth);
    clip.T_cam_world.push_back(seq.path().PoseAt(t));
  }
  return clip;
}

class OdometryTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const auto start = std::chrono::steady_clock::now();
    room_a_ = new Clip(RenderClip(0, 60));
    room_b_ = new Clip(RenderClip(1, 20));
    long_a_ = new Clip(RenderClip(0, 120));
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    std::printf("rendered 200 frames of 160x120 (3x supersampled) in %.0f ms\n", ms);
  }
  static void TearDownTestSuite() {
    delete room_a_;
    delete room_b_;
    delete long_a_;
  }
  static Clip* room_a_;
  static Clip* room_b_;
  // Room A for 4 s: the monocular initialization waits for parallax.
  static Clip* long_a_;
};
Clip* OdometryTest::long_a_ = nullptr;
Clip* OdometryTest::room_a_ = nullptr;
Clip* OdometryTest::room_b_ = nullptr;

FrontendOptions Mode(const std::string& mode) {
  FrontendOptions o;
  o.mode = mode;
  return o;
}

// The defaults scaled to a 160×120 image (a quarter of 640×480 in pixels): denser corners,
// a tighter RANSAC threshold, and a lower FAST threshold for the area-averaged images.
FrontendOptions Small(const std::string& mode) {
  FrontendOptions o = Mode(mode);
  o.tracker.min_distance = 8;
  o.tracker.max_features = 200;
  o.tracker.fast_threshold = 10;
  o.ransac_px = 1.0;
  return o;
}

TEST_F(OdometryTest, RgbdPosesMatchTheGroundTruth) {
  const Clip& clip = *room_a_;
  Odometry odometry(Small("rgbd"), clip.camera);
  std::vector<Pose> estimate;
  for (size_t i = 0; i < clip.gray.size(); ++i) {
    const FrameResult r = odometry.Process(clip.gray[i], clip.depth[i], std::nullopt, i / 30.0);
    EXPECT_EQ(r.index, static_cast<int64_t>(i));
    EXPECT_FALSE(r.lost) << "frame " << i;
    if (i > 0) {
      EXPECT_GE(r.inliers, odometry.options().min_inliers) << "frame " << i;
    }
    estimate.push_back(r.T_cam_world);
  }
  EXPECT_TRUE(estimate[0].IsApprox(Pose::Identity()));
  const ApeResult se3 = ComputeApe(estimate, clip.T_cam_world, /*with_scale=*/false);
  const ApeResult sim3 = ComputeApe(estimate, clip.T_cam_world, /*with_scale=*/true);
  std::printf("rgbd: %zu frames, path %.3f m, APE SE(3) rmse %.2f mm (max %.2f mm), Sim(3) scale %.4f, "
              "%zu keyframes, %zu points\n",
              estimate.size(), se3.path_length, 1e3 * se3.rmse, 1e3 * se3.max, sim3.alignment.scale,
              odometry.keyframes().size(), odometry.points().size());
  EXPECT_GT(se3.path_length, 0.3);  // the camera really moved
  EXPECT_LT(se3.rmse, 0.012);  // 6.7 mm with the re-tracking (realign_px), 12.4 mm without
  EXPECT_NEAR(sim3.alignment.scale, 1.0, 0.03);  // metric scale from the sensor depth
  EXPECT_EQ(odometry.lost_count(), 0);
  EXPECT_EQ(odometry.segments(), 1);

  // Keyframes: frame 0 first, increasing, at most keyframe_max_gap apart.
  const std::vector<int64_t>& kf = odometry.keyframes();
  ASSERT_GE(kf.size(), 3u);
  EXPECT_EQ(kf[0], 0);
  for (size_t k = 1; k < kf.size(); ++k) {
    EXPECT_GT(kf[k], kf[k - 1]);
    EXPECT_LE(kf[k] - kf[k - 1], odometry.options().keyframe_max_gap);
  }
  // Points: observed only at keyframes, in order; every point's first observation is at the
  // sensor depth of that keyframe, so it lies on the surface in the GT world as well.
  ASSERT_GT(odometry.points().size(), 100u);
  int multi = 0;
  for (const FrontendPoint& p : odometry.points()) {
    ASSERT_FALSE(p.observations.empty());
    EXPECT_EQ(p.segment, 0);
    multi += p.observations.size() > 1;
    for (size_t o = 0; o < p.observations.size(); ++o) {
      EXPECT_TRUE(std::binary_search(kf.begin(), kf.end(), p.observations[o].first));
      if (o > 0) {
        EXPECT_GT(p.observations[o].first, p.observations[o - 1].first);
      }
    }
  }
  EXPECT_GT(multi, 50);  // points are re-observed at later keyframes
}

// Monocular: two-view initialization, PnP tracking, triangulated points, local BA. The
// scale is free, so the trajectory is compared after a Sim(3) alignment (Umeyama).
TEST_F(OdometryTest, MonoTrajectoryMatchesTheGroundTruthUpToScale) {
  const Clip& clip = *long_a_;
  FrontendOptions options = Small("mono");
  Odometry odometry(options, clip.camera);
  std::vector<Pose> estimate, truth;
  int before = 0;
  const cv::Mat no_depth;
  for (size_t i = 0; i < clip.gray.size(); ++i) {
    const FrameResult r = odometry.Process(clip.gray[i], no_depth, std::nullopt, i / 30.0);
    if (r.initialized && estimate.empty()) {
      // The initialization's bundle adjustment leaves the scale free; the map is then scaled
      // so that its points' median depth in the reference is mono_scene_depth.
      const Pose reference = odometry.KeyframePose(odometry.keyframes().front());
      std::vector<double> depths;
      for (const FrontendPoint& p : odometry.points()) depths.push_back((reference * p.position).z());
      ASSERT_GT(depths.size(), 20u);
      std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
      EXPECT_NEAR(depths[depths.size() / 2], options.mono_scene_depth, 1e-9);
    }
    if (!r.initialized) {
      ++before;
      EXPECT_TRUE(estimate.empty()) << "frame " << i << ": no pose after tracking started";
      continue;
    }
    EXPECT_FALSE(r.lost) << "frame " << i;
    estimate.push_back(r.T_cam_world);
    truth.push_back(clip.T_cam_world[i]);
  }
  // The initialization waits for mono_init_parallax_deg (6°) of parallax: frame 28 here.
  ASSERT_GE(estimate.size(), 60u);
  EXPECT_GT(before, 0);
  const ApeResult sim3 = ComputeApe(estimate, truth, /*with_scale=*/true);
  // The map's scale: the initial points' median depth is mono_scene_depth.
  std::printf("mono: started at frame %d, %zu frames, path %.3f m, APE Sim(3) rmse %.2f mm (%.2f %% of the path), "
              "scale %.3f, %zu keyframes, %zu points\n",
              before, estimate.size(), sim3.path_length, 1e3 * sim3.rmse, 100 * sim3.rmse / sim3.path_length,
              sim3.alignment.scale, odometry.keyframes().size(), odometry.points().size());
  EXPECT_GT(sim3.path_length, 0.2);
  // 0.6 % with the re-tracking from the reference / last keyframe and the two-view BA of
  // the initialization; 1.9 % before them (docs/design.md, "SLAM integration").
  EXPECT_LT(sim3.rmse, 0.012 * sim3.path_length);
  EXPECT_EQ(odometry.lost_count(), 0);
  // Every point is in front of the keyframes that observe it and reprojects near each pixel.
  ASSERT_GT(odometry.points().size(), 50u);
  const std::vector<int64_t>& kf = odometry.keyframes();
  for (const FrontendPoint& p : odometry.points()) {
    ASSERT_GE(p.observations.size(), 1u);
    for (const auto& [frame, uv] : p.observations) {
      ASSERT_TRUE(std::binary_search(kf.begin(), kf.end(), frame));
      const Eigen::Vector3d c = odometry.KeyframePose(frame) * p.position;
      EXPECT_GT(c.z(), 0);
      EXPECT_LE((clip.camera.Project(c) - uv).norm(), 2 * options.ransac_px + 1e-9);
    }
  }
  EXPECT_TRUE(ThrowsErrorWith([&] { odometry.KeyframePose(kf.back() + 1); },
                              "front end: frame " + std::to_string(kf.back() + 1) + " is not a keyframe"));
}

// The local BA drops every observation whose point it moved out of [min_depth, max_depth]
// (an ill-conditioned point once ran off to 170 m and made a keyframe's sparse depth PNG
// unwritable). With max_depth 2.7 (just over mono_scene_depth, the initial points' median
// depth) the adjustment pushes points past it: without the cull the deepest observation is
// at 3.77 here, with it 2.70.
TEST_F(OdometryTest, MonoLocalBaKeepsEveryObservationWithinTheDepthRange) {
  const Clip& clip = *long_a_;
  FrontendOptions options = Small("mono");
  options.max_depth = 2.7;
  Odometry odometry(options, clip.camera);
  const cv::Mat no_depth;
  for (size_t i = 0; i < clip.gray.size(); ++i) odometry.Process(clip.gray[i], no_depth, std::nullopt, i / 30.0);
  ASSERT_GT(odometry.keyframes().size(), 3u);
  size_t observations = 0;
  double deepest = 0;
  for (const FrontendPoint& p : odometry.points()) {
    for (const auto& [frame, uv] : p.observations) {
      const double z = (odometry.KeyframePose(frame) * p.position).z();
      deepest = std::max(deepest, z);
      ++observations;
      EXPECT_GE(z, options.min_depth) << "point at " << p.position.transpose() << ", keyframe " << frame;
      EXPECT_LE(z, options.max_depth) << "point at " << p.position.transpose() << ", keyframe " << frame;
    }
  }
  std::printf("mono with max_depth %.1f: %zu keyframes, %zu points, %zu observations, deepest %.3f\n", options.max_depth,
              odometry.keyframes().size(), odometry.points().size(), observations, deepest);
  EXPECT_GT(observations, 100u);
  EXPECT_GT(deepest, 0.8 * options.max_depth);  // the range binds
}

TEST_F(OdometryTest, GtPoseTriangulatesPointsOnTheSurface) {
  const Clip& clip = *room_a_;
  FrontendOptions options = Small("gt-pose");
  // 5° is a 11 px disparity here (fx = 130): at 1.5° the KLT error of a few tenths of a
  // pixel alone is a ~10 % depth error at this resolution.
  options.min_parallax_deg = 5.0;
  Odometry odometry(options, clip.camera);
  const cv::Mat no_depth;
  for (size_t i = 0; i < clip.gray.size(); ++i) {
    const FrameResult r = odometry.Process(clip.gray[i], no_depth, clip.T_cam_world[i], i / 30.0);
    EXPECT_TRUE(r.T_cam_world.IsApprox(clip.T_cam_world[i], 1e-12));
    EXPECT_FALSE(r.lost) << "frame " << i;
  }
  ASSERT_GT(odometry.points().size(), 80u);
  const std::vector<int64_t>& kf = odometry.keyframes();
  // Every observation against the rendered depth of its keyframe: the nearest surface in the
  // 3×3 pixels around it (a corner on a silhouette sees both sides).
  std::vector<double> relative, absolute;
  for (const FrontendPoint& p : odometry.points()) {
    ASSERT_GE(p.observations.size(), 2u);  // the two views of the triangulation
    const Eigen::Vector3d c0 = clip.T_cam_world[p.observations[0].first].Inverse().translation();
    const Eigen::Vector3d c1 = clip.T_cam_world[p.observations[1].first].Inverse().translation();
    const double parallax_deg =
        std::acos(std::clamp((p.position - c0).normalized().dot((p.position - c1).normalized()), -1.0, 1.0)) * 180.0 / kPi;
    EXPECT_GE(parallax_deg, options.min_parallax_deg - 0.5);  // rays through the pixels, not the point
    for (const auto& [frame, uv] : p.observations) {
      EXPECT_TRUE(std::binary_search(kf.begin(), kf.end(), frame));
      const Eigen::Vector3d in_cam = clip.T_cam_world[frame] * p.position;
      EXPECT_LT((clip.camera.Project(in_cam) - uv).norm(), options.ransac_px + 1e-9);
      const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
      double best = 1e9;
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const float rendered = clip.depth[frame].at<float>(v + dv, u + du);
          if (rendered > 0 && std::abs(in_cam.z() - rendered) < std::abs(best)) best = in_cam.z() - rendered;
        }
      }
      absolute.push_back(std::abs(best));
      relative.push_back(std::abs(best) / (in_cam.z() - best));
    }
  }
  std::sort(relative.begin(), relative.end());
  std::sort(absolute.begin(), absolute.end());
  const auto at = [](const std::vector<double>& v, double q) { return v[static_cast<size_t>(q * (v.size() - 1))]; };
  std::printf("gt-pose: %zu points, %zu observations; depth error median %.1f mm (%.2f %%), 75th pct %.1f mm "
              "(%.2f %%), 90th pct %.1f mm\n",
              odometry.points().size(), relative.size(), 1e3 * at(absolute, 0.5), 100 * at(relative, 0.5),
              1e3 * at(absolute, 0.75), 100 * at(relative, 0.75), 1e3 * at(absolute, 0.9));
  // Measured: median 1.7 %, 75th percentile 6.6 % (T-junctions of a silhouette with the wall's
  // lines are consistent "points" off every surface, and KLT drifts by tenths of a pixel).
  EXPECT_LT(at(relative, 0.5), 0.03);
  EXPECT_LT(at(relative, 0.75), 0.10);
  EXPECT_LT(at(absolute, 0.5), 0.10);
}

TEST_F(OdometryTest, RecoversFromACutToAnotherRoom) {
  // Frames 0–29 of room A, then room B: the tracks are lost, a new segment starts.
  const Clip& a = *room_a_;
  const Clip& b = *room_b_;
  Odometry odometry(Small("rgbd"), a.camera);
  std::vector<FrameResult> results;
  constexpr int kCut = 30;
  for (int i = 0; i < kCut; ++i) results.push_back(odometry.Process(a.gray[i], a.depth[i], std::nullopt, i / 30.0));
  for (size_t i = 0; i < b.gray.size(); ++i) {
    results.push_back(odometry.Process(b.gray[i], b.depth[i], std::nullopt, (kCut + i) / 30.0));
  }
  int lost_frames = 0;
  for (int i = 0; i < kCut; ++i) EXPECT_FALSE(results[i].lost) << "frame " << i;
  for (const FrameResult& r : results) {
    EXPECT_TRUE(r.T_cam_world.IsFinite());
    lost_frames += r.lost;
    if (r.lost) {
      EXPECT_TRUE(r.keyframe);
    }
  }
  EXPECT_TRUE(results[kCut].lost);
  EXPECT_GE(odometry.lost_count(), 1);
  EXPECT_EQ(odometry.lost_count(), lost_frames);
  EXPECT_EQ(odometry.segments(), odometry.lost_count() + 1);
  // Tracking resumes: no frame after the cut's frame is lost...
  for (size_t i = kCut + 1; i < results.size(); ++i) EXPECT_FALSE(results[i].lost) << "frame " << i;
  // ...and room B's relative motion is right.
  std::vector<Pose> estimate_b(results.size() - kCut);
  for (size_t i = 0; i < estimate_b.size(); ++i) estimate_b[i] = results[kCut + i].T_cam_world;
  const ApeResult ape_b = ComputeApe(estimate_b, b.T_cam_world, false);
  std::printf("cut: lost %d times, %d segments, room B APE SE(3) %.2f mm\n", odometry.lost_count(),
              odometry.segments(), 1e3 * ape_b.rmse);
  EXPECT_LT(ape_b.rmse, 0.02);
  // The new segment's points exist; the old segment's points are not observed after the cut.
  int new_points = 0;
  for (const FrontendPoint& p : odometry.points()) {
    if (p.segment == 0) {
      EXPECT_LT(p.observations.back().first, kCut);
    } else {
      ++new_points;
      EXPECT_GE(p.observations.front().first, kCut);
    }
  }
  EXPECT_GT(new_points, 30);
}

// rgbd, frames 25–34 of room A blurred flat (a fast pan, a defocused camera): the KLT tracks
// die and PnP has too few points. With slam.frontend.dense_fallback the dense RGB-D
// alignment to the previous frame gives those poses and tracking is never lost; without
// it they are the constant-velocity prediction, lost, and the trajectory is worse.
TEST_F(OdometryTest, RgbdBlurredFramesAreTrackedDensely) {
  const Clip& clip = *room_a_;
  const auto run = [&](bool dense_fallback, int* lost, int* dense) {
    FrontendOptions o = Small("rgbd");
    o.dense_fallback = dense_fallback;
    Odometry odometry(o, clip.camera);
    std::vector<Pose> estimate;
    *dense = 0;
    for (size_t i = 0; i < clip.gray.size(); ++i) {
      cv::Mat gray = clip.gray[i];
      if (i >= 25 && i < 35) {
        cv::GaussianBlur(clip.gray[i], gray, cv::Size(0, 0), 4.0);
        gray.convertTo(gray, CV_8U, 0.3, 90);  // low contrast: FAST finds (almost) nothing
      }
      const FrameResult r = odometry.Process(gray, clip.depth[i], std::nullopt, i / 30.0);
      EXPECT_FALSE(r.dense && r.lost);
      *dense += r.dense;
      estimate.push_back(r.T_cam_world);
    }
    *lost = odometry.lost_count();
    EXPECT_EQ(odometry.dense_tracked_count(), *dense);
    return ComputeApe(estimate, clip.T_cam_world, /*with_scale=*/false).rmse;
  };
  int lost_with = 0, dense_with = 0, lost_without = 0, dense_without = 0;
  const double with = run(true, &lost_with, &dense_with);
  const double without = run(false, &lost_without, &dense_without);
  std::printf("blurred frames: dense fallback %d frames, lost %d, APE %.2f mm; without: lost %d, APE %.2f mm\n",
              dense_with, lost_with, 1e3 * with, lost_without, 1e3 * without);
  EXPECT_GE(lost_without, 5);  // the blur does defeat the feature tracking
  EXPECT_EQ(dense_without, 0);
  EXPECT_EQ(lost_with, 0);
  EXPECT_GE(dense_with, 5);
  EXPECT_LT(with, 0.03);
  EXPECT_LT(with, without);
}

TEST_F(OdometryTest, TexturelessStartThrowsNamingFrameZero) {
  const PinholeCamera& camera = room_a_->camera;
  const cv::Mat grey(camera.height(), camera.width(), CV_8UC1, cv::Scalar(128));
  const cv::Mat depth(camera.height(), camera.width(), CV_32F, cv::Scalar(2.0f));
  const auto FirstFrameOnly = [](const std::string& mode) {
    FrontendOptions o = Mode(mode);
    o.max_init_frames = 1;  // the first frame must do
    return o;
  };
  Odometry rgbd(FirstFrameOnly("rgbd"), camera);
  const std::string message = ErrorOf([&] { rgbd.Process(grey, depth, std::nullopt, 0.0); });
  EXPECT_EQ(message.rfind("frame 0: only 0 corners with depth, at least 20 needed (slam.frontend.min_inliers); is the sequence "
                          "textureless, or do slam.frontend.tracker's settings (max_features 300, fast_threshold ", 0),
            0u)
      << message;
  Odometry gt(FirstFrameOnly("gt-pose"), camera);
  EXPECT_EQ(ErrorOf([&] { gt.Process(grey, cv::Mat(), Pose::Identity(), 0.0); })
                .rfind("frame 0: only 0 corners, at least 20 needed (slam.frontend.min_inliers); is the sequence textureless", 0),
            0u);
  // Texture but no depth anywhere: said so (not "textureless").
  Odometry no_depth(FirstFrameOnly("rgbd"), camera);
  const cv::Mat zeros(camera.height(), camera.width(), CV_32F, cv::Scalar(0.0f));
  const std::string no_depth_message = ErrorOf([&] { no_depth.Process(room_a_->gray[0], zeros, std::nullopt, 0.0); });
  EXPECT_NE(no_depth_message.find("frame 0: no corner has a usable sensor depth"), std::string::npos) << no_depth_message;
  EXPECT_EQ(no_depth_message.find("textureless"), std::string::npos) << no_depth_message;
}

// Tracking starts at the first frame with enough corners: blank frames before it are skipped
// (no pose), and a sequence that stays blank for max_init_frames frames is an error.
TEST_F(OdometryTest, BlankFramesBeforeTheFirstTexturedOneAreSkipped) {
  const Clip& clip = *room_a_;
  const cv::Mat grey(clip.camera.height(), clip.camera.width(), CV_8UC1, cv::Scalar(128));
  FrontendOptions options = Mode("rgbd");
  options.max_init_frames = 3;
  Odometry odometry(options, clip.camera);
  EXPECT_FALSE(odometry.Process(grey, clip.depth[0], std::nullopt, 0.0).initialized);
  EXPECT_FALSE(odometry.Process(grey, clip.depth[0], std::nullopt, 0.1).initialized);
  EXPECT_TRUE(odometry.points().empty());
  const FrameResult started = odometry.Process(clip.gray[0], clip.depth[0], std::nullopt, 0.2);
  EXPECT_TRUE(started.initialized);
  EXPECT_TRUE(started.keyframe);
  EXPECT_EQ(started.index, 2);
  ASSERT_EQ(odometry.keyframes().size(), 1u);
  EXPECT_EQ(odometry.keyframes()[0], 2);
  EXPECT_TRUE(odometry.Process(clip.gray[1], clip.depth[1], std::nullopt, 0.3).initialized);
  Odometry blank(options, clip.camera);
  blank.Process(grey, clip.depth[0], std::nullopt, 0.0);
  blank.Process(grey, clip.depth[0], std::nullopt, 0.1);
  EXPECT_EQ(ErrorOf([&] { blank.Process(grey, clip.depth[0], std::nullopt, 0.2); })
                .rfind("frames 0-2: only 0 corners with depth, at least 20 needed (slam.frontend.min_inliers); is the sequence "
                       "textureless",
                       0),
            0u);
}

TEST_F(OdometryTest, MissingOrWrongInputsThrowNamingTheFrame) {
  const Clip& clip = *room_a_;
  Odometry rgbd(Mode("rgbd"), clip.camera);
  rgbd.Process(clip.gray[0], clip.depth[0], std::nullopt, 0.0);
  rgbd.Process(clip.gray[1], clip.depth[1], std::nullopt, 1 / 30.0);
  EXPECT_EQ(ErrorOf([&] { rgbd.Process(clip.gray[2], cv::Mat(), std::nullopt, 2 / 30.0); }),
            "frame 2: depth missing (rgbd mode needs a depth image)");
  cv::Mat depth_mm;
  clip.depth[2].convertTo(depth_mm, CV_16U, 1000.0);
  EXPECT_EQ(ErrorOf([&] { rgbd.Process(clip.gray[2], depth_mm, std::nullopt, 2 / 30.0); }).rfind("frame 2: depth is CV_16UC1", 0), 0u);
  cv::Mat small;
  cv::resize(clip.gray[2], small, cv::Size(80, 60));
  EXPECT_EQ(ErrorOf([&] { rgbd.Process(small, clip.depth[2], std::nullopt, 2 / 30.0); }),
            "frame 2: image is 80x60, the camera 160x120");
  cv::Mat bgr;
  cv::cvtColor(clip.gray[2], bgr, cv::COLOR_GRAY2BGR);
  EXPECT_EQ(ErrorOf([&] { rgbd.Process(bgr, clip.depth[2], std::nullopt, 2 / 30.0); }).rfind("frame 2: image is CV_8UC3", 0), 0u);
  // A failed call does not count: the next good frame is still frame 2.
  EXPECT_EQ(rgbd.Process(clip.gray[2], clip.depth[2], std::nullopt, 2 / 30.0).index, 2);

  Odometry gt(Mode("gt-pose"), clip.camera);
  EXPECT_EQ(ErrorOf([&] { gt.Process(clip.gray[0], cv::Mat(), std::nullopt, 0.0); }),
            "frame 0: ground-truth pose missing (gt-pose mode needs one)");
}

TEST(FrontendOptionsTest, ValidateMessages) {
  EXPECT_EQ(FrontendOptions().Validate(), "");
  EXPECT_EQ(Mode("gt-pose").Validate(), "");
  EXPECT_EQ(Mode("mono").Validate(), "");
  EXPECT_EQ(Mode("stereo").Validate(), "mode = 'stereo': must be one of rgbd, gt-pose, mono");
  FrontendOptions o;
  o.max_depth = 0.05;
  EXPECT_EQ(o.Validate(), "max_depth = 0.05: must be in (min_depth, 1e4]");
  o = FrontendOptions();
  o.tracker.klt_levels = -1;
  EXPECT_EQ(o.Validate(), "tracker.klt_levels = -1: must be in [0, 8]");
  o = FrontendOptions();
  o.min_inliers = 3;
  EXPECT_EQ(o.Validate(), "min_inliers = 3: must be in [6, 100000]");
  o = FrontendOptions();
  o.local_ba_window = -1;
  EXPECT_EQ(o.Validate(), "local_ba_window = -1: must be in [0, 64]");
  o = FrontendOptions();
  o.realign_px = -1;
  EXPECT_EQ(o.Validate(), "realign_px = -1: must be in [0, 100] (0 = off)");
  o = FrontendOptions();
  o.mono_scene_depth = 0;
  EXPECT_EQ(ErrorOf([&] { Odometry odometry(o, PinholeCamera(100, 100, 79.5, 59.5, 160, 120)); }),
            "FrontendOptions: mono_scene_depth = 0: must be in [0.001, 1000]");
  EXPECT_EQ(ErrorOf([] { Odometry odometry{FrontendOptions(), PinholeCamera()}; }), "front end: camera of size 0x0");
}

}  // namespace
}  // namespace bbc
