#include "bench/reference.h"

#include <Eigen/Core>
#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "common/timer.h"

namespace bbc {

double ReferenceWorkloadMs() {
  const Eigen::MatrixXd a = Eigen::MatrixXd::Random(256, 256), b = Eigen::MatrixXd::Random(256, 256);
  cv::Mat image(480, 640, CV_32F), blurred;
  cv::randu(image, 0, 1);
  std::vector<double> ms;
  volatile double sink = 0;  // keeps the work from being optimized away
  for (int r = 0; r < 5; ++r) {
    Timer t;
    for (int k = 0; k < 4; ++k) sink += (a * b).trace();
    for (int k = 0; k < 10; ++k) cv::GaussianBlur(image, blurred, cv::Size(9, 9), 2.0);
    sink += blurred.at<float>(0, 0);
    ms.push_back(t.ElapsedMs());
  }
  std::sort(ms.begin(), ms.end());
  return ms[2];
}

void AddReferenceRatios(Json& row, double reference_ms) {
  if (row.is_array()) {
    for (Json& item : row) AddReferenceRatios(item, reference_ms);
    return;
  }
  if (!row.is_object() || !(reference_ms > 0)) return;
  Json added = Json::object();
  for (auto it = row.begin(); it != row.end(); ++it) {
    const std::string& key = it.key();
    if (it->is_object() || it->is_array()) {
      AddReferenceRatios(*it, reference_ms);
      continue;
    }
    if (!it->is_number() || key.find("_per_reference") != std::string::npos || key.find("_in_references") != std::string::npos) continue;
    const double value = it->get<double>();
    if (key.size() > 6 && key.compare(key.size() - 6, 6, "_per_s") == 0) {
      added[key.substr(0, key.size() - 6) + "_per_reference"] = value * reference_ms / 1e3;
    } else if (key.rfind("ms_", 0) == 0 || key.find("_ms") != std::string::npos) {
      added[key + "_in_references"] = value / reference_ms;
    }
  }
  for (auto it = added.begin(); it != added.end(); ++it) row[it.key()] = *it;
}

Json ReferenceRecord(double before_ms, double after_ms) {
  return {{"ms_before", before_ms}, {"ms_after", after_ms}, {"ms", 0.5 * (before_ms + after_ms)}};
}

}  // namespace bbc
