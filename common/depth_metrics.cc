#include "common/depth_metrics.h"

#include <algorithm>
#include <cmath>

#include "common/check.h"

namespace bbc {

DepthMetrics ComputeDepthMetrics(const cv::Mat& pred, const cv::Mat& gt, const cv::Mat& mask) {
  BBC_CHECK_EQ(pred.type(), CV_32FC1);
  BBC_CHECK_EQ(gt.type(), CV_32FC1);
  BBC_CHECK(pred.size() == gt.size()) << "prediction and ground truth sizes differ";
  BBC_CHECK(mask.empty() || (mask.type() == CV_8UC1 && mask.size() == gt.size()));
  double se = 0, ae = 0, ise = 0, iae = 0, rel = 0;
  int64_t n = 0, d1 = 0, d2 = 0, d3 = 0, w10 = 0;
  for (int y = 0; y < gt.rows; ++y) {
    const float* g = gt.ptr<float>(y);
    const float* p = pred.ptr<float>(y);
    const uint8_t* m = mask.empty() ? nullptr : mask.ptr<uint8_t>(y);
    for (int x = 0; x < gt.cols; ++x) {
      if (!(g[x] > kMinValidDepth) || (m != nullptr && m[x] == 0)) continue;
      const double t = g[x], d = std::max(static_cast<double>(p[x]), 1e-6);
      const double e = d - t;
      se += e * e;
      ae += std::abs(e);
      const double ie = 1.0 / d - 1.0 / t;
      ise += ie * ie;
      iae += std::abs(ie);
      rel += std::abs(e) / t;
      const double ratio = std::max(t / d, d / t);
      d1 += ratio < 1.25;
      d2 += ratio < 1.25 * 1.25;
      d3 += ratio < 1.25 * 1.25 * 1.25;
      w10 += std::abs(e) / t < 0.1;
      ++n;
    }
  }
  DepthMetrics out;
  out.pixels = n;
  if (n == 0) return out;
  out.rmse = std::sqrt(se / n);
  out.mae = ae / n;
  out.irmse = 1e3 * std::sqrt(ise / n);
  out.imae = 1e3 * iae / n;
  out.rel = rel / n;
  out.delta1 = static_cast<double>(d1) / n;
  out.delta2 = static_cast<double>(d2) / n;
  out.delta3 = static_cast<double>(d3) / n;
  out.within10 = static_cast<double>(w10) / n;
  return out;
}

DepthMetrics AverageMetrics(const std::vector<DepthMetrics>& per_image) {
  DepthMetrics out;
  for (const DepthMetrics& m : per_image) {
    if (m.pixels == 0) continue;
    out.rmse += m.rmse;
    out.mae += m.mae;
    out.irmse += m.irmse;
    out.imae += m.imae;
    out.rel += m.rel;
    out.delta1 += m.delta1;
    out.delta2 += m.delta2;
    out.delta3 += m.delta3;
    out.within10 += m.within10;
    ++out.pixels;
  }
  if (out.pixels == 0) return out;
  const double k = 1.0 / out.pixels;
  for (double* v : {&out.rmse, &out.mae, &out.irmse, &out.imae, &out.rel, &out.delta1, &out.delta2,
                    &out.delta3, &out.within10}) {
    *v *= k;
  }
  return out;
}

Json MetricsToJson(const DepthMetrics& m) {
  return {{"rmse_m", m.rmse}, {"mae_m", m.mae}, {"irmse_per_km", m.irmse}, {"imae_per_km", m.imae},
          {"rel", m.rel}, {"delta1", m.delta1}, {"delta2", m.delta2}, {"delta3", m.delta3},
          {"within10", m.within10}, {"count", m.pixels}};
}

}  // namespace bbc
