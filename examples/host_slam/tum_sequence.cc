// The host's TUM reader (tum_sequence.h).

#include "tum_sequence.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <Eigen/Geometry>

namespace host {
namespace {

std::vector<std::pair<double, std::string>> ReadList(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::vector<std::pair<double, std::string>> out;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double time;
    std::string rest;
    if (!(fields >> time) || !std::getline(fields >> std::ws, rest) || rest.empty()) {
      throw std::runtime_error(path + ":" + std::to_string(number) + ": expected 'timestamp value…'");
    }
    out.emplace_back(time, rest);
  }
  if (out.empty()) throw std::runtime_error(path + ": no entries");
  return out;
}

// Index of the entry of `times` nearest to t (times sorted).
template <class V, class Time>
size_t Nearest(const std::vector<V>& list, double t, Time time) {
  const auto it = std::lower_bound(list.begin(), list.end(), t, [&](const V& v, double x) { return time(v) < x; });
  size_t i = static_cast<size_t>(it - list.begin());
  if (i == list.size() || (i > 0 && t - time(list[i - 1]) < time(list[i]) - t)) --i;
  return i;
}

struct PngFile {
  FILE* file = nullptr;
  ~PngFile() {
    if (file) std::fclose(file);
  }
};

}  // namespace

TumSequence::TumSequence(const std::string& folder) : folder_(folder) {
  for (const auto& [t, f] : ReadList(folder + "/rgb.txt")) rgb_.push_back({t, f});
  for (const auto& [t, f] : ReadList(folder + "/depth.txt")) depth_.push_back({t, f});
  const auto by_time = [](const Entry& a, const Entry& b) { return a.time < b.time; };
  std::sort(rgb_.begin(), rgb_.end(), by_time);
  std::sort(depth_.begin(), depth_.end(), by_time);
  if (std::filesystem::exists(folder + "/groundtruth.txt")) {
    for (const auto& [t, rest] : ReadList(folder + "/groundtruth.txt")) {
      std::istringstream v(rest);
      double tx, ty, tz, qx, qy, qz, qw;
      if (!(v >> tx >> ty >> tz >> qx >> qy >> qz >> qw)) throw std::runtime_error(folder + "/groundtruth.txt: a pose needs 7 numbers");
      truth_.emplace_back(t, bbc::Pose(Eigen::Quaterniond(qw, qx, qy, qz).normalized(), Eigen::Vector3d(tx, ty, tz)));
    }
    std::sort(truth_.begin(), truth_.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  }
  // The Freiburg cameras (TUM's published calibration), for 640×480 images.
  std::string name = std::filesystem::absolute(folder).lexically_normal().filename().string();
  if (name.empty()) name = std::filesystem::absolute(folder).lexically_normal().parent_path().filename().string();
  if (name.find("freiburg1") != std::string::npos) {
    camera_ = bbc::PinholeCamera(517.3, 516.5, 318.6, 255.3, 640, 480);
    camera_.distortion = {bbc::Distortion::Kind::kRadialTangential, {0.262383, -0.953104, -0.005358, 0.002628, 1.163314}};
  } else if (name.find("freiburg2") != std::string::npos) {
    camera_ = bbc::PinholeCamera(520.9, 521.0, 325.1, 249.7, 640, 480);
    camera_.distortion = {bbc::Distortion::Kind::kRadialTangential, {0.231222, -0.784899, -0.003257, -0.000105, 0.917205}};
  } else if (name.find("freiburg3") != std::string::npos) {
    camera_ = bbc::PinholeCamera(535.4, 539.2, 320.1, 247.6, 640, 480);
  } else {
    throw std::runtime_error(folder + ": no freiburg1/2/3 in the folder's name, so the camera is unknown");
  }
  const cv::Mat first = ReadPng(folder_ + "/" + rgb_.front().file);
  if (first.cols != 640 || first.rows != 480) {
    const bbc::Distortion lens = camera_.distortion;
    camera_ = camera_.intrinsics.Resized(first.cols, first.rows);
    camera_.distortion = lens;  // the coefficients act on normalized coordinates: unchanged
  }
}

Frame TumSequence::Get(size_t i) const {
  Frame f;
  f.timestamp = rgb_.at(i).time;
  f.image = ReadPng(folder_ + "/" + rgb_[i].file);
  const Entry& d = depth_[Nearest(depth_, f.timestamp, [](const Entry& e) { return e.time; })];
  if (std::abs(d.time - f.timestamp) < 0.02) {
    cv::Mat raw = ReadPng(folder_ + "/" + d.file);
    if (raw.type() != CV_16U) throw std::runtime_error(folder_ + "/" + d.file + ": a depth image must be 16-bit");
    raw.convertTo(f.depth, CV_32F, 1.0 / 5000.0);  // TUM: 5000 per metre
  }
  if (!truth_.empty()) {
    const auto& [t, T_world_cam] = truth_[Nearest(truth_, f.timestamp, [](const auto& e) { return e.first; })];
    if (std::abs(t - f.timestamp) < 0.02) f.T_cam_world = T_world_cam.Inverse();
  }
  return f;
}

cv::Mat ReadPng(const std::string& path) {
  PngFile in;
  in.file = std::fopen(path.c_str(), "rb");
  if (!in.file) throw std::runtime_error(path + ": cannot open");
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) throw std::runtime_error(path + ": out of memory");
  cv::Mat out;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw std::runtime_error(path + ": not a readable PNG");
  }
  png_init_io(png, in.file);
  png_read_info(png, info);
  const png_uint_32 width = png_get_image_width(png, info), height = png_get_image_height(png, info);
  const int depth = png_get_bit_depth(png, info), color = png_get_color_type(png, info);
  if (width == 0 || height == 0 || width > 16384 || height > 16384) longjmp(png_jmpbuf(png), 1);
  if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (depth < 8) png_set_expand(png);
  if (depth == 16 && color == PNG_COLOR_TYPE_GRAY) {
    png_set_swap(png);  // PNG is big-endian
  } else {
    if (depth == 16) png_set_strip_16(png);
    if (color == PNG_COLOR_TYPE_GRAY || color == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
    if (color & PNG_COLOR_MASK_ALPHA) png_set_strip_alpha(png);
    png_set_bgr(png);
  }
  png_read_update_info(png, info);
  const bool gray16 = depth == 16 && color == PNG_COLOR_TYPE_GRAY;
  out.create(static_cast<int>(height), static_cast<int>(width), gray16 ? CV_16U : CV_8UC3);
  std::vector<png_bytep> rows(height);
  for (png_uint_32 y = 0; y < height; ++y) rows[y] = out.ptr(static_cast<int>(y));
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return out;
}

void WritePng16(const std::string& path, const cv::Mat& image) {
  if (image.type() != CV_16U) throw std::runtime_error(path + ": WritePng16 takes CV_16U");
  PngFile out;
  out.file = std::fopen(path.c_str(), "wb");
  if (!out.file) throw std::runtime_error(path + ": cannot write");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) throw std::runtime_error(path + ": out of memory");
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error(path + ": cannot write the PNG");
  }
  png_init_io(png, out.file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.cols), static_cast<png_uint_32>(image.rows), 16, PNG_COLOR_TYPE_GRAY,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_set_swap(png);
  for (int y = 0; y < image.rows; ++y) png_write_row(png, const_cast<png_bytep>(image.ptr(y)));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
}

}  // namespace host
