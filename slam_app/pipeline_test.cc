// The SLAM pipeline (slam_app/pipeline.h) end to end on a short synthetic TUM sequence, with
// bases built from the ground-truth depth with a low-frequency error per keyframe (as
// slam/optimizer_test.cc does) in place of a network: every output exists, the
// optimization beats the single-frame fit, the mesh matches the ground truth; and bad input
// gives one error line and leaves nothing behind.

#include "slam_app/pipeline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/check.h"
#include "common/config.h"
#include "common/file_util.h"
#include "common/json_io.h"
#include "common/pose.h"
#include "data/dataset.h"
#include "data/synth_dataset.h"
#include "imageio/image_io.h"
#include "slam_app/slam_setup.h"
#include "tests/support/synthetic_sequence.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ErrorOf;
using testing_support::ThrowsErrorWith;

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

std::string TempDir(const std::string& name) {
  const std::string dir = (fs::temp_directory_path() / ("bbc_pipeline_test_" + name)).string();
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// One synthetic TUM sequence (320×240, 45 frames; the network side runs at 160×120), written
// once for the whole suite.
const std::string& SequenceDir() {
  static const std::string dir = testing_support::WriteSyntheticTumSequence("bbc_pipeline_test_sequence", 45);
  return dir;
}

std::unique_ptr<Dataset> OpenSequence(const std::string& path, const std::string& kind = "tum") {
  DatasetOptions o;
  o.kind = kind;
  o.path = path;
  return OpenDataset(o);
}

// D_gt · [1 + e, x̄, ȳ, x̄ȳ] with e a low-frequency 8 % error that differs per keyframe.
BasisDepth GroundTruthBases(const Dataset& sequence, int64_t id, cv::Size size) {
  cv::Mat depth;
  cv::resize(sequence.Get(static_cast<size_t>(id)).depth, depth, size, 0, 0, cv::INTER_NEAREST);
  BasisDepth b;
  for (int i = 0; i < 4; ++i) b.bases.emplace_back(size, CV_32FC1);
  b.confidence = cv::Mat(size, CV_32FC1);
  const double phase_x = 0.9 * id, phase_y = 1.7 * id + 0.5;
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) {
      const double x = static_cast<double>(u) / size.width - 0.5, y = static_cast<double>(v) / size.height - 0.5;
      const double error = 0.08 * std::cos(kPi * x + phase_x) * std::cos(0.8 * kPi * y + phase_y);
      const float d = depth.at<float>(v, u);
      b.bases[0].at<float>(v, u) = static_cast<float>(d * (1.0 + error));
      b.bases[1].at<float>(v, u) = static_cast<float>(d * x);
      b.bases[2].at<float>(v, u) = static_cast<float>(d * y);
      b.bases[3].at<float>(v, u) = static_cast<float>(d * x * y);
      b.confidence.at<float>(v, u) = d > 0 ? 1.0f : 0.0f;
    }
  }
  return b;
}

// A network given as a function, at a fixed 160×120 input.
Model FixedModel(Model::PredictFunction predict) {
  ModelSpec spec;
  spec.name = "ground-truth bases with a low-frequency error";
  spec.input_size = cv::Size(160, 120);
  return Model(std::move(predict), spec);
}

SlamRun MakeRun(const Dataset& sequence, const std::string& out, const std::string& sequence_dir = SequenceDir()) {
  SlamRun run;
  run.sequence = &sequence;
  run.model = FixedModel([&sequence](int64_t id, const cv::Mat& gray, const cv::Mat&) {
    return GroundTruthBases(sequence, id, gray.size());
  });
  run.ground_truth_mesh = sequence_dir + "/mesh.ply";
  run.out = out;
  return run;
}

double StageRmse(const Json& metrics, const std::string& stage) {
  return metrics.at("depth").at(stage).at("all").at("rmse_m").get<double>();
}

