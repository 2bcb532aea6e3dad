#include "data/scannet.h"

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "common/check.h"
#include "common/file_util.h"
#include "common/progress.h"
#include "data/dataset.h"
#include "data/synth_dataset.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

using testing_support::ErrorOf;
using testing_support::ThrowsErrorWith;

std::string Fresh(const std::string& name) { return testing_support::FreshDir("scannet_" + name, true); }

#define EXPECT_ERROR_NAMES(statement, text) \
  EXPECT_NE(ErrorOf([&] { statement; }).find(text), std::string::npos) << ErrorOf([&] { statement; })

DatasetOptions At(const std::string& path) {
  DatasetOptions options;
  options.path = path;
  return options;
}

Eigen::Matrix4d RotationPose(const Eigen::Vector3d& axis, double angle, const Eigen::Vector3d& t) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  m.topRightCorner<3, 1>() = t;
  return m;
}

const double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------
// Writer → reader round trip.

synth::SynthOptions SmallScanNet() {
  synth::SynthOptions o;
  o.scenes = 1;
  o.frames = 12;  // 3 % of 12 rounds to 0: the writer still marks one frame invalid
  o.format_scale = 0.1;
  return o;
}

void CheckRoundTrip(const Dataset& dataset, const synth::SynthOptions& options) {
  ASSERT_EQ(dataset.size() + dataset.skipped(), static_cast<size_t>(options.frames));
  EXPECT_EQ(dataset.skipped(), 1u);
  const synth::SynthSequence seq(options, 0, 30.0);
  const PinholeCamera color = synth::ScaledCamera(
      PinholeCamera(1169.62, 1167.11, 646.30, 489.93, 1296, 968), options.format_scale);
  const PinholeCamera depth = synth::ScaledCamera(
      PinholeCamera(577.59, 578.73, 318.91, 242.68, 640, 480), options.format_scale);
  ASSERT_EQ(depth.width(), 64);
  ASSERT_EQ(depth.height(), 48);
  const PinholeCamera expected_camera = color.Resized(64, 48);
  for (size_t i = 0; i < dataset.size(); ++i) {
    const Frame frame = dataset.Get(i);
    ASSERT_EQ(frame.id.rfind("scene0000_00/", 0), 0u) << frame.id;
    EXPECT_EQ(frame.id, dataset.FrameId(i));
    const int f = std::stoi(frame.id.substr(13));
    const double time = f / 30.0;
    EXPECT_NEAR(frame.timestamp, time, 1e-6) << frame.id;
    ASSERT_TRUE(frame.T_cam_world.has_value());
    EXPECT_TRUE(frame.T_cam_world->IsApprox(seq.path().PoseAt(time), 1e-5)) << frame.id;

    ASSERT_EQ(frame.depth.type(), CV_32FC1);
    ASSERT_EQ(frame.depth.size(), cv::Size(64, 48));
    EXPECT_EQ(frame.image.size(), frame.depth.size());
    EXPECT_EQ(frame.image.type(), CV_8UC3);
    const synth::RenderedFrame rendered = seq.Render(depth, time, 0);
    EXPECT_LE(cv::norm(frame.depth, rendered.depth, cv::NORM_INF), 0.5e-3 + 1e-6) << frame.id;
    EXPECT_GT(cv::countNonZero(frame.depth), 64 * 48 / 2) << frame.id;
    const cv::Scalar mean_read = cv::mean(frame.image);
    const cv::Scalar mean_rendered = cv::mean(seq.Render(color, time, 0).bgr);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean_read[c], mean_rendered[c], 4.0) << frame.id;

    EXPECT_NEAR(frame.camera.fx(), expected_camera.fx(), 1e-3);
    EXPECT_NEAR(frame.camera.fy(), expected_camera.fy(), 1e-3);
    EXPECT_NEAR(frame.camera.cx(), expected_camera.cx(), 1e-3);
    EXPECT_NEAR(frame.camera.cy(), expected_camera.cy(), 1e-3);
    EXPECT_EQ(frame.camera.width(), 64);
    EXPECT_EQ(frame.camera.height(), 48);
  }
}

