#include "data/nyu.h"

#include <matio.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "common/check.h"
#include "common/file_util.h"
#include "data/hdf5_util.h"
#include "data/synth_dataset.h"
#include "imageio/image_io.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

// splits.mat's v5 container, checked before matio reads it (docs/reliability.md, "Fuzzing"):
// matio 1.5 allocates and clears sizes read from the file before it checks them against the
// file (fuzz_nyu_mat: 6–8 GB, seconds of memset, from a 300-byte file). Here every data
// element's size must fit inside its parent, a compressed element inflates to at most
// kMaxMatElement bytes, and an array holds at most that many elements. Little endian only
// (what MATLAB writes on every platform NYUv2 ships for).
constexpr uint64_t kMaxMatElement = 64u << 20;

uint32_t Le32(const uint8_t* p) { return p[0] | (p[1] << 8) | (p[2] << 16) | (uint32_t(p[3]) << 24); }

void CheckMatElements(const uint8_t* data, uint64_t size, int depth, bool top, const std::string& path);

// One MAT_T_MATRIX body: flags, dims, name, then the data sub-elements.
void CheckMatMatrix(const uint8_t* data, uint64_t size, int depth, const std::string& path) {
  if (depth > 8) BBC_THROW() << path << ": corrupt MAT file (arrays nested deeper than 8)";
  uint64_t at = 0, elements = 1;
  for (int field = 0; at < size; ++field) {
    if (size - at < 8) BBC_THROW() << path << ": corrupt MAT file (truncated data element)";
    uint32_t type = Le32(data + at), bytes = Le32(data + at + 4);
    uint64_t header = 8, padded;
    if (type >> 16) {  // small data element: size in the upper half, data in the tag
      bytes = type >> 16, type &= 0xFFFF, header = 4;
      if (bytes > 4) BBC_THROW() << path << ": corrupt MAT file (small element of " << bytes << " bytes)";
      padded = 4;
    } else {
      padded = (uint64_t(bytes) + 7) / 8 * 8;
    }
    if (bytes > size - at - header) {  // the last element may lack its padding
      BBC_THROW() << path << ": corrupt MAT file (a data element of " << bytes << " bytes overruns its array)";
    }
    if (field == 1) {  // dimensions: int32 each
      if (type != MAT_T_INT32 || bytes % 4 != 0 || bytes < 8) BBC_THROW() << path << ": corrupt MAT file (bad dimensions)";
      for (uint32_t d = 0; d < bytes / 4; ++d) {
        elements *= Le32(data + at + header + 4 * d);
        if (elements > kMaxMatElement) BBC_THROW() << path << ": corrupt MAT file (an array claims over " << kMaxMatElement << " elements)";
      }
    }
    if (field >= 3 && type == MAT_T_MATRIX) CheckMatMatrix(data + at + header, bytes, depth + 1, path);
    at += header + std::min<uint64_t>(padded, size - at - header);
  }
}

void CheckMatElements(const uint8_t* data, uint64_t size, int depth, bool top, const std::string& path) {
  uint64_t at = 0;
  while (at < size) {
    if (size - at < 8) BBC_THROW() << path << ": corrupt MAT file (truncated data element)";
    const uint32_t type = Le32(data + at), bytes = Le32(data + at + 4);
    if (bytes > size - at - 8) BBC_THROW() << path << ": corrupt MAT file (truncated: an element of " << bytes << " bytes)";
    const uint8_t* body = data + at + 8;
    if (top && type == MAT_T_COMPRESSED) {
      std::vector<uint8_t> inflated(std::min<uint64_t>(kMaxMatElement, std::max<uint64_t>(64, uint64_t(bytes) * 64)));
      z_stream z{};
      if (inflateInit(&z) != Z_OK) BBC_THROW() << path << ": cannot inflate";
      z.next_in = const_cast<uint8_t*>(body);
      z.avail_in = bytes;
      int status = Z_OK;
      while (status == Z_OK) {
        if (z.total_out == inflated.size()) {
          if (inflated.size() >= kMaxMatElement) break;
          inflated.resize(std::min<uint64_t>(kMaxMatElement, inflated.size() * 2));
        }
        z.next_out = inflated.data() + z.total_out;
        z.avail_out = static_cast<uInt>(inflated.size() - z.total_out);
        status = inflate(&z, Z_NO_FLUSH);
      }
      const uint64_t out = z.total_out;
      inflateEnd(&z);
      if (status != Z_STREAM_END) {
        BBC_THROW() << path << ": corrupt MAT file (" << (status == Z_OK ? "a compressed element inflates past 64 MB" : "bad compressed data") << ")";
      }
      CheckMatElements(inflated.data(), out, depth, false, path);
    } else if (type == MAT_T_MATRIX) {
      CheckMatMatrix(body, bytes, depth, path);
    }
    at += 8 + (top && type == MAT_T_COMPRESSED ? bytes : (uint64_t(bytes) + 7) / 8 * 8);
  }
}

