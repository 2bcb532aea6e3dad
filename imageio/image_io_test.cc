#include "imageio/image_io.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <opencv2/imgcodecs.hpp>

#include "common/check.h"
#include "common/file_util.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

cv::Mat RampDepth() {
  cv::Mat depth(48, 64, CV_32F);
  for (int y = 0; y < depth.rows; ++y) {
    for (int x = 0; x < depth.cols; ++x) depth.at<float>(y, x) = 0.5f + 0.0731f * x + 0.013f * y;
  }
  depth.at<float>(3, 5) = 0.0f;  // missing
  return depth;
}

TEST(DepthPng, RoundTripWithinHalfAStep) {
  for (double scale : {1000.0, 5000.0}) {
    const std::string path = testing::TempDir() + "/depth_" + std::to_string(int(scale)) + ".png";
    const cv::Mat depth = RampDepth();
    WriteDepthPng(path, depth, scale);
    const cv::Mat raw = cv::imread(path, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(raw.type(), CV_16UC1);
    EXPECT_EQ(raw.at<uint16_t>(0, 1), static_cast<uint16_t>(std::lround(double(depth.at<float>(0, 1)) * scale)));
    const cv::Mat back = ReadDepthPng(path, scale);
    ASSERT_EQ(back.type(), CV_32FC1);
    double max_error = 0;
    for (int y = 0; y < depth.rows; ++y) {
      for (int x = 0; x < depth.cols; ++x) {
        max_error = std::max(max_error, std::abs(double(back.at<float>(y, x)) - depth.at<float>(y, x)));
      }
    }
    EXPECT_LE(max_error, 0.5 / scale + 1e-6);
    EXPECT_EQ(back.at<float>(3, 5), 0.0f);
  }
}

TEST(DepthPng, RejectsUnstorableDepths) {
  cv::Mat depth = RampDepth();
  depth.at<float>(1, 1) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(ThrowsErrorWith(
      [&] { WriteDepthPng(testing::TempDir() + "/nan.png", depth, 1000); },
      "nan.png: depth nan m at pixel (1, 1) cannot be stored as uint16 with scale 1000 (range 0 … 65.535 m)"));
  depth = RampDepth();
  depth.at<float>(1, 1) = 14.0f;  // > 65535 / 5000
  try {
    WriteDepthPng(testing::TempDir() + "/far.png", depth, 5000);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("far.png"), std::string::npos);
  }
}

