#include "imageio/image_io.h"

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "common/check.h"
#include "common/file_util.h"

namespace bbc {
namespace {

std::string Extension(const std::string& path) {
  const size_t dot = path.find_last_of('.');
  const size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  return path.substr(dot);
}

}  // namespace

double Percentile(const cv::Mat& values, double q, bool positive_only) {
  std::vector<float> v;
  v.reserve(values.total());
  for (int y = 0; y < values.rows; ++y) {
    const float* row = values.ptr<float>(y);
    for (int x = 0; x < values.cols; ++x) {
      if (std::isfinite(row[x]) && (!positive_only || row[x] > 0)) v.push_back(row[x]);
    }
  }
  if (v.empty()) return 0.0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

namespace {

cv::Mat ApplyMap(const cv::Mat& values, double lo, double hi, int colormap, bool invalid_black) {
  BBC_CHECK_EQ(values.type(), CV_32FC1) << "colourize expects CV_32F";
  cv::Mat scaled(values.size(), CV_8UC1);
  cv::Mat invalid(values.size(), CV_8UC1, cv::Scalar(0));
  const double span = std::max(hi - lo, 1e-12);
  for (int y = 0; y < values.rows; ++y) {
    const float* in = values.ptr<float>(y);
    uint8_t* out = scaled.ptr<uint8_t>(y);
    uint8_t* bad = invalid.ptr<uint8_t>(y);
    for (int x = 0; x < values.cols; ++x) {
      const float v = in[x];
      if (!std::isfinite(v) || (invalid_black && v <= 0)) {
        out[x] = 0;
        bad[x] = 255;
        continue;
      }
      out[x] = cv::saturate_cast<uint8_t>(255.0 * (v - lo) / span);
    }
  }
  cv::Mat color;
  cv::applyColorMap(scaled, color, colormap);
  color.setTo(cv::Scalar(0, 0, 0), invalid);
  return color;
}

}  // namespace

void WriteImage(const std::string& path, const cv::Mat& image) {
  if (image.empty()) BBC_THROW() << "empty image for " << path;
  std::vector<uint8_t> buffer;
  bool ok = false;
  try {
    ok = cv::imencode(Extension(path), image, buffer);
  } catch (const cv::Exception& e) {
    BBC_THROW() << path << ": cannot encode image: " << e.what();
  }
  if (!ok) BBC_THROW() << path << ": cannot encode image";
  WriteFileAtomic(path, std::string(buffer.begin(), buffer.end()));
}

namespace {

uint32_t BigEndian(const uint8_t* p, int bytes) {
  uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

void CheckPng(const uint8_t* data, size_t size, const std::string& source) {
  size_t at = 8;
  bool first = true;
  while (true) {
    if (size - at < 12) BBC_THROW() << source << ": truncated PNG (ends before its IEND chunk)";
    const uint32_t length = BigEndian(data + at, 4);
    const uint8_t* type = data + at + 4;
    for (int i = 0; i < 4; ++i) {
      if (!std::isalpha(type[i])) BBC_THROW() << source << ": corrupt PNG (bad chunk name at byte " << at + 4 << ")";
    }
    const std::string name(reinterpret_cast<const char*>(type), 4);
    if (length > size - at - 12) BBC_THROW() << source << ": truncated PNG (chunk " << name << " is cut off)";
    const uint32_t crc = BigEndian(type + 4 + length, 4);
    if (crc32(crc32(0L, Z_NULL, 0), type, length + 4) != crc) {
      BBC_THROW() << source << ": corrupt PNG (CRC error in chunk " << name << ")";
    }
    if (first) {
      if (name != "IHDR" || length != 13) BBC_THROW() << source << ": corrupt PNG (no IHDR chunk first)";
      CheckImageSize(BigEndian(type + 4, 4), BigEndian(type + 8, 4), source, "the PNG header's size");
      first = false;
    }
    if (name == "IEND") return;
    at += 12 + length;
  }
}

void CheckJpeg(const uint8_t* data, size_t size, const std::string& source) {
  size_t at = 2;
  bool frame = false;
  while (true) {
    if (at >= size || data[at] != 0xFF) BBC_THROW() << source << ": corrupt or truncated JPEG (no marker at byte " << at << ")";
    while (at < size && data[at] == 0xFF) ++at;
    if (at >= size) BBC_THROW() << source << ": truncated JPEG (ends in its header)";
    const uint8_t marker = data[at++];
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) continue;  // no length
    if (marker == 0xD9) BBC_THROW() << source << ": corrupt JPEG (end-of-image before any scan)";
    if (size - at < 2) BBC_THROW() << source << ": truncated JPEG (ends in its header)";
    const uint32_t length = BigEndian(data + at, 2);
    if (length < 2 || length > size - at) BBC_THROW() << source << ": truncated JPEG (segment at byte " << at << " is cut off)";
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      if (length < 8) BBC_THROW() << source << ": corrupt JPEG (short frame header)";
      CheckImageSize(BigEndian(data + at + 5, 2), BigEndian(data + at + 3, 2), source, "the JPEG header's size");
      frame = true;
    }
    if (marker == 0xDA) {
      if (!frame) BBC_THROW() << source << ": corrupt JPEG (scan before the frame header)";
      break;
    }
    at += length;
  }
  // The entropy-coded data runs to the end-of-image marker, the file's last two bytes (some
  // writers pad after it: allow a few bytes).
  size_t end = size;
  while (end > at && size - end < 64 && !(data[end - 2] == 0xFF && data[end - 1] == 0xD9)) --end;
  if (end - at < 2 || !(data[end - 2] == 0xFF && data[end - 1] == 0xD9)) {
    BBC_THROW() << source << ": truncated JPEG (no end-of-image marker)";
  }
}

}  // namespace

void CheckImageSize(uint64_t width, uint64_t height, const std::string& source, const std::string& what) {
  if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide) {
    BBC_THROW() << source << ": " << what << " is " << width << "×" << height << ", expected 1 … "
                << kMaxImageSide << " pixels a side (corrupt header?)";
  }
}