void CheckMatV5(const std::string& path) {
  const std::string bytes = ReadFile(path);
  const auto* data = reinterpret_cast<const uint8_t*>(bytes.data());
  if (bytes.size() < 128) BBC_THROW() << path << ": truncated MAT file (no 128-byte header)";
  if (data[126] != 'I' || data[127] != 'M') BBC_THROW() << path << ": not a little-endian MATLAB file";
  if (data[124] != 0x00 || data[125] != 0x01) return;  // v7.3 (HDF5): HDF5 checks its own structure
  CheckMatElements(data + 128, bytes.size() - 128, 0, true, path);
}

// Indices (0-based) of the split, read from splits.mat (MATLAB v5, 1-based double vectors
// trainNdxs / testNdxs) or from a text file of 1-based indices.
std::vector<size_t> ReadSplit(const std::string& path, const std::string& split, size_t count) {
  std::vector<double> values;
  std::ifstream probe(path, std::ios::binary);
  if (!probe) BBC_THROW() << path << ": cannot open split file";
  char head[6] = {0};
  probe.read(head, 6);
  probe.close();
  if (std::strncmp(head, "MATLAB", 6) == 0) {
    CheckMatV5(path);
    auto lock = h5::Lock();  // matio reads v7.3 files through HDF5
    mat_t* mat = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
    if (mat == nullptr) BBC_THROW() << path << ": not a readable MATLAB file";
    const std::string name = split == "train" ? "trainNdxs" : "testNdxs";
    // The header first: a corrupt size must not make matio allocate it.
    matvar_t* info = Mat_VarReadInfo(mat, name.c_str());
    if (info == nullptr) {
      Mat_Close(mat);
      BBC_THROW() << path << ": missing variable '" << name << "'";
    }
    // A split lists at most every image once (NYUv2: 1449).
    uint64_t n = 1;
    bool sane = info->class_type == MAT_C_DOUBLE && info->rank >= 1 && info->rank <= 2;
    for (int d = 0; sane && d < info->rank; ++d) {
      sane = info->dims[d] <= count;
      n *= info->dims[d];
    }
    sane = sane && n <= count;
    Mat_VarFree(info);
    matvar_t* var = sane ? Mat_VarRead(mat, name.c_str()) : nullptr;
    if (var == nullptr) {
      Mat_Close(mat);
      BBC_THROW() << path << ": '" << name << "' must be a double vector of at most " << count
                  << " indices (corrupt file?)";
    }
    // The variable as read must be what its header said: real doubles, n of them (a complex
    // variable's data is matio's {Re, Im} pair of pointers, not doubles — found by fuzz_nyu_mat).
    uint64_t read_n = var->rank >= 1 ? 1 : 0;
    for (int d = 0; d < var->rank; ++d) read_n *= var->dims[d];
    const bool ok = var->class_type == MAT_C_DOUBLE && !var->isComplex && var->data != nullptr &&
                    var->data_size == sizeof(double) && read_n == n && var->nbytes >= n * sizeof(double);
    if (ok) values.assign(static_cast<const double*>(var->data), static_cast<const double*>(var->data) + n);
    Mat_VarFree(var);
    Mat_Close(mat);
    if (!ok) BBC_THROW() << path << ": '" << name << "' must be a double vector";
  } else {
    // Text: one 1-based index per line, for the requested split only.
    std::ifstream in(path);
    double v;
    while (in >> v) values.push_back(v);
    if (!in.eof()) BBC_THROW() << path << ": expected 1-based indices, one per line";
  }
  std::vector<size_t> out;
  for (double v : values) {
    if (!(v >= 1 && v <= static_cast<double>(count)) || v != std::floor(v)) {
      BBC_THROW() << path << ": index " << v << " outside 1 … " << count;
    }
    out.push_back(static_cast<size_t>(v) - 1);
  }
  return out;
}

