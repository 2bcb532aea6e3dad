#include "data/nyu.h"
#include "data/synth_dataset.h"

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include <hdf5.h>
#include <matio.h>

#include <filesystem>
#include <fstream>

#include "common/check.h"
#include "common/file_util.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

using testing_support::ErrorOf;

std::string Fresh(const std::string& name) { return testing_support::FreshDir("nyu_" + name, true); }

synth::SynthOptions SmallSynth() {
  synth::SynthOptions o;
  o.scenes = 3;
  o.frames = 2;
  o.format_scale = 0.1;  // 64×48
  o.val_every = 3;       // scene 2 is the test scene
  return o;
}

DatasetOptions Options(const std::string& kind, const std::string& path, const std::string& split = "all") {
  DatasetOptions d;
  d.kind = kind;
  d.path = path;
  d.split = split;
  return d;
}

// Pattern that tells x, y and the channel apart: R, G, B each depend on x and y differently.
uint8_t Pattern(int n, int c, int x, int y) { return static_cast<uint8_t>((n * 50 + c * 80 + x * 3 + y * 7) % 256); }

TEST(NyuMat, WriterReaderRoundTripWithSplits) {
  const std::string dir = Fresh("mat_roundtrip");
  const std::string out = dir + "/data";
  synth::WriteSynthFormat("nyu-mat", SmallSynth(), out, false);
  // The MATLAB v7.3 header sits in the 512-byte user block.
  const std::string head = ReadFile(out + "/nyu_depth_v2_labeled.mat").substr(0, 128);
  EXPECT_EQ(head.rfind("MATLAB 7.3 MAT-file", 0), 0u);
  EXPECT_EQ(head.substr(126, 2), "IM");
  const auto all = OpenDataset(Options("nyu-mat", out + "/nyu_depth_v2_labeled.mat"));
  ASSERT_EQ(all->size(), 6u);
  const auto train = OpenDataset(Options("nyu-mat", out + "/nyu_depth_v2_labeled.mat", "train"));
  const auto test = OpenDataset(Options("nyu-mat", out + "/nyu_depth_v2_labeled.mat", "test"));
  EXPECT_EQ(train->size(), 4u);
  ASSERT_EQ(test->size(), 2u);
  EXPECT_EQ(test->FrameId(0), "5");  // 1-based, the third scene's first frame
  const Frame frame = test->Get(1);
  EXPECT_EQ(frame.image.type(), CV_8UC3);
  EXPECT_EQ(frame.camera, NyuCamera().Resized(64, 48));
  // The stored frame is the render of scene 2, frame 1.
  const synth::SynthSequence sequence(SmallSynth(), 2, 30.0);
  const synth::RenderedFrame expected = sequence.Render(frame.camera, 1 / 30.0, 1);
  EXPECT_EQ(cv::norm(frame.image, expected.bgr, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(frame.depth, expected.depth, cv::NORM_INF), 0.0);
}

TEST(NyuMat, ReadsAHandMadeFileWithReversedAxes) {
  const std::string dir = Fresh("mat_handmade");
  const std::string path = dir + "/labeled.mat";
  const int n = 2, w = 6, h = 4;  // width ≠ height
  {
    // Built with the HDF5 C API directly, as MATLAB does: user block, (N, 3, W, H) uint8.
    const hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
    H5Pset_userblock(fcpl, 512);
    const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT);
    std::vector<uint8_t> images(n * 3 * w * h);
    std::vector<float> depths(n * w * h);
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c)
        for (int x = 0; x < w; ++x)
          for (int y = 0; y < h; ++y) images[((i * 3 + c) * w + x) * h + y] = Pattern(i, c, x, y);
    for (int i = 0; i < n; ++i)
      for (int x = 0; x < w; ++x)
        for (int y = 0; y < h; ++y) depths[(i * w + x) * h + y] = 1.0f + i + 0.1f * x + 0.01f * y;
    const hsize_t image_dims[4] = {hsize_t(n), 3, hsize_t(w), hsize_t(h)};
    const hsize_t depth_dims[3] = {hsize_t(n), hsize_t(w), hsize_t(h)};
    const hid_t s1 = H5Screate_simple(4, image_dims, nullptr), s2 = H5Screate_simple(3, depth_dims, nullptr);
    const hid_t d1 = H5Dcreate2(file, "images", H5T_STD_U8LE, s1, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t d2 = H5Dcreate2(file, "depths", H5T_IEEE_F32LE, s2, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d1, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, images.data());
    H5Dwrite(d2, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, depths.data());
    H5Dclose(d1), H5Dclose(d2), H5Sclose(s1), H5Sclose(s2), H5Fclose(file), H5Pclose(fcpl);
  }
  {
    // splits.mat with matio, MATLAB v5, 1-based.
    mat_t* mat = Mat_CreateVer((dir + "/splits.mat").c_str(), nullptr, MAT_FT_MAT5);
    double train[] = {1}, test[] = {2};
    size_t dims[2] = {1, 1};
    for (auto [name, data] : {std::pair{"trainNdxs", train}, std::pair{"testNdxs", test}}) {
      matvar_t* var = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data, 0);
      Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE);
      Mat_VarFree(var);
    }
    Mat_Close(mat);
  }
  const auto test = OpenDataset(Options("nyu-mat", path, "test"));
  ASSERT_EQ(test->size(), 1u);
  const Frame frame = test->Get(0);
  ASSERT_EQ(frame.image.cols, w);
  ASSERT_EQ(frame.image.rows, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const cv::Vec3b bgr = frame.image.at<cv::Vec3b>(y, x);
      ASSERT_EQ(bgr[2], Pattern(1, 0, x, y)) << x << "," << y;  // R
      ASSERT_EQ(bgr[1], Pattern(1, 1, x, y));                    // G
      ASSERT_EQ(bgr[0], Pattern(1, 2, x, y));                    // B
      ASSERT_FLOAT_EQ(frame.depth.at<float>(y, x), 2.0f + 0.1f * x + 0.01f * y);
    }
  }
  // A plain index list works as a split too.
  std::ofstream(dir + "/train.txt") << "2\n1\n";
  DatasetOptions listed = Options("nyu-mat", path, "train");
  listed.split_file = dir + "/train.txt";
  const auto train = OpenDataset(listed);
  ASSERT_EQ(train->size(), 2u);
  EXPECT_EQ(train->FrameId(0), "2");
  std::ofstream(dir + "/bad.txt") << "3\n";
  listed.split_file = dir + "/bad.txt";
  EXPECT_NE(ErrorOf([&] { OpenDataset(listed); }).find("bad.txt: index 3 outside 1 … 2"), std::string::npos);
}