TEST(ScanNet, SensRoundTrip) {
  const std::string out = Fresh("sens_round_trip");
  const synth::SynthOptions options = SmallScanNet();
  synth::WriteSynthFormat("scannet-sens", options, out, /*overwrite=*/true);
  const std::string scene = out + "/scene0000_00";
  ASSERT_TRUE(fs::exists(scene + "/scene0000_00.sens"));
  const auto dataset = OpenScanNetSens(At(scene));
  EXPECT_EQ(dataset->kind(), "scannet-sens");
  CheckRoundTrip(*dataset, options);
  EXPECT_EQ(OpenScanNetSens(At(scene + "/scene0000_00.sens"))->Identity(), dataset->Identity());
}

TEST(ScanNet, ScansRootAndOfficialListOpenSeveralScans) {
  const std::string out = Fresh("scans_root");
  synth::SynthOptions options = SmallScanNet();
  options.scenes = 3;
  for (const std::string kind : {"scannet-sens", "scannet-frames"}) {
    const std::string root = out + "/" + kind;
    synth::WriteSynthFormat(kind, options, root, /*overwrite=*/true);
    DatasetOptions all = At(root);
    all.kind = kind;
    const auto every = OpenDataset(all);
    DatasetOptions one = all;
    one.path = root + "/scene0001_00";
    const auto single = OpenDataset(one);
    EXPECT_GT(single->size(), 0u);
    EXPECT_EQ(every->size(), 3 * single->size()) << kind;  // the synthetic scans have equal lengths
    EXPECT_EQ(every->skipped(), 3 * single->skipped());
    EXPECT_EQ(every->FrameId(single->size()), single->FrameId(0)) << "scan order";
    // The official list picks scans (scannetv2_train.txt format).
    std::ofstream(out + "/train.txt") << "scene0002_00\nscene0000_00\n";
    DatasetOptions listed = all;
    listed.split_file = out + "/train.txt";
    const auto two = OpenDataset(listed);
    EXPECT_EQ(two->size(), 2 * single->size());
    EXPECT_EQ(two->FrameId(0).substr(0, 12), "scene0002_00") << two->FrameId(0);
    EXPECT_EQ(two->Get(two->size() - 1).depth.size(), cv::Size(64, 48));
    std::ofstream(out + "/bad.txt") << "scene0009_00\n";
    listed.split_file = out + "/bad.txt";
    try {
      OpenDataset(listed);
      FAIL() << "expected an error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("scene0009_00"), std::string::npos) << e.what();
    }
  }
  DatasetOptions empty = At(out);
  empty.kind = "scannet-sens";
  EXPECT_TRUE(ThrowsErrorWith([&] { OpenDataset(empty); },
                              "scannet_scans_root: no ScanNet scan (sceneXXXX_XX/sceneXXXX_XX.sens) in the folder"));
}

TEST(ScanNet, FramesRoundTrip) {
  const std::string out = Fresh("frames_round_trip");
  const synth::SynthOptions options = SmallScanNet();
  synth::WriteSynthFormat("scannet-frames", options, out, /*overwrite=*/true);
  const std::string scene = out + "/scene0000_00";
  for (const char* file : {"intrinsic/intrinsic_color.txt", "intrinsic/intrinsic_depth.txt",
                           "intrinsic/extrinsic_color.txt", "intrinsic/extrinsic_depth.txt",
                           "color/11.jpg", "depth/11.png", "pose/11.txt"}) {
    EXPECT_TRUE(fs::exists(scene + "/" + file)) << file;
  }
  EXPECT_EQ(cv::imread(scene + "/color/0.jpg").size(), cv::Size(130, 97));
  const auto dataset = OpenScanNetFrames(At(scene));
  EXPECT_EQ(dataset->kind(), "scannet-frames");
  CheckRoundTrip(*dataset, options);
}

// ---------------------------------------------------------------------------------------
// A .sens written here byte by byte, independent of our writer.

struct SensSpec {
  uint32_t version = 4;
  int32_t color_compression = 0;  // 0 raw RGB, 1 png
  int32_t depth_compression = 1;  // 0 raw, 1 zlib, 2 occi
  bool corrupt_zlib = false;
  // Depth blobs of 3 bytes (cannot hold any image larger than ~1000 pixels).
  bool short_zlib = false;
  // Colour and depth share this size, so the reader does not resize.
  int width = 7, height = 5;
  // Camera-to-world of each frame.
  std::vector<Eigen::Matrix4d> poses;
};

// Distinct in x, y and channel, and per frame.
cv::Vec3b ColorRgb(int x, int y, int frame) {
  return cv::Vec3b(10 * x + 1 + frame, 20 * y + 2, 3 * x + 40 * y + 5);
}
uint16_t DepthMm(int x, int y, int frame) { return 1000 + 100 * x + 7 * y + 50 * frame; }
uint64_t DepthUs(int frame) { return 2000000 + 33333 * frame; }

