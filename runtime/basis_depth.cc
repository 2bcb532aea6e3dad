#include "runtime/basis_depth.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "common/check.h"

namespace bbc {
namespace {

// Bilinear corner weights of (u, v) inside [0, W−1] × [0, H−1]. On the last column / row
// the cell to the left / above is taken (a = 1), which gives the same value and a one-sided
// gradient instead of a zero one.
struct Bilinear {
  int x0, y0, x1, y1;
  double ax, ay;
};

bool MakeBilinear(double u, double v, cv::Size size, Bilinear* b) {
  if (!(u >= 0.0 && v >= 0.0 && u <= size.width - 1 && v <= size.height - 1)) return false;
  b->x0 = std::min(static_cast<int>(std::floor(u)), std::max(size.width - 2, 0));
  b->y0 = std::min(static_cast<int>(std::floor(v)), std::max(size.height - 2, 0));
  b->x1 = std::min(b->x0 + 1, size.width - 1);
  b->y1 = std::min(b->y0 + 1, size.height - 1);
  b->ax = u - b->x0;
  b->ay = v - b->y0;
  return true;
}

// The four corner values of the cell of `b`.
struct Corners {
  double a00, a01, a10, a11;
};

Corners Read(const cv::Mat& m, const Bilinear& b) {
  return {m.at<float>(b.y0, b.x0), m.at<float>(b.y0, b.x1), m.at<float>(b.y1, b.x0), m.at<float>(b.y1, b.x1)};
}

double Interpolate(const Corners& c, const Bilinear& b) {
  const double top = (1 - b.ax) * c.a00 + b.ax * c.a01;
  const double bottom = (1 - b.ax) * c.a10 + b.ax * c.a11;
  return (1 - b.ay) * top + b.ay * bottom;
}

double At(const cv::Mat& m, const Bilinear& b) { return Interpolate(Read(m, b), b); }

// The derivatives of the bilinear interpolant w.r.t. u and v.
void Gradient(const Corners& c, const Bilinear& b, double* d_du, double* d_dv) {
  // A one-pixel-wide (or -high) image has no extent along that axis: the derivative is 0.
  *d_du = b.x1 > b.x0 ? (1 - b.ay) * (c.a01 - c.a00) + b.ay * (c.a11 - c.a10) : 0.0;
  *d_dv = b.y1 > b.y0 ? (1 - b.ax) * (c.a10 - c.a00) + b.ax * (c.a11 - c.a01) : 0.0;
}

}  // namespace

bool BasisDepth::SampleWithGradient(double u, double v, double* values, double* d_du, double* d_dv) const {
  Bilinear b;
  if (bases.empty() || !MakeBilinear(u, v, size(), &b)) return false;
  for (size_t i = 0; i < bases.size(); ++i) {
    const Corners c = Read(bases[i], b);  // read once for the value and the gradient
    values[i] = Interpolate(c, b);
    Gradient(c, b, &d_du[i], &d_dv[i]);
  }
  return true;
}

InterleavedBases::InterleavedBases(const BasisDepth& bd) : num_bases_(bd.num_bases()), size_(bd.size()) {
  for (const cv::Mat& basis : bd.bases) {
    BBC_CHECK(basis.type() == CV_32FC1 && basis.size() == size_) << "InterleavedBases: the bases must be CV_32FC1 of one size";
  }
  data_.resize(static_cast<size_t>(num_bases_) * size_.area());
  for (int i = 0; i < num_bases_; ++i) {
    for (int y = 0; y < size_.height; ++y) {
      const float* row = bd.bases[i].ptr<float>(y);
      float* out = data_.data() + (static_cast<size_t>(y) * size_.width) * num_bases_ + i;
      for (int x = 0; x < size_.width; ++x) out[static_cast<size_t>(x) * num_bases_] = row[x];
    }
  }
}

bool InterleavedBases::SampleWithGradient(double u, double v, double* values, double* d_du, double* d_dv) const {
  Cell cell;
  if (!Locate(u, v, &cell)) return false;
  Bilinear b;
  b.ax = cell.ax;
  b.ay = cell.ay;
  b.x0 = b.y0 = 0;
  b.x1 = cell.extent_u ? 1 : 0;
  b.y1 = cell.extent_v ? 1 : 0;
  for (int i = 0; i < num_bases_; ++i) {
    const Corners c = {cell.p00[i], cell.p01[i], cell.p10[i], cell.p11[i]};
    values[i] = Interpolate(c, b);
    Gradient(c, b, &d_du[i], &d_dv[i]);
  }
  return true;
}

bool BasisDepth::Sample(double u, double v, double* values) const {
  Bilinear b;
  if (bases.empty() || !MakeBilinear(u, v, size(), &b)) return false;
  for (size_t i = 0; i < bases.size(); ++i) values[i] = At(bases[i], b);
  return true;
}

double BasisDepth::SampleConfidence(double u, double v) const {
  if (confidence.empty()) return std::numeric_limits<double>::infinity();
  Bilinear b;
  if (!MakeBilinear(u, v, confidence.size(), &b)) return 0.0;
  return At(confidence, b);
}

cv::Mat BasisDepth::Depth(const Eigen::VectorXd& weights) const {
  BBC_CHECK_EQ(static_cast<int64_t>(weights.size()), static_cast<int64_t>(bases.size()))
      << "BasisDepth::Depth: one weight per basis";
  BBC_CHECK(!bases.empty()) << "BasisDepth::Depth: no bases";
  cv::Mat depth(size(), CV_32FC1, cv::Scalar(0));
  for (size_t i = 0; i < bases.size(); ++i) cv::scaleAdd(bases[i], weights[static_cast<Eigen::Index>(i)], depth, depth);
  return depth;
}

cv::Mat BasisDepth::ConfidenceMask(double threshold) const {
  if (confidence.empty()) return cv::Mat(size(), CV_8UC1, cv::Scalar(255));
  cv::Mat mask;
  cv::compare(confidence, threshold, mask, cv::CMP_GE);
  return mask;
}

WeightFit FitWeights(const BasisDepth& bd, const std::vector<SparseDepthPoint>& points, const WeightFitOptions& options) {
  const int n = bd.num_bases();
  BBC_CHECK(n > 0) << "FitWeights: the prediction has no bases";
  const std::string invalid = options.Validate();
  BBC_CHECK(invalid.empty()) << "FitWeights: " << invalid;
  std::vector<Eigen::VectorXd> rows;
  std::vector<double> depths;
  WeightFit fit;
  Eigen::VectorXd row(n);
  // Why points are dropped, so that "none usable" says which: depth, place, bases, confidence.
  int bad_depth = 0, outside = 0, not_finite = 0, unconfident = 0;
  for (const SparseDepthPoint& p : points) {
    bool ok = false;
    if (!(std::isfinite(p.depth) && p.depth > 0)) {
      ++bad_depth;
    } else if (!bd.Sample(p.u, p.v, row.data())) {
      ++outside;
    } else if (!row.allFinite()) {
      ++not_finite;
    } else if (!(bd.SampleConfidence(p.u, p.v) >= options.min_confidence)) {
      ++unconfident;
    } else {
      ok = true;
    }
    if (!ok) {
      ++fit.dropped;
      continue;
    }
    rows.push_back(row);
    depths.push_back(p.depth);
  }
  fit.used = static_cast<int>(rows.size());
  if (!(fit.used > 0)) {
    BBC_THROW() << "FitWeights: no usable sparse depth point (" << points.size() << " given: " << bad_depth
                << " with a depth that is not positive and finite, " << outside << " outside the image, " << not_finite
                << " where the bases are not finite, " << unconfident << " below the confidence threshold "
                << options.min_confidence << ")";
  }
  if (options.RefusesUnderdetermined() && fit.used < n)
    BBC_THROW() << "FitWeights: K = " << fit.used << " usable points < N = " << n << " bases (fit.underdetermined = error)";
  // One unweighted solve, then robust_iterations with the previous residuals' Huber weights.
  std::vector<double> w(rows.size(), 1.0);
  for (int it = 0; it <= options.robust_iterations; ++it) {
    if (it > 0) {
      for (size_t k = 0; k < rows.size(); ++k) {
        w[k] = FitRule::HuberWeight(rows[k].dot(fit.weights) - depths[k], options.HuberDelta(depths[k]));
      }
    }
    Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
    for (size_t k = 0; k < rows.size(); ++k) {
      gram.selfadjointView<Eigen::Lower>().rankUpdate(rows[k], w[k]);
      rhs += w[k] * depths[k] * rows[k];
    }
    gram = gram.selfadjointView<Eigen::Lower>();
    const auto solve = [&](double ridge, bool* singular) {
      Eigen::MatrixXd system = gram;
      system.diagonal().array() += FitRule::Lambda(ridge, gram.trace(), n);
      const Eigen::VectorXd x = system.ldlt().solve(rhs);
      const Eigen::VectorXd eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(system, Eigen::EigenvaluesOnly).eigenvalues();
      *singular = !x.allFinite() || FitRule::Singular(eigenvalues[0], eigenvalues[n - 1]);
      return x;
    };
    bool singular = false;
    fit.weights = solve(options.ridge, &singular);
    if (singular) fit.weights = solve(options.FallbackRidge(), &singular);
  }
  double sq = 0;
  for (size_t k = 0; k < rows.size(); ++k) sq += std::pow(rows[k].dot(fit.weights) - depths[k], 2);
  fit.rms = std::sqrt(sq / rows.size());
  if (!fit.weights.allFinite()) BBC_THROW() << "FitWeights: the fit is not finite (degenerate bases)";
  return fit;
}

std::vector<SparseDepthPoint> SparsePointsFromMap(const cv::Mat& sparse) {
  if (!(sparse.type() == CV_32FC1)) BBC_THROW() << "sparse depth map must be CV_32FC1 metres";
  std::vector<SparseDepthPoint> points;
  for (int y = 0; y < sparse.rows; ++y) {
    const float* row = sparse.ptr<float>(y);
    for (int x = 0; x < sparse.cols; ++x) {
      if (row[x] != 0.0f) points.push_back({static_cast<float>(x), static_cast<float>(y), row[x]});
    }
  }
  return points;
}

}  // namespace bbc
