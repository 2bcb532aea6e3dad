#include "data/scannet.h"

#include <zlib.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "common/check.h"
#include "common/file_util.h"
#include "data/synth_dataset.h"
#include "imageio/image_io.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

// ScanNet records at 30 Hz; the exported layout has no timestamps of its own.
constexpr double kScanNetFps = 30.0;
// Bytes of a .sens frame header: 4×4 float pose and four uint64.
constexpr uint64_t kSensFrameHeader = 16 * 4 + 4 * 8;

// Parses a 4×4 text matrix; "-inf" / "nan" entries are kept (invalid ScanNet poses).
Eigen::Matrix4d ParseMatrix4(const std::string& text, const std::string& source) {
  std::istringstream s(text);
  std::vector<double> values;
  std::string token;
  while (s >> token) {
    char* end = nullptr;
    const double value = std::strtod(token.c_str(), &end);
    if (end != token.c_str() + token.size()) {
      BBC_THROW() << source << ": '" << token << "' is not a number";
    }
    values.push_back(value);
  }
  if (values.size() != 16) {
    BBC_THROW() << source << ": expected a 4×4 matrix (16 numbers), got " << values.size();
  }
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = values[i];
  return m;
}

PinholeCamera CameraFromK(const Eigen::Matrix4d& K, int width, int height, const std::string& source) {
  if (!K.allFinite() || !(K(0, 0) > 0) || !(K(1, 1) > 0)) {
    BBC_THROW() << source << ": intrinsic matrix has no positive finite focal lengths";
  }
  return PinholeCamera(K(0, 0), K(1, 1), K(0, 2), K(1, 2), width, height);
}

// T_cam_world from ScanNet's camera-to-world. The rotation is stored as float32 (.sens) or
// with 6 decimals (exported text), so it is projected onto SO(3) when it is nearly one.
Pose CamFromWorld(Eigen::Matrix4d T_world_cam, const std::string& source) {
  const Eigen::Matrix3d R = T_world_cam.topLeftCorner<3, 3>();
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-3) {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    T_world_cam.topLeftCorner<3, 3>() = svd.matrixU() * svd.matrixV().transpose();
  }
  try {
    return Pose::FromMatrix(T_world_cam).Inverse();
  } catch (const Error& e) {
    BBC_THROW() << source << ": camera-to-world pose is " << e.what();
  }
}

// Colour resized to the depth resolution, its intrinsics scaled alike (or overridden).
void RegisterColor(const cv::Mat& color, const PinholeCamera& color_camera,
                   const DatasetOptions& options, Frame* frame) {
  const cv::Size size = frame->depth.size();
  if (color.size() == size) {
    frame->image = color;
  } else {
    cv::resize(color, frame->image, size, 0, 0, cv::INTER_AREA);
  }
  frame->camera = color_camera.Resized(size.width, size.height);
  if (auto camera = IntrinsicsOverride(options, size.width, size.height)) frame->camera = *camera;
}

std::string FolderName(const std::string& path) {
  fs::path p = fs::absolute(path).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p.filename().string();
}

std::string FindSens(const std::string& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return path;
  if (!fs::is_directory(path, ec)) BBC_THROW() << path << ": no such .sens file or folder";
  std::vector<std::string> found;
  for (const auto& entry : fs::directory_iterator(path, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".sens") {
      found.push_back(entry.path().string());
    }
  }
  if (found.size() != 1) {
    BBC_THROW() << path << ": expected exactly one .sens file in the folder, found " << found.size();
  }
  return found[0];
}