// Pixel (y, x, c) of a (3, W, H) buffer (MATLAB's reversed axes) or a (3, H, W) one.
cv::Mat PlanarToBgr(const std::vector<uint8_t>& planes, int width, int height, bool x_major) {
  cv::Mat bgr(height, width, CV_8UC3);
  const size_t plane = static_cast<size_t>(width) * height;
  for (int y = 0; y < height; ++y) {
    cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < width; ++x) {
      const size_t at = x_major ? static_cast<size_t>(x) * height + y : static_cast<size_t>(y) * width + x;
      for (int c = 0; c < 3; ++c) row[x][2 - c] = planes[c * plane + at];
    }
  }
  return bgr;
}

std::vector<uint8_t> BgrToPlanar(const cv::Mat& bgr, bool x_major) {
  const int width = bgr.cols, height = bgr.rows;
  const size_t plane = static_cast<size_t>(width) * height;
  std::vector<uint8_t> planes(3 * plane);
  for (int y = 0; y < height; ++y) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < width; ++x) {
      const size_t at = x_major ? static_cast<size_t>(x) * height + y : static_cast<size_t>(y) * width + x;
      for (int c = 0; c < 3; ++c) planes[c * plane + at] = row[x][2 - c];
    }
  }
  return planes;
}

void RequireFloat(const h5::DatasetInfo& info, const std::string& path, const std::string& name) {
  // float32 or float64; any other size is a corrupt type (fuzz_nyu_mat: a 4 GB "float" made
  // HDF5 allocate a 4 GB conversion buffer per element).
  if (info.type_name != "float32" && info.type_name != "float64") {
    BBC_THROW() << path << ": dataset '" << name << "' is " << info.type_name << ", expected float32 or float64";
  }
}

PinholeCamera CameraFor(const DatasetOptions& options, int width, int height) {
  if (auto override_camera = IntrinsicsOverride(options, width, height)) return *override_camera;
  return width == 640 && height == 480 ? NyuCamera() : NyuCamera().Resized(width, height);
}

class NyuMatDataset : public Dataset {
 public:
  explicit NyuMatDataset(const DatasetOptions& options) : options_(options), path_(options.path) {
    auto lock = h5::Lock();
    file_ = h5::OpenFile(path_);
    const h5::DatasetInfo images = h5::Require(file_.id(), "images", path_, "uint8", 4);
    const h5::Handle depths_set = h5::OpenDataset(file_.id(), "depths", path_);
    const h5::DatasetInfo depths = h5::Inspect(depths_set.id());
    RequireFloat(depths, path_, "depths");
    if (images.dims[1] != 3) {
      BBC_THROW() << path_ << ": 'images' must be (N, 3, width, height), got channel axis "
                  << images.dims[1];
    }
    if (depths.dims.size() != 3 || depths.dims[0] != images.dims[0] ||
        depths.dims[1] != images.dims[2] || depths.dims[2] != images.dims[3]) {
      BBC_THROW() << path_ << ": 'depths' must be (N, width, height) matching 'images'";
    }
    CheckImageSize(images.dims[2], images.dims[3], path_, "'images'");
    if (images.dims[0] > 1000000) BBC_THROW() << path_ << ": 'images' claims " << images.dims[0] << " images (corrupt file?)";
    count_ = images.dims[0];
    width_ = static_cast<int>(images.dims[2]);
    height_ = static_cast<int>(images.dims[3]);
    if (options.split == "all") {
      for (size_t i = 0; i < count_; ++i) indices_.push_back(i);
    } else {
      const std::string split_file =
          options.split_file.empty() ? (fs::path(path_).parent_path() / "splits.mat").string()
                                     : options.split_file;
      indices_ = ReadSplit(split_file, options.split, count_);
    }
  }

  size_t size() const override { return indices_.size(); }
  std::string kind() const override { return "nyu-mat"; }
  std::string FrameId(size_t index) const override {
    BBC_CHECK_LT(index, indices_.size());
    return std::to_string(indices_[index] + 1);  // MATLAB's 1-based index
  }
  std::string ShapeKey() const override { return options_.eval_crop ? "eval_crop" : ""; }

