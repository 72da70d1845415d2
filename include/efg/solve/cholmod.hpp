#pragma once
// CholmodSolver: supernodal sparse Cholesky through Eigen's CholmodSupport (component
// efg::cholmod; this is the only efg header that includes CHOLMOD).
//
// Same workflow and failure reporting as SparseSPDSolver (efg/solve/linear.hpp): analyze(A)
// once per pattern, factorize(A) when only the values change (the symbolic analysis — ordering,
// supernodes — is reused), compute(A) re-analyses only for a new pattern. info() is
// NumericalIssue and report() names the column when CHOLMOD stops at a non-positive pivot
// (the matrix is not positive definite) or when a pivot L_kk^2 is below singular_tolerance
// times its diagonal entry A_kk (singular to working precision). Misuse throws efg::Error.
// Only the lower triangle of A is read. The dense kernels run in the BLAS CHOLMOD was built
// with (OpenBLAS on Debian), whose thread count is set by that library's own means.

#include <cstdint>
#include <string>

#include <Eigen/CholmodSupport>
#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/solve/linear.hpp"

namespace efg {

namespace detail {

// Gives access to CHOLMOD's factor (diagonal of L, permutation) for pivot reporting.
class InspectableSupernodalLLT : public Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> {
public:
  InspectableSupernodalLLT() {
    cholmod().print = 0;  // failures are reported through FactorReport, not printed by CHOLMOD
  }
  const cholmod_factor* factor() const { return m_cholmodFactor; }

  /// Squared diagonal of L in elimination order (entries 0 .. n-1).
  Eigen::VectorXd pivots() const {
    const cholmod_factor* L = m_cholmodFactor;
    const Index n = static_cast<Index>(L->n);
    Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
    const double* x = static_cast<const double*>(L->x);
    if (L->is_super) {
      const int* super = static_cast<const int*>(L->super);
      const int* pi = static_cast<const int*>(L->pi);
      const int* px = static_cast<const int*>(L->px);
      for (std::size_t s = 0; s < L->nsuper; ++s) {
        const int ncols = super[s + 1] - super[s], nrows = pi[s + 1] - pi[s];
        // Supernode s is a dense column-major nrows x ncols block starting at x + px[s].
        for (int j = 0; j < ncols; ++j) d[super[s] + j] = x[px[s] + j * (nrows + 1)];
      }
    } else {
      const int* p = static_cast<const int*>(L->p);
      for (Index k = 0; k < n; ++k) d[k] = x[p[k]];
    }
    if (L->is_ll) d = d.array().square();
    return d;
  }
  Index original_column(Index k) const {
    const int* perm = static_cast<const int*>(m_cholmodFactor->Perm);
    return perm ? perm[k] : k;
  }
};

}  // namespace detail

class CholmodSolver {
public:
  explicit CholmodSolver(SPDSolverOptions options = {}) : options_(options) { check_options(); }
  explicit CholmodSolver(const SparseMatrix& A, SPDSolverOptions options = {}) : options_(options) {
    check_options();
    compute(A);
  }
  CholmodSolver(const CholmodSolver&) = delete;
  CholmodSolver& operator=(const CholmodSolver&) = delete;

  CholmodSolver& analyze(const SparseMatrix& A) {
    detail::check_square(A, "CholmodSolver::analyze");
    llt_.analyzePattern(A);
    EFG_REQUIRE(llt_.info() == Eigen::Success, "CholmodSolver::analyze: CHOLMOD's symbolic analysis failed (status ",
                llt_.cholmod().status, ", e.g. out of memory)");
    pattern_ = detail::pattern_hash(A);
    rows_ = A.rows();
    analysed_ = true;
    factorized_ = false;
    report_ = FactorReport{};
    ++analyses_;
    return *this;
  }

  CholmodSolver& factorize(const SparseMatrix& A) {
    detail::check_square(A, "CholmodSolver::factorize");
    EFG_REQUIRE(analysed_, "CholmodSolver::factorize: no pattern analysed; call analyze() or compute() first");
    EFG_REQUIRE(A.rows() == rows_ && detail::pattern_hash(A) == pattern_, "CholmodSolver::factorize: the matrix (",
                A.rows(), " x ", A.cols(), ", ", A.nonZeros(),
                " stored entries) does not have the analysed sparsity pattern; call analyze() or compute()");
    detail::check_finite(A, "CholmodSolver::factorize");
    llt_.factorize(A);
    ++factorizations_;
    const Eigen::VectorXd diag = A.diagonal();
    const cholmod_factor* L = llt_.factor();
    const Index minor = static_cast<Index>(L->minor);
    if (minor < rows_) {
      report_ = FactorReport{};
      report_.status = FactorStatus::not_positive_definite;
      report_.column = llt_.original_column(minor);
      report_.message = detail::concat("CholmodSolver: the matrix is not positive definite: CHOLMOD met a "
                                       "non-positive pivot at column ", report_.column, " (diagonal entry ",
                                       diag[report_.column], "); expected a symmetric positive definite matrix "
                                       "(check the essential boundary conditions and the penalty factor)");
    } else {
      const Eigen::VectorXd d = llt_.pivots();
      Eigen::VectorXd permuted(rows_);
      for (Index k = 0; k < rows_; ++k) permuted[k] = diag[llt_.original_column(k)];
      detail::classify_pivots(
          d, permuted, [&](Index k) { return llt_.original_column(k); }, options_.singular_tolerance, "CholmodSolver",
          report_);
    }
    factorized_ = report_.status == FactorStatus::success;
    return *this;
  }

  CholmodSolver& compute(const SparseMatrix& A) {
    detail::check_square(A, "CholmodSolver::compute");
    if (!analysed_ || A.rows() != rows_ || detail::pattern_hash(A) != pattern_) analyze(A);
    return factorize(A);
  }

  Eigen::ComputationInfo info() const {
    return report_.status == FactorStatus::success ? Eigen::Success : Eigen::NumericalIssue;
  }
  const FactorReport& report() const { return report_; }
  Index rows() const { return rows_; }
  int analyses() const { return analyses_; }
  int factorizations() const { return factorizations_; }

  template <class Rhs>
  Eigen::Matrix<double, Eigen::Dynamic, Rhs::ColsAtCompileTime> solve(const Eigen::MatrixBase<Rhs>& b) const {
    EFG_REQUIRE(factorized_, "CholmodSolver::solve: no successful factorisation (",
                report_.status == FactorStatus::none ? std::string("none was computed") : report_.message, ")");
    EFG_REQUIRE(b.rows() == rows_, "CholmodSolver::solve: right-hand side has ", b.rows(), " rows; expected ", rows_);
    EFG_REQUIRE(b.allFinite(), "CholmodSolver::solve: the right-hand side has non-finite entries");
    Eigen::Matrix<double, Eigen::Dynamic, Rhs::ColsAtCompileTime> x = llt_.solve(b.derived());
    EFG_REQUIRE(llt_.info() == Eigen::Success, "CholmodSolver::solve: CHOLMOD's triangular solve failed");
    return x;
  }

private:
  void check_options() const {
    EFG_REQUIRE(options_.singular_tolerance >= 0 && options_.singular_tolerance < 1,
                "CholmodSolver: singular_tolerance = ", options_.singular_tolerance, ", expected 0 <= tolerance < 1");
  }

  SPDSolverOptions options_;
  mutable detail::InspectableSupernodalLLT llt_;
  std::uint64_t pattern_ = 0;
  Index rows_ = 0;
  bool analysed_ = false, factorized_ = false;
  FactorReport report_;
  int analyses_ = 0, factorizations_ = 0;
};

}  // namespace efg
