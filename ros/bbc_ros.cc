// bbc_ros: bbc::DenseMapper (plugin/dense_mapper.h) as a ROS 1 node for a host SLAM that
// publishes its keyframes (docs/ros.md). Inputs, matched by header stamp:
//   keyframe/image   sensor_msgs/Image (mono8, rgb8, bgr8) of the host's camera
//   keyframe/pose    geometry_msgs/PoseStamped: the camera's pose in the world (T_world_cam)
//   keyframe/points  sensor_msgs/PointCloud2: the keyframe's map points, fields x y z (world,
//                    metres), u v (pixel in the image) and id (the host's point id), any of
//                    float32 / float64 / int32 / uint32
//   camera_info      sensor_msgs/CameraInfo (when the ~fx … ~height parameters are not given)
//   ~save_mesh       std_msgs/String: a path; the fused mesh is written there (PLY), and
//                    ~mesh_saved answers with the path, or "error: …"
//   ~finish          std_msgs/Empty: every keyframe finalized (global BA when ~global_ba)
// Outputs, one per final keyframe (paper Eq. (4)-(6) fitted, after the window's optimization):
//   ~depth           sensor_msgs/Image 32FC1 metres (0 = not confident), the keyframe's stamp;
//                    at the host camera's size unless ~network_resolution
//   ~confidence      sensor_msgs/Image 32FC1, the network's confidence map (network size)
//   ~received        std_msgs/Int32: keyframes whose three messages arrived so far (a host
//                    that sends ~finish after its last keyframe waits for this count)
//   ~map             sensor_msgs/PointCloud2 (x y z float32) of the fused TSDF surface's
//                    vertices, after each batch of final keyframes
// Parameters: ~model (an exported model; bbc_ros.launch gives the released one), ~fx ~fy ~cx ~cy ~width ~height,
// ~global_ba (true), ~network_resolution (false), ~min_confidence (the mapper's default).

#include <ros/ros.h>
#include <geometry_msgs/PoseStamped.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Empty.h>
#include <std_msgs/Int32.h>
#include <std_msgs/String.h>

#include <opencv2/imgproc.hpp>

#include <cstring>
#include <map>
#include <memory>
#include <optional>

#include "common/image_encoding.h"
#include "fusion/fusion.h"
#include "plugin/dense_mapper.h"
#include "runtime/model.h"

namespace {

// One field of a PointCloud2 point as a double.
double FieldValue(const uint8_t* point, const sensor_msgs::PointField& f) {
  const uint8_t* p = point + f.offset;
  switch (f.datatype) {
    case sensor_msgs::PointField::FLOAT32: { float v; std::memcpy(&v, p, 4); return v; }
    case sensor_msgs::PointField::FLOAT64: { double v; std::memcpy(&v, p, 8); return v; }
    case sensor_msgs::PointField::INT32: { int32_t v; std::memcpy(&v, p, 4); return v; }
    case sensor_msgs::PointField::UINT32: { uint32_t v; std::memcpy(&v, p, 4); return v; }
    default: throw std::runtime_error("point field '" + f.name + "': datatype " + std::to_string(f.datatype) +
                                      " is not read (float32, float64, int32, uint32)");
  }
}

cv::Mat ImageOf(const sensor_msgs::Image& m) {
  return bbc::ImageFromEncoding({m.encoding, static_cast<int>(m.width), static_cast<int>(m.height), m.step, m.data.data(),
                                 m.data.size(), m.is_bigendian != 0},
                                "keyframe/image");
}

sensor_msgs::Image FloatImage(const cv::Mat& m, const std_msgs::Header& header) {
  sensor_msgs::Image out;
  out.header = header;
  out.height = static_cast<uint32_t>(m.rows);
  out.width = static_cast<uint32_t>(m.cols);
  out.encoding = "32FC1";
  out.step = static_cast<uint32_t>(m.cols * sizeof(float));
  cv::Mat c = m.isContinuous() ? m : m.clone();
  out.data.assign(c.data, c.data + c.total() * sizeof(float));
  return out;
}

class Node {
 public:
  Node() : nh_(), pn_("~") {
    if (!pn_.getParam("model", model_path_)) {
      throw std::runtime_error("~model is not set: give an exported model (model.onnx, e.g. the released "
                               "models/bbcnet_randomized.onnx; the launch file sets it)");
    }
    pn_.param("global_ba", global_ba_, true);
    pn_.param("network_resolution", network_resolution_, false);
    pn_.param("min_confidence", min_confidence_, -1.0);
    model_ = std::make_unique<bbc::Model>(bbc::Model::Open(model_path_));
    double fx = 0, fy = 0, cx = 0, cy = 0;
    int width = 0, height = 0;
    if (pn_.getParam("fx", fx) && pn_.getParam("fy", fy) && pn_.getParam("cx", cx) && pn_.getParam("cy", cy) &&
        pn_.getParam("width", width) && pn_.getParam("height", height)) {
      Start(bbc::PinholeCamera(fx, fy, cx, cy, width, height));
    } else {
      info_sub_ = nh_.subscribe("camera_info", 1, &Node::OnCameraInfo, this);
    }
    depth_pub_ = pn_.advertise<sensor_msgs::Image>("depth", 64);
    confidence_pub_ = pn_.advertise<sensor_msgs::Image>("confidence", 64);
    map_pub_ = pn_.advertise<sensor_msgs::PointCloud2>("map", 1, /*latch=*/true);
    mesh_pub_ = pn_.advertise<std_msgs::String>("mesh_saved", 4);
    received_pub_ = pn_.advertise<std_msgs::Int32>("received", 64, /*latch=*/true);
    image_sub_ = nh_.subscribe("keyframe/image", 64, &Node::OnImage, this);
    pose_sub_ = nh_.subscribe("keyframe/pose", 64, &Node::OnPose, this);
    points_sub_ = nh_.subscribe("keyframe/points", 64, &Node::OnPoints, this);
    mesh_sub_ = pn_.subscribe("save_mesh", 4, &Node::OnSaveMesh, this);
    finish_sub_ = pn_.subscribe("finish", 1, &Node::OnFinish, this);
    // The mapper's fits run when the network's bases arrive: collect them often.
    timer_ = nh_.createTimer(ros::Duration(0.02), [this](const ros::TimerEvent&) { Collect(false); });
    ROS_INFO("bbc_ros: model %s, waiting for keyframes", model_path_.c_str());
  }

