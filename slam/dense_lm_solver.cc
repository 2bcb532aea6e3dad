// The dense Levenberg–Marquardt solver of LBA (slam/dense_lm_solver.h; docs/design.md,
// "SLAM side"): the normal equations of the factors and the LM iteration on them.

#include "slam/dense_lm_solver.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "slam/robust_rows.h"

namespace bbc::optimizer_internal {

DenseNormalEquations::DenseNormalEquations(const std::vector<Factor>& factors,
                                           const std::vector<std::pair<double*, int>>& variables,
                                           const ceres::LossFunction* loss)
    : loss_(loss) {
  std::map<const double*, std::pair<int, int>> layout;  // block → (offset, size)
  for (const auto& [block, size] : variables) {
    layout[block] = {size_, size};
    size_ += size;
  }
  size_t max_rows = 0, max_jacobian = 0, max_columns = 0;
  for (const Factor& f : factors) {
    Term t;
    t.factor = &f;
    t.params.assign(f.blocks.begin(), f.blocks.end());
    const size_t rows = static_cast<size_t>(f.cost->num_residuals());
    size_t jacobian = 0;
    for (const double* block : f.blocks) {
      const auto it = layout.find(block);
      t.offsets.push_back(it == layout.end() ? -1 : it->second.first);
      t.sizes.push_back(it == layout.end() ? 0 : it->second.second);
      jacobian += rows * static_cast<size_t>(t.sizes.back());
      t.columns += t.sizes.back();
    }
    max_columns = std::max(max_columns, static_cast<size_t>(t.columns));
    max_rows = std::max(max_rows, rows);
    max_jacobian = std::max(max_jacobian, jacobian);
    terms_.push_back(std::move(t));
  }
  residuals_.resize(max_rows);
  row_weights_.resize(max_rows);
  jacobians_.resize(max_jacobian);
  combined_.resize(max_jacobian);
  weighted_jacobian_.resize(max_jacobian);
  term_H_.resize(max_columns * max_columns);
  term_g_.resize(max_columns);
  // Each term's Jacobian pointers: the variable blocks into jacobians_, the others nullptr.
  for (Term& t : terms_) {
    size_t at = 0;
    for (size_t b = 0; b < t.offsets.size(); ++b) {
      t.jacobians.push_back(t.offsets[b] >= 0 ? jacobians_.data() + at : nullptr);
      at += static_cast<size_t>(t.factor->cost->num_residuals()) * static_cast<size_t>(t.sizes[b]);
    }
  }
}

bool DenseNormalEquations::Linearize(double* cost, Eigen::MatrixXd* H, Eigen::VectorXd* g) {
  *cost = 0.0;
  if (H) {
    H->setZero(size_, size_);
    g->setZero(size_);
  }
  for (Term& t : terms_) {
    const ceres::CostFunction& c = *t.factor->cost;
    const int m = c.num_residuals();
    if (t.factor->feasible && !t.factor->feasible(t.params.data())) return false;
    if (!c.Evaluate(t.params.data(), residuals_.data(), H ? t.jacobians.data() : nullptr)) return false;
    const Eigen::Map<const Eigen::VectorXd> r(residuals_.data(), m);
    Eigen::Map<Eigen::VectorXd> w(row_weights_.data(), m);
    if (!r.allFinite()) return false;
    if (t.factor->robust && loss_) {
      for (int k = 0; k < m; ++k) {
        double rho = 0.0;
        w[k] = RobustWeight(*loss_, r[k] * r[k], &rho);  // the one rule (slam/robust_rows.h)
        *cost += 0.5 * rho;
      }
    } else {
      *cost += 0.5 * r.squaredNorm();
      w.setOnes();
    }
    if (!H) continue;
    // The variable blocks' Jacobians side by side (m × c), then one product for the term.
    const int columns = t.columns;
    Eigen::Map<RowMajorMatrix> J(combined_.data(), m, columns);
    Eigen::Map<RowMajorMatrix> wJ(weighted_jacobian_.data(), m, columns);
    for (size_t a = 0, at = 0; a < t.offsets.size(); ++a) {
      if (t.offsets[a] < 0) continue;
      J.middleCols(static_cast<Eigen::Index>(at), t.sizes[a]) = Eigen::Map<const RowMajorMatrix>(t.jacobians[a], m, t.sizes[a]);
      at += static_cast<size_t>(t.sizes[a]);
    }
    wJ = w.asDiagonal() * J;
    Eigen::Map<Eigen::MatrixXd> Hc(term_H_.data(), columns, columns);
    Eigen::Map<Eigen::VectorXd> gc(term_g_.data(), columns);
    Hc.noalias() = J.transpose() * wJ;
    gc.noalias() = wJ.transpose() * r;
    for (size_t a = 0, at_a = 0; a < t.offsets.size(); ++a) {
      if (t.offsets[a] < 0) continue;
      g->segment(t.offsets[a], t.sizes[a]) += gc.segment(static_cast<Eigen::Index>(at_a), t.sizes[a]);
      for (size_t b = 0, at_b = 0; b < t.offsets.size(); ++b) {
        if (t.offsets[b] < 0) continue;
        H->block(t.offsets[a], t.offsets[b], t.sizes[a], t.sizes[b]) +=
            Hc.block(static_cast<Eigen::Index>(at_a), static_cast<Eigen::Index>(at_b), t.sizes[a], t.sizes[b]);
        at_b += static_cast<size_t>(t.sizes[b]);
      }
      at_a += static_cast<size_t>(t.sizes[a]);
    }
  }
  return std::isfinite(*cost);
}

DenseSolveResult SolveDense(const std::vector<Factor>& factors, const std::vector<std::pair<double*, int>>& variables,
                            const ceres::LossFunction* loss, int max_iterations, double function_tolerance) {
  DenseNormalEquations equations(factors, variables, loss);
  constexpr double kParameterTolerance = 1e-8, kGradientTolerance = 1e-10;
  constexpr double kMinRelativeDecrease = 1e-3, kMinDiagonal = 1e-6, kMaxDiagonal = 1e32;
  DenseSolveResult result;
  const int n = equations.size();
  Eigen::VectorXd x(n), x_new(n), g(n), g_new(n), delta(n), neg_g(n), H_delta(n);
  Eigen::MatrixXd H(n, n), H_new(n, n), A(n, n);
  Eigen::LDLT<Eigen::MatrixXd> ldlt(n);
  const auto gather = [&](Eigen::VectorXd* to) {
    int at = 0;
    for (const auto& [block, size] : variables) {
      to->segment(at, size) = Eigen::Map<const Eigen::VectorXd>(block, size);
      at += size;
    }
  };
  const auto scatter = [&](const Eigen::VectorXd& from) {
    int at = 0;
    for (const auto& [block, size] : variables) {
      Eigen::Map<Eigen::VectorXd>(block, size) = from.segment(at, size);
      at += size;
    }
  };
  gather(&x);
  double cost = 0.0;
  if (!equations.Linearize(&cost, &H, &g)) {
    result.termination = "FAILURE";
    result.message = "the residuals or Jacobians at the initial estimate could not be evaluated";
    return result;
  }
  result.initial_cost = result.final_cost = cost;
  result.usable = true;
  result.termination = "NO_CONVERGENCE";
  result.message = "maximum number of iterations reached";
  double lambda = 1e-4, nu = 2.0;  // Ceres's initial trust region radius 1e4 is λ = 1e-4
  while (result.iterations < max_iterations) {
    if (g.lpNorm<Eigen::Infinity>() <= kGradientTolerance) {
      result.termination = "CONVERGENCE";
      result.message = "gradient tolerance reached";
      break;
    }
    A = H;
    A.diagonal() += lambda * H.diagonal().cwiseMax(kMinDiagonal).cwiseMin(kMaxDiagonal);
    ldlt.compute(A);
    neg_g = -g;
    delta = ldlt.solve(neg_g);
    ++result.iterations;
    if (ldlt.info() != Eigen::Success || !delta.allFinite()) {
      lambda *= nu;
      nu *= 2.0;
      continue;
    }
    if (delta.norm() <= kParameterTolerance * (x.norm() + kParameterTolerance)) {
      result.termination = "CONVERGENCE";
      result.message = "parameter tolerance reached";
      break;
    }
    // The decrease the Gauss–Newton model predicts: −(gᵀδ + ½ δᵀHδ).
    H_delta.noalias() = H * delta;
    const double model_decrease = -(g.dot(delta) + 0.5 * delta.dot(H_delta));
    x_new = x + delta;
    scatter(x_new);
    double cost_new = 0.0;
    const bool evaluated = equations.Linearize(&cost_new, &H_new, &g_new);
    const double quality = evaluated && model_decrease > 0 ? (cost - cost_new) / model_decrease : -1.0;
    if (!(quality > kMinRelativeDecrease)) {
      scatter(x);
      lambda *= nu;
      nu *= 2.0;
      continue;
    }
    const double relative_decrease = (cost - cost_new) / std::max(cost, std::numeric_limits<double>::min());
    x.swap(x_new);
    H.swap(H_new);
    g.swap(g_new);
    cost = cost_new;
    lambda *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * quality - 1.0, 3));
    nu = 2.0;
    if (relative_decrease <= function_tolerance) {
      result.termination = "CONVERGENCE";
      result.message = "function tolerance reached";
      break;
    }
  }
  result.final_cost = cost;
  return result;
}

}  // namespace bbc::optimizer_internal
