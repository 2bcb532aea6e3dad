#include "data/dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/check.h"
#include "common/random.h"
#include "data/formats.h"
#include "data/parse.h"
#include "data/synth_stream.h"

namespace bbc {

void DatasetOptions::Visit(OptionsVisitor& v) {
  v.Field("kind", kind);
  v.Field("path", path);
  v.Field("split", split);
  v.Field("split_file", split_file);
  v.Field("test_every", test_every);
  v.Field("eval_crop", eval_crop);
  v.Field("association_tolerance", association_tolerance);
  v.Field("pose_tolerance", pose_tolerance);
  v.Field("intrinsics", intrinsics);
  v.Field("depth_scale", depth_scale);
  v.Section("bag", bag);
}

void BagTopics::Visit(OptionsVisitor& v) {
  v.Field("image_topic", image_topic);
  v.Field("depth_topic", depth_topic);
  v.Field("camera_info_topic", camera_info_topic);
  v.Field("tf_topic", tf_topic);
  v.Field("world_frame", world_frame);
  v.Field("camera_frame", camera_frame);
  v.Field("pose_topic", pose_topic);
}

namespace {

// [fx, fy, cx, cy]: empty, or four finite numbers with fx and fy > 0; "" when so, else what
// is wrong.
std::string IntrinsicsProblem(const std::vector<double>& k) {
  if (k.empty()) return "";
  if (k.size() != 4) return "expected 4 numbers [fx, fy, cx, cy] (or [] for the dataset's camera)";
  for (double x : k) {
    if (!std::isfinite(x)) return "every number must be finite ([fx, fy, cx, cy])";
  }
  if (!(k[0] > 0 && k[1] > 0 && k[0] < 1e6 && k[1] < 1e6)) return "fx and fy must be in (0, 1e6) pixels ([fx, fy, cx, cy])";
  if (!(k[2] >= -0.5 && k[3] >= -0.5 && k[2] <= 16384 && k[3] <= 16384)) {
    return "cx and cy must lie inside an image (0 … 16384 pixels; [fx, fy, cx, cy])";
  }
  return "";
}

std::string IntrinsicsText(const std::vector<double>& k) {
  std::ostringstream s;
  s << "[";
  for (size_t i = 0; i < k.size(); ++i) s << (i ? ", " : "") << k[i];
  s << "]";
  return s.str();
}

}  // namespace

std::string DatasetOptions::Validate() const {
  const std::string intrinsics_problem = IntrinsicsProblem(intrinsics);
  Validator v("");
  return v.Require(FindDatasetFormat(kind) != nullptr, "kind", "'" + kind + "'", "must be one of " + DatasetFormatList())
      .OneOf("split", split, {"all", "train", "test"})
      .InRange("test_every", test_every, 2, 100000)
      .InRange("association_tolerance", association_tolerance, 0.0, 1.0)
      .InRange("pose_tolerance", pose_tolerance, 0.0, 1.0)
      .Require(depth_scale >= 0, "depth_scale", depth_scale, "must be >= 0 (0 = the format's)")
      .Require(depth_scale == 0 || kind == "tum", "depth_scale", depth_scale, "only the tum reader takes one (the other formats carry theirs)")
      .Require(intrinsics_problem.empty(), "intrinsics", IntrinsicsText(intrinsics), intrinsics_problem)
      .Require(intrinsics.empty() || !(kind == "native" || kind == "euroc" || kind == "synth-stream"), "intrinsics",
               IntrinsicsText(intrinsics), "the " + kind + " reader carries its own camera; only tum, nyu and scannet take one")
      .Require(!bag.image_topic.empty(), "bag.image_topic", "''", "the colour (or grey) image topic is required")
      .Require(path.empty() || kind != "synth-stream", "path", "'" + path + "'",
               "the synth-stream renders its rooms (it reads no files); leave data.path empty")
      .message();
}

std::string Dataset::Identity() const {
  uint64_t h = 0x1d3a;
  for (const char c : kind() + "|" + ShapeKey()) h = HashCombine(h, static_cast<uint8_t>(c));
  for (size_t i = 0; i < size(); ++i) {
    for (const char c : FrameId(i)) h = HashCombine(h, static_cast<uint8_t>(c));
    h = HashCombine(h, 0xff);
  }
  // Content of the first and last frames: two datasets with the same file names differ.
  for (size_t i : {size_t{0}, size() - 1}) {
    if (size() == 0) break;
    const Frame frame = Get(i);
    for (const cv::Mat& m : {frame.image, frame.depth}) {
      if (m.empty()) continue;
      const cv::Mat c = m.isContinuous() ? m : m.clone();
      const uint8_t* bytes = c.ptr<uint8_t>();
      for (size_t k = 0; k < c.total() * c.elemSize(); k += 7) h = HashCombine(h, bytes[k]);
    }
  }
  std::ostringstream s;
  s << kind() << ":" << size() << ":" << std::hex << h;
  return s.str();
}

std::vector<size_t> SelectSplit(size_t count, const DatasetOptions& options) {
  std::vector<size_t> out;
  for (size_t i = 0; i < count; ++i) {
    const bool test = static_cast<int>(i % options.test_every) == options.test_every - 1;
    if (options.split == "all" || (options.split == "test") == test) out.push_back(i);
  }
  return out;
}

std::optional<PinholeCamera> IntrinsicsOverride(const DatasetOptions& options, int width, int height) {
  if (options.intrinsics.empty()) return std::nullopt;
  const std::vector<double>& k = options.intrinsics;
  const std::string problem = IntrinsicsProblem(k);
  if (!problem.empty()) BBC_THROW() << "data.intrinsics = " << IntrinsicsText(k) << ": " << problem;
  return PinholeCamera(k[0], k[1], k[2], k[3], width, height);
}

std::string IntrinsicsKey(const DatasetOptions& options) {
  // Each number in its shortest form that reads back the same ("520.9", not 17 digits).
  std::string key;
  for (double x : options.intrinsics) {
    char text[32];
    for (int precision = 1; precision <= 17; ++precision) {
      std::snprintf(text, sizeof(text), "%.*g", precision, x);
      if (std::strtod(text, nullptr) == x) break;
    }
    key += (key.empty() ? "" : " ") + std::string(text);
  }
  return key;
}

namespace {

// Several datasets as one (ScanNet scans in scan order, the sequences of an evaluation set).
class ConcatDataset : public Dataset {
 public:
  ConcatDataset(std::vector<std::unique_ptr<Dataset>> parts) : parts_(std::move(parts)) {
    size_t total = 0;
    for (const auto& p : parts_) {
      starts_.push_back(total);
      total += p->size();
    }
    size_ = total;
  }
  size_t size() const override { return size_; }
  Frame Get(size_t index) const override { return Locate(index).first->Get(Locate(index).second); }
  std::string FrameId(size_t index) const override {
    const auto [part, local] = Locate(index);
    return part->FrameId(local);
  }
  std::string kind() const override { return parts_.front()->kind(); }
  size_t skipped() const override {
    size_t n = 0;
    for (const auto& p : parts_) n += p->skipped();
    return n;
  }