template <class T>
void Append(std::string* bytes, const T& value) {
  bytes->append(reinterpret_cast<const char*>(&value), sizeof(value));
}
void AppendMatrix(std::string* bytes, const Eigen::Matrix4d& m) {
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) Append(bytes, static_cast<float>(m(r, c)));
  }
}

// `blob_starts`: offset of each frame's colour blob.
std::string BuildSens(const SensSpec& spec, std::vector<size_t>* blob_starts = nullptr) {
  std::string bytes;
  Append(&bytes, spec.version);
  const std::string name = "StructureSensor";
  Append(&bytes, static_cast<uint64_t>(name.size()));
  bytes += name;
  Eigen::Matrix4d K_color = Eigen::Matrix4d::Identity(), K_depth = Eigen::Matrix4d::Identity();
  K_color(0, 0) = 5, K_color(1, 1) = 6, K_color(0, 2) = 3, K_color(1, 2) = 2;
  K_depth(0, 0) = 50, K_depth(1, 1) = 60, K_depth(0, 2) = 30, K_depth(1, 2) = 20;
  AppendMatrix(&bytes, K_color);
  AppendMatrix(&bytes, Eigen::Matrix4d::Identity());
  AppendMatrix(&bytes, K_depth);
  AppendMatrix(&bytes, Eigen::Matrix4d::Identity());
  Append(&bytes, spec.color_compression);
  Append(&bytes, spec.depth_compression);
  for (int i = 0; i < 2; ++i) {
    Append(&bytes, static_cast<uint32_t>(spec.width));
    Append(&bytes, static_cast<uint32_t>(spec.height));
  }
  Append(&bytes, 1000.0f);
  Append(&bytes, static_cast<uint64_t>(spec.poses.size()));
  for (size_t f = 0; f < spec.poses.size(); ++f) {
    const int k = static_cast<int>(f);
    std::string color, depth;
    cv::Mat bgr(spec.height, spec.width, CV_8UC3);
    for (int y = 0; y < spec.height; ++y) {
      for (int x = 0; x < spec.width; ++x) {
        const cv::Vec3b rgb = ColorRgb(x, y, k);
        color.append(reinterpret_cast<const char*>(&rgb[0]), 3);
        bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(rgb[2], rgb[1], rgb[0]);
        Append(&depth, DepthMm(x, y, k));
      }
    }
    if (spec.color_compression == 1) {
      std::vector<uchar> png;
      EXPECT_TRUE(cv::imencode(".png", bgr, png));
      color.assign(png.begin(), png.end());
    }
    if (spec.depth_compression == 1) {
      uLongf length = compressBound(depth.size());
      std::string z(length, '\0');
      EXPECT_EQ(compress(reinterpret_cast<Bytef*>(z.data()), &length,
                         reinterpret_cast<const Bytef*>(depth.data()), depth.size()),
                Z_OK);
      z.resize(length);
      depth = spec.corrupt_zlib ? std::string(length, 'x') : z;
      if (spec.short_zlib) depth = "xyz";
    }
    AppendMatrix(&bytes, spec.poses[f]);
    Append(&bytes, DepthUs(k) + 1234);
    Append(&bytes, DepthUs(k));
    Append(&bytes, static_cast<uint64_t>(color.size()));
    Append(&bytes, static_cast<uint64_t>(depth.size()));
    if (blob_starts) blob_starts->push_back(bytes.size());
    bytes += color + depth;
  }
  Append(&bytes, uint64_t{0});
  return bytes;
}

SensSpec ThreeFrames() {
  SensSpec spec;
  spec.poses = {RotationPose({0, 1, 0}, 0.2, {1, 2, 3}), Eigen::Matrix4d::Constant(-kInf),
                RotationPose({1, 0.5, 0}, -0.7, {-1, 0.5, 2})};
  return spec;
}

std::string WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

