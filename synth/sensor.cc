#include "synth/sensor.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/check.h"
#include "common/random.h"
#include "synth/texture.h"

namespace bbc::synth {
namespace {

// Uniform in [0, 1) and approximately standard normal from a hash.
inline double HashUniform(uint64_t h) { return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0); }
inline double HashGauss(uint64_t h) {
  double sum = 0;
  for (int k = 0; k < 4; ++k) sum += static_cast<double>((h >> (16 * k)) & 0xffff) / 65536.0;
  return (sum - 2.0) * 1.7320508;
}

// Kinect v1: baseline 7.5 cm, focal 580 px at 640 px width, disparity in 1/8 px steps.
constexpr double kBaseline = 0.075;
constexpr double kDisparityStep = 1.0 / 8.0;

}  // namespace

void ApplyCameraEffects(const FrameEffects& e, cv::Mat* bgr) {
  BBC_CHECK_EQ(bgr->type(), CV_8UC3);
  cv::Mat image;
  bgr->convertTo(image, CV_32FC3);
  const int w = image.cols, h = image.rows;
  const double cx = (w - 1) / 2.0, cy = (h - 1) / 2.0, r2_max = cx * cx + cy * cy;
  for (int v = 0; v < h; ++v) {
    cv::Vec3f* row = image.ptr<cv::Vec3f>(v);
    for (int u = 0; u < w; ++u) {
      // Vignetting: brightness × (1 − a · r²/r²max), the corners lose the share a.
      const double r2 = ((u - cx) * (u - cx) + (v - cy) * (v - cy)) / r2_max;
      const double fall = 1.0 - e.vignetting * r2;
      for (int c = 0; c < 3; ++c) row[u][c] = static_cast<float>(row[u][c] * e.gain[c] * fall);
    }
  }
  if (e.blur_sigma > 0) cv::GaussianBlur(image, image, cv::Size(0, 0), e.blur_sigma);
  image.convertTo(*bgr, CV_8UC3);
  if (e.jpeg_quality > 0) {
    std::vector<uchar> bytes;
    cv::imencode(".jpg", *bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, e.jpeg_quality});
    *bgr = cv::imdecode(bytes, cv::IMREAD_COLOR);
  }
}

cv::Mat ApplyDepthSensor(const FrameEffects& e, const DomainOptions& o, const RenderedFrame& frame, double fx,
                         uint64_t seed) {
  const cv::Mat& exact = frame.depth;
  if (!e.sensor) return exact.clone();
  BBC_CHECK(!frame.albedo.empty() && !frame.incidence.empty()) << "ApplyDepthSensor needs the surface buffers";
  const int w = exact.cols, h = exact.rows;
  // The nearest depth around each pixel: a pixel farther than it by the edge ratio lies in
  // the shadow of a depth edge (the projector and the camera see the edge from two sides).
  // The window is wider than high, as the Kinect's horizontal baseline makes its shadows.
  cv::Mat far_as_inf = exact.clone();
  far_as_inf.setTo(1e9f, exact <= 0);
  cv::Mat nearest;
  const int rx = static_cast<int>(std::ceil(e.edge_hole_px)), ry = std::max(0, rx / 2);
  cv::erode(far_as_inf, nearest, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * rx + 1, 2 * ry + 1)));
  const double f640 = fx * 640.0 / w;
  const double dropout_threshold = 1.0 - 2.5 * e.dropout_share;  // value noise above it: a hole
  cv::Mat depth(h, w, CV_32FC1);
  for (int v = 0; v < h; ++v) {
    const float* z_row = exact.ptr<float>(v);
    const float* near_row = nearest.ptr<float>(v);
    const float* albedo_row = frame.albedo.ptr<float>(v);
    const float* cos_row = frame.incidence.ptr<float>(v);
    float* out = depth.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      const double z = z_row[u];
      const uint64_t hash = HashCombine(seed, static_cast<uint64_t>(v) * 7919u + u);
      bool hole = !(z > 0) || z < e.min_depth || z > e.max_depth;
      // Ragged edges: each pixel in the edge's shadow is lost with probability 0.85.
      hole = hole || (z > near_row[u] * (1.0 + o.edge_ratio) && HashUniform(hash) < 0.85);
      hole = hole || albedo_row[u] < e.dark_albedo || cos_row[u] < e.grazing_cos;
      if (!hole && e.dropout_share > 0) {
        hole = ValueNoise(seed ^ 0xd20f, u / 3.0, v / 3.0) > dropout_threshold;
      }
      if (hole) {
        out[u] = 0.0f;
        continue;
      }
      double measured = z;
      if (o.depth_noise) measured += (0.0012 + 0.0019 * (z - 0.4) * (z - 0.4)) * HashGauss(HashCombine(hash, 1));
      if (o.quantization) {
        const double disparity = f640 * kBaseline / std::max(measured, 1e-3);
        const double quantized = std::max(kDisparityStep, std::round(disparity / kDisparityStep) * kDisparityStep);
        measured = f640 * kBaseline / quantized;
      }
      out[u] = static_cast<float>(measured);
    }
  }
  return depth;
}

}  // namespace bbc::synth