  Frame Get(size_t index) const override {
    BBC_CHECK_LT(index, indices_.size());
    const hsize_t n = indices_[index];
    const hsize_t w = width_, h = height_;
    std::vector<uint8_t> planes(3 * w * h);
    std::vector<float> depth_xy(w * h);
    {
      auto lock = h5::Lock();
      h5::ReadSlab(file_.id(), "images", path_, {n, 0, 0, 0}, {1, 3, w, h}, H5T_NATIVE_UINT8, planes.data());
      h5::ReadSlab(file_.id(), "depths", path_, {n, 0, 0}, {1, w, h}, H5T_NATIVE_FLOAT, depth_xy.data());
    }
    Frame frame;
    frame.image = PlanarToBgr(planes, width_, height_, /*x_major=*/true);
    frame.depth.create(height_, width_, CV_32F);
    for (int y = 0; y < height_; ++y) {
      for (int x = 0; x < width_; ++x) frame.depth.at<float>(y, x) = depth_xy[x * h + y];
    }
    frame.camera = CameraFor(options_, width_, height_);
    frame.id = FrameId(index);
    const std::string source = path_ + " image " + frame.id;
    ValidateFrame(frame, source);
    if (options_.eval_crop) ApplyNyuEvalCrop(&frame);
    return frame;
  }

 private:
  DatasetOptions options_;
  std::string path_;
  h5::Handle file_;
  size_t count_ = 0;
  int width_ = 0, height_ = 0;
  std::vector<size_t> indices_;
};

class NyuH5Dataset : public Dataset {
 public:
  explicit NyuH5Dataset(const DatasetOptions& options) : options_(options), root_(options.path) {
    if (!fs::is_directory(root_)) BBC_THROW() << root_ << ": not a folder (expected train/ and val/)";
    if (options.split != "test") Collect("train");
    if (options.split != "train") Collect("val");
    if (files_.empty()) {
      BBC_THROW() << root_ << ": no .h5 files under " << (options.split == "test" ? "val/" : "train/");
    }
  }

  size_t size() const override { return files_.size(); }
  std::string kind() const override { return "nyu-h5"; }
  std::string FrameId(size_t index) const override {
    BBC_CHECK_LT(index, files_.size());
    return fs::path(files_[index]).replace_extension().string();
  }
  std::string ShapeKey() const override { return options_.eval_crop ? "eval_crop" : ""; }

  Frame Get(size_t index) const override {
    BBC_CHECK_LT(index, files_.size());
    const std::string path = root_ + "/" + files_[index];
    Frame frame;
    {
      auto lock = h5::Lock();
      const h5::Handle file = h5::OpenFile(path);
      const h5::DatasetInfo rgb = h5::Require(file.id(), "rgb", path, "uint8", 3);
      const h5::Handle depth_set = h5::OpenDataset(file.id(), "depth", path);
      const h5::DatasetInfo depth = h5::Inspect(depth_set.id());
      RequireFloat(depth, path, "depth");
      if (rgb.dims[0] != 3 || depth.dims.size() != 2 || depth.dims[0] != rgb.dims[1] ||
          depth.dims[1] != rgb.dims[2]) {
        BBC_THROW() << path << ": expected 'rgb' (3, H, W) and 'depth' (H, W)";
      }
      CheckImageSize(rgb.dims[2], rgb.dims[1], path, "'rgb'");
      const int height = static_cast<int>(rgb.dims[1]), width = static_cast<int>(rgb.dims[2]);
      std::vector<uint8_t> planes(3 * static_cast<size_t>(width) * height);
      h5::ReadAll(file.id(), "rgb", path, H5T_NATIVE_UINT8, planes.data());
      frame.image = PlanarToBgr(planes, width, height, /*x_major=*/false);
      frame.depth.create(height, width, CV_32F);
      h5::ReadAll(file.id(), "depth", path, H5T_NATIVE_FLOAT, frame.depth.data);
      frame.camera = CameraFor(options_, width, height);
    }
    frame.id = FrameId(index);
    ValidateFrame(frame, path);
    if (options_.eval_crop) ApplyNyuEvalCrop(&frame);
    return frame;
  }

 private:
  void Collect(const std::string& split_dir) {
    const fs::path dir = fs::path(root_) / split_dir;
    if (!fs::is_directory(dir)) return;
    std::vector<std::string> found;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
      if (entry.is_regular_file() && entry.path().extension() == ".h5") {
        found.push_back(fs::relative(entry.path(), root_).string());
      }
    }
    std::sort(found.begin(), found.end());
    files_.insert(files_.end(), found.begin(), found.end());
  }

  DatasetOptions options_;
  std::string root_;
  std::vector<std::string> files_;
};

}  // namespace

