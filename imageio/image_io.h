#pragma once

// Image and depth-map files, and the colour maps used for every picture we write.

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace bbc {

// Encodes `image` by the extension of `path` (png, jpg, …) and writes it atomically.
// Throws bbc::Error naming the path.
void WriteImage(const std::string& path, const cv::Mat& image);
// Reads a PNG or JPEG image as stored (cv::IMREAD_UNCHANGED) unless `flags` says otherwise;
// throws bbc::Error naming the path when it is missing, another format, or cannot be decoded.
cv::Mat ReadImage(const std::string& path, int flags = -1);
// Decodes an encoded image in memory as ReadImage does; `source` names it in errors.
cv::Mat DecodeImage(const uint8_t* data, size_t size, int flags, const std::string& source);

// The largest image side any reader accepts from a file's header (the real datasets' largest is
// ScanNet's 1296 px colour): a corrupt size field is an error before anything is allocated.
constexpr uint64_t kMaxImageSide = 16384;
// Throws bbc::Error "<source>: <what> is W×H, expected 1 … 16384 pixels a side (corrupt
// header?)" unless both sides are in 1 … kMaxImageSide.
void CheckImageSize(uint64_t width, uint64_t height, const std::string& source, const std::string& what);

// The structure check DecodeImage runs before OpenCV sees the bytes (docs/reliability.md): a
// PNG must hold its chunks whole with valid CRCs up to IEND, a JPEG its segments up to the
// first scan and an end-of-image marker, and either must be 1 … 16384 pixels a side.
// Truncated or corrupt files are one bbc::Error line naming `source` — before libpng /
// libjpeg would print their own warnings or allocate what a corrupt header claims. Every
// other format is refused: OpenCV would pick a decoder by the content (fuzzing found GDCM,
// its DICOM reader, aborting the process on a corrupt file named .png), and every dataset
// format we read stores PNG or JPEG.
void CheckEncodedImage(const uint8_t* data, size_t size, const std::string& source);

// Depth PNG: uint16 with value = depth_m · scale (scale 1000 → millimetres, TUM uses 5000),
// 0 = missing. `depth_m` is CV_32F metres with 0 = missing. Rounds to the nearest step.
// Throws bbc::Error on NaN/inf/negative depths or depths above 65535 / scale.
cv::Mat DepthToUint16(const cv::Mat& depth_m, double scale, const std::string& what);
void WriteDepthPng(const std::string& path, const cv::Mat& depth_m, double scale);
// Reads a uint16 PNG and returns CV_32F metres; throws bbc::Error naming the file when it
// is missing, not single-channel or not 16-bit.
cv::Mat ReadDepthPng(const std::string& path, double scale);

// Colourizes metric depth (CV_32F) with the turbo colour map over [min_depth, max_depth];
// 0 or non-finite pixels are black. With min_depth >= max_depth, the range is taken from the
// valid pixels (2nd–98th percentile). Returns CV_8UC3 BGR.
cv::Mat ColorizeDepth(const cv::Mat& depth_m, double min_depth = 0.0, double max_depth = 0.0);
// Colourizes a non-negative confidence map (CV_32F) with the viridis-like "magma" map over
// [0, max_value] (max_value <= 0: the 98th percentile). Returns CV_8UC3 BGR.
cv::Mat ColorizeConfidence(const cv::Mat& confidence, double max_value = 0.0);
// Colourizes a signed map (e.g. a depth basis) symmetric around 0, blue < 0 < red.
cv::Mat ColorizeSigned(const cv::Mat& values, double max_abs = 0.0);

// Percentile q ∈ [0, 1] of the finite (and, with positive_only, positive) values of a CV_32F
// map; 0 when there are none.
double Percentile(const cv::Mat& values, double q, bool positive_only);

// The colour maps above, for colour bars.
enum class ColorScale { kNone, kDepth, kConfidence, kSigned };

// A picture tile a person can read: scaled up to at least `min_width` pixels (nearest
// neighbour), a caption above and, unless scale is kNone, a colour bar below running from lo
// to hi with tick labels in `unit`.
cv::Mat LabelledTile(const cv::Mat& picture, const std::string& caption, ColorScale scale = ColorScale::kNone,
                     double lo = 0, double hi = 1, const std::string& unit = "", int min_width = 320);

// Tiles images (all CV_8UC3 or CV_8UC1, converted to BGR) into a grid with `columns`,
// each resized to the first image's size.
cv::Mat MakeMontage(const std::vector<cv::Mat>& images, int columns);

}  // namespace bbc