void CheckHandMadeSens(const SensSpec& spec, const std::string& path, const std::string& stem) {
  const auto dataset = OpenScanNetSens(At(path));
  ASSERT_EQ(dataset->size(), 2u);
  EXPECT_EQ(dataset->skipped(), 1u);
  const int frames[] = {0, 2};
  for (size_t i = 0; i < 2; ++i) {
    const int k = frames[i];
    const Frame frame = dataset->Get(i);
    EXPECT_EQ(frame.id, stem + "/" + std::to_string(k));
    EXPECT_NEAR(frame.timestamp, DepthUs(k) * 1e-6, 1e-9);
    ASSERT_TRUE(frame.T_cam_world.has_value());
    EXPECT_TRUE(frame.T_cam_world->IsApprox(Pose::FromMatrix(spec.poses[k]).Inverse(), 1e-5));
    EXPECT_NEAR(frame.camera.fx(), 5, 1e-9);
    EXPECT_NEAR(frame.camera.fy(), 6, 1e-9);
    EXPECT_NEAR(frame.camera.cx(), 3, 1e-9);
    EXPECT_NEAR(frame.camera.cy(), 2, 1e-9);
    ASSERT_EQ(frame.image.type(), CV_8UC3);
    ASSERT_EQ(frame.image.size(), cv::Size(spec.width, spec.height));
    ASSERT_EQ(frame.depth.size(), cv::Size(spec.width, spec.height));
    for (int y = 0; y < spec.height; ++y) {
      for (int x = 0; x < spec.width; ++x) {
        const cv::Vec3b rgb = ColorRgb(x, y, k), bgr = frame.image.at<cv::Vec3b>(y, x);
        ASSERT_EQ(bgr, cv::Vec3b(rgb[2], rgb[1], rgb[0])) << "pixel (" << x << ", " << y << ")";
        ASSERT_FLOAT_EQ(frame.depth.at<float>(y, x), DepthMm(x, y, k) / 1000.0f)
            << "pixel (" << x << ", " << y << ")";
      }
    }
  }
}

TEST(ScanNet, ReadsHandMadeSensRawColourZlibDepth) {
  const std::string dir = Fresh("hand_raw");
  const SensSpec spec = ThreeFrames();
  CheckHandMadeSens(spec, WriteBytes(dir + "/raw.sens", BuildSens(spec)), "raw");
  CheckHandMadeSens(spec, dir, "raw");  // the folder holding exactly one .sens

  DatasetOptions test = At(dir);
  test.split = "test";
  test.test_every = 2;
  const auto split = OpenScanNetSens(test);
  ASSERT_EQ(split->size(), 1u);
  EXPECT_EQ(split->FrameId(0), "raw/2");

  DatasetOptions intrinsics = At(dir);
  intrinsics.intrinsics = {9, 8, 3.5, 2.5};
  EXPECT_EQ(OpenScanNetSens(intrinsics)->Get(0).camera, PinholeCamera(9, 8, 3.5, 2.5, 7, 5));
}

TEST(ScanNet, ReadsHandMadeSensPngColourRawDepth) {
  SensSpec spec = ThreeFrames();
  spec.color_compression = 1;
  spec.depth_compression = 0;
  spec.width = 4;
  spec.height = 6;
  CheckHandMadeSens(spec, WriteBytes(Fresh("hand_png") + "/png.sens", BuildSens(spec)), "png");
}