class ScanNetSensDataset : public Dataset {
 public:
  explicit ScanNetSensDataset(const DatasetOptions& options)
      : options_(options), path_(FindSens(options.path)), stem_(fs::path(path_).stem().string()) {
    std::ifstream in(path_, std::ios::binary);
    if (!in) BBC_THROW() << path_ << ": cannot open";
    const uint64_t file_size = fs::file_size(path_);
    const uint32_t version = Read<uint32_t>(in, -1);
    if (version != 4) BBC_THROW() << path_ << ": .sens version " << version << " is not supported (expected 4)";
    const uint64_t name_length = Read<uint64_t>(in, -1);
    if (name_length > file_size) BBC_THROW() << path_ << ": truncated in the header";
    in.seekg(static_cast<std::streamoff>(name_length), std::ios::cur);
    float matrices[4][16];
    ReadBytes(in, matrices, sizeof(matrices), -1);
    Eigen::Matrix4d K_color;
    for (int i = 0; i < 16; ++i) K_color(i / 4, i % 4) = matrices[0][i];
    color_compression_ = Read<int32_t>(in, -1);
    depth_compression_ = Read<int32_t>(in, -1);
    if (color_compression_ < 0 || color_compression_ > 2) {
      BBC_THROW() << path_ << ": colour compression " << color_compression_
                  << " is not supported (0 raw, 1 png, 2 jpeg)";
    }
    if (depth_compression_ < 0 || depth_compression_ > 1) {
      BBC_THROW() << path_ << ": depth compression " << depth_compression_
                  << " is not supported (0 raw ushort, 1 zlib ushort; occi and unknown are not)";
    }
    uint32_t sizes[4];
    ReadBytes(in, sizes, sizeof(sizes), -1);
    CheckImageSize(sizes[0], sizes[1], path_, "the colour size in the header");
    CheckImageSize(sizes[2], sizes[3], path_, "the depth size in the header");
    color_size_ = cv::Size(sizes[0], sizes[1]);
    depth_size_ = cv::Size(sizes[2], sizes[3]);
    depth_shift_ = Read<float>(in, -1);
    if (!std::isfinite(depth_shift_) || !(depth_shift_ > 0)) {
      BBC_THROW() << path_ << ": bad depth shift " << depth_shift_;
    }
    color_camera_ = CameraFromK(K_color, color_size_.width, color_size_.height, path_);
    const uint64_t count = Read<uint64_t>(in, -1);

    std::vector<Item> valid;
    valid.reserve(std::min<uint64_t>(count, file_size / kSensFrameHeader));
    // Most real .sens files carry all-zero (or a few stray) timestamps: when the depth
    // stamps do not increase strictly, the clock is the frame index at 30 Hz.
    bool clock_usable = true;
    uint64_t previous_us = 0;
    for (uint64_t f = 0; f < count; ++f) {
      const int64_t frame = static_cast<int64_t>(f);
      float pose[16];
      ReadBytes(in, pose, sizeof(pose), frame);
      Read<uint64_t>(in, frame);  // colour timestamp
      const uint64_t depth_us = Read<uint64_t>(in, frame);
      clock_usable = clock_usable && (f == 0 || depth_us > previous_us);
      previous_us = depth_us;
      Item item;
      item.frame = f;
      item.color_bytes = Read<uint64_t>(in, frame);
      item.depth_bytes = Read<uint64_t>(in, frame);
      item.offset = static_cast<uint64_t>(in.tellg());
      if (item.color_bytes > file_size - item.offset ||
          item.depth_bytes > file_size - item.offset - item.color_bytes) {
        BBC_THROW() << path_ << ": truncated in frame " << f;
      }
      in.seekg(static_cast<std::streamoff>(item.color_bytes + item.depth_bytes), std::ios::cur);
      Eigen::Matrix4d T_world_cam;
      for (int i = 0; i < 16; ++i) T_world_cam(i / 4, i % 4) = pose[i];
      if (!T_world_cam.allFinite()) {
        ++skipped_;
        continue;
      }
      item.T_cam_world = CamFromWorld(T_world_cam, path_ + ": frame " + std::to_string(f));
      item.timestamp = static_cast<double>(depth_us) * 1e-6;
      valid.push_back(item);
    }
    if (!clock_usable) {
      for (Item& item : valid) item.timestamp = static_cast<double>(item.frame) / kScanNetFps;
    }
    for (size_t i : SelectSplit(valid.size(), options)) items_.push_back(valid[i]);
  }

  size_t size() const override { return items_.size(); }
  std::string kind() const override { return "scannet-sens"; }
  size_t skipped() const override { return skipped_; }

  std::string FrameId(size_t index) const override {
    BBC_CHECK_LT(index, items_.size());
    return stem_ + "/" + std::to_string(items_[index].frame);
  }

