#include "slam/relative_depth_factors.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "common/check.h"
#include "slam/depth_sampling.h"
#include "slam/robust_rows.h"

namespace bbc {
namespace {

using namespace factor_internal;

using RowStatus = FixedPoseRelativeDepthFactor::RowStatus;

// Whether the bilinear cell of `uv` (inside the image; chosen as BasisDepth::Sample chooses
// it) spans a depth edge: its largest corner depth above `ratio` times its smallest, or a
// corner depth not positive (DepthFactorOptions::max_cell_depth_ratio).
// The depth-edge rule on a cell's four corner depths.
bool CornersSpanDepthEdge(double d00, double d01, double d10, double d11, double ratio) {
  const double lo = std::min(std::min(d00, d01), std::min(d10, d11)), hi = std::max(std::max(d00, d01), std::max(d10, d11));
  return !(lo > 0) || !(hi <= ratio * lo);
}

template <class Weights>
bool SpansDepthEdge(const BasisDepth& bd, const Eigen::Vector2d& uv, const Weights& weights, double ratio) {
  const int w = bd.size().width, h = bd.size().height;
  const int x0 = std::min(static_cast<int>(uv.x()), std::max(w - 2, 0)), y0 = std::min(static_cast<int>(uv.y()), std::max(h - 2, 0));
  const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
  BasisVector values(bd.num_bases());
  const auto depth = [&](int x, int y) {
    bd.Sample(x, y, values.data());
    return values.dot(weights);
  };
  return CornersSpanDepthEdge(depth(x0, y0), depth(x1, y0), depth(x0, y1), depth(x1, y1), ratio);
}

// A relative row's second half: the camera point X of frame j sampled there, the residual
// r = (z − B_j(π(X))ᵀ w_j) / sigma, d r / d X and (where asked) d r / d w_j.
RowStatus SampleFrameJ(const InterleavedBases& bases_j, const BasisDepth& basis_depth_j, const PinholeCamera& camera,
                       const DepthFactorOptions& options, const Eigen::Vector3d& X, const double* weights_j, double* residual,
                       Eigen::RowVector3d* d_res_d_X, double* d_res_d_wj) {
  if (!(X.z() >= options.min_depth) || !X.allFinite()) return RowStatus::kInfeasible;
  const double inv_z = 1.0 / X.z();
  const double fx_x = camera.fx() * X.x() * inv_z, fy_y = camera.fy() * X.y() * inv_z;
  const double u = fx_x + camera.cx(), v = fy_y + camera.cy();
  InterleavedBases::Cell cell;
  if (!bases_j.Locate(u, v, &cell)) return RowStatus::kOff;
  if (options.min_confidence > 0 && !(basis_depth_j.SampleConfidence(u, v) >= options.min_confidence)) return RowStatus::kOff;
  // D_j and its gradient from the weighted corner sums Σ_c w_c B_c(corner): the bilinear
  // interpolant is linear in the bases.
  const int nj = bases_j.num_bases();
  double s00 = 0.0, s01 = 0.0, s10 = 0.0, s11 = 0.0;
  for (int c = 0; c < nj; ++c) {
    s00 += weights_j[c] * cell.p00[c];
    s01 += weights_j[c] * cell.p01[c];
    s10 += weights_j[c] * cell.p10[c];
    s11 += weights_j[c] * cell.p11[c];
  }
  if (options.max_cell_depth_ratio > 0 && CornersSpanDepthEdge(s00, s01, s10, s11, options.max_cell_depth_ratio)) return RowStatus::kOff;
  const double ax = cell.ax, ay = cell.ay;
  const double depth_j = (1 - ay) * ((1 - ax) * s00 + ax * s01) + ay * ((1 - ax) * s10 + ax * s11);
  const double gu = cell.extent_u ? (1 - ay) * (s01 - s00) + ay * (s11 - s10) : 0.0;
  const double gv = cell.extent_v ? (1 - ax) * (s10 - s00) + ax * (s11 - s01) : 0.0;
  const double r = (X.z() - depth_j) / options.sigma;
  if (!std::isfinite(r) || !std::isfinite(gu) || !std::isfinite(gv)) return RowStatus::kOff;
  *residual = r;
  // (e₃ᵀ − ∇D_j J_π) / sigma.
  if (d_res_d_X) {
    *d_res_d_X = Eigen::RowVector3d(-gu * camera.fx() * inv_z, -gv * camera.fy() * inv_z, 1.0 + (gu * fx_x + gv * fy_y) * inv_z) /
                 options.sigma;
  }
  if (d_res_d_wj) {
    const double k00 = (1 - ax) * (1 - ay), k01 = ax * (1 - ay), k10 = (1 - ax) * ay, k11 = ax * ay;
    for (int c = 0; c < nj; ++c) {
      d_res_d_wj[c] = -(k00 * cell.p00[c] + k01 * cell.p01[c] + k10 * cell.p10[c] + k11 * cell.p11[c]) / options.sigma;
    }
  }
  return RowStatus::kValid;
}

// A relative row with both poses variable, shared by RelativeDepthWeightFactor and
// RelativeDepthPairFactor: pixel p of frame i (its bases b_i, N_i of them, and its ray) at
// depth b_iᵀ w_i, moved to frame j's camera and sampled there by
// sample_j(X_cj, residual, d r / d X_cj or null, d r / d w_j or null) → RowStatus; then the
// chain rule into the Jacobian rows J[0 … 3] (pose_i, pose_j, w_i, w_j; J and each row may
// be null). Parameters: pose_i [7], pose_j [7], w_i, w_j.
template <class SampleJ>
RowStatus PosedRelativeRow(double const* const* parameters, const double* b_i, int ni, const Eigen::Vector3d& ray, double min_depth,
                           SampleJ&& sample_j, double* residual, double** J) {
  double depth_i = 0.0;
  for (int c = 0; c < ni; ++c) depth_i += b_i[c] * parameters[2][c];
  if (!(depth_i >= min_depth) || !std::isfinite(depth_i)) return RowStatus::kInfeasible;
  // Only the Jacobians asked for are formed.
  const bool need_pose_i = J && J[0], need_pose_j = J && J[1], need_weights_i = J && J[2];
  const bool need_world = need_pose_i || need_weights_i;
  Eigen::Matrix<double, 3, kPoseSize> d_world_d_pose_i, d_cam_j_d_pose_j;
  Eigen::Matrix3d d_world_d_cam_i, d_cam_j_d_world;
  const Eigen::Vector3d point_in_world = TransformToWorld(parameters[0], depth_i * ray, need_pose_i ? &d_world_d_pose_i : nullptr,
                                                          need_weights_i ? &d_world_d_cam_i : nullptr);
  const Eigen::Vector3d point_in_cam_j = TransformToCamera(parameters[1], point_in_world, need_pose_j ? &d_cam_j_d_pose_j : nullptr,
                                                           need_world ? &d_cam_j_d_world : nullptr);
  Eigen::RowVector3d d_res_d_cam_j;
  const RowStatus status = sample_j(point_in_cam_j, residual, need_world || need_pose_j ? &d_res_d_cam_j : nullptr, J ? J[3] : nullptr);
  if (status != RowStatus::kValid || !J) return status;
  const Eigen::RowVector3d d_res_d_world = need_world ? Eigen::RowVector3d(d_res_d_cam_j * d_cam_j_d_world) : Eigen::RowVector3d::Zero();
  if (J[0]) Eigen::Map<Eigen::Matrix<double, 1, kPoseSize>>{J[0]} = d_res_d_world * d_world_d_pose_i;
  if (J[1]) Eigen::Map<Eigen::Matrix<double, 1, kPoseSize>>{J[1]} = d_res_d_cam_j * d_cam_j_d_pose_j;
  if (J[2]) {
    // ∂r/∂w_i = (e₃ᵀ − ∇D_j J_π) R_ji π⁻¹(p) B_i(p)ᵀ / sigma (docs/design.md, "The SLAM maths").
    const double d_res_d_depth_i = d_res_d_world * d_world_d_cam_i * ray;
    for (int c = 0; c < ni; ++c) J[2][c] = d_res_d_depth_i * b_i[c];
  }
  return status;
}

// Row k of a pair factor: rows off are zeroed; false at the first infeasible row. Then the
// loss per row.
template <class EvaluateRowFn>
bool EvaluateRows(const ceres::CostFunction& f, const ceres::LossFunction* loss, double* residuals, double** jacobians,
                  EvaluateRowFn&& evaluate_row) {
  const std::vector<int32_t>& sizes = f.parameter_block_sizes();
  std::vector<double*> row_jacobians(sizes.size(), nullptr);
  for (int k = 0; k < f.num_residuals(); ++k) {
    for (size_t b = 0; b < sizes.size(); ++b) {
      row_jacobians[b] = jacobians && jacobians[b] ? jacobians[b] + static_cast<ptrdiff_t>(k) * sizes[b] : nullptr;
    }
    const RowStatus status = evaluate_row(k, &residuals[k], row_jacobians.data());
    if (status == RowStatus::kInfeasible) return false;
    if (status == RowStatus::kOff) {
      residuals[k] = 0.0;
      for (size_t b = 0; b < sizes.size(); ++b) {
        if (row_jacobians[b]) std::fill(row_jacobians[b], row_jacobians[b] + sizes[b], 0.0);
      }
    }
  }
  if (loss) ApplyRobustLossPerRow(*loss, f.num_residuals(), sizes, residuals, jacobians);
  return true;
}

}  // namespace

// ---- RelativeDepthWeightFactor ----

RelativeDepthWeightFactor::RelativeDepthWeightFactor(const BasisDepth* basis_depth_i, const BasisDepth* basis_depth_j,
                                                     const PinholeCamera& camera, const Eigen::Vector2d& pixel_in_i,
                                                     const DepthFactorOptions& options)
    : basis_depth_j_(basis_depth_j), camera_(camera), options_(options) {
  CheckBasisDepth(basis_depth_i, camera, "RelativeDepthWeightFactor (frame i)");
  CheckBasisDepth(basis_depth_j, camera, "RelativeDepthWeightFactor (frame j)");
  CheckOptions(options, "RelativeDepthWeightFactor");
  set_num_residuals(1);
  *mutable_parameter_block_sizes() = {kPoseSize, kPoseSize, basis_depth_i->num_bases(), basis_depth_j->num_bases()};
  bases_at_pixel_ = Eigen::VectorXd::Zero(basis_depth_i->num_bases());
  pixel_valid_ = basis_depth_i->Sample(pixel_in_i.x(), pixel_in_i.y(), bases_at_pixel_.data()) &&
                 bases_at_pixel_.allFinite() &&
                 (options.min_confidence <= 0 ||
                  basis_depth_i->SampleConfidence(pixel_in_i.x(), pixel_in_i.y()) >= options.min_confidence);
  ray_ = Eigen::Vector3d((pixel_in_i.x() - camera.cx()) / camera.fx(), (pixel_in_i.y() - camera.cy()) / camera.fy(), 1.0);
}

bool RelativeDepthWeightFactor::Compute(double const* const* parameters, double* residual, double** jacobians) const {
  if (!pixel_valid_) return false;
  const Eigen::Map<const Eigen::VectorXd> weights_j(parameters[3], basis_depth_j_->num_bases());
  // Frame j sampled through its BasisDepth (RelativeDepthPairFactor reads it interleaved).
  const auto sample_j = [&](const Eigen::Vector3d& X, double* r, Eigen::RowVector3d* d_res_d_X, double* d_res_d_wj) {
    if (!X.allFinite() || !(X.z() >= options_.min_depth)) return RowStatus::kInfeasible;
    DepthSample s;
    if (!ProjectAndSample(*basis_depth_j_, camera_, options_, X, &s)) return RowStatus::kOff;
    if (options_.max_cell_depth_ratio > 0 && SpansDepthEdge(*basis_depth_j_, camera_.Project(X), weights_j, options_.max_cell_depth_ratio)) {
      return RowStatus::kOff;
    }
    *r = (X.z() - s.bases.dot(weights_j)) / options_.sigma;
    if (!std::isfinite(*r)) return RowStatus::kOff;
    if (d_res_d_X) *d_res_d_X = ResidualByCameraPoint(s, weights_j, options_.sigma);
    if (d_res_d_wj) Eigen::Map<Eigen::RowVectorXd>(d_res_d_wj, s.bases.size()) = -s.bases.transpose() / options_.sigma;
    return RowStatus::kValid;
  };
  return PosedRelativeRow(parameters, bases_at_pixel_.data(), static_cast<int>(bases_at_pixel_.size()), ray_, options_.min_depth,
                          sample_j, residual, jacobians) == RowStatus::kValid;
}

bool RelativeDepthWeightFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  if (!Compute(parameters, residuals, jacobians)) SetSwitchedOff(*this, residuals, jacobians);
  return true;
}

