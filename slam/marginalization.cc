#include "slam/marginalization.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <utility>

#include "common/check.h"

namespace bbc {
namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The square-root factor of H* from a decomposition H* = Σᵢ sᵢ aᵢ aᵢᵀ (aᵢ the rows of
// `rows`) with b* = Σᵢ yᵢ aᵢ: J₀ gets √sᵢ aᵢ and r₀ gets yᵢ / √sᵢ for every sᵢ above
// `min_value`, in order (Marginalize's pivoted-LDLᵀ and eigen-decomposition paths).
void KeepPositiveTerms(const Eigen::VectorXd& s, const Eigen::MatrixXd& rows, const Eigen::VectorXd& y, double min_value,
                       MarginalPrior* prior) {
  int rank = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i) rank += s[i] > min_value;
  prior->J0.resize(rank, rows.cols());
  prior->r0.resize(rank);
  for (Eigen::Index i = 0, k = 0; i < s.size(); ++i) {
    if (!(s[i] > min_value)) continue;
    const double sqrt_s = std::sqrt(s[i]);
    prior->J0.row(k) = sqrt_s * rows.row(i);
    prior->r0[k++] = y[i] / sqrt_s;
  }
}

}  // namespace

// ---- TangentSystem ----

bool TangentSystem::AddBlock(double* block, int tangent_size, bool pose) {
  BBC_CHECK(H_.size() == 0) << "TangentSystem: blocks are added before the terms";
  if (layout_.count(block)) return false;
  Slot& slot = layout_[block];
  slot.offset = size_;
  slot.tangent = tangent_size;
  slot.pose = pose;
  if (pose) PoseManifold().PlusJacobian(block, slot.plus_jacobian.data());
  size_ += tangent_size;
  return true;
}

int TangentSystem::MakeSpans(const std::vector<double*>& blocks) {
  if (H_.rows() != size_) {
    H_ = Eigen::MatrixXd::Zero(size_, size_);
    b_ = Eigen::VectorXd::Zero(size_);
  }
  spans_.clear();
  slots_.clear();
  int columns = 0;
  for (double* block : blocks) {
    const auto it = layout_.find(block);
    slots_.push_back(it == layout_.end() ? nullptr : &it->second);
    if (it == layout_.end()) continue;
    spans_.push_back({it->second.offset, columns, it->second.tangent});
    columns += it->second.tangent;
  }
  return columns;
}

void TangentSystem::Accumulate(int rows) {
  const auto Jr = Jc_.topRows(rows);
  Hc_.setZero(Jc_.cols(), Jc_.cols());
  Hc_.selfadjointView<Eigen::Lower>().rankUpdate(Jr.transpose());
  Hc_.triangularView<Eigen::StrictlyUpper>() = Hc_.transpose();
  bc_.noalias() = Jr.transpose() * rs_.head(rows);
  for (const Span& a : spans_) {
    b_.segment(a.offset, a.size) += bc_.segment(a.column, a.size);
    for (const Span& c : spans_) H_.block(a.offset, c.offset, a.size, c.size) += Hc_.block(a.column, c.column, a.size, c.size);
  }
}

void TangentSystem::AddTerm(const std::vector<double*>& blocks, const Eigen::VectorXd& r, const std::vector<RowMajorMatrix>& J,
                            double scale) {
  const int columns = MakeSpans(blocks);
  if (columns == 0) return;
  Jc_.resize(r.size(), columns);
  for (size_t k = 0, s = 0; k < blocks.size(); ++k) {
    const Slot* slot = slots_[k];
    if (!slot) continue;
    if (slot->pose) {
      Jc_.middleCols(spans_[s].column, spans_[s].size).noalias() = scale * (J[k] * slot->plus_jacobian);
    } else {
      Jc_.middleCols(spans_[s].column, spans_[s].size) = scale * J[k];
    }
    ++s;
  }
  rs_ = scale * r;
  Accumulate(static_cast<int>(r.size()));
}

bool TangentSystem::BeginRows(const std::vector<double*>& blocks, int max_rows) {
  const int columns = MakeSpans(blocks);
  rows_ = 0;
  if (columns == 0) return false;
  Jc_.resize(max_rows, columns);
  rs_.resize(max_rows);
  return true;
}