void WriteH5(const std::string& path, const std::vector<uint8_t>* rgb, const hsize_t* rgb_dims,
             hid_t rgb_type, const std::vector<float>* depth, const hsize_t* depth_dims) {
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (rgb != nullptr) {
    const hid_t s = H5Screate_simple(3, rgb_dims, nullptr);
    const hid_t d = H5Dcreate2(file, "rgb", rgb_type, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, rgb->data());
    H5Dclose(d), H5Sclose(s);
  }
  if (depth != nullptr) {
    const hid_t s = H5Screate_simple(2, depth_dims, nullptr);
    const hid_t d = H5Dcreate2(file, "depth", H5T_IEEE_F32LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    // An empty `depth` leaves the dataset declared but never written (no storage).
    if (!depth->empty()) H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, depth->data());
    H5Dclose(d), H5Sclose(s);
  }
  H5Fclose(file);
}

TEST(NyuH5, ReadsAHandMadeTreeAndNamesBadFiles) {
  const std::string root = Fresh("h5_handmade");
  fs::create_directories(root + "/train/kitchen_0001");
  fs::create_directories(root + "/val/official");
  const int w = 5, h = 3;
  std::vector<uint8_t> rgb(3 * w * h);
  for (int c = 0; c < 3; ++c)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) rgb[(c * h + y) * w + x] = Pattern(0, c, x, y);  // (3, H, W)
  std::vector<float> depth(w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) depth[y * w + x] = 0.5f + x + 0.1f * y;
  const hsize_t rgb_dims[3] = {3, hsize_t(h), hsize_t(w)}, depth_dims[2] = {hsize_t(h), hsize_t(w)};
  WriteH5(root + "/train/kitchen_0001/00001.h5", &rgb, rgb_dims, H5T_STD_U8LE, &depth, depth_dims);
  WriteH5(root + "/val/official/00001.h5", &rgb, rgb_dims, H5T_STD_U8LE, &depth, depth_dims);
  const auto train = OpenDataset(Options("nyu-h5", root, "train"));
  ASSERT_EQ(train->size(), 1u);
  EXPECT_EQ(train->FrameId(0), "train/kitchen_0001/00001");
  const Frame frame = train->Get(0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      ASSERT_EQ(frame.image.at<cv::Vec3b>(y, x)[2], Pattern(0, 0, x, y));
      ASSERT_EQ(frame.image.at<cv::Vec3b>(y, x)[0], Pattern(0, 2, x, y));
      ASSERT_FLOAT_EQ(frame.depth.at<float>(y, x), 0.5f + x + 0.1f * y);
    }
  }
  EXPECT_EQ(OpenDataset(Options("nyu-h5", root, "test"))->size(), 1u);
  EXPECT_EQ(OpenDataset(Options("nyu-h5", root, "all"))->size(), 2u);

  // Missing dataset, wrong dtype, NaN depth, truncated file: one error naming the file.
  const std::string bad = root + "/val/official/00002.h5";
  WriteH5(bad, &rgb, rgb_dims, H5T_STD_U8LE, nullptr, nullptr);
  const auto val = OpenDataset(Options("nyu-h5", root, "test"));
  EXPECT_NE(ErrorOf([&] { val->Get(1); }).find("00002.h5: missing dataset 'depth'"), std::string::npos);
  WriteH5(bad, &rgb, rgb_dims, H5T_STD_U16LE, &depth, depth_dims);
  EXPECT_NE(ErrorOf([&] { val->Get(1); }).find("00002.h5: dataset 'rgb' is uint16, expected uint8"),
            std::string::npos);
  std::vector<float> nan_depth = depth;
  nan_depth[7] = std::numeric_limits<float>::quiet_NaN();
  WriteH5(bad, &rgb, rgb_dims, H5T_STD_U8LE, &nan_depth, depth_dims);
  const std::string nan_error = ErrorOf([&] { val->Get(1); });
  EXPECT_NE(nan_error.find("00002.h5: invalid depth nan at pixel (2, 1)"), std::string::npos) << nan_error;
  WriteH5(bad, &rgb, rgb_dims, H5T_STD_U8LE, &depth, depth_dims);
  const std::string bytes = ReadFile(bad);
  WriteFileAtomic(bad, bytes.substr(0, bytes.size() / 2));
  EXPECT_NE(ErrorOf([&] { val->Get(1); }).find("00002.h5"), std::string::npos);
  WriteFileAtomic(bad, "not hdf5 at all");
  EXPECT_NE(ErrorOf([&] { val->Get(1); }).find("00002.h5: not an HDF5 file"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { OpenDataset(Options("nyu-h5", root + "/nothing")); }).find("nothing"),
            std::string::npos);
}

