#include "data/rosbag.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>

#include "common/check.h"
#include "common/file_util.h"
#include "common/image_encoding.h"
#include "data/synth_dataset.h"
#include "data/tum_common.h"
#include "imageio/image_io.h"

#ifdef BBC_HAVE_ROSBAG
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>
#endif

namespace bbc {

namespace fs = std::filesystem;

#ifdef BBC_HAVE_ROSBAG

namespace {

// A ROS stamp as TUM's folders write it: seconds with 6 decimals when the stamp is whole
// microseconds (TUM's), else with 9.
std::string StampText(const ros::Time& t) {
  char text[40];
  if (t.nsec % 1000 == 0) {
    std::snprintf(text, sizeof(text), "%u.%06u", t.sec, t.nsec / 1000);
  } else {
    std::snprintf(text, sizeof(text), "%u.%09u", t.sec, t.nsec);
  }
  return text;
}

// The stamp in seconds as the folder reader gets it from that text (strtod of the decimal
// value: the same double to the last bit).
double StampSeconds(const ros::Time& t) {
  char text[40];
  std::snprintf(text, sizeof(text), "%u.%09u", t.sec, t.nsec);
  return std::strtod(text, nullptr);
}

// "1305031100.003000" -> the exact ros::Time (no detour through a double).
ros::Time ParseStamp(const std::string& text, const std::string& source) {
  const size_t dot = text.find('.');
  std::string whole = text.substr(0, dot), fraction = dot == std::string::npos ? "" : text.substr(dot + 1);
  if (whole.empty() || whole.size() > 10 || fraction.size() > 9 ||
      whole.find_first_not_of("0123456789") != std::string::npos ||
      fraction.find_first_not_of("0123456789") != std::string::npos) {
    BBC_THROW() << source << ": timestamp '" << text << "' is not seconds with at most 9 decimals";
  }
  fraction.resize(9, '0');
  return ros::Time(static_cast<uint32_t>(std::stoull(whole)), static_cast<uint32_t>(std::stoul(fraction)));
}

std::string StripSlash(const std::string& frame) {
  return !frame.empty() && frame[0] == '/' ? frame.substr(1) : frame;
}

// The ground truth's T_world_cam from a TUM-style sample (translation, quaternion) with the
// folder reader's arithmetic (groundtruth.txt -> T_cam_world -> T_world_cam), so that a bag
// and its folder give the same poses to the last bit.
Pose WorldFromCamera(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) { return Pose(q, t).Inverse().Inverse(); }

class RosbagDataset : public Dataset {
 public:
  explicit RosbagDataset(const DatasetOptions& options) : options_(options), path_(options.path) {
    std::error_code ec;
    if (!fs::is_regular_file(path_, ec)) BBC_THROW() << path_ << ": not a file (expected a ROS 1 bag, .bag)";
    try {
      bag_.open(path_, rosbag::bagmode::Read);
    } catch (const rosbag::BagUnindexedException&) {
      BBC_THROW() << path_ << ": the bag has no index (cut short while it was recorded or copied); "
                  << "'rosbag reindex " << path_ << "' repairs it";
    } catch (const std::exception& e) {
      BBC_THROW() << path_ << ": not a readable ROS 1 bag (" << e.what()
                  << "; a bag cut short while recorded or copied may be repaired with 'rosbag reindex')";
    }
    try {
      Index();
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      BBC_THROW() << path_ << ": cannot read the bag (" << e.what() << "; a truncated or damaged file?)";
    }
  }

  size_t size() const override { return items_.size(); }
  std::string kind() const override { return "rosbag"; }
  size_t skipped() const override { return skipped_; }
  std::string ShapeKey() const override {
    const BagTopics& b = options_.bag;
    return IntrinsicsKey(options_) + "|" + b.image_topic + "|" + b.depth_topic + "|" + b.camera_info_topic;
  }

  std::string FrameId(size_t index) const override {
    BBC_CHECK_LT(index, items_.size());
    return items_[index].image.text;
  }