  Frame Get(size_t index) const override {
    BBC_CHECK_LT(index, items_.size());
    const Item& item = items_[index];
    const int64_t f = static_cast<int64_t>(item.frame);
    std::ifstream in(path_, std::ios::binary);
    if (!in) BBC_THROW() << path_ << ": cannot open";
    in.seekg(static_cast<std::streamoff>(item.offset));
    std::vector<uchar> color(item.color_bytes), depth(item.depth_bytes);
    ReadBytes(in, color.data(), color.size(), f);
    ReadBytes(in, depth.data(), depth.size(), f);
    const std::string source = path_ + ": frame " + std::to_string(item.frame);
    Frame frame;
    frame.depth = DecodeDepth(depth, source);
    RegisterColor(DecodeColor(color, source), color_camera_, options_, &frame);
    frame.T_cam_world = item.T_cam_world;
    frame.timestamp = item.timestamp;
    frame.id = FrameId(index);
    ValidateFrame(frame, source);
    return frame;
  }

 protected:
  std::string ShapeKey() const override { return IntrinsicsKey(options_); }

 private:
  struct Item {
    uint64_t frame = 0, offset = 0, color_bytes = 0, depth_bytes = 0;
    double timestamp = 0.0;
    Pose T_cam_world;
  };

  // `frame` < 0: the header. The format is little endian, as are the hosts we build for.
  void ReadBytes(std::ifstream& in, void* data, size_t bytes, int64_t frame) const {
    if (!in.read(static_cast<char*>(data), static_cast<std::streamsize>(bytes))) {
      if (frame < 0) BBC_THROW() << path_ << ": truncated in the header";
      BBC_THROW() << path_ << ": truncated in frame " << frame;
    }
  }
  template <class T>
  T Read(std::ifstream& in, int64_t frame) const {
    T value;
    ReadBytes(in, &value, sizeof(value), frame);
    return value;
  }

  cv::Mat DecodeColor(const std::vector<uchar>& bytes, const std::string& source) const {
    cv::Mat image;
    if (color_compression_ == 0) {
      const size_t expected = static_cast<size_t>(color_size_.area()) * 3;
      if (bytes.size() != expected) {
        BBC_THROW() << source << ": raw colour has " << bytes.size() << " bytes, expected " << expected;
      }
      const cv::Mat rgb(color_size_, CV_8UC3, const_cast<uchar*>(bytes.data()));
      cv::cvtColor(rgb, image, cv::COLOR_RGB2BGR);
      return image;
    }
    // Colour is resized to the (at most half as large) depth size anyway: let libjpeg decode
    // at half resolution, 2–3× faster than a full decode.
    const bool reduce = color_compression_ == 2 && 2 * depth_size_.width <= color_size_.width &&
                        2 * depth_size_.height <= color_size_.height;
    image = DecodeImage(bytes.data(), bytes.size(), reduce ? cv::IMREAD_REDUCED_COLOR_2 : cv::IMREAD_COLOR,
                        source + " (" + (color_compression_ == 1 ? "png" : "jpeg") + " colour)");
    const cv::Size expected =
        reduce ? cv::Size((color_size_.width + 1) / 2, (color_size_.height + 1) / 2) : color_size_;
    if (image.size() != expected) {
      BBC_THROW() << source << ": colour is " << image.cols << "×" << image.rows << ", the header says "
                  << color_size_.width << "×" << color_size_.height;
    }
    return image;
  }

  cv::Mat DecodeDepth(const std::vector<uchar>& bytes, const std::string& source) const {
    const uLongf expected = static_cast<uLongf>(depth_size_.area()) * 2;
    // zlib deflates at most ~1032:1: fewer bytes cannot hold the image (checked before allocating).
    if (depth_compression_ == 1 && bytes.size() < expected / 1100) {
      BBC_THROW() << source << ": corrupt zlib depth (" << bytes.size() << " bytes cannot hold "
                  << depth_size_.width << "×" << depth_size_.height << ")";
    }
    cv::Mat raw(depth_size_, CV_16UC1);
    if (depth_compression_ == 0) {
      if (bytes.size() != expected) {
        BBC_THROW() << source << ": raw depth has " << bytes.size() << " bytes, expected " << expected;
      }
      std::memcpy(raw.data, bytes.data(), expected);
    } else {
      uLongf length = expected;
      const int status = uncompress(raw.data, &length, bytes.data(), static_cast<uLong>(bytes.size()));
      if (status != Z_OK || length != expected) {
        BBC_THROW() << source << ": corrupt zlib depth (" << (status == Z_OK ? "wrong size" : zError(status))
                    << ")";
      }
    }
    cv::Mat depth;
    raw.convertTo(depth, CV_32F, 1.0 / depth_shift_);
    return depth;
  }