TEST(DepthPng, ReadErrorsNameTheFile) {
  const std::string dir = testing::TempDir();
  WriteFileAtomic(dir + "/corrupt.png", "\x89PNG\r\n\x1a\n garbage");
  EXPECT_TRUE(ThrowsErrorWith([&] { ReadDepthPng(dir + "/corrupt.png", 1000); },
                              "corrupt.png: truncated PNG (ends before its IEND chunk)"));
  WriteImage(dir + "/color8.png", cv::Mat(8, 8, CV_8UC3, cv::Scalar(1, 2, 3)));
  try {
    ReadDepthPng(dir + "/color8.png", 1000);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("color8.png: depth image must be single-channel uint16"),
              std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(ThrowsErrorWith([&] { ReadDepthPng(dir + "/missing.png", 1000); },
                              "missing.png: cannot open: No such file or directory"));
}

TEST(Colorize, InvalidIsBlackAndRangeMatters) {
  const cv::Mat depth = RampDepth();
  const cv::Mat color = ColorizeDepth(depth, 0.5, 6.0);
  ASSERT_EQ(color.type(), CV_8UC3);
  EXPECT_EQ(color.at<cv::Vec3b>(3, 5), cv::Vec3b(0, 0, 0));
  EXPECT_NE(color.at<cv::Vec3b>(0, 0), color.at<cv::Vec3b>(47, 63));
  const cv::Mat automatic = ColorizeDepth(depth);
  EXPECT_NE(automatic.at<cv::Vec3b>(0, 0), automatic.at<cv::Vec3b>(47, 63));
  cv::Mat confidence(4, 4, CV_32F, cv::Scalar(0.0f));
  confidence.at<float>(2, 2) = 5.0f;
  const cv::Mat c = ColorizeConfidence(confidence, 5.0);
  EXPECT_NE(c.at<cv::Vec3b>(0, 0), c.at<cv::Vec3b>(2, 2));
  const cv::Mat s = ColorizeSigned(cv::Mat(2, 2, CV_32F, cv::Scalar(-1.0f)), 1.0);
  EXPECT_EQ(s.type(), CV_8UC3);
}

TEST(Montage, TilesInAGrid) {
  std::vector<cv::Mat> tiles = {cv::Mat(10, 20, CV_8UC3, cv::Scalar(255, 0, 0)),
                                cv::Mat(10, 20, CV_8UC1, cv::Scalar(128)),
                                cv::Mat(5, 10, CV_8UC3, cv::Scalar(0, 0, 255))};
  const cv::Mat m = MakeMontage(tiles, 2);
  EXPECT_EQ(m.cols, 40);
  EXPECT_EQ(m.rows, 20);
  EXPECT_EQ(m.at<cv::Vec3b>(15, 5), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(m.at<cv::Vec3b>(5, 25), cv::Vec3b(128, 128, 128));
}


// The structure check before decoding (docs/reliability.md): truncated / corrupt PNG and JPEG
// files are one error line naming the file, and libpng / libjpeg print nothing of their own.
std::string DecodeError(const std::string& bytes) {
  testing::internal::CaptureStderr();
  std::string message;
  try {
    DecodeImage(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), cv::IMREAD_UNCHANGED, "img");
  } catch (const Error& e) {
    message = e.what();
  }
  const std::string printed = testing::internal::GetCapturedStderr();
  EXPECT_EQ(printed, "") << "the codec printed its own line";
  return message;
}

std::string Encoded(const char* ext) {
  cv::Mat image(20, 30, CV_8UC3);
  cv::randu(image, 0, 255);
  std::vector<uint8_t> bytes;
  EXPECT_TRUE(cv::imencode(ext, image, bytes));
  return std::string(bytes.begin(), bytes.end());
}

TEST(ImageStructure, TruncatedOrCorruptPngAndJpegAreOneCleanLine) {
  const std::string png = Encoded(".png"), jpg = Encoded(".jpg");
  EXPECT_EQ(DecodeError(png), "");
  EXPECT_EQ(DecodeError(jpg), "");
  EXPECT_EQ(DecodeError(png.substr(0, png.size() / 2)), "img: truncated PNG (chunk IDAT is cut off)");
  EXPECT_EQ(DecodeError(png.substr(0, png.size() - 12)), "img: truncated PNG (ends before its IEND chunk)");
  std::string flipped = png;
  flipped[png.size() / 2] ^= 0x10;
  EXPECT_EQ(DecodeError(flipped), "img: corrupt PNG (CRC error in chunk IDAT)");
  std::string wide = png;  // IHDR width (bytes 16–19) = 100000, CRC fixed up
  wide[17] = 0x01, wide[18] = char(0x86), wide[19] = char(0xA0);
  const uLong crc = crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(wide.data() + 12), 17);
  for (int i = 0; i < 4; ++i) wide[29 + i] = char((crc >> (24 - 8 * i)) & 0xFF);
  EXPECT_EQ(DecodeError(wide), "img: the PNG header's size is 100000×20, expected 1 … 16384 pixels a side (corrupt header?)");
  EXPECT_EQ(DecodeError(jpg.substr(0, jpg.size() / 2)), "img: truncated JPEG (no end-of-image marker)");
  for (size_t cut : {size_t(150), size_t(212), size_t(300)}) {
    EXPECT_NE(DecodeError(jpg.substr(0, cut)).find("img: truncated JPEG ("), std::string::npos) << cut;
  }
  EXPECT_NE(DecodeError(jpg.substr(0, 30)).find("img: truncated JPEG"), std::string::npos);
  EXPECT_EQ(DecodeError(""), "img: not a readable image (empty file)");
  // Any other format is refused before OpenCV picks a decoder by the content: a DICOM
  // preamble (128 bytes + "DICM") reached GDCM, which aborted the process on the corrupt rest
  // (fuzz_tum, fuzz_scannet_frames; their inputs are in fuzz/regressions/).
  const std::string other = "img: not a PNG or JPEG image (corrupt, or a format bbc does not read)";
  EXPECT_EQ(DecodeError("GIF89a junk"), other);
  EXPECT_EQ(DecodeError(std::string(128, '\xff') + "DICM" + std::string(40, '\xff')), other);
  EXPECT_EQ(DecodeError("BM" + std::string(60, '\0')), other);
  std::vector<uint8_t> bmp;
  cv::imencode(".bmp", cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)), bmp);
  EXPECT_EQ(DecodeError(std::string(bmp.begin(), bmp.end())), other) << "a whole BMP too";
}

}  // namespace
}  // namespace bbc