PinholeCamera NyuCamera() {
  return PinholeCamera(5.1885790117450188e+02, 5.1946961112127485e+02, 3.2558244941119034e+02 - 1.0,
                       2.5373616633400465e+02 - 1.0, 640, 480);
}

void ApplyNyuEvalCrop(Frame* frame) {
  // 480×640 → 240×320 → centre 228×304; other sizes keep these proportions.
  const int width = frame->image.cols, height = frame->image.rows;
  const int resized_w = static_cast<int>(std::lround(width * 0.5));
  const int resized_h = static_cast<int>(std::lround(height * 0.5));
  const int crop_w = static_cast<int>(std::lround(resized_w * 304.0 / 320.0));
  const int crop_h = static_cast<int>(std::lround(resized_h * 228.0 / 240.0));
  const int x0 = (resized_w - crop_w) / 2, y0 = (resized_h - crop_h) / 2;
  const cv::Rect roi(x0, y0, crop_w, crop_h);
  cv::Mat image, depth;
  cv::resize(frame->image, image, cv::Size(resized_w, resized_h), 0, 0, cv::INTER_LINEAR);
  frame->image = image(roi).clone();
  if (!frame->depth.empty()) {
    // Nearest neighbour as the sparse-to-dense protocol does: no depths mixed across edges.
    cv::resize(frame->depth, depth, cv::Size(resized_w, resized_h), 0, 0, cv::INTER_NEAREST);
    frame->depth = depth(roi).clone();
  }
  frame->camera = frame->camera.Resized(resized_w, resized_h).Cropped(x0, y0, crop_w, crop_h);
}

std::unique_ptr<Dataset> OpenNyuMat(const DatasetOptions& options) {
  return std::make_unique<NyuMatDataset>(options);
}

std::unique_ptr<Dataset> OpenNyuH5(const DatasetOptions& options) {
  return std::make_unique<NyuH5Dataset>(options);
}

namespace synth {
namespace {

// Kinect-like raw depth: holes at depth discontinuities and a few random dropouts.
cv::Mat RawDepth(const cv::Mat& depth, uint64_t seed) {
  cv::Mat raw = depth.clone();
  for (int y = 1; y + 1 < depth.rows; ++y) {
    for (int x = 1; x + 1 < depth.cols; ++x) {
      const float d = depth.at<float>(y, x);
      const float jump = std::max(std::abs(depth.at<float>(y, x + 1) - d), std::abs(depth.at<float>(y + 1, x) - d));
      const uint64_t h = HashCombine(seed, static_cast<uint64_t>(y) * 4096 + x);
      if (jump > 0.05f * d || (h & 1023) < 20) raw.at<float>(y, x) = 0.0f;
    }
  }
  return raw;
}

// MATLAB 7.3's 128-byte header inside the 512-byte HDF5 user block.
void WriteMatlabHeader(const std::string& path) {
  char header[128];
  std::memset(header, ' ', sizeof(header));
  char date[64];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof(date), "%a %b %d %H:%M:%S %Y", std::gmtime(&now));
  const std::string text = std::string("MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: ") + date +
                           " HDF5 schema 1.00 .";
  std::memcpy(header, text.data(), std::min<size_t>(text.size(), 116));
  std::memset(header + 116, 0, 8);  // subsystem data offset
  header[124] = 0x00;               // version 0x0200, little endian
  header[125] = 0x02;
  header[126] = 'I';
  header[127] = 'M';
  std::fstream file(path, std::ios::in | std::ios::out | std::ios::binary);
  if (!file) BBC_THROW() << path << ": cannot write the MATLAB header";
  file.write(header, sizeof(header));
}

struct RenderedNyu {
  cv::Mat bgr, depth;
};

RenderedNyu RenderNyuFrame(const SynthSequence& sequence, const PinholeCamera& camera, int f) {
  const RenderedFrame frame = sequence.Render(camera, f / 30.0, static_cast<uint64_t>(f));
  return {frame.bgr, frame.depth};
}

}  // namespace

