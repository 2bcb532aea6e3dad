#include "data/euroc.h"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "common/check.h"
#include "common/file_util.h"
#include "data/synth_dataset.h"
#include "imageio/image_io.h"

namespace bbc {
namespace {

namespace fs = std::filesystem;

std::string Trim(const std::string& text) {
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  return text.substr(first, text.find_last_not_of(" \t\r\n") - first + 1);
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream s(line);
  std::string field;
  while (std::getline(s, field, ',')) fields.push_back(Trim(field));
  return fields;
}

bool ParseInt64(const std::string& text, int64_t* value) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), *value);
  return ec == std::errc() && end == text.data() + text.size() && !text.empty();
}

bool ParseDouble(const std::string& text, double* value) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), *value);
  return ec == std::errc() && end == text.data() + text.size() && std::isfinite(*value);
}

// Calls `row(fields, "file:line")` for every non-comment, non-blank line of a csv file.
template <class RowFn>
void ReadCsv(const std::string& path, RowFn row) {
  std::ifstream in(path);
  if (!in) BBC_THROW() << path << ": cannot open";
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string text = Trim(line);
    if (text.empty() || text[0] == '#') continue;
    row(SplitCsv(text), path + ":" + std::to_string(number));
  }
}

struct CameraSensor {
  Pose T_body_cam;
  PinholeCamera camera;
  std::vector<double> distortion;
};

// mav0/cam0/sensor.yaml.
CameraSensor ReadSensorYaml(const std::string& path) {
  if (!fs::exists(path)) BBC_THROW() << path << ": cannot open";
  try {
    const YAML::Node yaml = YAML::LoadFile(path);
    const auto numbers = [&](const YAML::Node& node, const std::string& key, size_t count) {
      try {
        if (node && node.IsSequence() && (count == 0 || node.size() == count)) {
          return node.as<std::vector<double>>();
        }
      } catch (const YAML::Exception&) {
      }
      BBC_THROW() << path << ": '" << key << "' must be a list of "
                  << (count > 0 ? std::to_string(count) + " " : "") << "numbers";
    };
    const auto text = [&](const std::string& key) {
      if (!yaml[key]) BBC_THROW() << path << ": missing '" << key << "'";
      return yaml[key].as<std::string>();
    };
    CameraSensor sensor;
    const YAML::Node t_bs = yaml["T_BS"];
    if (!t_bs || (t_bs["rows"] && t_bs["rows"].as<int>() != 4) ||
        (t_bs["cols"] && t_bs["cols"].as<int>() != 4)) {
      BBC_THROW() << path << ": 'T_BS' must be a 4×4 matrix {cols: 4, rows: 4, data: [...]}";
    }
    const std::vector<double> data = numbers(t_bs["data"], "T_BS.data", 16);
    try {
      sensor.T_body_cam =
          Pose::FromMatrix(Eigen::Matrix<double, 4, 4, Eigen::RowMajor>(data.data()));
    } catch (const Error& e) {
      BBC_THROW() << path << ": T_BS is " << e.what();
    }
    if (text("camera_model") != "pinhole") {
      BBC_THROW() << path << ": camera_model '" << text("camera_model")
                  << "': only pinhole is supported";
    }
    if (text("distortion_model") != "radial-tangential" && text("distortion_model") != "radtan") {
      BBC_THROW() << path << ": distortion_model '" << text("distortion_model")
                  << "': only radial-tangential is supported";
    }
    const std::vector<double> resolution = numbers(yaml["resolution"], "resolution", 2);
    const std::vector<double> k = numbers(yaml["intrinsics"], "intrinsics", 4);
    sensor.distortion = numbers(yaml["distortion_coefficients"], "distortion_coefficients", 0);
    if (sensor.distortion.size() != 4 && sensor.distortion.size() != 5) {
      BBC_THROW() << path << ": 'distortion_coefficients' must be [k1, k2, p1, p2] (or with k3)";
    }
    // Bounded before the undistortion maps are allocated (OpenCV's own allocator error otherwise).
    for (const double r : resolution) {
      if (!(r >= 1 && r <= 16384 && r == std::floor(r))) {
        BBC_THROW() << path << ": resolution [" << resolution[0] << ", " << resolution[1]
                    << "]: must be whole numbers of pixels in [1, 16384]";
      }
    }
    if (!(k[0] > 0 && k[1] > 0 && std::isfinite(k[0]) && std::isfinite(k[1]) && std::isfinite(k[2]) && std::isfinite(k[3]))) {
      BBC_THROW() << path << ": bad intrinsics (fx, fy must be > 0, all finite)";
    }
    sensor.camera = PinholeCamera(k[0], k[1], k[2], k[3], static_cast<int>(resolution[0]),
                                  static_cast<int>(resolution[1]));
    return sensor;
  } catch (const YAML::Exception& e) {
    BBC_THROW() << path << ": " << e.what();
  }
}

cv::Mat CameraMatrix(const PinholeCamera& camera) {
  return (cv::Mat_<double>(3, 3) << camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0,
          1);
}