bool RelativeDepthWeightFactor::Valid(double const* const* parameters) const {
  double residual;
  return Compute(parameters, &residual, nullptr);
}

// ---- RelativeRows ----

void RelativeRows::Check(const char* what) const {
  CheckBasisDepth(basis_depth_j, camera, what);
  CheckOptions(options, what);
  BBC_CHECK(bases_j && bases_j->num_bases() == basis_depth_j->num_bases() && bases_j->size() == basis_depth_j->size())
      << what << ": the interleaved bases of frame j do not match its BasisDepth";
  BBC_CHECK(bases_i.rows() > 0 && bases_i.cols() > 0 && bases_i.cols() <= kMaxFactorBases)
      << what << ": " << bases_i.rows() << " rows of " << bases_i.cols() << " bases in frame i";
  BBC_CHECK_EQ(rays_i.cols(), bases_i.rows()) << what << ": one ray per row";
}

RelativeRows RelativeRows::Select(const std::vector<int>& rows, const char* what) const {
  BBC_CHECK(!rows.empty()) << what << "::Select: no row";
  RelativeRows out = *this;
  out.bases_i.resize(static_cast<Eigen::Index>(rows.size()), bases_i.cols());
  out.rays_i.resize(3, static_cast<Eigen::Index>(rows.size()));
  for (size_t k = 0; k < rows.size(); ++k) {
    BBC_CHECK(rows[k] >= 0 && rows[k] < bases_i.rows()) << what << "::Select: no row " << rows[k];
    out.bases_i.row(static_cast<Eigen::Index>(k)) = bases_i.row(rows[k]);
    out.rays_i.col(static_cast<Eigen::Index>(k)) = rays_i.col(rows[k]);
  }
  return out;
}