void CheckEncodedImage(const uint8_t* data, size_t size, const std::string& source) {
  static const uint8_t kPng[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (size >= 8 && std::memcmp(data, kPng, 8) == 0) return CheckPng(data, size, source);
  if (size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF) return CheckJpeg(data, size, source);
  BBC_THROW() << source << ": not a PNG or JPEG image (corrupt, or a format bbc does not read)";
}

cv::Mat DecodeImage(const uint8_t* data, size_t size, int flags, const std::string& source) {
  if (size == 0) BBC_THROW() << source << ": not a readable image (empty file)";
  CheckEncodedImage(data, size, source);
  cv::Mat image;
  try {
    image = cv::imdecode(cv::Mat(1, static_cast<int>(std::min<size_t>(size, INT32_MAX)), CV_8UC1,
                                 const_cast<uint8_t*>(data)),
                         flags);
  } catch (const cv::Exception&) {
    image.release();
  }
  if (image.empty()) BBC_THROW() << source << ": not a readable image (corrupt or unknown format)";
  return image;
}

cv::Mat ReadImage(const std::string& path, int flags) {
  const std::string bytes = ReadFile(path);
  return DecodeImage(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), flags, path);
}

cv::Mat DepthToUint16(const cv::Mat& depth_m, double scale, const std::string& what) {
  BBC_CHECK_EQ(depth_m.type(), CV_32FC1) << what;
  BBC_CHECK_GT(scale, 0.0) << what;
  cv::Mat out(depth_m.size(), CV_16UC1);
  const double max_depth = 65535.0 / scale;
  for (int y = 0; y < depth_m.rows; ++y) {
    const float* in = depth_m.ptr<float>(y);
    uint16_t* o = out.ptr<uint16_t>(y);
    for (int x = 0; x < depth_m.cols; ++x) {
      const double d = in[x];
      if (!std::isfinite(d) || d < 0 || d * scale > 65535.5) {
        BBC_THROW() << what << ": depth " << d << " m at pixel (" << x << ", " << y
                    << ") cannot be stored as uint16 with scale " << scale << " (range 0 … "
                    << max_depth << " m)";
      }
      o[x] = static_cast<uint16_t>(std::lround(d * scale));
    }
  }
  return out;
}

void WriteDepthPng(const std::string& path, const cv::Mat& depth_m, double scale) {
  WriteImage(path, DepthToUint16(depth_m, scale, path));
}