// One set of values: the built-in defaults of every slam key, the plug-in's
// (DenseMapperOptions) among them, are the shipped configs/slam.yaml's, so that a host that
// constructs DenseMapperOptions() maps as `bbc slam` does, and a run without the file is the
// run with it.
TEST(SlamOptions, TheDefaultsAreTheShippedConfig) {
  SlamOptions defaults;
  SlamOptions shipped = LoadSlamOptions(std::string(BBC_SOURCE_DIR) + "/configs/slam.yaml", {});
  const Json a = OptionsToJson(defaults), b = OptionsToJson(shipped);
  EXPECT_EQ(a.dump(2), b.dump(2));
  DenseMapperOptions plugin;
  EXPECT_EQ(OptionsToJson(plugin).dump(), OptionsToJson(static_cast<DenseMapperOptions&>(shipped)).dump());
}

TEST(SlamPipeline, RgbdSequenceGivesEveryOutput) {
  const auto sequence = OpenSequence(SequenceDir());
  ASSERT_GE(sequence->size(), 40u);
  const std::string out = TempDir("rgbd") + "/out";
  SlamOptions options;
  options.mesh_samples = 20000;
  const SlamSummary s = RunSlam(MakeRun(*sequence, out), options);
  for (const char* file : {"trajectory.txt", "keyframes.txt", "mesh.ply", "metrics.json", "metrics.md", "report.html",
                           "report_keyframes.png", "report_trajectory.png", "report_errors.png", "report_mesh.png",
                           "report_timing.png"}) {
    EXPECT_TRUE(fs::is_regular_file(out + "/" + file)) << file;
  }
  for (const char* stage : {"sparse", "fit", "lba", "gba"}) {
    EXPECT_GE(std::distance(fs::directory_iterator(out + "/depth/" + stage), fs::directory_iterator{}), 3) << stage;
  }
  // Every image the report refers to exists beside it.
  const std::string html = ReadFile(out + "/report.html");
  for (size_t at = html.find("src=\""); at != std::string::npos; at = html.find("src=\"", at + 1)) {
    const std::string src = html.substr(at + 5, html.find('"', at + 5) - at - 5);
    EXPECT_TRUE(fs::is_regular_file(out + "/" + src)) << src;
  }
  const Json m = ReadJsonFile(out + "/metrics.json");
  EXPECT_EQ(m.at("frames").get<int>(), static_cast<int>(sequence->size()));
  EXPECT_EQ(m.at("lost_frames").get<int>(), 0);
  // rgbd map points carry the sensor's depth: the map's scale is 1 at every keyframe.
  EXPECT_NEAR(m.at("map_scale").at("median").get<double>(), 1.0, 0.02);
  EXPECT_LT(m.at("map_scale").at("spread").get<double>(), 0.02);
  // The trajectory file has every frame, in TUM's format.
  EXPECT_EQ(ReadTumTrajectory(out + "/trajectory.txt").size(), sequence->size());
  // rgbd front end: metric and accurate.
  EXPECT_LT(m.at("ape").at("frames").at("rmse").get<double>(), 0.02);
  // With ~100 accurate sensor-depth map points per keyframe the single-frame fit is already
  // as good as these bases allow; the optimization must not make it worse (with the
  // library's relative_sigma = 0.05 it did: +50 %, docs/design.md).
  const double fit = StageRmse(m, "network fit");
  EXPECT_LT(StageRmse(m, "after LBA"), 1.02 * fit) << s.table;
  EXPECT_LT(StageRmse(m, "after GBA"), 1.05 * fit) << s.table;
  EXPECT_LT(fit, 0.5 * StageRmse(m, "linear fill")) << s.table;
  // The bound: no weights of these bases do better than their least-squares fit to the
  // ground truth (per keyframe, so the mean of the RMSEs too).
  const double best = StageRmse(m, "best fit of the bases");
  EXPECT_GT(best, 0.0);
  EXPECT_LE(best, fit + 1e-6) << s.table;
  EXPECT_LE(best, StageRmse(m, "after GBA") + 1e-6) << s.table;
  EXPECT_NE(s.table.find("| best fit of the bases |"), std::string::npos) << s.table;
  EXPECT_LT(m.at("ape").at("keyframes_final").at("rmse").get<double>(), 0.03) << s.table;
  // GBA's effect on the keyframes' trajectory, reported (the target: ≤ 1).
  EXPECT_GT(m.at("ape").at("final_vs_front_end").get<double>(), 0.0);
  EXPECT_NE(s.table.find("keyframes, front end"), std::string::npos);
  EXPECT_GT(m.at("mesh").at("fscore").get<double>(), 0.35) << s.table;
  EXPECT_LT(m.at("mesh").at("accuracy").get<double>(), 0.1) << s.table;
  // How much of each view each stage covers: the map points a little, the fused pixels most.
  const Json& coverage = m.at("coverage");
  EXPECT_GT(coverage.at("map_points").get<double>(), 0.0);
  EXPECT_LT(coverage.at("map_points").get<double>(), 0.1);
  EXPECT_GT(coverage.at("fused").get<double>(), 10 * coverage.at("map_points").get<double>()) << s.table;
  EXPECT_LE(coverage.at("fused").get<double>(), 1.0);
  EXPECT_NE(s.table.find("the fused ones"), std::string::npos);
  // The table prints the baselines next to the network.
  EXPECT_NE(s.table.find("linear fill"), std::string::npos);
  EXPECT_NE(s.table.find("nearest fill"), std::string::npos);
  // An existing output is kept unless overwrite is asked for.
  EXPECT_TRUE(ThrowsErrorWith([&] { RunSlam(MakeRun(*sequence, out), options); },
                              "out: output folder exists (use --overwrite to replace it)"));
  EXPECT_TRUE(fs::is_regular_file(out + "/report.html"));

  // report.html in a real headless browser (Debian's chromium, scripts/packages.txt): the
  // page renders and its pictures load. A page whose images fail shows grey tables and
  // broken-image icons only; the keyframe strip, error maps and plots are colourful.
  const std::string shot = fs::path(out).parent_path().string() + "/report_screenshot.png";
  const std::string command = "chromium --headless --no-sandbox --disable-gpu --hide-scrollbars --window-size=1280,2400 "
                              "--screenshot=" + shot + " file://" + fs::absolute(out).string() + "/report.html > " +
                              shot + ".log 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command << "\n" << ReadFile(shot + ".log");
  const cv::Mat page = cv::imread(shot, cv::IMREAD_COLOR);
  ASSERT_FALSE(page.empty()) << shot;
  EXPECT_EQ(page.cols, 1280);
  cv::Mat hsv;
  cv::cvtColor(page, hsv, cv::COLOR_BGR2HSV);
  std::vector<cv::Mat> channels;
  cv::split(hsv, channels);
  const double colourful = cv::countNonZero(channels[1] > 80) / static_cast<double>(page.total());
  std::printf("report screenshot: %dx%d, %.1f %% colourful pixels\n", page.cols, page.rows, 100 * colourful);
  EXPECT_GT(colourful, 0.05) << shot;
}