TEST(NyuH5, WriterLayoutAndEvalCrop) {
  const std::string dir = Fresh("h5_writer");
  synth::SynthOptions options = SmallSynth();
  options.format_scale = 1.0;  // the real 640×480
  options.scenes = 2;
  options.frames = 1;
  options.val_every = 2;
  synth::WriteSynthFormat("nyu-h5", options, dir + "/data", false);
  EXPECT_TRUE(fs::exists(dir + "/data/train/synth_0000/00001.h5"));
  EXPECT_TRUE(fs::exists(dir + "/data/val/official/00001.h5"));
  DatasetOptions d = Options("nyu-h5", dir + "/data", "test");
  const Frame full = OpenDataset(d)->Get(0);
  EXPECT_EQ(full.image.cols, 640);
  EXPECT_EQ(full.camera, NyuCamera());
  d.eval_crop = true;
  const auto cropped_set = OpenDataset(d);
  EXPECT_NE(cropped_set->Identity(), OpenDataset(Options("nyu-h5", dir + "/data", "test"))->Identity());
  const Frame cropped = cropped_set->Get(0);
  EXPECT_EQ(cropped.image.cols, 304);
  EXPECT_EQ(cropped.image.rows, 228);
  EXPECT_NEAR(cropped.camera.fx(), NyuCamera().fx() / 2, 1e-9);
  EXPECT_NEAR(cropped.camera.cx(), (NyuCamera().cx() + 0.5) / 2 - 0.5 - 8, 1e-9);
  EXPECT_NEAR(cropped.camera.cy(), (NyuCamera().cy() + 0.5) / 2 - 0.5 - 6, 1e-9);
  // Nearest-neighbour depth: pixel (x, y) of the crop is pixel (2(x + 8), 2(y + 6)) or a
  // neighbour of the original.
  const float d_crop = cropped.depth.at<float>(100, 150);
  bool found = false;
  for (int dy = 0; dy <= 1; ++dy)
    for (int dx = 0; dx <= 1; ++dx) found |= full.depth.at<float>(2 * 106 + dy, 2 * 158 + dx) == d_crop;
  EXPECT_TRUE(found);
}