class EurocDataset : public Dataset {
 public:
  explicit EurocDataset(const DatasetOptions& options) {
    const fs::path path(options.path);
    if (fs::is_directory(path / "mav0")) {
      root_ = (path / "mav0").string();
    } else if (fs::is_directory(path / "cam0")) {
      root_ = path.string();
    } else {
      BBC_THROW() << options.path << ": not a EuRoC sequence (no mav0/ or cam0/ folder)";
    }
    const CameraSensor sensor = ReadSensorYaml(root_ + "/cam0/sensor.yaml");
    camera_ = sensor.camera;
    cv::initUndistortRectifyMap(CameraMatrix(camera_), sensor.distortion, cv::noArray(),
                                CameraMatrix(camera_), cv::Size(camera_.width(), camera_.height()),
                                CV_32FC1, map_x_, map_y_);

    std::vector<TimedPose> gt;  // T_world_body
    const std::string gt_path = root_ + "/state_groundtruth_estimate0/data.csv";
    if (fs::exists(gt_path)) {
      ReadCsv(gt_path, [&](const std::vector<std::string>& fields, const std::string& source) {
        int64_t ns = 0;
        double v[7] = {0, 0, 0, 0, 0, 0, 0};
        bool ok = fields.size() >= 8 && ParseInt64(fields[0], &ns);
        for (int j = 0; ok && j < 7; ++j) ok = ParseDouble(fields[j + 1], &v[j]);
        const Eigen::Quaterniond q_world_body(v[3], v[4], v[5], v[6]);
        if (!ok || std::abs(q_world_body.norm() - 1.0) > 1e-2) {
          BBC_THROW() << source << ": expected 'timestamp, p_RS_R_x, p_RS_R_y, p_RS_R_z, q_RS_w, "
                      << "q_RS_x, q_RS_y, q_RS_z, ...' with a unit quaternion";
        }
        gt.push_back({ns * 1e-9, Pose(q_world_body, Eigen::Vector3d(v[0], v[1], v[2]))});
      });
      std::stable_sort(gt.begin(), gt.end(),
                       [](const TimedPose& a, const TimedPose& b) { return a.time < b.time; });
    }

    std::vector<Item> all;
    ReadCsv(root_ + "/cam0/data.csv",
            [&](const std::vector<std::string>& fields, const std::string& source) {
              Item item;
              if (fields.size() != 2 || !ParseInt64(fields[0], &item.ns) || fields[1].empty()) {
                BBC_THROW() << source << ": expected 'timestamp [ns],filename'";
              }
              item.stamp = fields[0];
              item.file = fields[1];
              if (auto T_world_body = InterpolatePose(gt, item.ns * 1e-9, options.pose_tolerance)) {
                item.T_cam_world = (*T_world_body * sensor.T_body_cam).Inverse();
              }
              all.push_back(item);
            });
    for (size_t i : SelectSplit(all.size(), options)) items_.push_back(all[i]);
  }

  size_t size() const override { return items_.size(); }
  std::string kind() const override { return "euroc"; }

  std::string FrameId(size_t index) const override {
    BBC_CHECK_LT(index, items_.size());
    return items_[index].stamp;
  }

  Frame Get(size_t index) const override {
    BBC_CHECK_LT(index, items_.size());
    const Item& item = items_[index];
    const std::string path = root_ + "/cam0/data/" + item.file;
    const cv::Mat distorted = ReadImage(path, cv::IMREAD_GRAYSCALE);
    if (distorted.cols != camera_.width() || distorted.rows != camera_.height()) {
      BBC_THROW() << path << ": image is " << distorted.cols << "×" << distorted.rows
                  << " but sensor.yaml says " << camera_.width() << "×" << camera_.height();
    }
    Frame frame;
    cv::remap(distorted, frame.image, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    frame.camera = camera_;
    frame.T_cam_world = item.T_cam_world;
    frame.timestamp = static_cast<double>(item.ns) * 1e-9;
    frame.id = item.stamp;
    ValidateFrame(frame, path);
    return frame;
  }

 private:
  struct Item {
    int64_t ns = 0;
    std::string stamp, file;
    std::optional<Pose> T_cam_world;
  };
  std::string root_;
  PinholeCamera camera_;
  cv::Mat map_x_, map_y_;
  std::vector<Item> items_;
};

}  // namespace

std::unique_ptr<Dataset> OpenEuroc(const DatasetOptions& options) {
  return std::make_unique<EurocDataset>(options);
}