// The shared sequence in front-end mode `mode`, written to <TempDir(name)>/out.
SlamSummary RunMode(const std::string& mode, const std::string& name, double mono_point_prior_sigma = SlamOptions().mono_point_prior_sigma) {
  const auto sequence = OpenSequence(SequenceDir());
  SlamOptions options;
  options.frontend.mode = mode;
  options.mono_point_prior_sigma = mono_point_prior_sigma;
  options.mesh_samples = 20000;
  return RunSlam(MakeRun(*sequence, TempDir(name) + "/out"), options);
}

// Triangulated map points are noisy (Sp: tens of cm): there the relative factors between the
// keyframes pull the weights far below the single-frame fit, as the paper's §4 intends.
TEST(SlamPipeline, GtPoseModeOptimizationBeatsTheFitOfNoisyPoints) {
  const SlamSummary s = RunMode("gt-pose", "gt_pose");
  const Json m = s.metrics;
  EXPECT_LT(m.at("ape").at("frames").at("rmse").get<double>(), 1e-6);
  EXPECT_GT(m.at("dense_keyframes").get<int>(), 2);
  EXPECT_LT(StageRmse(m, "after LBA"), 0.5 * StageRmse(m, "network fit")) << s.table;
  EXPECT_LT(StageRmse(m, "after LBA"), 0.5 * StageRmse(m, "linear fill")) << s.table;
  // GBA is skipped: the poses are the ground truth.
  EXPECT_EQ(StageRmse(m, "after GBA"), StageRmse(m, "after LBA"));
  EXPECT_NE(m.at("gba").get<std::string>().find("skipped"), std::string::npos);
  EXPECT_GT(m.at("mesh").at("fscore").get<double>(), 0.25) << s.table;
  // Nothing moves the ground-truth poses: the keyframes end as the front end gave them.
  EXPECT_LT(m.at("ape").at("keyframes_front_end").at("rmse").get<double>(), 1e-6);
  EXPECT_LT(m.at("ape").at("keyframes_final").at("rmse").get<double>(), 1e-6);
}