  DatasetOptions options_;
  std::string path_, stem_;
  int32_t color_compression_ = 0, depth_compression_ = 0;
  cv::Size color_size_, depth_size_;
  float depth_shift_ = 1000.0f;
  PinholeCamera color_camera_;
  std::vector<Item> items_;
  size_t skipped_ = 0;
};

class ScanNetFramesDataset : public Dataset {
 public:
  explicit ScanNetFramesDataset(const DatasetOptions& options)
      : options_(options), root_(options.path), name_(FolderName(options.path)) {
    std::error_code ec;
    for (const char* folder : {"color", "depth", "pose", "intrinsic"}) {
      if (!fs::is_directory(root_ + "/" + folder, ec)) {
        BBC_THROW() << root_ << "/" << folder << ": missing folder (expected ScanNet's exported layout)";
      }
    }
    K_color_ = ParseMatrix4(ReadExisting(root_ + "/intrinsic/intrinsic_color.txt"),
                            root_ + "/intrinsic/intrinsic_color.txt");
    CameraFromK(K_color_, 1, 1, root_ + "/intrinsic/intrinsic_color.txt");
    const std::string depth_K_path = root_ + "/intrinsic/intrinsic_depth.txt";
    CameraFromK(ParseMatrix4(ReadExisting(depth_K_path), depth_K_path), 1, 1, depth_K_path);

    std::vector<size_t> indices;
    for (const auto& entry : fs::directory_iterator(root_ + "/depth", ec)) {
      const std::string stem = entry.path().stem().string();
      if (entry.path().extension() != ".png" || stem.empty() ||
          !std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; })) {
        continue;
      }
      indices.push_back(std::stoull(stem));
    }
    if (indices.empty()) BBC_THROW() << root_ << "/depth: no <index>.png depth images";
    std::sort(indices.begin(), indices.end());

    std::vector<Item> valid;
    for (const size_t i : indices) {
      const std::string pose_path = Path("pose", i, ".txt");
      if (!fs::is_regular_file(Path("color", i, ".jpg"), ec)) {
        BBC_THROW() << Path("color", i, ".jpg") << ": missing colour image";
      }
      const Eigen::Matrix4d T_world_cam = ParseMatrix4(ReadExisting(pose_path), pose_path);
      if (!T_world_cam.allFinite()) {
        ++skipped_;
        continue;
      }
      valid.push_back({i, CamFromWorld(T_world_cam, pose_path)});
    }
    for (size_t i : SelectSplit(valid.size(), options)) items_.push_back(valid[i]);
  }

  size_t size() const override { return items_.size(); }
  std::string kind() const override { return "scannet-frames"; }
  size_t skipped() const override { return skipped_; }

  std::string FrameId(size_t index) const override {
    BBC_CHECK_LT(index, items_.size());
    return name_ + "/" + std::to_string(items_[index].index);
  }

  Frame Get(size_t index) const override {
    BBC_CHECK_LT(index, items_.size());
    const Item& item = items_[index];
    const std::string color_path = Path("color", item.index, ".jpg");
    const cv::Mat color = ReadImage(color_path, cv::IMREAD_COLOR);
    Frame frame;
    frame.depth = ReadDepthPng(Path("depth", item.index, ".png"), 1000.0);
    RegisterColor(color, CameraFromK(K_color_, color.cols, color.rows, color_path), options_, &frame);
    frame.T_cam_world = item.T_cam_world;
    frame.timestamp = static_cast<double>(item.index) / kScanNetFps;
    frame.id = FrameId(index);
    ValidateFrame(frame, color_path);
    return frame;
  }

 protected:
  std::string ShapeKey() const override { return IntrinsicsKey(options_); }

 private:
  struct Item {
    size_t index;
    Pose T_cam_world;
  };

  std::string Path(const char* folder, size_t index, const char* extension) const {
    return root_ + "/" + folder + "/" + std::to_string(index) + extension;
  }
  static std::string ReadExisting(const std::string& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) BBC_THROW() << path << ": missing file";
    return ReadFile(path);
  }

  DatasetOptions options_;
  std::string root_, name_;
  Eigen::Matrix4d K_color_;
  std::vector<Item> items_;
  size_t skipped_ = 0;
};

}  // namespace