  Frame Get(size_t index) const override {
    BBC_CHECK_LT(index, items_.size());
    const Item& item = items_[index];
    const std::string source = path_ + ": " + options_.bag.image_topic + " at " + item.image.text;
    Frame frame;
    {
      std::lock_guard<std::mutex> lock(mutex_);  // rosbag::Bag is not thread-safe
      try {
        frame.image = ImageOf(*Read(options_.bag.image_topic, item.image), source);
        if (item.depth) {
          const std::string depth_source = path_ + ": " + options_.bag.depth_topic + " at " + item.depth->text;
          frame.depth = DepthOf(*Read(options_.bag.depth_topic, *item.depth), depth_source);
        }
      } catch (const Error&) {
        throw;
      } catch (const std::exception& e) {
        BBC_THROW() << source << ": cannot read the message (" << e.what() << ")";
      }
    }
    const int w = frame.image.cols, h = frame.image.rows;
    if (auto camera = IntrinsicsOverride(options_, w, h)) {
      frame.camera = *camera;  // user intrinsics: the images are taken as undistorted
    } else {
      if (info_.camera.width() != w || info_.camera.height() != h) {
        BBC_THROW() << source << ": the image is " << w << "x" << h << " but " << options_.bag.camera_info_topic
                    << " describes " << info_.camera.width() << "x" << info_.camera.height() << " (give data.intrinsics for these images)";
      }
      frame.camera = info_.camera;
      UndistortRegistered(frame, info_.distortion);
    }
    frame.T_cam_world = item.T_cam_world;
    frame.timestamp = item.image.time;
    frame.id = item.image.text;
    ValidateFrame(frame, source);
    return frame;
  }

 private:
  struct Message {
    ros::Time bag_time;  // when the bag recorded it (its index)
    ros::Time stamp;     // its header stamp (the frame's time)
    uint32_t seq = 0;
    double time = 0;
    std::string text;
  };
  struct Item {
    Message image;
    std::optional<Message> depth;
    std::optional<Pose> T_cam_world;
  };
  struct CameraInfo {
    PinholeCamera camera;
    std::vector<double> distortion;
    bool found = false;
  };