// The error of reading the one frame train/a/00001.h5 of a tree in `name` holding `rgb` and `depth`.
std::string H5FrameError(const std::string& name, const std::vector<uint8_t>& rgb, const hsize_t* rgb_dims,
                         const std::vector<float>& depth, const hsize_t* depth_dims) {
  const std::string root = Fresh(name);
  fs::create_directories(root + "/train/a");
  WriteH5(root + "/train/a/00001.h5", &rgb, rgb_dims, H5T_STD_U8LE, &depth, depth_dims);
  const auto train = OpenDataset(Options("nyu-h5", root, "train"));
  return ErrorOf([&] { train->Get(0); });
}

// Found by fuzz_nyu_mat (docs/reliability.md): an image size read from a corrupt file was
// allocated before anything checked it (8 GB). Sizes are bounded before any allocation.
TEST(NyuH5, ImpossibleImageSizesAreErrorsBeforeAllocating) {
  const hsize_t rgb_dims[3] = {3, 1, 20000}, depth_dims[2] = {1, 20000};
  const std::string message =
      H5FrameError("h5_huge", std::vector<uint8_t>(3 * 20000, 7), rgb_dims, std::vector<float>(20000, 1.0f), depth_dims);
  EXPECT_NE(message.find("00001.h5: 'rgb' is 20000×1, expected 1 … 16384 pixels a side"), std::string::npos)
      << message;
}

// A dataset declared but never written would read as its fill value, for which HDF5 sizes a
// buffer from the file's own messages (fuzz_nyu_h5: 285 MB cleared for a 23 kB file): it is
// refused before the read (data/hdf5_util.cc, CheckBeforeRead).
TEST(NyuH5, UnwrittenDepthIsAnErrorNamingTheDataset) {
  const hsize_t rgb_dims[3] = {3, 2, 4}, depth_dims[2] = {2, 4};
  const std::string message = H5FrameError("h5_unwritten", std::vector<uint8_t>(3 * 8, 7), rgb_dims, {}, depth_dims);
  EXPECT_NE(message.find("00001.h5: dataset 'depth' has no stored data (truncated or corrupt?)"), std::string::npos)
      << message;
}