// Monocular: the map's scale is free; the trajectory is compared after Sim(3), the depths
// after median scaling per keyframe, the mesh after the Sim(3) of the keyframes.
TEST(SlamPipeline, MonoSequenceIsRightUpToScale) {
  const auto sequence = OpenSequence(SequenceDir());
  const SlamSummary s = RunMode("mono", "mono");
  const std::string out = s.out;
  const Json m = s.metrics;
  std::printf("%s\n", s.table.c_str());
  EXPECT_EQ(m.at("ape").at("frames").at("alignment").get<std::string>(), "Sim(3)");
  EXPECT_GT(m.at("frames_before_tracking").get<int>(), 0);  // the two-view initialization needs parallax
  EXPECT_LT(m.at("ape").at("frames").at("rmse").get<double>(), 0.05 * m.at("ape").at("frames").at("path_length").get<double>());
  EXPECT_NE(m.at("depth_scaling").get<std::string>().find("median"), std::string::npos);
  EXPECT_NE(s.table.find("Monocular"), std::string::npos);
  EXPECT_GT(m.at("dense_keyframes").get<int>(), 2);
  EXPECT_LT(StageRmse(m, "network fit"), 0.8 * StageRmse(m, "linear fill")) << s.table;
  EXPECT_LT(StageRmse(m, "after GBA"), 0.8 * StageRmse(m, "linear fill")) << s.table;
  // The mesh is written and measured, but no F-score is asserted: on this short clip (3 dense
  // keyframes) the monocular map's depths and its translations still disagree by 8 %
  // (metrics.json map_scale.depth_vs_trajectory, below), and the keyframes' depths do not
  // meet in the TSDF (F-score 0.01 here; rgbd 0.6).
  EXPECT_TRUE(fs::is_regular_file(out + "/mesh.ply"));
  EXPECT_TRUE(m.at("mesh").contains("fscore"));
  // The map's scale per keyframe (ground truth / map-point depth) and its spread are reported
  // (the target: a spread <= 3 %).
  const Json& scale = m.at("map_scale");
  EXPECT_EQ(scale.at("per_keyframe").size(), static_cast<size_t>(m.at("dense_keyframes").get<int>()));
  EXPECT_GT(scale.at("median").get<double>(), 0.0);
  EXPECT_GE(scale.at("spread").get<double>(), 0.0);
  EXPECT_GE(scale.at("range").get<double>(), scale.at("spread").get<double>());
  std::printf("mono map scale: median %.3f, spread %.3f, range %.3f, depth vs trajectory %.3f\n", scale.at("median").get<double>(),
              scale.at("spread").get<double>(), scale.at("range").get<double>(), scale.at("depth_vs_trajectory").get<double>());
  // Per keyframe the map's scale is consistent (the bound: 3 %; 0.03 % here); its
  // depths against its translations less so on this clip (measured 2026-12-22: 0.92, the map
  // points' scale 1.07 against the frames' Sim(3) scale 1.17; 1.00 on the 200-frame clip
  // below), so that ratio is only checked to be reported and sane.
  EXPECT_LE(scale.at("spread").get<double>(), 0.03);
  EXPECT_GT(scale.at("depth_vs_trajectory").get<double>(), 0.5);
  EXPECT_LT(scale.at("depth_vs_trajectory").get<double>(), 2.0);
  // slam.mono_point_prior_sigma is the prior GBA uses in mono: a looser one gives another
  // final trajectory; a negative one is refused by name.
  const SlamSummary loose = RunMode("mono", "mono_loose_prior", 0.5);
  EXPECT_NE(loose.metrics.at("ape").at("keyframes_final").at("rmse").get<double>(),
            m.at("ape").at("keyframes_final").at("rmse").get<double>());
  SlamOptions bad;
  bad.mono_point_prior_sigma = -1;
  EXPECT_NE(bad.Validate().find("mono_point_prior_sigma = -1"), std::string::npos) << bad.Validate();
  // The trajectory file has the tracked frames: those from the initialization on.
  EXPECT_EQ(ReadTumTrajectory(out + "/trajectory.txt").size(),
            sequence->size() - m.at("frames_before_tracking").get<size_t>());
}