cv::Mat ReadDepthPng(const std::string& path, double scale) {
  const cv::Mat raw = ReadImage(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (raw.type() != CV_16UC1) {
    BBC_THROW() << path << ": depth image must be single-channel uint16, got "
                << raw.channels() << " channel(s) of " << (raw.depth() == CV_8U ? "uint8" : "another type");
  }
  cv::Mat depth;
  raw.convertTo(depth, CV_32F, 1.0 / scale);
  return depth;
}

cv::Mat ColorizeDepth(const cv::Mat& depth_m, double min_depth, double max_depth) {
  if (min_depth >= max_depth) {
    min_depth = Percentile(depth_m, 0.02, true);
    max_depth = Percentile(depth_m, 0.98, true);
  }
  return ApplyMap(depth_m, min_depth, max_depth, cv::COLORMAP_TURBO, true);
}

cv::Mat ColorizeConfidence(const cv::Mat& confidence, double max_value) {
  if (max_value <= 0) max_value = std::max(Percentile(confidence, 0.98, false), 1e-6);
  return ApplyMap(confidence, 0.0, max_value, cv::COLORMAP_MAGMA, false);
}

cv::Mat ColorizeSigned(const cv::Mat& values, double max_abs) {
  if (max_abs <= 0) {
    cv::Mat abs_values = cv::abs(values);
    max_abs = std::max(Percentile(abs_values, 0.98, false), 1e-12);
  }
  return ApplyMap(values, -max_abs, max_abs, cv::COLORMAP_JET, false);
}

cv::Mat MakeMontage(const std::vector<cv::Mat>& images, int columns) {
  BBC_CHECK(!images.empty());
  BBC_CHECK_GT(columns, 0);
  const cv::Size size = images[0].size();
  const int rows = (static_cast<int>(images.size()) + columns - 1) / columns;
  cv::Mat montage(rows * size.height, std::min<int>(columns, images.size()) * size.width,
                  CV_8UC3, cv::Scalar(0, 0, 0));
  for (size_t i = 0; i < images.size(); ++i) {
    cv::Mat tile = images[i];
    BBC_CHECK(tile.depth() == CV_8U && (tile.channels() == 1 || tile.channels() == 3))
        << "montage tile " << i;
    if (tile.channels() == 1) cv::cvtColor(tile, tile, cv::COLOR_GRAY2BGR);
    if (tile.size() != size) cv::resize(tile, tile, size, 0, 0, cv::INTER_AREA);
    const int r = static_cast<int>(i) / columns, c = static_cast<int>(i) % columns;
    tile.copyTo(montage(cv::Rect(c * size.width, r * size.height, size.width, size.height)));
  }
  return montage;
}

namespace {

int ColorMapOf(ColorScale scale) {
  switch (scale) {
    case ColorScale::kDepth: return cv::COLORMAP_TURBO;
    case ColorScale::kConfidence: return cv::COLORMAP_MAGMA;
    default: return cv::COLORMAP_JET;
  }
}

void PutText(cv::Mat& image, const std::string& text, cv::Point at, double scale) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

int TextWidth(const std::string& text, double scale) {
  int baseline = 0;
  return cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline).width;
}

}  // namespace

cv::Mat LabelledTile(const cv::Mat& picture, const std::string& caption, ColorScale scale, double lo, double hi,
                     const std::string& unit, int min_width) {
  BBC_CHECK(picture.depth() == CV_8U && (picture.channels() == 1 || picture.channels() == 3)) << "tile " << caption;
  cv::Mat tile = picture;
  if (tile.channels() == 1) cv::cvtColor(tile, tile, cv::COLOR_GRAY2BGR);
  if (tile.cols < min_width) {
    const double f = std::ceil(static_cast<double>(min_width) / tile.cols);
    cv::resize(tile, tile, cv::Size(), f, f, cv::INTER_NEAREST);
  }
  const int w = tile.cols, caption_h = 22, bar_h = scale == ColorScale::kNone ? 0 : 38;
  cv::Mat out(caption_h + tile.rows + bar_h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  PutText(out, caption, {4, 16}, 0.45);
  tile.copyTo(out(cv::Rect(0, caption_h, w, tile.rows)));
  if (scale == ColorScale::kNone) return out;
  // The bar: 12 px of the colour map from lo to hi, ticks and labels below.
  const int margin = 24, y = caption_h + tile.rows + 4, bar_w = w - 2 * margin;
  cv::Mat ramp(1, bar_w, CV_32F);
  for (int x = 0; x < bar_w; ++x) ramp.at<float>(0, x) = static_cast<float>(lo + (hi - lo) * x / std::max(1, bar_w - 1));
  cv::Mat bar = ApplyMap(ramp, lo, hi, ColorMapOf(scale), false);
  cv::resize(bar, bar, cv::Size(bar_w, 12), 0, 0, cv::INTER_NEAREST);
  bar.copyTo(out(cv::Rect(margin, y, bar_w, 12)));
  for (int k = 0; k <= 4; ++k) {
    const double v = lo + (hi - lo) * k / 4.0;
    const int x = margin + (bar_w - 1) * k / 4;
    cv::line(out, {x, y + 12}, {x, y + 16}, cv::Scalar(0, 0, 0), 1);
    char text[32];
    std::snprintf(text, sizeof(text), "%.3g%s", v, k == 4 ? unit.c_str() : "");
    const int tw = TextWidth(text, 0.38);
    PutText(out, text, {std::clamp(x - tw / 2, 0, w - tw), y + 30}, 0.38);
  }
  return out;
}

}  // namespace bbc
