#include "runtime/basis_room.h"

#include <opencv2/imgproc.hpp>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "common/check.h"

namespace bbc {

Eigen::VectorXd BestFitWeights(const BasisDepth& b, const cv::Mat& target, const cv::Mat& mask) {
  const int n = b.num_bases();
  BBC_CHECK(target.type() == CV_32FC1 && mask.type() == CV_8UC1 && target.size() == b.size() && mask.size() == b.size())
      << "BestFitWeights: a CV_32F target and a CV_8U mask of the bases' size";
  Eigen::MatrixXd AtA = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd Atb = Eigen::VectorXd::Zero(n), row(n);
  for (int y = 0; y < target.rows; ++y) {
    for (int x = 0; x < target.cols; ++x) {
      if (!mask.at<uchar>(y, x)) continue;
      for (int i = 0; i < n; ++i) row[i] = b.bases[i].at<float>(y, x);
      AtA.noalias() += row * row.transpose();
      Atb += row * static_cast<double>(target.at<float>(y, x));
    }
  }
  if (AtA.diagonal().maxCoeff() <= 0) return Eigen::VectorXd::Zero(n);
  AtA.diagonal().array() += 1e-9 * std::max(1.0, AtA.diagonal().maxCoeff());
  return AtA.ldlt().solve(Atb);
}

std::vector<double> BasisLocality(const BasisDepth& b, const cv::Mat& near, double sigma_px) {
  BBC_CHECK(near.type() == CV_8UC1 && near.size() == b.size()) << "BasisLocality: a CV_8U mask of the bases' size";
  const double area = static_cast<double>(cv::countNonZero(near)) / near.total();
  cv::Mat weight;
  cv::Mat(near > 0).convertTo(weight, CV_64F, 1.0 / 255);
  std::vector<double> out;
  for (const cv::Mat& basis : b.bases) {
    cv::Mat blurred, high;
    cv::GaussianBlur(basis, blurred, cv::Size(), sigma_px, sigma_px, cv::BORDER_REFLECT);
    cv::subtract(basis, blurred, high, cv::noArray(), CV_64F);
    high = high.mul(high);
    const double total = cv::sum(high)[0], on = cv::sum(high.mul(weight))[0];
    // Round-off of a flat basis is not high-frequency energy.
    const double floor = 1e-10 * cv::norm(basis, cv::NORM_L2SQR);
    out.push_back(total > floor && area > 0 && area < 1 ? (on / total) / area : std::numeric_limits<double>::quiet_NaN());
  }
  return out;
}

}  // namespace bbc