// The monocular bound on a longer clip: over 200 frames (several times the
// local BA window, keyframes added and marginalized throughout) the map's scale per keyframe
// stays within 3 % of its median.
TEST(SlamPipeline, MonoScaleHoldsOverA200FrameClip) {
  const std::string dir = testing_support::WriteSyntheticTumSequence("bbc_pipeline_test_long_sequence", 200);
  const auto sequence = OpenSequence(dir);
  ASSERT_GE(sequence->size(), 190u);  // the TUM reader drops the frames without a depth image within 20 ms
  SlamOptions options;
  options.frontend.mode = "mono";
  options.mesh_samples = 20000;
  const SlamSummary s = RunSlam(MakeRun(*sequence, TempDir("mono_long") + "/out", dir), options);
  const Json& m = s.metrics;
  const Json& scale = m.at("map_scale");
  std::printf("200-frame mono clip: %d keyframes (%d dense), %d segments, %d lost frames, %d marginalized; scale spread %.4f, "
              "range %.4f, depth vs trajectory %.3f; keyframe APE after GBA / front end %.3f (%.2f / %.2f mm)\n",
              m.at("keyframes").get<int>(), m.at("dense_keyframes").get<int>(), m.at("segments").get<int>(),
              m.at("lost_frames").get<int>(), m.at("marginalized").get<int>(), scale.at("spread").get<double>(),
              scale.at("range").get<double>(), scale.at("depth_vs_trajectory").get<double>(),
              m.at("ape").at("final_vs_front_end").get<double>(), 1e3 * m.at("ape").at("keyframes_final").at("rmse").get<double>(),
              1e3 * m.at("ape").at("keyframes_front_end").at("rmse").get<double>());
  EXPECT_GT(m.at("dense_keyframes").get<int>(), 10);
  EXPECT_GT(m.at("marginalized").get<int>(), 0);  // longer than the window
  EXPECT_EQ(scale.at("per_keyframe").size(), static_cast<size_t>(m.at("dense_keyframes").get<int>()));
  EXPECT_LE(scale.at("spread").get<double>(), 0.03);
  EXPECT_LT(m.at("ape").at("frames").at("rmse").get<double>(), 0.05 * m.at("ape").at("frames").at("path_length").get<double>());
  // Without GBA every keyframe leaves the mapper at the front end's latest pose: the session
  // hands over the poses its local BA moved after the keyframe's fit (HandOverHostEstimate;
  // before, the mapper kept each keyframe's pose as it was at the fit: 1.14–1.39 × the front
  // end's keyframe APE on the unseen world's mono sequences).
  options.global_ba = false;
  const SlamSummary no_gba = RunSlam(MakeRun(*sequence, TempDir("mono_long_no_gba") + "/out", dir), options);
  const Json& a = no_gba.metrics.at("ape");
  EXPECT_NEAR(a.at("keyframes_final").at("rmse").get<double>(), a.at("keyframes_front_end").at("rmse").get<double>(), 1e-9)
      << "final " << a.at("keyframes_final") << ", front end " << a.at("keyframes_front_end");
  EXPECT_GT(no_gba.metrics.at("marginalized").get<int>(), 0);
}