namespace synth {

void WriteEuroc(const SynthOptions& options, const std::string& folder, ProgressBar& progress) {
  constexpr int64_t kBaseNs = 1403636579763555584;
  const PinholeCamera camera = ScaledCamera(
      PinholeCamera(458.654, 457.296, 367.215, 248.375, 752, 480), options.format_scale);
  const std::vector<double> distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  const double t_bs[16] = {0.0148655429818,
                           -0.999880929698,
                           0.00414029679422,
                           -0.0216401454975,
                           0.999557249008,
                           0.0149672133247,
                           0.025715529948,
                           -0.064676986768,
                           -0.0257744366974,
                           0.00375618835797,
                           0.999660727178,
                           0.00981073058949,
                           0.0,
                           0.0,
                           0.0,
                           1.0};
  const Pose T_body_cam = Pose::FromMatrix(Eigen::Matrix<double, 4, 4, Eigen::RowMajor>(t_bs));
  const Pose T_cam_body = T_body_cam.Inverse();
  const int width = camera.width(), height = camera.height();

  // The undistorted ray (x, y, 1) of every distorted pixel.
  std::vector<cv::Point2d> pixels, normalized;
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) pixels.emplace_back(u, v);
  }
  cv::undistortPoints(pixels, normalized, CameraMatrix(camera), distortion, cv::noArray(),
                      cv::noArray(), cv::TermCriteria(cv::TermCriteria::COUNT, 50, 0));
  const RayFunction ray_in_cam = [&](int u, int v) {
    const cv::Point2d& p = normalized[static_cast<size_t>(v) * width + u];
    return Eigen::Vector3d(p.x, p.y, 1.0);
  };

  // Numbers as EuRoC writes them: 0.0, not 0.
  const auto num = [](double x) {
    std::ostringstream s;
    s << std::setprecision(12) << x;
    return s.str().find_first_of(".e") == std::string::npos ? s.str() + ".0" : s.str();
  };
  std::ostringstream yaml;
  yaml << "# General sensor definitions.\n"
       << "sensor_type: camera\n"
       << "comment: VI-Sensor cam0 (MT9M034)\n\n"
       << "# Sensor extrinsics wrt. the body-frame.\n"
       << "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int j = 0; j < 16; ++j) {
    if (j % 4 == 0 && j > 0) yaml << (t_bs[j] < 0 ? ",\n        " : ",\n         ");
    yaml << (j % 4 == 0 ? "" : ", ") << num(t_bs[j]);
  }
  yaml << "]\n\n";
  yaml << "# Camera specific definitions.\n"
       << "rate_hz: 20\n"
       << "resolution: [" << width << ", " << height << "]\n"
       << "camera_model: pinhole\n"
       << "intrinsics: [" << num(camera.fx()) << ", " << num(camera.fy()) << ", "
       << num(camera.cx()) << ", " << num(camera.cy()) << "] #fu, fv, cu, cv\n"
       << "distortion_model: radial-tangential\n"
       << "distortion_coefficients: [" << num(distortion[0]) << ", " << num(distortion[1]) << ", "
       << num(distortion[2]) << ", " << num(distortion[3]) << "]\n";

  for (int i = 0; i < options.scenes; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "synth_%04d", i);
    const std::string mav0 = folder + "/" + name + "/mav0";
    CreateDirectories(mav0 + "/cam0/data");
    CreateDirectories(mav0 + "/state_groundtruth_estimate0");
    WriteFileAtomic(mav0 + "/cam0/sensor.yaml", yaml.str());
    const SynthSequence seq(options, i, 20.0);
    const int64_t start_ns = kBaseNs + static_cast<int64_t>(i) * 1'000'000'000'000;

    std::string images = "#timestamp [ns],filename\n";
    for (int f = 0; f < options.frames; ++f) {
      const std::string stamp = std::to_string(start_ns + static_cast<int64_t>(f) * 50'000'000);
      const RenderedFrame frame = seq.RenderRays(width, height, ray_in_cam, f / 20.0, f);
      WriteImage(mav0 + "/cam0/data/" + stamp + ".png", ToGray(frame.bgr));
      images += stamp + "," + stamp + ".png\n";
      progress.Advance();
    }
    WriteFileAtomic(mav0 + "/cam0/data.csv", images);

    // 200 Hz, 1 ms off the image grid, a little beyond the images at both ends.
    std::ostringstream gt;
    gt << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
          "q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], "
          "b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], "
          "b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n"
       << std::fixed << std::setprecision(9);
    const auto T_world_body = [&](double t) { return seq.path().PoseAt(t).Inverse() * T_cam_body; };
    const int samples = static_cast<int>(std::ceil((seq.duration() + 0.1) * 200));
    for (int k = -20; k <= samples; ++k) {
      const int64_t offset_ns = static_cast<int64_t>(k) * 5'000'000 + 1'000'000;
      const double t = offset_ns * 1e-9, h = 1e-3;
      const Pose T = T_world_body(t);
      const Eigen::Vector3d& p = T.translation();
      const Eigen::Quaterniond& q = T.rotation();
      const Eigen::Vector3d v =
          (T_world_body(t + h).translation() - T_world_body(t - h).translation()) / (2 * h);
      gt << start_ns + offset_ns << "," << p.x() << "," << p.y() << "," << p.z() << "," << q.w()
         << "," << q.x() << "," << q.y() << "," << q.z() << "," << v.x() << "," << v.y() << ","
         << v.z() << ",0,0,0,0,0,0\n";
    }
    WriteFileAtomic(mav0 + "/state_groundtruth_estimate0/data.csv", gt.str());
  }
}

}  // namespace synth
}  // namespace bbc