void TangentSystem::AddRow(double residual, double const* const* row_jacobians, const std::vector<int32_t>& sizes,
                            double scale) {
  for (size_t blk = 0, s = 0; blk < slots_.size(); ++blk) {
    const Slot* slot = slots_[blk];
    if (!slot) continue;
    if (slot->pose) {
      Jc_.row(rows_).segment(spans_[s].column, spans_[s].size).noalias() =
          scale * (Eigen::Map<const Eigen::Matrix<double, 1, kPoseSize>>(row_jacobians[blk]) * slot->plus_jacobian);
    } else {
      Jc_.row(rows_).segment(spans_[s].column, spans_[s].size) =
          scale * Eigen::Map<const Eigen::RowVectorXd>(row_jacobians[blk], sizes[blk]);
    }
    ++s;
  }
  rs_[rows_++] = scale * residual;
}

void TangentSystem::EndRows() {
  if (rows_ > 0) Accumulate(rows_);
  rows_ = 0;
}

// ---- Marginalization ----

int MarginalPrior::tangent_size() const {
  int n = 0;
  for (const PriorBlock& block : blocks) n += block.tangent_size();
  return n;
}

MarginalPrior Marginalize(const Eigen::MatrixXd& H, const Eigen::VectorXd& b, int marginalized_size,
                          const std::vector<PriorBlock>& kept, const MarginalizeOptions& options) {
  BBC_CHECK_EQ(H.rows(), H.cols()) << "Marginalize: H must be square";
  BBC_CHECK_EQ(b.size(), H.rows()) << "Marginalize: b and H";
  BBC_CHECK(marginalized_size >= 0 && marginalized_size < H.rows())
      << "Marginalize: marginalized_size " << marginalized_size << " of " << H.rows() << " rows";
  BBC_CHECK(H.allFinite() && b.allFinite()) << "Marginalize: non-finite H or b";
  MarginalPrior prior;
  prior.blocks = kept;
  for (const PriorBlock& block : kept) {
    BBC_CHECK(block.kind != PriorBlock::Kind::kPose || block.ambient_size() == kPoseSize)
        << "Marginalize: a pose block has " << block.ambient_size() << " numbers, not " << kPoseSize;
    BBC_CHECK(block.ambient_size() > 0) << "Marginalize: empty kept block";
  }
  const int m = marginalized_size;
  const int r = static_cast<int>(H.rows()) - m;
  BBC_CHECK_EQ(prior.tangent_size(), r) << "Marginalize: the kept blocks' tangent sizes and the kept rows of H";

  const Eigen::MatrixXd Hs = 0.5 * (H + H.transpose());
  Eigen::MatrixXd H_star = Hs.bottomRightCorner(r, r);
  Eigen::VectorXd b_star = b.tail(r);
  if (m > 0) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig_mm(Hs.topLeftCorner(m, m));
    const Eigen::ArrayXd inv = (eig_mm.eigenvalues().array() > options.min_eigenvalue)
                                   .select(eig_mm.eigenvalues().array().inverse(), 0.0);
    const Eigen::MatrixXd H_mm_pinv =
        eig_mm.eigenvectors() * inv.matrix().asDiagonal() * eig_mm.eigenvectors().transpose();
    const Eigen::MatrixXd H_rm_H_mm_pinv = Hs.bottomLeftCorner(r, m) * H_mm_pinv;
    H_star -= H_rm_H_mm_pinv * Hs.topRightCorner(m, r);
    b_star -= H_rm_H_mm_pinv * b.head(m);
  }
  H_star = 0.5 * (H_star + H_star.transpose()).eval();

  // Well-conditioned positive definite H* (the usual case): H* = L Lᵀ, J₀ = Lᵀ, r₀ = L⁻¹ b*,
  // several times cheaper than the eigen-decomposition below, which handles the rest.
  const Eigen::LLT<Eigen::MatrixXd> llt(H_star);
  if (llt.info() == Eigen::Success && llt.rcond() > options.min_cholesky_rcond) {
    prior.J0 = llt.matrixU();
    prior.r0 = llt.matrixL().solve(b_star);
    if (prior.J0.allFinite() && prior.r0.allFinite()) return prior;
  }
  // Semidefinite H* (directions no factor constrains, e.g. a pose seen by two neighbours
  // only): LDLᵀ with diagonal pivoting, i.e. pivoted Cholesky, rank-revealing for a
  // positive semidefinite matrix: H* = Pᵀ L D Lᵀ P, J₀ = D^½ Lᵀ P over the pivots with
  // D > min_eigenvalue, r₀ = D^-½ L⁻¹ P b*. A fraction of the eigen-decomposition's cost;
  // that stays for the rare H* whose pivots come out clearly negative (indefinite).
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(H_star);
  if (ldlt.info() == Eigen::Success) {
    const Eigen::VectorXd d = ldlt.vectorD();
    const double largest = d.maxCoeff();
    if (largest > options.min_eigenvalue && d.minCoeff() > -1e-9 * largest) {
      Eigen::MatrixXd P = Eigen::MatrixXd::Identity(r, r);
      P = ldlt.transpositionsP() * P;
      const Eigen::MatrixXd LtP = ldlt.matrixU() * P;
      Eigen::VectorXd y = P * b_star;
      ldlt.matrixL().solveInPlace(y);
      KeepPositiveTerms(d, LtP, y, options.min_eigenvalue, &prior);
      if (prior.J0.allFinite() && prior.r0.allFinite()) return prior;
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H_star);
  const Eigen::MatrixXd& V = eig.eigenvectors();
  Eigen::VectorXd y(r);
  for (int i = 0; i < r; ++i) y[i] = V.col(i).dot(b_star);
  KeepPositiveTerms(eig.eigenvalues(), V.transpose(), y, options.min_eigenvalue, &prior);
  return prior;
}