  // One pass over the bag's index and message headers: the frames, the camera, the ground truth.
  void Index() {
    const BagTopics& b = options_.bag;
    std::map<std::string, std::string> types;  // topic -> message type
    {
      rosbag::View all(bag_);
      for (const rosbag::ConnectionInfo* c : all.getConnections()) types[c->topic] = c->datatype;
    }
    const auto topics_list = [&] {
      std::string list;
      for (const auto& [topic, type] : types) list += (list.empty() ? "" : ", ") + topic + " (" + type + ")";
      return list.empty() ? std::string("none") : list;
    };
    const auto require = [&](const std::string& topic, const char* key, const std::vector<std::string>& allowed,
                             const std::string& hint) {
      const auto it = types.find(topic);
      if (it == types.end()) {
        BBC_THROW() << path_ << ": no topic " << topic << " (data.bag." << key << ")" << hint << "; the bag has "
                    << topics_list();
      }
      if (std::find(allowed.begin(), allowed.end(), it->second) == allowed.end()) {
        std::string names;
        for (const auto& a : allowed) names += (names.empty() ? "" : " or ") + a;
        BBC_THROW() << path_ << ": topic " << topic << " (data.bag." << key << ") carries " << it->second
                    << ", expected " << names;
      }
    };
    require(b.image_topic, "image_topic", {"sensor_msgs/Image"}, "");
    if (!b.depth_topic.empty()) {
      require(b.depth_topic, "depth_topic", {"sensor_msgs/Image"}, " (data.bag.depth_topic=\"\" reads a bag without depth)");
    }
    const bool want_info = options_.intrinsics.empty();
    if (want_info) {
      if (b.camera_info_topic.empty()) {
        BBC_THROW() << path_ << ": no camera: data.bag.camera_info_topic is empty and data.intrinsics is not given";
      }
      require(b.camera_info_topic, "camera_info_topic", {"sensor_msgs/CameraInfo"},
              " for the camera: give its topic, or data.intrinsics = [fx, fy, cx, cy] (bbc slam: --camera camera.yaml)");
    }
    const bool use_pose_topic = !b.pose_topic.empty();
    if (use_pose_topic) {
      require(b.pose_topic, "pose_topic", {"geometry_msgs/PoseStamped", "geometry_msgs/TransformStamped"}, "");
    }
    const bool use_tf = !use_pose_topic && !b.tf_topic.empty() && types.count(b.tf_topic) > 0;
    if (use_tf) require(b.tf_topic, "tf_topic", {"tf2_msgs/TFMessage", "tf/tfMessage"}, "");

    std::vector<std::string> topics = {b.image_topic};
    if (!b.depth_topic.empty()) topics.push_back(b.depth_topic);
    if (want_info) topics.push_back(b.camera_info_topic);
    if (use_pose_topic) topics.push_back(b.pose_topic);
    if (use_tf) topics.push_back(b.tf_topic);

    std::vector<Message> images, depths;
    std::vector<TimedPose> gt;  // T_world_cam
    const std::string world = StripSlash(b.world_frame), camera = StripSlash(b.camera_frame);
    rosbag::View view(bag_, rosbag::TopicQuery(topics));
    for (const rosbag::MessageInstance& m : view) {
      const std::string& topic = m.getTopic();
      if (topic == b.image_topic || topic == b.depth_topic) {
        const bool depth = topic == b.depth_topic;
        const auto image = m.instantiate<sensor_msgs::Image>();
        BBC_CHECK(image != nullptr) << topic << ": not a sensor_msgs/Image";
        Message msg{m.getTime(), image->header.stamp, image->header.seq, StampSeconds(image->header.stamp),
                    StampText(image->header.stamp)};
        // An encoding that Get could not convert is refused at open, before any frame is used.
        const std::string source = path_ + ": " + topic + " at " + msg.text;
        if (depth) {
          CheckDepthEncoding(image->encoding, source);
        } else {
          CheckImageEncoding(image->encoding, source);
        }
        (depth ? depths : images).push_back(msg);
      } else if (want_info && topic == b.camera_info_topic) {
        if (info_.found) continue;
        const auto info = m.instantiate<sensor_msgs::CameraInfo>();
        BBC_CHECK(info != nullptr) << topic << ": not a sensor_msgs/CameraInfo";
        ReadCameraInfo(*info);
      } else if (use_pose_topic && topic == b.pose_topic) {
        if (const auto p = m.instantiate<geometry_msgs::PoseStamped>()) {
          const auto& o = p->pose.orientation;
          const auto& x = p->pose.position;
          gt.push_back({StampSeconds(p->header.stamp), WorldFromCamera({o.w, o.x, o.y, o.z}, {x.x, x.y, x.z})});
        } else if (const auto t = m.instantiate<geometry_msgs::TransformStamped>()) {
          AddTransform(*t, &gt);
        }
      } else if (use_tf && topic == b.tf_topic) {
        const auto tf = m.instantiate<tf2_msgs::TFMessage>();
        if (tf == nullptr) continue;
        for (const geometry_msgs::TransformStamped& t : tf->transforms) {
          if (StripSlash(t.header.frame_id) == world && StripSlash(t.child_frame_id) == camera) AddTransform(t, &gt);
        }
      }
    }
    if (images.empty()) BBC_THROW() << path_ << ": topic " << b.image_topic << " (data.bag.image_topic) has no messages";
    if (want_info && !info_.found) {
      BBC_THROW() << path_ << ": topic " << b.camera_info_topic << " has no messages: give data.intrinsics = [fx, fy, cx, cy]";
    }
    // The frames in time order, as TUM's lists are (a bag is in the order it was recorded).
    const auto by_time = [](const Message& a, const Message& c) { return a.time < c.time; };
    std::stable_sort(images.begin(), images.end(), by_time);
    std::stable_sort(depths.begin(), depths.end(), by_time);
    std::stable_sort(gt.begin(), gt.end(), [](const TimedPose& a, const TimedPose& c) { return a.time < c.time; });

    std::vector<std::pair<size_t, size_t>> matches;
    if (b.depth_topic.empty()) {
      for (size_t i = 0; i < images.size(); ++i) matches.emplace_back(i, 0);
    } else {
      std::vector<double> image_times, depth_times;
      for (const Message& m : images) image_times.push_back(m.time);
      for (const Message& m : depths) depth_times.push_back(m.time);
      matches = AssociateByTime(image_times, depth_times, options_.association_tolerance);
    }
    skipped_ = images.size() - matches.size();
    for (size_t i : SelectSplit(matches.size(), options_)) {
      Item item;
      item.image = images[matches[i].first];
      if (!b.depth_topic.empty()) item.depth = depths[matches[i].second];
      if (auto T_world_cam = InterpolatePose(gt, item.image.time, options_.pose_tolerance)) {
        item.T_cam_world = T_world_cam->Inverse();
      }
      items_.push_back(std::move(item));
    }
  }

