#include "data/tum_common.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <tuple>

#include "common/check.h"
#include "data/parse.h"

namespace bbc {

std::vector<TumListEntry> ReadTumList(const std::string& path) {
  std::ifstream in(path);
  if (!in) BBC_THROW() << path << ": cannot open TUM list (lines 'timestamp path')";
  std::vector<TumListEntry> entries;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream s(line);
    TumListEntry e;
    std::string rest;
    if (!(s >> e.stamp) || e.stamp[0] == '#') continue;
    if (!ParseFiniteDouble(e.stamp, &e.time) || !(s >> e.file) || (s >> rest)) {
      BBC_THROW() << path << ":" << number << ": expected 'timestamp path', got '" << line << "'";
    }
    entries.push_back(e);
  }
  return entries;
}

std::optional<FreiburgCamera> FreiburgCameraOf(const std::string& folder) {
  namespace fs = std::filesystem;
  fs::path p = fs::absolute(fs::path(folder)).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  const std::string name = p.filename().string();
  if (name.find("freiburg1") != std::string::npos) {
    return FreiburgCamera{PinholeCamera(517.3, 516.5, 318.6, 255.3, 640, 480),
                          {0.262383, -0.953104, -0.005358, 0.002628, 1.163314}};
  }
  if (name.find("freiburg2") != std::string::npos) {
    return FreiburgCamera{PinholeCamera(520.9, 521.0, 325.1, 249.7, 640, 480),
                          {0.231222, -0.784899, -0.003257, -0.000105, 0.917205}};
  }
  if (name.find("freiburg3") != std::string::npos) {
    return FreiburgCamera{PinholeCamera(535.4, 539.2, 320.1, 247.6, 640, 480), {}};
  }
  return std::nullopt;
}

std::vector<std::pair<size_t, size_t>> AssociateByTime(const std::vector<double>& rgb, const std::vector<double>& depth,
                                                       double tolerance) {
  std::vector<size_t> by_time(depth.size());
  for (size_t d = 0; d < depth.size(); ++d) by_time[d] = d;
  std::sort(by_time.begin(), by_time.end(),
            [&](size_t a, size_t b) { return depth[a] < depth[b]; });
  std::vector<std::tuple<double, size_t, size_t>> candidates;
  for (size_t r = 0; r < rgb.size(); ++r) {
    auto it = std::lower_bound(by_time.begin(), by_time.end(), rgb[r] - tolerance,
                               [&](size_t d, double t) { return depth[d] < t; });
    for (; it != by_time.end() && depth[*it] <= rgb[r] + tolerance; ++it) {
      candidates.emplace_back(std::abs(depth[*it] - rgb[r]), r, *it);
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<bool> rgb_used(rgb.size()), depth_used(depth.size());
  std::vector<std::pair<size_t, size_t>> matches;
  for (const auto& [diff, r, d] : candidates) {
    if (rgb_used[r] || depth_used[d]) continue;
    rgb_used[r] = depth_used[d] = true;
    matches.emplace_back(r, d);
  }
  std::sort(matches.begin(), matches.end());
  return matches;
}

void UndistortRegistered(Frame& frame, const std::vector<double>& distortion) {
  if (std::all_of(distortion.begin(), distortion.end(), [](double k) { return k == 0.0; })) return;
  const cv::Matx33d K(frame.camera.fx(), 0, frame.camera.cx(), 0, frame.camera.fy(), frame.camera.cy(), 0, 0, 1);
  cv::Mat map_x, map_y, image, depth;
  cv::initUndistortRectifyMap(K, distortion, cv::noArray(), K, frame.image.size(), CV_32FC1, map_x, map_y);
  cv::remap(frame.image, image, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  if (frame.depth.size() == frame.image.size()) {
    cv::remap(frame.depth, depth, map_x, map_y, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
    frame.depth = depth;
  }
  frame.image = image;
}

}  // namespace bbc