 private:
  std::pair<const Dataset*, size_t> Locate(size_t index) const {
    BBC_CHECK_LT(index, size_) << "frame index out of range";
    const size_t k = static_cast<size_t>(std::upper_bound(starts_.begin(), starts_.end(), index) - starts_.begin()) - 1;
    return {parts_[k].get(), index - starts_[k]};
  }
  std::vector<std::unique_ptr<Dataset>> parts_;
  std::vector<size_t> starts_;
  size_t size_ = 0;
};

// A ScanNet `scans/` root: sub-folders sceneXXXX_XX that hold a .sens file (scannet-sens)
// or an exported scan (scannet-frames, with color/). Empty when `path` is a single scan.
std::vector<std::string> ScanNetScans(const DatasetOptions& options) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path root(options.path);
  if (!fs::is_directory(root, ec)) return {};
  const bool sens = options.kind == "scannet-sens";
  const auto is_scan = [&](const fs::path& folder) {
    if (!sens) return fs::is_directory(folder / "color", ec);
    return fs::exists(folder / (folder.filename().string() + ".sens"), ec);
  };
  if (is_scan(root) || (sens && [&] {
        for (const auto& e : fs::directory_iterator(root, ec)) {
          if (e.path().extension() == ".sens") return true;
        }
        return false;
      }())) {
    return {};
  }
  std::vector<std::string> names;
  if (!options.split_file.empty()) {
    // The official lists (scannetv2_train.txt, …): one scan id per line.
    std::ifstream in(options.split_file);
    if (!in.good()) BBC_THROW() << options.split_file << ": cannot open the ScanNet scan list (data.split_file)";
    std::string line;
    while (std::getline(in, line)) {
      line.erase(line.find_last_not_of(" \t\r") + 1);
      if (line.empty() || line[0] == '#') continue;
      if (!(is_scan(root / line)))
        BBC_THROW() << options.split_file << ": scan '" << line << "' is not under " << options.path;
      names.push_back(line);
    }
  } else {
    for (const auto& e : fs::directory_iterator(root, ec)) {
      if (e.is_directory() && is_scan(e.path())) names.push_back(e.path().filename().string());
    }
    std::sort(names.begin(), names.end());
  }
  if (names.empty())
    BBC_THROW() << options.path << ": no ScanNet scan (sceneXXXX_XX/" << (sens ? "sceneXXXX_XX.sens" : "color/")
                << ") in the folder";
  std::vector<std::string> scans;
  for (const auto& n : names) scans.push_back((root / n).string());
  return scans;
}

}  // namespace