// ---- FixedPoseRelativeDepthFactor ----

FixedPoseRelativeDepthFactor::FixedPoseRelativeDepthFactor(RowMajorMatrix bases_i, const Eigen::Matrix3Xd& rays_i, const Pose& T_j_i,
                                                           const BasisDepth* basis_depth_j,
                                                           std::shared_ptr<const InterleavedBases> bases_j,
                                                           const PinholeCamera& camera, const DepthFactorOptions& options,
                                                           std::shared_ptr<const ceres::LossFunction> loss)
    : FixedPoseRelativeDepthFactor(RelativeRows{std::move(bases_i), rays_i, basis_depth_j, std::move(bases_j), camera, options, std::move(loss)},
                                   T_j_i) {}

FixedPoseRelativeDepthFactor::FixedPoseRelativeDepthFactor(RelativeRows rows, const Pose& T_j_i)
    : rows_(std::move(rows)), T_j_i_(T_j_i), t_j_i_(T_j_i.translation()) {
  rows_.Check("FixedPoseRelativeDepthFactor");
  directions_ = T_j_i.rotation().toRotationMatrix() * rows_.rays_i;
  set_num_residuals(static_cast<int>(rows_.bases_i.rows()));
  *mutable_parameter_block_sizes() = {static_cast<int32_t>(rows_.bases_i.cols()), rows_.basis_depth_j->num_bases()};
}

