// bbc_ros end to end: a rosmaster on the loopback, the node with the tiny (untrained) model,
// and this test as the host SLAM publishing keyframes of a synthetic TUM sequence (image,
// ground-truth pose, map points from the ground-truth depth). Every wait is for progress (a
// subscriber connected, a message counted, the node's exit); the only clock is a safety bound
// far above any machine's need, and no verdict depends on it.

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <geometry_msgs/PoseStamped.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Empty.h>
#include <std_msgs/Int32.h>
#include <std_msgs/String.h>

#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>

#include "data/dataset.h"
#include "data/synth_dataset.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

int FreePort() {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  bind(s, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  socklen_t n = sizeof(a);
  getsockname(s, reinterpret_cast<sockaddr*>(&a), &n);
  const int port = ntohs(a.sin_port);
  close(s);
  return port;
}

pid_t Spawn(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

void Stop(pid_t pid) {
  if (pid <= 0) return;
  kill(-pid, SIGINT);
  int status = 0;
  for (int i = 0; i < 200 && waitpid(pid, &status, WNOHANG) == 0; ++i) usleep(50000);
  kill(-pid, SIGKILL);
  waitpid(pid, &status, 0);
}

bool Running(pid_t pid) {
  int status = 0;
  return waitpid(pid, &status, WNOHANG) == 0;
}

// Spins until `done` or `pid` exits; the bound only keeps a broken build from hanging CI.
bool WaitFor(const std::function<bool()>& done, pid_t pid) {
  for (int i = 0; i < 6000; ++i) {  // 10 minutes at most
    ros::spinOnce();
    if (done()) return true;
    if (pid > 0 && !Running(pid)) return done();
    usleep(100000);
  }
  return done();
}

sensor_msgs::PointCloud2 Points(const Frame& f, const ros::Time& stamp, int frame) {
  sensor_msgs::PointCloud2 cloud;
  cloud.header.stamp = stamp;
  const char* names[] = {"x", "y", "z", "u", "v", "id"};
  for (int i = 0; i < 6; ++i) {
    sensor_msgs::PointField field;
    field.name = names[i];
    field.offset = 4 * i;
    field.datatype = i == 5 ? sensor_msgs::PointField::UINT32 : sensor_msgs::PointField::FLOAT32;
    field.count = 1;
    cloud.fields.push_back(field);
  }
  cloud.point_step = 24;
  cloud.height = 1;
  const Pose T_world_cam = f.T_cam_world->Inverse();
  for (int y = 4; y < f.depth.rows; y += 6) {
    for (int x = 4; x < f.depth.cols; x += 6) {
      const float d = f.depth.at<float>(y, x);
      if (!(d > 0)) continue;
      const Eigen::Vector3d p = T_world_cam * (d * Eigen::Vector3d((x - f.camera.cx()) / f.camera.fx(),
                                                                   (y - f.camera.cy()) / f.camera.fy(), 1.0));
      const float v[5] = {float(p.x()), float(p.y()), float(p.z()), float(x), float(y)};
      const uint32_t id = static_cast<uint32_t>(frame * 100000 + y * 1000 + x);
      const size_t at = cloud.data.size();
      cloud.data.resize(at + 24);
      std::memcpy(cloud.data.data() + at, v, 20);
      std::memcpy(cloud.data.data() + at + 20, &id, 4);
      ++cloud.width;
    }
  }
  cloud.row_step = cloud.point_step * cloud.width;
  return cloud;
}

TEST(BbcRos, PublishesADepthForEveryKeyframeAHostSends) {
  const std::string dir = testing_support::FreshDir("bbc_ros_test", true);
  // The sequence and an exported tiny model.
  synth::SynthOptions world;
  world.scenes = 1;
  world.frames = 24;
  world.format_scale = 0.5;
  synth::WriteSynthFormat("tum", world, dir + "/seq", true);
  ASSERT_EQ(std::system((std::string(BBC_BINARY_DIR) + "/tools/bbc --quiet export --config " + BBC_SOURCE_DIR +
                         "/configs/tiny.yaml --format onnx --out " + dir + "/model > " + dir + "/export.log 2>&1")
                            .c_str()),
            0);
  DatasetOptions data;
  data.kind = "tum";
  data.path = dir + "/seq/rgbd_dataset_freiburg3_synth_0000";
  const auto sequence = OpenDataset(data);

  const std::string master = "http://127.0.0.1:" + std::to_string(FreePort());
  setenv("ROS_MASTER_URI", master.c_str(), 1);
  setenv("ROS_IP", "127.0.0.1", 1);
  setenv("ROS_HOME", dir.c_str(), 1);
  setenv("ROS_LOG_DIR", dir.c_str(), 1);
  const pid_t rosmaster = Spawn({BBC_ROSMASTER, "--core", "-p", master.substr(master.rfind(':') + 1)}, dir + "/master.log");
  std::map<std::string, std::string> remappings = {{"__master", master}, {"__ip", "127.0.0.1"}};
  ros::init(remappings, "bbc_ros_test_host", ros::init_options::NoSigintHandler | ros::init_options::NoRosout);
  ASSERT_TRUE(WaitFor([] { return ros::master::check(); }, rosmaster)) << "rosmaster did not start (" << dir << "/master.log)";

  const Frame first = sequence->Get(0);
  const PinholeCamera& K = first.camera;
  const pid_t node = Spawn({BBC_ROS_NODE, "__master:=" + master, "__ip:=127.0.0.1", "_model:=" + dir + "/model/model.onnx",
                            "_fx:=" + std::to_string(K.fx()), "_fy:=" + std::to_string(K.fy()),
                            "_cx:=" + std::to_string(K.cx()), "_cy:=" + std::to_string(K.cy()),
                            "_width:=" + std::to_string(K.width()), "_height:=" + std::to_string(K.height()),
                            "_min_confidence:=0.0"},
                           dir + "/node.log");
  {
    ros::NodeHandle nh;
    ros::Publisher image = nh.advertise<sensor_msgs::Image>("keyframe/image", 64);
    ros::Publisher pose = nh.advertise<geometry_msgs::PoseStamped>("keyframe/pose", 64);
    ros::Publisher points = nh.advertise<sensor_msgs::PointCloud2>("keyframe/points", 64);
    ros::Publisher finish = nh.advertise<std_msgs::Empty>("bbc_ros/finish", 1);
    ros::Publisher save = nh.advertise<std_msgs::String>("bbc_ros/save_mesh", 1);
    std::atomic<int> depths{0}, confidences{0}, maps{0}, received{0};
    std::string saved;
    bool sized = true;
    ros::Subscriber d = nh.subscribe<sensor_msgs::Image>("bbc_ros/depth", 64, [&](const sensor_msgs::ImageConstPtr& m) {
      ++depths;
      sized = sized && m->encoding == "32FC1" && int(m->width) == K.width() && int(m->height) == K.height();
    });
    ros::Subscriber c = nh.subscribe<sensor_msgs::Image>("bbc_ros/confidence", 64, [&](const sensor_msgs::ImageConstPtr&) { ++confidences; });
    ros::Subscriber m = nh.subscribe<sensor_msgs::PointCloud2>("bbc_ros/map", 4, [&](const sensor_msgs::PointCloud2ConstPtr& cloud) {
      if (cloud->width > 0) ++maps;
    });
    ros::Subscriber r = nh.subscribe<std_msgs::Int32>("bbc_ros/received", 64, [&](const std_msgs::Int32ConstPtr& n) { received = n->data; });
    ros::Subscriber s = nh.subscribe<std_msgs::String>("bbc_ros/mesh_saved", 4, [&](const std_msgs::StringConstPtr& a) { saved = a->data; });
    ASSERT_TRUE(WaitFor([&] {
      return image.getNumSubscribers() > 0 && pose.getNumSubscribers() > 0 && points.getNumSubscribers() > 0 &&
             finish.getNumSubscribers() > 0 && save.getNumSubscribers() > 0 && d.getNumPublishers() > 0;
    }, node)) << "the node did not come up (" << dir << "/node.log)";

    int sent = 0;
    for (size_t i = 0; i < sequence->size(); i += 3) {
      const Frame f = sequence->Get(i);
      const ros::Time stamp(f.timestamp);
      sensor_msgs::Image im;
      im.header.stamp = stamp;
      im.header.frame_id = "camera";
      im.width = f.image.cols;
      im.height = f.image.rows;
      im.encoding = "bgr8";
      im.step = f.image.cols * 3;
      im.data.assign(f.image.data, f.image.data + f.image.total() * 3);
      geometry_msgs::PoseStamped p;
      p.header.stamp = stamp;
      const Pose T_world_cam = f.T_cam_world->Inverse();
      p.pose.position.x = T_world_cam.translation().x();
      p.pose.position.y = T_world_cam.translation().y();
      p.pose.position.z = T_world_cam.translation().z();
      p.pose.orientation.w = T_world_cam.rotation().w();
      p.pose.orientation.x = T_world_cam.rotation().x();
      p.pose.orientation.y = T_world_cam.rotation().y();
      p.pose.orientation.z = T_world_cam.rotation().z();
      points.publish(Points(f, stamp, sent));
      pose.publish(p);
      image.publish(im);
      ++sent;
    }
    // Finish once the node has every keyframe (topics are ordered each on its own only).
    ASSERT_TRUE(WaitFor([&] { return received.load() == sent; }, node)) << received << " of " << sent;
    finish.publish(std_msgs::Empty());
    EXPECT_TRUE(WaitFor([&] { return depths.load() >= sent; }, node)) << depths << " of " << sent << " (" << dir << "/node.log)";
    EXPECT_EQ(depths.load(), sent);
    EXPECT_EQ(confidences.load(), sent);
    EXPECT_TRUE(sized);
    EXPECT_TRUE(WaitFor([&] { return maps.load() > 0; }, node));
    std_msgs::String path;
    path.data = dir + "/mesh.ply";
    save.publish(path);
    EXPECT_TRUE(WaitFor([&] { return !saved.empty(); }, node));
    EXPECT_EQ(saved, dir + "/mesh.ply");
    EXPECT_TRUE(std::filesystem::file_size(dir + "/mesh.ply") > 1000);
  }
  Stop(node);
  ros::shutdown();
  Stop(rosmaster);
}

}  // namespace
}  // namespace bbc