std::unique_ptr<Dataset> ConcatDatasets(std::vector<std::unique_ptr<Dataset>> parts) {
  BBC_CHECK(!parts.empty()) << "ConcatDatasets: no part";
  if (parts.size() == 1) return std::move(parts.front());
  return std::make_unique<ConcatDataset>(std::move(parts));
}

std::string GroundTruthMeshOf(const std::string& sequence) {
  std::error_code ec;
  namespace fs = std::filesystem;
  const std::string mesh = fs::is_directory(sequence, ec)
                               ? sequence + "/mesh.ply"
                               : (fs::path(sequence).parent_path() / (fs::path(sequence).stem().string() + ".mesh.ply")).string();
  return fs::is_regular_file(mesh, ec) ? mesh : "";
}

std::unique_ptr<Dataset> OpenDataset(const DatasetOptions& options, const synth::SynthOptions* world) {
  const std::string invalid = options.Validate();
  if (!invalid.empty()) throw Error(InSection("data", invalid));
  if (options.kind == "synth-stream") {
    if (world == nullptr) BBC_THROW() << "data.kind = synth-stream: this command reads datasets on disk only";
    return OpenSynthStream(options, *world);
  }
  if (options.path.empty()) BBC_THROW() << "data.path: no dataset path given";
  {
    // A .bag file given as TUM (the default of bbc slam's --format) is TUM's bag.
    std::error_code ec;
    namespace fs = std::filesystem;
    if (options.kind == "tum" && fs::path(options.path).extension() == ".bag" && fs::is_regular_file(options.path, ec)) {
      DatasetOptions bag = options;
      bag.kind = "rosbag";
      return OpenDataset(bag, world);
    }
  }
  const DatasetFormat& format = *FindDatasetFormat(options.kind);  // Validate() checked the kind
  const std::vector<std::string> scans =
      options.kind == "scannet-sens" || options.kind == "scannet-frames" ? ScanNetScans(options) : std::vector<std::string>();
  if (scans.empty()) return format.open(options);
  std::vector<std::unique_ptr<Dataset>> parts;
  for (const std::string& scan : scans) {
    DatasetOptions one = options;
    one.path = scan;
    parts.push_back(format.open(one));
  }
  return ConcatDatasets(std::move(parts));
}

}  // namespace bbc