FixedPoseRelativeDepthFactor::RowStatus FixedPoseRelativeDepthFactor::EvaluateRow(int k, const double* weights_i,
                                                                                  const double* weights_j, double* residual,
                                                                                  double* d_res_d_wi, double* d_res_d_wj) const {
  const int ni = static_cast<int>(rows_.bases_i.cols());
  const double* b_i = rows_.bases_i.data() + static_cast<Eigen::Index>(k) * ni;
  double depth_i = 0.0;
  for (int c = 0; c < ni; ++c) depth_i += b_i[c] * weights_i[c];
  if (!(depth_i >= rows_.options.min_depth) || !std::isfinite(depth_i)) return RowStatus::kInfeasible;
  const Eigen::Vector3d direction = directions_.col(k);
  Eigen::RowVector3d d_res_d_X;
  const RowStatus status = SampleFrameJ(*rows_.bases_j, *rows_.basis_depth_j, rows_.camera, rows_.options, depth_i * direction + t_j_i_,
                                        weights_j, residual, d_res_d_wi ? &d_res_d_X : nullptr, d_res_d_wj);
  if (status == RowStatus::kValid && d_res_d_wi) {
    const double d_res_d_depth_i = d_res_d_X.dot(direction);
    for (int c = 0; c < ni; ++c) d_res_d_wi[c] = d_res_d_depth_i * b_i[c];
  }
  return status;
}

bool FixedPoseRelativeDepthFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  return EvaluateRows(*this, rows_.loss.get(), residuals, jacobians, [&](int k, double* r, double** J) {
    return EvaluateRow(k, parameters[0], parameters[1], r, J ? J[0] : nullptr, J ? J[1] : nullptr);
  });
}

std::unique_ptr<FixedPoseRelativeDepthFactor> FixedPoseRelativeDepthFactor::Select(const std::vector<int>& rows) const {
  return std::make_unique<FixedPoseRelativeDepthFactor>(rows_.Select(rows, "FixedPoseRelativeDepthFactor"), T_j_i_);
}

// ---- RelativeDepthPairFactor ----

RelativeDepthPairFactor::RelativeDepthPairFactor(RowMajorMatrix bases_i, Eigen::Matrix3Xd rays_i, const BasisDepth* basis_depth_j,
                                                 std::shared_ptr<const InterleavedBases> bases_j, const PinholeCamera& camera,
                                                 const DepthFactorOptions& options, std::shared_ptr<const ceres::LossFunction> loss)
    : RelativeDepthPairFactor(
          RelativeRows{std::move(bases_i), std::move(rays_i), basis_depth_j, std::move(bases_j), camera, options, std::move(loss)}) {}

RelativeDepthPairFactor::RelativeDepthPairFactor(RelativeRows rows) : rows_(std::move(rows)) {
  rows_.Check("RelativeDepthPairFactor");
  set_num_residuals(static_cast<int>(rows_.bases_i.rows()));
  *mutable_parameter_block_sizes() = {kPoseSize, kPoseSize, static_cast<int32_t>(rows_.bases_i.cols()), rows_.basis_depth_j->num_bases()};
}

RelativeDepthPairFactor::RowStatus RelativeDepthPairFactor::EvaluateRow(int k, double const* const* parameters, double* residual,
                                                                        double** J) const {
  const int ni = static_cast<int>(rows_.bases_i.cols());
  const auto sample_j = [&](const Eigen::Vector3d& X, double* r, Eigen::RowVector3d* d_res_d_X, double* d_res_d_wj) {
    return SampleFrameJ(*rows_.bases_j, *rows_.basis_depth_j, rows_.camera, rows_.options, X, parameters[3], r, d_res_d_X, d_res_d_wj);
  };
  return PosedRelativeRow(parameters, rows_.bases_i.data() + static_cast<Eigen::Index>(k) * ni, ni, rows_.rays_i.col(k),
                          rows_.options.min_depth, sample_j, residual, J);
}

bool RelativeDepthPairFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  return EvaluateRows(*this, rows_.loss.get(), residuals, jacobians, [&](int k, double* r, double** J) {
    return EvaluateRow(k, parameters, r, jacobians ? J : nullptr);
  });
}

std::unique_ptr<RelativeDepthPairFactor> RelativeDepthPairFactor::Select(const std::vector<int>& rows) const {
  return std::make_unique<RelativeDepthPairFactor>(rows_.Select(rows, "RelativeDepthPairFactor"));
}

}  // namespace bbc