  void AddTransform(const geometry_msgs::TransformStamped& t, std::vector<TimedPose>* gt) const {
    const auto& r = t.transform.rotation;
    const auto& x = t.transform.translation;
    const Eigen::Quaterniond q(r.w, r.x, r.y, r.z);
    if (!(std::abs(q.norm() - 1.0) <= 1e-3) || !std::isfinite(x.x + x.y + x.z)) {
      BBC_THROW() << path_ << ": ground truth at " << StampText(t.header.stamp) << ": not a rigid transform (quaternion norm "
                  << q.norm() << ")";
    }
    gt->push_back({StampSeconds(t.header.stamp), WorldFromCamera(q, {x.x, x.y, x.z})});
  }

  void ReadCameraInfo(const sensor_msgs::CameraInfo& info) {
    const std::string where = path_ + ": " + options_.bag.camera_info_topic;
    const auto& K = info.K;
    if (!(K[0] > 0 && K[4] > 0 && K[0] < 1e6 && K[4] < 1e6 && std::isfinite(K[2]) && std::isfinite(K[5]))) {
      BBC_THROW() << where << ": no usable calibration (K = [" << K[0] << ", " << K[1] << ", " << K[2] << "; …; fx "
                  << K[0] << ", fy " << K[4] << "]): give data.intrinsics = [fx, fy, cx, cy]";
    }
    if (info.width == 0 || info.height == 0 || info.width > 16384 || info.height > 16384) {
      BBC_THROW() << where << ": image size " << info.width << "x" << info.height << " is not usable";
    }
    const std::string& model = info.distortion_model;
    const bool any = std::any_of(info.D.begin(), info.D.end(), [](double k) { return k != 0.0; });
    if (any && model != "plumb_bob" && model != "rational_polynomial") {
      BBC_THROW() << where << ": distortion model '" << model << "' is not read (plumb_bob, rational_polynomial); "
                  << "undistort the images or give data.intrinsics for undistorted ones";
    }
    info_.camera = PinholeCamera(K[0], K[4], K[2], K[5], static_cast<int>(info.width), static_cast<int>(info.height));
    if (any) info_.distortion.assign(info.D.begin(), info.D.end());
    info_.found = true;
  }

  sensor_msgs::ImageConstPtr Read(const std::string& topic, const Message& want) const {
    rosbag::View view(bag_, rosbag::TopicQuery(topic), want.bag_time, want.bag_time);
    for (const rosbag::MessageInstance& m : view) {
      auto image = m.instantiate<sensor_msgs::Image>();
      if (image && image->header.stamp == want.stamp && image->header.seq == want.seq) return image;
    }
    BBC_THROW() << path_ << ": " << topic << " at " << want.text << ": the message is gone (was the bag changed?)";
  }

  static EncodedPixels PixelsOf(const sensor_msgs::Image& m) {
    return {m.encoding, static_cast<int>(m.width), static_cast<int>(m.height), m.step, m.data.data(), m.data.size(),
            m.is_bigendian != 0};
  }
  static cv::Mat ImageOf(const sensor_msgs::Image& m, const std::string& source) { return ImageFromEncoding(PixelsOf(m), source); }
  static cv::Mat DepthOf(const sensor_msgs::Image& m, const std::string& source) { return DepthFromEncoding(PixelsOf(m), source); }