TEST(ScanNet, BadSensFilesGiveOneErrorNamingTheFile) {
  const std::string dir = Fresh("bad_sens");
  std::vector<size_t> blob_starts;
  const std::string good = BuildSens(ThreeFrames(), &blob_starts);
  const std::string cut = WriteBytes(dir + "/cut.sens", good.substr(0, blob_starts[2] + 20));
  EXPECT_ERROR_NAMES(OpenScanNetSens(At(cut)), "cut.sens: truncated in frame 2");
  const std::string header = WriteBytes(dir + "/header.sens", good.substr(0, 40));
  EXPECT_ERROR_NAMES(OpenScanNetSens(At(header)), "header.sens: truncated in the header");

  SensSpec version = ThreeFrames();
  version.version = 3;
  const std::string v3 = WriteBytes(dir + "/v3.sens", BuildSens(version));
  EXPECT_ERROR_NAMES(OpenScanNetSens(At(v3)), "v3.sens: .sens version 3 is not supported");

  SensSpec occi = ThreeFrames();
  occi.depth_compression = 2;
  occi.corrupt_zlib = true;
  const std::string occi_path = WriteBytes(dir + "/occi.sens", BuildSens(occi));
  EXPECT_ERROR_NAMES(OpenScanNetSens(At(occi_path)), "occi.sens: depth compression 2");

  SensSpec corrupt = ThreeFrames();
  corrupt.corrupt_zlib = true;
  const std::string zlib = WriteBytes(dir + "/zlib.sens", BuildSens(corrupt));
  const auto dataset = OpenScanNetSens(At(zlib));
  ASSERT_EQ(dataset->size(), 2u);
  EXPECT_ERROR_NAMES(dataset->Get(1), "zlib.sens: frame 2: corrupt zlib depth");

  SensSpec bent = ThreeFrames();
  bent.poses[2](0, 0) = 3.0;
  const std::string bent_path = WriteBytes(dir + "/bent.sens", BuildSens(bent));
  EXPECT_ERROR_NAMES(OpenScanNetSens(At(bent_path)),
                     "bent.sens: frame 2: camera-to-world pose is not a rigid");

  // Found by fuzzing (docs/reliability.md): sizes from a corrupt header are bounded before
  // anything is allocated, and a depth blob too short for its image is refused unread.
  SensSpec huge = ThreeFrames();
  huge.width = 20000;
  const std::string huge_path = WriteBytes(dir + "/huge.sens", BuildSens(huge));
  EXPECT_ERROR_NAMES(OpenScanNetSens(At(huge_path)),
                     "huge.sens: the colour size in the header is 20000×5, expected 1 … 16384 pixels a side");
  fs::remove(huge_path);
  SensSpec short_depth = ThreeFrames();
  short_depth.width = 2000;
  short_depth.short_zlib = true;
  const std::string short_path = WriteBytes(dir + "/short.sens", BuildSens(short_depth));
  EXPECT_ERROR_NAMES(OpenScanNetSens(At(short_path))->Get(0),
                     "short.sens: frame 0: corrupt zlib depth (3 bytes cannot hold 2000×5)");
  fs::remove(short_path);

  EXPECT_ERROR_NAMES(OpenScanNetSens(At(dir)), "expected exactly one .sens file");
  EXPECT_ERROR_NAMES(OpenScanNetSens(At(dir + "/none.sens")), "none.sens: no such");
}

// ---------------------------------------------------------------------------------------
// The exported layout written here with cv::imwrite and text files.

void WriteText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

std::string MatrixText(const Eigen::Matrix4d& m, const char* format) {
  std::string text;
  char entry[64];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      std::snprintf(entry, sizeof(entry), format, m(r, c));
      text += entry + std::string(c < 3 ? " " : "\n");
    }
  }
  return text;
}

struct ExportedFrame {
  int index;
  Eigen::Matrix4d T_world_cam;
  cv::Vec3b bgr;
};

std::vector<ExportedFrame> WriteExported(const std::string& root) {
  for (const char* sub : {"color", "depth", "pose", "intrinsic"}) CreateDirectories(root + "/" + sub);
  Eigen::Matrix4d K = Eigen::Matrix4d::Identity();
  K(0, 0) = 20, K(1, 1) = 21, K(0, 2) = 7.5, K(1, 2) = 5.5;
  WriteText(root + "/intrinsic/intrinsic_color.txt", MatrixText(K, "%f"));
  WriteText(root + "/intrinsic/intrinsic_depth.txt", MatrixText(K / 2, "%f"));
  const std::vector<ExportedFrame> frames = {
      {0, RotationPose({0, 0, 1}, 0.3, {0.5, -1, 2}), {200, 100, 30}},
      {2, RotationPose({1, 1, 0}, 1.1, {3, 1, 0.25}), {40, 220, 90}},
      {9, Eigen::Matrix4d::Constant(-kInf), {0, 0, 0}},
      {10, RotationPose({0, 1, 1}, -0.4, {0, 0, 1}), {90, 30, 250}}};
  for (const ExportedFrame& f : frames) {
    const std::string i = std::to_string(f.index);
    cv::imwrite(root + "/color/" + i + ".jpg", cv::Mat(12, 16, CV_8UC3, cv::Scalar(f.bgr)));
    cv::Mat depth(6, 8, CV_16UC1);
    for (int y = 0; y < 6; ++y) {
      for (int x = 0; x < 8; ++x) depth.at<uint16_t>(y, x) = DepthMm(x, y, f.index);
    }
    cv::imwrite(root + "/depth/" + i + ".png", depth);
    // 6 decimals, as ScanNet's SensReader writes them.
    WriteText(root + "/pose/" + i + ".txt", MatrixText(f.T_world_cam, "%f"));
  }
  return frames;
}