MarginalPriorFactor::MarginalPriorFactor(MarginalPrior prior) : prior_(std::move(prior)) {
  BBC_CHECK(prior_.J0.rows() > 0) << "MarginalPriorFactor: the prior has rank 0";
  BBC_CHECK_EQ(prior_.J0.cols(), prior_.tangent_size()) << "MarginalPriorFactor: J0 columns and the blocks";
  BBC_CHECK_EQ(prior_.r0.size(), prior_.J0.rows()) << "MarginalPriorFactor: r0 and J0";
  set_num_residuals(static_cast<int>(prior_.J0.rows()));
  for (const PriorBlock& block : prior_.blocks) {
    BBC_CHECK(block.kind != PriorBlock::Kind::kPose || block.ambient_size() == kPoseSize)
        << "MarginalPriorFactor: a pose block has " << block.ambient_size() << " numbers";
    mutable_parameter_block_sizes()->push_back(block.ambient_size());
  }
}

bool MarginalPriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const int rows = num_residuals();
  Eigen::VectorXd dx(prior_.J0.cols());
  std::vector<Eigen::Matrix<double, kPoseTangentSize, kPoseSize>> d_minus(prior_.blocks.size());
  int offset = 0;
  for (size_t k = 0; k < prior_.blocks.size(); ++k) {
    const PriorBlock& block = prior_.blocks[k];
    if (block.kind == PriorBlock::Kind::kPose) {
      const bool want = jacobians && jacobians[k];
      dx.segment<kPoseTangentSize>(offset) = PoseMinus(parameters[k], block.x0.data(), want ? &d_minus[k] : nullptr);
    } else {
      dx.segment(offset, block.ambient_size()) = Eigen::Map<const Eigen::VectorXd>(parameters[k], block.ambient_size()) - block.x0;
    }
    offset += block.tangent_size();
  }
  Eigen::Map<Eigen::VectorXd>(residuals, rows) = prior_.r0 + prior_.J0 * dx;
  if (!jacobians) return true;
  offset = 0;
  for (size_t k = 0; k < prior_.blocks.size(); ++k) {
    const PriorBlock& block = prior_.blocks[k];
    if (jacobians[k]) {
      Eigen::Map<RowMajorMatrix> J(jacobians[k], rows, block.ambient_size());
      if (block.kind == PriorBlock::Kind::kPose) {
        J = prior_.J0.middleCols<kPoseTangentSize>(offset) * d_minus[k];
      } else {
        J = prior_.J0.middleCols(offset, block.ambient_size());
      }
    }
    offset += block.tangent_size();
  }
  return true;
}

}  // namespace bbc