  DatasetOptions options_;
  std::string path_;
  mutable std::mutex mutex_;
  mutable rosbag::Bag bag_;
  CameraInfo info_;
  std::vector<Item> items_;
  size_t skipped_ = 0;
};

sensor_msgs::Image ImageMessage(const cv::Mat& image, const ros::Time& stamp, uint32_t seq, const std::string& frame) {
  sensor_msgs::Image m;
  m.header.stamp = stamp;
  m.header.seq = seq;
  m.header.frame_id = frame;
  m.height = static_cast<uint32_t>(image.rows);
  m.width = static_cast<uint32_t>(image.cols);
  cv::Mat packed;
  if (image.type() == CV_8UC3) {
    m.encoding = "rgb8";
    cv::cvtColor(image, packed, cv::COLOR_BGR2RGB);
  } else if (image.type() == CV_8UC1) {
    m.encoding = "mono8";
    packed = image.clone();
  } else {
    BBC_CHECK_EQ(image.type(), CV_32FC1);
    m.encoding = "32FC1";
    packed = image.clone();
    // TUM's bags: NaN where there is no depth.
    packed.forEach<float>([](float& d, const int*) {
      if (d == 0.0f) d = std::numeric_limits<float>::quiet_NaN();
    });
  }
  m.step = static_cast<uint32_t>(packed.cols * packed.elemSize());
  m.data.assign(packed.data, packed.data + packed.total() * packed.elemSize());
  return m;
}

}  // namespace

bool RosbagSupported() { return true; }

std::unique_ptr<Dataset> OpenRosbag(const DatasetOptions& options) { return std::make_unique<RosbagDataset>(options); }

void WriteTumBag(const std::string& folder, const std::string& bag_path, const std::string& compression) {
  rosbag::compression::CompressionType type = rosbag::compression::Uncompressed;
  if (compression == "bz2") {
    type = rosbag::compression::BZ2;
  } else if (compression == "lz4") {
    type = rosbag::compression::LZ4;
  } else if (compression != "none") {
    BBC_THROW() << "bag compression '" << compression << "': use none, bz2 or lz4";
  }
  const std::optional<FreiburgCamera> freiburg = FreiburgCameraOf(folder);
  if (!freiburg) BBC_THROW() << folder << ": no freiburg1/2/3 in the folder name, so the camera for camera_info is unknown";
  const std::vector<TumListEntry> rgb = ReadTumList(folder + "/rgb.txt");
  const std::vector<TumListEntry> depth = ReadTumList(folder + "/depth.txt");
  // groundtruth.txt as written (not ReadTumTrajectory, which inverts the pose and turns the
  // stamp into a double): the bag carries the very stamp and numbers the folder reader parses.
  struct Sample {
    ros::Time stamp;
    Eigen::Vector3d t;
    Eigen::Quaterniond q;
  };
  std::vector<Sample> gt;
  if (fs::exists(folder + "/groundtruth.txt")) {
    std::ifstream in(folder + "/groundtruth.txt");
    std::string line;
    for (int number = 1; std::getline(in, line); ++number) {
      std::istringstream s(line);
      std::string stamp;
      double v[7];
      if (!(s >> stamp) || stamp[0] == '#') continue;
      for (double& x : v) {
        if (!(s >> x)) BBC_THROW() << folder << "/groundtruth.txt:" << number << ": expected 'timestamp tx ty tz qx qy qz qw'";
      }
      gt.push_back({ParseStamp(stamp, folder + "/groundtruth.txt:" + std::to_string(number)), {v[0], v[1], v[2]},
                    Eigen::Quaterniond(v[6], v[3], v[4], v[5])});
    }
  }
  // Every message in time order: 0 colour (+ camera_info), 1 depth, 2 ground truth.
  std::vector<std::tuple<ros::Time, int, size_t>> order;
  for (size_t i = 0; i < rgb.size(); ++i) order.emplace_back(ParseStamp(rgb[i].stamp, folder + "/rgb.txt"), 0, i);
  for (size_t i = 0; i < depth.size(); ++i) order.emplace_back(ParseStamp(depth[i].stamp, folder + "/depth.txt"), 1, i);
  for (size_t i = 0; i < gt.size(); ++i) order.emplace_back(gt[i].stamp, 2, i);
  std::stable_sort(order.begin(), order.end(),
                   [](const auto& a, const auto& b) { return std::get<0>(a) < std::get<0>(b); });

  const std::string partial = bag_path + ".partial-" + UniqueSuffix();
  try {
    rosbag::Bag bag;
    bag.open(partial, rosbag::bagmode::Write);
    bag.setCompression(type);
    const BagTopics topics;  // TUM's layout: the defaults
    uint32_t seq[3] = {0, 0, 0};
    for (const auto& [stamp, what, i] : order) {
      if (what == 0) {
        const cv::Mat image = ReadImage(folder + "/" + rgb[i].file, -1);
        bag.write(topics.image_topic, stamp, ImageMessage(image, stamp, seq[0], "/openni_rgb_optical_frame"));
        sensor_msgs::CameraInfo info;
        info.header.stamp = stamp;
        info.header.seq = seq[0]++;
        info.header.frame_id = "/openni_rgb_optical_frame";
        const PinholeCamera c = (image.cols == 640 && image.rows == 480) ? freiburg->camera : freiburg->camera.Resized(image.cols, image.rows);
        info.width = static_cast<uint32_t>(image.cols);
        info.height = static_cast<uint32_t>(image.rows);
        info.distortion_model = "plumb_bob";
        info.D = freiburg->distortion.empty() ? std::vector<double>(5, 0.0) : freiburg->distortion;
        info.K = {c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1};
        info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        info.P = {c.fx(), 0, c.cx(), 0, 0, c.fy(), c.cy(), 0, 0, 0, 1, 0};
        bag.write(topics.camera_info_topic, stamp, info);
      } else if (what == 1) {
        const cv::Mat d = ReadDepthPng(folder + "/" + depth[i].file, kTumDepthScale);
        bag.write(topics.depth_topic, stamp, ImageMessage(d, stamp, seq[1]++, "/openni_depth_optical_frame"));
      } else {
        tf2_msgs::TFMessage tf;
        geometry_msgs::TransformStamped t;
        t.header.stamp = stamp;
        t.header.seq = seq[2]++;
        t.header.frame_id = topics.world_frame;
        t.child_frame_id = topics.camera_frame;
        t.transform.translation.x = gt[i].t.x();
        t.transform.translation.y = gt[i].t.y();
        t.transform.translation.z = gt[i].t.z();
        t.transform.rotation.x = gt[i].q.x();
        t.transform.rotation.y = gt[i].q.y();
        t.transform.rotation.z = gt[i].q.z();
        t.transform.rotation.w = gt[i].q.w();
        tf.transforms.push_back(t);
        bag.write(topics.tf_topic, stamp, tf);
      }
    }
    bag.close();
    std::error_code ec;
    fs::rename(partial, bag_path, ec);
    if (ec) BBC_THROW() << bag_path << ": cannot move the written bag into place (" << ec.message() << ")";
  } catch (...) {
    std::error_code ec;
    fs::remove(partial, ec);
    throw;
  }
}

#else  // !BBC_HAVE_ROSBAG

namespace {
[[noreturn]] void NoRos(const std::string& what) {
  BBC_THROW() << what << ": this build reads no ROS bags (the ROS packages were not found when it was configured: "
              << "install librosbag-storage-dev libsensor-msgs-dev libtf2-msgs-dev libgeometry-msgs-dev, configure again)";
}
}  // namespace

bool RosbagSupported() { return false; }
std::unique_ptr<Dataset> OpenRosbag(const DatasetOptions& options) { NoRos(options.path); }
void WriteTumBag(const std::string&, const std::string& bag_path, const std::string&) { NoRos(bag_path); }

#endif  // BBC_HAVE_ROSBAG

namespace synth {

void WriteRosbag(const SynthOptions& options, const std::string& folder, ProgressBar& progress) {
  if (!RosbagSupported()) {
    BBC_THROW() << "--format rosbag: this build writes no ROS bags (the ROS packages were not found when it was configured)";
  }
  // The TUM folders first (inside the output, which is ours), then each as a bag.
  const std::string folders = folder + "/.tum-folders";
  WriteTum(options, folders, progress);
  std::vector<fs::path> sequences;
  for (const auto& entry : fs::directory_iterator(folders)) sequences.push_back(entry.path());
  std::sort(sequences.begin(), sequences.end());
  for (const fs::path& sequence : sequences) {
    const std::string name = sequence.filename().string();
    WriteTumBag(sequence.string(), folder + "/" + name + ".bag", "lz4");
    fs::rename(sequence / "mesh.ply", fs::path(folder) / (name + ".mesh.ply"));
  }
  fs::remove_all(folders);
}

}  // namespace synth

}  // namespace bbc