TEST(ScanNet, ReadsHandMadeExportedFolder) {
  const std::string root = Fresh("exported") + "/scene0042_00";
  const std::vector<ExportedFrame> written = WriteExported(root);
  const auto dataset = OpenScanNetFrames(At(root));
  ASSERT_EQ(dataset->size(), 3u);
  EXPECT_EQ(dataset->skipped(), 1u);
  const ExportedFrame* expected[] = {&written[0], &written[1], &written[3]};  // 0, 2, 10: numeric order
  for (size_t i = 0; i < 3; ++i) {
    const ExportedFrame& e = *expected[i];
    const Frame frame = dataset->Get(i);
    EXPECT_EQ(frame.id, "scene0042_00/" + std::to_string(e.index));
    ASSERT_TRUE(frame.T_cam_world.has_value());
    EXPECT_TRUE(frame.T_cam_world->IsApprox(Pose::FromMatrix(e.T_world_cam).Inverse(), 1e-5)) << frame.id;
    EXPECT_NEAR(frame.timestamp, e.index / 30.0, 1e-12);
    ASSERT_EQ(frame.image.size(), cv::Size(8, 6));
    ASSERT_EQ(frame.depth.size(), cv::Size(8, 6));
    EXPECT_EQ(frame.camera, PinholeCamera(20, 21, 7.5, 5.5, 16, 12).Resized(8, 6));
    EXPECT_NEAR(frame.camera.fx(), 10, 1e-12);
    EXPECT_NEAR(frame.camera.cx(), 3.5, 1e-12);
    for (int y = 0; y < 6; ++y) {
      for (int x = 0; x < 8; ++x) {
        ASSERT_FLOAT_EQ(frame.depth.at<float>(y, x), DepthMm(x, y, e.index) / 1000.0f);
        const cv::Vec3b bgr = frame.image.at<cv::Vec3b>(y, x);
        for (int c = 0; c < 3; ++c) ASSERT_NEAR(bgr[c], e.bgr[c], 3) << frame.id << " channel " << c;
      }
    }
  }
}

TEST(ScanNet, BadExportedFoldersGiveOneErrorNamingTheFile) {
  const std::string root = Fresh("bad_exported") + "/scene0001_00";
  WriteExported(root);
  WriteText(root + "/pose/2.txt", "1 0 0 0\n0 1 0 0\n0 0 1 zero\n0 0 0 1\n");
  EXPECT_ERROR_NAMES(OpenScanNetFrames(At(root)), "pose/2.txt: 'zero' is not a number");
  WriteText(root + "/pose/2.txt", "1 0 0 0\n0 1 0 0\n");
  EXPECT_ERROR_NAMES(OpenScanNetFrames(At(root)), "pose/2.txt: expected a 4×4 matrix");
  fs::remove(root + "/pose/2.txt");
  EXPECT_ERROR_NAMES(OpenScanNetFrames(At(root)), "pose/2.txt: missing file");
  WriteExported(root);
  WriteText(root + "/intrinsic/intrinsic_color.txt", "1 2 3");
  EXPECT_ERROR_NAMES(OpenScanNetFrames(At(root)), "intrinsic_color.txt: expected a 4×4 matrix");
  fs::remove(root + "/intrinsic/intrinsic_color.txt");
  EXPECT_ERROR_NAMES(OpenScanNetFrames(At(root)), "intrinsic/intrinsic_color.txt: missing file");
  WriteExported(root);
  fs::remove(root + "/color/10.jpg");
  EXPECT_ERROR_NAMES(OpenScanNetFrames(At(root)), "color/10.jpg: missing colour image");
  fs::remove_all(root + "/pose");
  EXPECT_ERROR_NAMES(OpenScanNetFrames(At(root)), "scene0001_00/pose: missing folder");
}

TEST(ScanNet, ZeroTimestampsFallBackToTheFrameIndex) {
  const std::string out = testing::TempDir() + "/scannet_zero_clock";
  fs::remove_all(out);
  synth::SynthOptions options;
  options.scenes = 2;
  options.frames = 3;
  options.format_scale = 0.05;
  synth::WriteSynthFormat("scannet-sens", options, out, false);
  DatasetOptions d;
  d.kind = "scannet-sens";
  d.path = out + "/scene0001_00";  // written without a clock, like most real scans
  const auto dataset = OpenDataset(d);
  ASSERT_EQ(dataset->size(), 3u);
  EXPECT_NEAR(dataset->Get(2).timestamp, 2 / 30.0, 1e-9);
  d.path = out + "/scene0000_00";
  EXPECT_NEAR(OpenDataset(d)->Get(2).timestamp, 2 / 30.0, 1e-6);
}

}  // namespace
}  // namespace bbc