 private:
  struct Pending {
    sensor_msgs::ImageConstPtr image;
    geometry_msgs::PoseStampedConstPtr pose;
    sensor_msgs::PointCloud2ConstPtr points;
  };

  void Start(const bbc::PinholeCamera& camera) {
    bbc::DenseMapperOptions options;  // configs/slam.yaml's values
    options.camera_resolution_depth = !network_resolution_;
    if (min_confidence_ >= 0) options.optimizer.min_confidence = min_confidence_;
    bbc::DenseMapper::Callbacks callbacks;
    callbacks.on_final = [this](const bbc::FinalKeyframe& kf) { Publish(kf); };
    mapper_ = std::make_unique<bbc::DenseMapper>(options, bbc::HostCamera(camera), *model_, callbacks);
    ROS_INFO("bbc_ros: camera %dx%d fx %.1f", camera.width(), camera.height(), camera.fx());
  }

  void OnCameraInfo(const sensor_msgs::CameraInfoConstPtr& info) {
    if (mapper_) return;
    Start(bbc::PinholeCamera(info->K[0], info->K[4], info->K[2], info->K[5], static_cast<int>(info->width),
                             static_cast<int>(info->height)));
    info_sub_.shutdown();
  }
  void OnImage(const sensor_msgs::ImageConstPtr& m) { pending_[m->header.stamp].image = m; Try(m->header.stamp); }
  void OnPose(const geometry_msgs::PoseStampedConstPtr& m) { pending_[m->header.stamp].pose = m; Try(m->header.stamp); }
  void OnPoints(const sensor_msgs::PointCloud2ConstPtr& m) { pending_[m->header.stamp].points = m; Try(m->header.stamp); }

  // A keyframe whose three messages are in: to the mapper.
  void Try(const ros::Time& stamp) {
    const Pending& p = pending_[stamp];
    if (!p.image || !p.pose || !p.points) return;
    if (!mapper_) {
      ROS_WARN_THROTTLE(5, "bbc_ros: a keyframe before the camera (camera_info or ~fx … ~height): dropped");
      pending_.erase(stamp);
      return;
    }
    try {
      bbc::HostKeyframe kf;
      kf.id = next_id_;
      kf.image = ImageOf(*p.image);
      const auto& q = p.pose->pose.orientation;
      const auto& t = p.pose->pose.position;
      kf.pose = bbc::Pose(Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized(), Eigen::Vector3d(t.x, t.y, t.z)).Inverse();
      kf.observations = Observations(*p.points);
      ++next_id_;  // ids increase also past a refused keyframe
      if (mapper_->AddKeyframe(kf)) {
        headers_[kf.id] = p.image->header;  // until its depth is published
      } else {
        ROS_WARN("bbc_ros: keyframe at %u.%09u: too few usable map points (no dense depth)", stamp.sec, stamp.nsec);
      }
    } catch (const std::exception& e) {
      ROS_ERROR("bbc_ros: keyframe at %u.%09u refused: %s", stamp.sec, stamp.nsec, e.what());
    }
    // Messages older than this keyframe will not complete any more.
    pending_.erase(pending_.begin(), pending_.upper_bound(stamp));
    std_msgs::Int32 received;
    received.data = ++received_;
    received_pub_.publish(received);
    Collect(false);
  }