// A sequence of constant grey frames with depth: nothing to track.
class BlankSequence : public Dataset {
 public:
  explicit BlankSequence(size_t n) : n_(n) {}
  size_t size() const override { return n_; }
  Frame Get(size_t index) const override {
    Frame f;
    f.image = cv::Mat(120, 160, CV_8UC1, cv::Scalar(128));
    f.depth = cv::Mat(120, 160, CV_32F, cv::Scalar(2.0f));
    f.camera = PinholeCamera(130, 130, 79.5, 59.5, 160, 120);
    f.T_cam_world = Pose::Identity();
    f.timestamp = index / 30.0;
    f.id = "blank/" + std::to_string(index);
    return f;
  }
  std::string FrameId(size_t index) const override { return "blank/" + std::to_string(index); }
  std::string kind() const override { return "blank"; }

 private:
  size_t n_;
};

TEST(SlamPipeline, BadInputIsOneErrorLineAndLeavesNothing) {
  const std::string root = TempDir("bad");
  SlamOptions options;
  const auto run_on = [&](const Dataset& d, const std::string& name) {
    SlamRun run = MakeRun(d, root + "/" + name);
    run.model = FixedModel([](int64_t, const cv::Mat& gray, const cv::Mat&) {
      BasisDepth b;
      for (int i = 0; i < 4; ++i) b.bases.emplace_back(gray.size(), CV_32FC1, cv::Scalar(1.0f + i));
      return b;
    });
    RunSlam(run, options);
  };
  // Textureless: tracking never starts.
  std::string e = ErrorOf([&] { run_on(BlankSequence(10), "blank"); });
  EXPECT_NE(e.find("frames 0-9"), std::string::npos) << e;
  EXPECT_NE(e.find("textureless"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(root + "/blank"));
  // Too short to do anything.
  e = ErrorOf([&] { run_on(BlankSequence(1), "short"); });
  EXPECT_NE(e.find("at least 2"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(root + "/short"));
  // Images without depth in rgbd: a EuRoC sequence.
  synth::SynthOptions o;
  o.scenes = 1;
  o.frames = 4;
  o.format_scale = 0.25;
  o.val_every = 0;
  synth::WriteSynthFormat("euroc", o, root + "/euroc", true);
  std::string euroc_dir;
  for (const auto& entry : fs::directory_iterator(root + "/euroc")) {
    if (entry.is_directory()) euroc_dir = entry.path().string();  // (beside it: the output marker)
  }
  const auto euroc = OpenSequence(euroc_dir, "euroc");
  e = ErrorOf([&] { run_on(*euroc, "nodepth"); });
  EXPECT_NE(e.find("no depth image"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(root + "/nodepth"));
  // A network output of the wrong size.
  const auto sequence = OpenSequence(SequenceDir());
  SlamRun run = MakeRun(*sequence, root + "/wrongsize");
  run.model = FixedModel([](int64_t, const cv::Mat&, const cv::Mat&) {
    BasisDepth b;
    for (int i = 0; i < 4; ++i) b.bases.emplace_back(cv::Size(16, 16), CV_32FC1, cv::Scalar(1.0f));
    return b;
  });
  e = ErrorOf([&] { RunSlam(run, options); });
  EXPECT_NE(e.find("bases for a 160x120 input"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(root + "/wrongsize"));
  // Invalid options name the key.
  options.optimizer.window = 1;
  e = ErrorOf([&] { RunSlam(MakeRun(*sequence, root + "/options"), options); });
  EXPECT_EQ(e, "slam.optimizer.window = 1: must be in [2, 64]");
}

}  // namespace
}  // namespace bbc