std::unique_ptr<Dataset> OpenScanNetSens(const DatasetOptions& options) {
  return std::make_unique<ScanNetSensDataset>(options);
}

std::unique_ptr<Dataset> OpenScanNetFrames(const DatasetOptions& options) {
  return std::make_unique<ScanNetFramesDataset>(options);
}

namespace synth {
namespace {

struct ScanNetFrame {
  int index = 0;
  cv::Mat bgr;
  // uint16 millimetres at the depth resolution.
  cv::Mat depth_mm;
  // Camera-to-world; all −inf for the frames ScanNet's tracking lost.
  Eigen::Matrix4d T_world_cam;
  uint64_t color_us = 0, depth_us = 0;
};

std::string ScanNetSceneName(int index) {
  char name[32];
  std::snprintf(name, sizeof(name), "scene%04d_00", index);
  return name;
}

// ScanNet's colour (1296×968) and depth (640×480) cameras at options.format_scale.
PinholeCamera ColorCamera(const SynthOptions& options) {
  return ScaledCamera(PinholeCamera(1169.62, 1167.11, 646.30, 489.93, 1296, 968), options.format_scale);
}
PinholeCamera DepthCamera(const SynthOptions& options) {
  return ScaledCamera(PinholeCamera(577.59, 578.73, 318.91, 242.68, 640, 480), options.format_scale);
}

Eigen::Matrix4d K4(const PinholeCamera& camera) {
  Eigen::Matrix4d K = Eigen::Matrix4d::Identity();
  K.topLeftCorner<3, 3>() = camera.K();
  return K;
}

// SensReader's export format: one row per line, "%f" entries.
std::string MatrixText(const Eigen::Matrix4d& m) {
  std::string text;
  char entry[64];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      std::snprintf(entry, sizeof(entry), c < 3 ? "%f " : "%f\n", m(r, c));
      text += entry;
    }
  }
  return text;
}

// Renders scene `index` frame by frame at 30 fps. About 3 % of the frames (at least one
// from 10 frames on, never the first) get ScanNet's invalid −inf pose; depth is stamped at
// the render time and colour a few milliseconds later.
void RenderScene(const SynthOptions& options, int index, ProgressBar& progress,
                 const std::function<void(const ScanNetFrame&)>& emit) {
  const SynthSequence seq(options, index, kScanNetFps);
  const PinholeCamera color_camera = ColorCamera(options), depth_camera = DepthCamera(options);
  Rng rng(HashCombine(seq.scene().seed, 0x5ca77e7));
  std::set<int> invalid;
  const int invalid_count =
      options.frames >= 10 ? std::max(1, static_cast<int>(std::lround(0.03 * options.frames))) : 0;
  while (static_cast<int>(invalid.size()) < invalid_count) {
    invalid.insert(rng.UniformInt(1, options.frames - 1));
  }
  for (int f = 0; f < options.frames; ++f) {
    const double time = f / kScanNetFps;
    ScanNetFrame frame;
    frame.index = f;
    frame.bgr = seq.Render(color_camera, time, 2 * f).bgr;
    frame.depth_mm = DepthToUint16(seq.Render(depth_camera, time, 2 * f + 1).depth, 1000.0,
                                   ScanNetSceneName(index) + " frame " + std::to_string(f));
    frame.T_world_cam = invalid.count(f)
                            ? Eigen::Matrix4d::Constant(-std::numeric_limits<double>::infinity())
                            : seq.path().PoseAt(time).Inverse().ToMatrix();
    // Like most real scans, odd-numbered scenes record no clock (all stamps 0).
    const bool clock = index % 2 == 0;
    frame.depth_us = clock ? static_cast<uint64_t>(std::llround(time * 1e6)) : 0;
    frame.color_us = clock ? frame.depth_us + rng.UniformInt(500, 4000) : 0;
    emit(frame);
    progress.Advance();
  }
}

template <class T>
void Put(std::ofstream& out, const T& value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(value));
}

void PutMatrix(std::ofstream& out, const Eigen::Matrix4d& m) {
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) Put(out, static_cast<float>(m(r, c)));
  }
}

}  // namespace