  std::vector<bbc::HostObservation> Observations(const sensor_msgs::PointCloud2& cloud) const {
    std::map<std::string, const sensor_msgs::PointField*> fields;
    for (const auto& f : cloud.fields) fields[f.name] = &f;
    for (const char* name : {"x", "y", "z", "u", "v", "id"}) {
      if (!fields.count(name)) throw std::runtime_error(std::string("keyframe/points: no field '") + name + "' (x y z u v id)");
    }
    if (cloud.data.size() < static_cast<size_t>(cloud.row_step) * cloud.height) {
      throw std::runtime_error("keyframe/points: data shorter than height x row_step");
    }
    std::vector<bbc::HostObservation> out;
    for (uint32_t r = 0; r < cloud.height; ++r) {
      for (uint32_t c = 0; c < cloud.width; ++c) {
        const uint8_t* p = cloud.data.data() + r * cloud.row_step + c * cloud.point_step;
        bbc::HostObservation o;
        o.position = {FieldValue(p, *fields["x"]), FieldValue(p, *fields["y"]), FieldValue(p, *fields["z"])};
        o.pixel = {FieldValue(p, *fields["u"]), FieldValue(p, *fields["v"])};
        o.point_id = static_cast<int64_t>(FieldValue(p, *fields["id"]));
        out.push_back(o);
      }
    }
    return out;
  }

  void Collect(bool finish) {
    if (!mapper_) return;
    try {
      if (finish) {
        mapper_->Finish(global_ba_);
      } else {
        mapper_->Process();
      }
    } catch (const bbc::KeyframeDropped& e) {
      ROS_WARN("bbc_ros: %s", e.what());
    } catch (const std::exception& e) {
      ROS_ERROR("bbc_ros: %s", e.what());
    }
    if (published_since_map_ > 0) PublishMap();
  }

  void Publish(const bbc::FinalKeyframe& kf) {
    std_msgs::Header header = headers_.count(kf.id) ? headers_[kf.id] : std_msgs::Header();
    headers_.erase(kf.id);
    depth_pub_.publish(FloatImage(kf.camera_depth.empty() ? kf.depth : kf.camera_depth, header));
    if (kf.bases != nullptr && kf.bases->has_confidence()) confidence_pub_.publish(FloatImage(kf.bases->confidence, header));
    ++published_since_map_;
  }

  void PublishMap() {
    published_since_map_ = 0;
    const bbc::Mesh mesh = mapper_->ExtractMesh();
    sensor_msgs::PointCloud2 cloud;
    cloud.header.stamp = ros::Time::now();
    cloud.header.frame_id = "world";
    cloud.height = 1;
    cloud.width = static_cast<uint32_t>(mesh.vertices.size());
    for (const char* name : {"x", "y", "z"}) {
      sensor_msgs::PointField f;
      f.name = name;
      f.offset = static_cast<uint32_t>(4 * cloud.fields.size());
      f.datatype = sensor_msgs::PointField::FLOAT32;
      f.count = 1;
      cloud.fields.push_back(f);
    }
    cloud.point_step = 12;
    cloud.row_step = 12 * cloud.width;
    cloud.is_dense = true;
    cloud.data.resize(cloud.row_step);
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
      const float xyz[3] = {static_cast<float>(mesh.vertices[i].x()), static_cast<float>(mesh.vertices[i].y()),
                            static_cast<float>(mesh.vertices[i].z())};
      std::memcpy(cloud.data.data() + 12 * i, xyz, 12);
    }
    map_pub_.publish(cloud);
  }

  void OnSaveMesh(const std_msgs::StringConstPtr& path) {
    std_msgs::String answer;
    try {
      if (!mapper_) throw std::runtime_error("no camera yet, so no map");
      bbc::WriteMesh(path->data, mapper_->ExtractMesh());
      answer.data = path->data;
    } catch (const std::exception& e) {
      answer.data = std::string("error: ") + e.what();
      ROS_ERROR("bbc_ros: save_mesh %s: %s", path->data.c_str(), e.what());
    }
    mesh_pub_.publish(answer);
  }

  void OnFinish(const std_msgs::EmptyConstPtr&) {
    Collect(true);
    ROS_INFO("bbc_ros: finished (%d keyframes final)", mapper_ ? mapper_->stats().finalized : 0);
  }

  ros::NodeHandle nh_, pn_;
  std::string model_path_;
  bool global_ba_ = true, network_resolution_ = false;
  double min_confidence_ = -1;
  std::unique_ptr<bbc::Model> model_;
  std::unique_ptr<bbc::DenseMapper> mapper_;
  std::map<ros::Time, Pending> pending_;
  std::map<int64_t, std_msgs::Header> headers_;
  int64_t next_id_ = 0;
  int published_since_map_ = 0;
  int received_ = 0;
  ros::Publisher depth_pub_, confidence_pub_, map_pub_, mesh_pub_, received_pub_;
  ros::Subscriber info_sub_, image_sub_, pose_sub_, points_sub_, mesh_sub_, finish_sub_;
  ros::Timer timer_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "bbc_ros");
  try {
    Node node;
    ros::spin();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bbc_ros: %s\n", e.what());
    return 1;
  }
  return 0;
}