// The error of reading a 2×4 frame whose `depth` dataset is declared (never written) with
// `type`, and chunked as `chunk` (extendible) when given.
std::string DeclaredDepthError(const std::string& name, hid_t type, const hsize_t* chunk) {
  const std::string root = Fresh(name);
  fs::create_directories(root + "/train/a");
  const std::string path = root + "/train/a/00001.h5";
  const hsize_t rgb_dims[3] = {3, 2, 4};
  const std::vector<uint8_t> rgb(3 * 8, 7);
  WriteH5(path, &rgb, rgb_dims, H5T_STD_U8LE, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hsize_t dims[2] = {2, 4}, max_dims[2] = {H5S_UNLIMITED, H5S_UNLIMITED};
  const hid_t space = H5Screate_simple(2, dims, chunk != nullptr ? max_dims : nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (chunk != nullptr) H5Pset_chunk(dcpl, 2, chunk);
  const hid_t depth = H5Dcreate2(file, "depth", type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  EXPECT_GE(depth, 0);
  H5Dclose(depth), H5Pclose(dcpl), H5Sclose(space), H5Fclose(file);
  return ErrorOf([&] { OpenDataset(Options("nyu-h5", root, "train"))->Get(0); });
}

// A chunked dataset is read a whole chunk at a time: a chunk size from a corrupt layout message
// was allocated and cleared (fuzz_nyu_mat: 4 GB). Chunks above 256 MB are refused first.
TEST(NyuH5, HugeChunksAreAnErrorBeforeHdf5AllocatesThem) {
  const hsize_t chunk[2] = {8200, 8200};  // 8200² floats: 269 MB per chunk
  const std::string message = DeclaredDepthError("h5_chunks", H5T_IEEE_F32LE, chunk);
  EXPECT_NE(message.find("00001.h5: dataset 'depth' has chunks of more than 256 MB (corrupt layout?)"), std::string::npos)
      << message;
}

// A compact dataset (its values inside the object header) whose buffer is smaller than its
// extent: HDF5 1.10 copied the extent out of it anyway (fuzz_nyu_h5: a NULL read inside
// H5D__compact_readvv). The depth is written compact, then its layout message's size is cut
// to 0 bytes, as a corrupt file can say.
TEST(NyuH5, CompactDataSmallerThanItsExtentIsAnErrorBeforeTheRead) {
  const std::string root = Fresh("h5_compact");
  fs::create_directories(root + "/train/a");
  const std::string path = root + "/train/a/00001.h5";
  const hsize_t rgb_dims[3] = {3, 2, 4}, dims[2] = {2, 4};
  const std::vector<uint8_t> rgb(3 * 8, 7);
  WriteH5(path, &rgb, rgb_dims, H5T_STD_U8LE, nullptr, nullptr);
  const std::vector<float> depth = {1.25f, 1.5f, 1.75f, 2.0f, 2.25f, 2.5f, 2.75f, 3.0f};
  {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t space = H5Screate_simple(2, dims, nullptr);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_layout(dcpl, H5D_COMPACT);
    const hid_t d = H5Dcreate2(file, "depth", H5T_IEEE_F32LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    EXPECT_GE(H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, depth.data()), 0);
    H5Dclose(d), H5Pclose(dcpl), H5Sclose(space), H5Fclose(file);
  }
  const auto train = OpenDataset(Options("nyu-h5", root, "train"));
  const Frame frame = train->Get(0);  // whole, it reads
  EXPECT_FLOAT_EQ(frame.depth.at<float>(1, 3), 3.0f);
  // The compact layout message (version 3): 03 00 <size, 2 bytes> <the 32 bytes of data>.
  std::string bytes = ReadFile(path);
  const std::string data(reinterpret_cast<const char*>(depth.data()), depth.size() * sizeof(float));
  const size_t at = bytes.find(std::string("\x03\x00\x20\x00", 4) + data);
  ASSERT_NE(at, std::string::npos);
  ASSERT_EQ(bytes.find(data, at + 5), std::string::npos);  // one copy: the patch is the dataset's
  bytes[at + 2] = 0;
  WriteFileAtomic(path, bytes);
  const std::string message = ErrorOf([&] { OpenDataset(Options("nyu-h5", root, "train"))->Get(0); });
  EXPECT_NE(message.find("00001.h5: dataset 'depth' stores 0 bytes for 8 values of 4 bytes (truncated or corrupt?)"),
            std::string::npos)
      << message;
}

// HDF5 1.10 follows the root group's symbol table without checking its addresses: a local heap
// address of all ones (HDF5's "undefined") made it copy from a NULL buffer, a segfault in any
// build (fuzz_nyu_h5). The root group's addresses are checked before HDF5 opens the file; the
// symbol table message (B-tree and heap address, as in the superblock's scratch pad) is found in
// a file HDF5 wrote and its heap address set to all ones, as the fuzzer's file had it.
TEST(NyuH5, RootGroupPointingOutsideTheFileIsAnErrorBeforeHdf5FollowsIt) {
  const std::string root = Fresh("h5_root_heap");
  fs::create_directories(root + "/train/a");
  const std::string path = root + "/train/a/00001.h5";
  const hsize_t rgb_dims[3] = {3, 2, 4}, depth_dims[2] = {2, 4};
  const std::vector<uint8_t> rgb(3 * 8, 7);
  const std::vector<float> depth(8, 2.0f);
  WriteH5(path, &rgb, rgb_dims, H5T_STD_U8LE, &depth, depth_dims);
  EXPECT_NO_THROW(OpenDataset(Options("nyu-h5", root, "train"))->Get(0));
  std::string bytes = ReadFile(path);
  ASSERT_EQ(bytes[8], 0);  // superblock version 0: the root entry's scratch pad at 80 … 95
  const std::string addresses = bytes.substr(80, 16);
  const size_t message = bytes.find(addresses, 96);
  ASSERT_NE(message, std::string::npos);
  bytes.replace(message + 8, 8, std::string(8, '\xff'));
  WriteFileAtomic(path, bytes);
  const std::string error = ErrorOf([&] { OpenDataset(Options("nyu-h5", root, "train"))->Get(0); });
  EXPECT_NE(error.find("00001.h5: the root group's symbol table local heap points outside the file (corrupt HDF5 "
                       "metadata)"),
            std::string::npos)
      << error;
}

// A float type of a size other than 4 or 8 bytes is a corrupt type (fuzz_nyu_mat: 4 GB
// "floats" made HDF5 allocate a 4 GB conversion buffer).
TEST(NyuH5, FloatsOfOtherSizesAreAnErrorNamingTheType) {
  const hid_t type = H5Tcopy(H5T_IEEE_F32LE);
  ASSERT_GE(H5Tset_size(type, 32), 0);
  const std::string message = DeclaredDepthError("h5_float_size", type, nullptr);
  H5Tclose(type);
  EXPECT_NE(message.find("00001.h5: dataset 'depth' is float256, expected float32 or float64"), std::string::npos)
      << message;
}

// splits.mat's v5 container is checked before matio reads it (data/nyu.cc, CheckMatV5):
// fuzz_nyu_mat found matio allocating and clearing 6–8 GB for sizes read from a 300-byte
// corrupt file. Compressed splits (MATLAB's default) read as before.
TEST(NyuMat, CorruptSplitsMatIsAnErrorBeforeMatioAllocates) {
  const std::string dir = Fresh("mat_splits");
  const std::string out = dir + "/data";
  synth::WriteSynthFormat("nyu-mat", SmallSynth(), out, false);
  const std::string mat_path = out + "/nyu_depth_v2_labeled.mat", splits = out + "/splits.mat";
  const std::string good = ReadFile(splits);
  {
    mat_t* mat = Mat_CreateVer((dir + "/zipped.mat").c_str(), nullptr, MAT_FT_MAT5);
    double train[] = {1, 2, 3, 4}, test[] = {5, 6};
    size_t train_dims[2] = {4, 1}, test_dims[2] = {2, 1};
    matvar_t* a = Mat_VarCreate("trainNdxs", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, train_dims, train, 0);
    matvar_t* b = Mat_VarCreate("testNdxs", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, test_dims, test, 0);
    Mat_VarWrite(mat, a, MAT_COMPRESSION_ZLIB);
    Mat_VarWrite(mat, b, MAT_COMPRESSION_ZLIB);
    Mat_VarFree(a), Mat_VarFree(b), Mat_Close(mat);
  }
  DatasetOptions zipped = Options("nyu-mat", mat_path, "test");
  zipped.split_file = dir + "/zipped.mat";
  EXPECT_EQ(OpenDataset(zipped)->size(), 2u);

  const auto error_with = [&](const std::string& bytes) {
    WriteFileAtomic(splits, bytes);
    return ErrorOf([&] { OpenDataset(Options("nyu-mat", mat_path, "train")); });
  };
  EXPECT_NE(error_with(good.substr(0, good.size() - 20)).find("splits.mat: corrupt MAT file (truncated"), std::string::npos);
  EXPECT_NE(error_with(good.substr(0, 100)).find("splits.mat: truncated MAT file (no 128-byte header)"), std::string::npos);
  std::string huge = good;  // the first array's first dimension (after its tag, flags and dims tag)
  huge[160] = huge[161] = huge[162] = char(0xFF), huge[163] = 0x7F;
  EXPECT_NE(error_with(huge).find("splits.mat: corrupt MAT file (an array claims over"), std::string::npos)
      << error_with(huge);
  std::string overrun = good;  // the first array's size field
  overrun[132] = overrun[133] = char(0xFF);
  EXPECT_NE(error_with(overrun).find("splits.mat: corrupt MAT file (truncated: an element of"), std::string::npos)
      << error_with(overrun);
  std::string complex = good;  // the first array's flags: complex (fuzz_nyu_mat: a heap overflow)
  complex[145] = char(complex[145] | 0x08);
  EXPECT_NE(error_with(complex).find("splits.mat: 'trainNdxs' must be a double vector"), std::string::npos)
      << error_with(complex);
  const std::string zipped_bytes = ReadFile(dir + "/zipped.mat");
  std::string bad_zip = zipped_bytes;
  for (size_t k = 140; k < 150; ++k) bad_zip[k] = char(0xAA);
  EXPECT_NE(error_with(bad_zip).find("splits.mat: corrupt MAT file (bad compressed data)"), std::string::npos)
      << error_with(bad_zip);
  WriteFileAtomic(splits, good);
  EXPECT_EQ(OpenDataset(Options("nyu-mat", mat_path, "train"))->size(), 4u);
}

}  // namespace
}  // namespace bbc