void WriteScanNetSens(const SynthOptions& options, const std::string& folder, ProgressBar& progress) {
  const PinholeCamera color_camera = ColorCamera(options), depth_camera = DepthCamera(options);
  for (int i = 0; i < options.scenes; ++i) {
    const std::string name = ScanNetSceneName(i);
    CreateDirectories(folder + "/" + name);
    const std::string path = folder + "/" + name + "/" + name + ".sens";
    std::ofstream out(path, std::ios::binary);
    if (!out) BBC_THROW() << path << ": cannot write";
    const std::string sensor = "StructureSensor";
    Put(out, uint32_t{4});
    Put(out, static_cast<uint64_t>(sensor.size()));
    out.write(sensor.data(), static_cast<std::streamsize>(sensor.size()));
    PutMatrix(out, K4(color_camera));
    PutMatrix(out, Eigen::Matrix4d::Identity());
    PutMatrix(out, K4(depth_camera));
    PutMatrix(out, Eigen::Matrix4d::Identity());
    Put(out, int32_t{2});
    Put(out, int32_t{1});
    for (const PinholeCamera& camera : {color_camera, depth_camera}) {
      Put(out, static_cast<uint32_t>(camera.width()));
      Put(out, static_cast<uint32_t>(camera.height()));
    }
    Put(out, 1000.0f);
    Put(out, static_cast<uint64_t>(options.frames));
    RenderScene(options, i, progress, [&](const ScanNetFrame& frame) {
      std::vector<uchar> jpeg;
      if (!cv::imencode(".jpg", frame.bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, 90})) {
        BBC_THROW() << path << ": cannot encode the colour of frame " << frame.index;
      }
      const uLong raw_bytes = static_cast<uLong>(frame.depth_mm.total() * frame.depth_mm.elemSize());
      uLongf zlib_bytes = compressBound(raw_bytes);
      std::vector<Bytef> zlib(zlib_bytes);
      if (compress(zlib.data(), &zlib_bytes, frame.depth_mm.data, raw_bytes) != Z_OK) {
        BBC_THROW() << path << ": cannot compress the depth of frame " << frame.index;
      }
      PutMatrix(out, frame.T_world_cam);
      Put(out, frame.color_us);
      Put(out, frame.depth_us);
      Put(out, static_cast<uint64_t>(jpeg.size()));
      Put(out, static_cast<uint64_t>(zlib_bytes));
      out.write(reinterpret_cast<const char*>(jpeg.data()), static_cast<std::streamsize>(jpeg.size()));
      out.write(reinterpret_cast<const char*>(zlib.data()), static_cast<std::streamsize>(zlib_bytes));
      if (!out) BBC_THROW() << path << ": write failed in frame " << frame.index;
    });
    Put(out, uint64_t{0});
    out.close();
    if (!out) BBC_THROW() << path << ": write failed";
  }
}

void WriteScanNetFrames(const SynthOptions& options, const std::string& folder, ProgressBar& progress) {
  const PinholeCamera color_camera = ColorCamera(options), depth_camera = DepthCamera(options);
  for (int i = 0; i < options.scenes; ++i) {
    const std::string dir = folder + "/" + ScanNetSceneName(i);
    for (const char* sub : {"color", "depth", "pose", "intrinsic"}) CreateDirectories(dir + "/" + sub);
    WriteFileAtomic(dir + "/intrinsic/intrinsic_color.txt", MatrixText(K4(color_camera)));
    WriteFileAtomic(dir + "/intrinsic/intrinsic_depth.txt", MatrixText(K4(depth_camera)));
    WriteFileAtomic(dir + "/intrinsic/extrinsic_color.txt", MatrixText(Eigen::Matrix4d::Identity()));
    WriteFileAtomic(dir + "/intrinsic/extrinsic_depth.txt", MatrixText(Eigen::Matrix4d::Identity()));
    RenderScene(options, i, progress, [&](const ScanNetFrame& frame) {
      const std::string f = std::to_string(frame.index);
      WriteImage(dir + "/color/" + f + ".jpg", frame.bgr);
      WriteImage(dir + "/depth/" + f + ".png", frame.depth_mm);
      WriteFileAtomic(dir + "/pose/" + f + ".txt", MatrixText(frame.T_world_cam));
    });
  }
}

}  // namespace synth
}  // namespace bbc
