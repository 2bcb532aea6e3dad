#include "data/native.h"

#include <filesystem>

#include "common/check.h"
#include "common/file_util.h"
#include "common/json_io.h"
#include "imageio/image_io.h"

namespace bbc {
namespace {

class NativeDataset : public Dataset {
 public:
  explicit NativeDataset(const DatasetOptions& options) : root_(options.path) {
    const std::string meta_path = root_ + "/dataset.json";
    const Json meta = ReadJsonFile(meta_path);
    if (!meta.is_object() || !meta.contains("format") || meta["format"] != "bbc-synth-native") {
      BBC_THROW() << meta_path << ": not a bbc-synth-native dataset";
    }
    if (!meta.contains("depth_scale") || !meta["depth_scale"].is_number() ||
        !(meta["depth_scale"].get<double>() > 0)) {
      BBC_THROW() << meta_path << ": missing or bad depth_scale";
    }
    depth_scale_ = meta["depth_scale"].get<double>();
    if (!meta.contains("scenes") || !meta["scenes"].is_array()) {
      BBC_THROW() << meta_path << ": missing scene list";
    }
    std::vector<Item> all;
    for (const Json& name : meta["scenes"]) {
      Scene scene;
      // A scene is a folder next to dataset.json.
      if (!name.is_string() || name.get<std::string>().empty() || name.get<std::string>().find('/') != std::string::npos ||
          name.get<std::string>() == "." || name.get<std::string>() == "..") {
        BBC_THROW() << meta_path << ": scene names must be folder names, got " << name.dump();
      }
      scene.name = name.get<std::string>();
      const std::string dir = root_ + "/" + scene.name;
      scene.camera = PinholeCamera::FromString(ReadFile(dir + "/intrinsics.txt"), dir + "/intrinsics.txt");
      scene.poses = ReadTumTrajectory(dir + "/poses.txt");
      // One image and one depth map per pose line: a missing file is named (not blamed on
      // poses.txt), and a shorter poses.txt would drop frames without a word.
      std::error_code ec;
      char last[32];
      std::snprintf(last, sizeof(last), "%06zu.png", scene.poses.empty() ? 0 : scene.poses.size() - 1);
      for (size_t f = 0; f < scene.poses.size(); ++f) {
        char file[32];
        std::snprintf(file, sizeof(file), "%06zu.png", f);
        for (const char* sub : {"rgb", "depth"}) {
          const std::string path = dir + "/" + sub + "/" + file;
          if (!std::filesystem::is_regular_file(path, ec)) {
            BBC_THROW() << path << ": missing (poses.txt has " << scene.poses.size() << " frames, so rgb/ and depth/ hold "
                        << "000000.png to " << last << ")";
          }
        }
      }
      for (const char* sub : {"rgb", "depth"}) {
        size_t images = 0;
        for (const auto& e : std::filesystem::directory_iterator(dir + "/" + sub, ec)) images += e.path().extension() == ".png";
        if (images != scene.poses.size()) {
          BBC_THROW() << dir << "/poses.txt: " << scene.poses.size() << " poses for " << images << " images in " << sub
                      << "/ (one pose line per frame)";
        }
      }
      scenes_.push_back(scene);
      for (size_t f = 0; f < scene.poses.size(); ++f) all.push_back({scenes_.size() - 1, f});
    }
    for (size_t i : SelectSplit(all.size(), options)) items_.push_back(all[i]);
  }

  size_t size() const override { return items_.size(); }
  std::string kind() const override { return "native"; }

  std::string FrameId(size_t index) const override {
    BBC_CHECK_LT(index, items_.size());
    char name[16];
    std::snprintf(name, sizeof(name), "%06zu", items_[index].frame);
    return scenes_[items_[index].scene].name + "/" + name;
  }

  Frame Get(size_t index) const override {
    BBC_CHECK_LT(index, items_.size());
    const Item& item = items_[index];
    const Scene& scene = scenes_[item.scene];
    char name[16];
    std::snprintf(name, sizeof(name), "%06zu.png", item.frame);
    const std::string dir = root_ + "/" + scene.name;
    Frame frame;
    frame.image = ReadImage(dir + "/rgb/" + name, -1);
    frame.depth = ReadDepthPng(dir + "/depth/" + name, depth_scale_);
    frame.camera = scene.camera;
    frame.T_cam_world = scene.poses[item.frame].T_cam_world;
    frame.timestamp = scene.poses[item.frame].timestamp;
    frame.id = FrameId(index);
    ValidateFrame(frame, dir + "/rgb/" + name);
    return frame;
  }

 private:
  struct Scene {
    std::string name;
    PinholeCamera camera;
    std::vector<StampedPose> poses;
  };
  struct Item {
    size_t scene, frame;
  };
  std::string root_;
  double depth_scale_ = 0;
  std::vector<Scene> scenes_;
  std::vector<Item> items_;
};

}  // namespace

std::unique_ptr<Dataset> OpenNative(const DatasetOptions& options) {
  return std::make_unique<NativeDataset>(options);
}

}  // namespace bbc