void WriteNyuMat(const SynthOptions& options, const std::string& folder, ProgressBar& progress) {
  const PinholeCamera camera = ScaledCamera(NyuCamera(), options.format_scale);
  const hsize_t n = static_cast<hsize_t>(options.scenes) * options.frames;
  const hsize_t w = camera.width(), h = camera.height();
  const std::string path = folder + "/nyu_depth_v2_labeled.mat";
  std::vector<double> train, test;
  {
    auto lock = h5::Lock();
    const h5::Handle file = h5::CreateFile(path, 512);
    h5::Write(file.id(), "images", {n, 3, w, h}, H5T_STD_U8LE, H5T_NATIVE_UINT8, nullptr);
    h5::Write(file.id(), "depths", {n, w, h}, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, nullptr);
    h5::Write(file.id(), "rawDepths", {n, w, h}, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, nullptr);
    for (const auto& [name, matlab_class] : {std::pair{"images", "uint8"}, std::pair{"depths", "single"},
                                             std::pair{"rawDepths", "single"}}) {
      const h5::Handle dataset = h5::OpenDataset(file.id(), name, path);
      h5::WriteStringAttribute(dataset.id(), "MATLAB_class", matlab_class);
    }
    hsize_t index = 0;
    for (int scene = 0; scene < options.scenes; ++scene) {
      const SynthSequence sequence(options, scene, 30.0);
      for (int f = 0; f < options.frames; ++f, ++index) {
        const RenderedNyu frame = RenderNyuFrame(sequence, camera, f);
        const std::vector<uint8_t> planes = BgrToPlanar(frame.bgr, /*x_major=*/true);
        h5::WriteSlab(file.id(), "images", {index, 0, 0, 0}, {1, 3, w, h}, H5T_NATIVE_UINT8, planes.data());
        for (const auto& [name, map] : {std::pair{"depths", frame.depth},
                                        std::pair{"rawDepths", RawDepth(frame.depth, sequence.scene().seed + f)}}) {
          std::vector<float> xy(w * h);
          for (hsize_t y = 0; y < h; ++y) {
            for (hsize_t x = 0; x < w; ++x) xy[x * h + y] = map.at<float>(y, x);
          }
          h5::WriteSlab(file.id(), name, {index, 0, 0}, {1, w, h}, H5T_NATIVE_FLOAT, xy.data());
        }
        (IsValScene(options, scene) ? test : train).push_back(static_cast<double>(index + 1));
        progress.Advance();
      }
    }
  }
  WriteMatlabHeader(path);

  const std::string split_path = folder + "/splits.mat";
  mat_t* mat = Mat_CreateVer(split_path.c_str(), nullptr, MAT_FT_MAT5);
  if (mat == nullptr) BBC_THROW() << split_path << ": cannot create";
  for (const auto& [name, values] : {std::pair{"trainNdxs", &train}, std::pair{"testNdxs", &test}}) {
    size_t dims[2] = {values->size(), 1};
    matvar_t* var = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, values->data(), 0);
    Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE);
    Mat_VarFree(var);
  }
  Mat_Close(mat);
}

void WriteNyuH5(const SynthOptions& options, const std::string& folder, ProgressBar& progress) {
  const PinholeCamera camera = ScaledCamera(NyuCamera(), options.format_scale);
  const hsize_t w = camera.width(), h = camera.height();
  int val_index = 0;
  for (int scene = 0; scene < options.scenes; ++scene) {
    const SynthSequence sequence(options, scene, 30.0);
    const bool val = IsValScene(options, scene);
    char scene_name[32];
    std::snprintf(scene_name, sizeof(scene_name), "synth_%04d", scene);
    const std::string dir = folder + (val ? "/val/official" : std::string("/train/") + scene_name);
    CreateDirectories(dir);
    for (int f = 0; f < options.frames; ++f) {
      const RenderedNyu frame = RenderNyuFrame(sequence, camera, f);
      char name[32];
      std::snprintf(name, sizeof(name), "/%05d.h5", val ? ++val_index : f + 1);
      auto lock = h5::Lock();
      const h5::Handle file = h5::CreateFile(dir + name);
      const std::vector<uint8_t> planes = BgrToPlanar(frame.bgr, /*x_major=*/false);
      h5::Write(file.id(), "rgb", {3, h, w}, H5T_STD_U8LE, H5T_NATIVE_UINT8, planes.data());
      h5::Write(file.id(), "depth", {h, w}, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, frame.depth.data);
      progress.Advance();
    }
  }
}

}  // namespace synth
}  // namespace bbc
