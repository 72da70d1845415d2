#pragma once
/// @file
/// SparseSPDSolver: sparse symmetric positive definite solves by Eigen's SimplicialLDLT, with
/// failures reported, not hidden.
///
/// Workflow: analyze(A) once per sparsity pattern (fill-reducing ordering and elimination tree),
/// factorize(A) whenever the values change, solve(b) as often as needed; compute(A) does both and
/// re-analyses only when the pattern differs from the analysed one. Only the lower triangle of
/// A is read, so both full symmetric and lower-triangular storage work.
///
/// Numerical failure is information, misuse is an error:
///  - after factorize(), info() is Eigen::Success, or Eigen::NumericalIssue with report() naming
///    the failure: a pivot d_k <= 0 (the matrix is not positive definite) or a pivot that is tiny
///    against its own diagonal entry, d_k / A_kk < singular_tolerance (singular to working
///    precision, e.g. rigid-body modes left free by missing boundary conditions);
///  - a non-square matrix, a pattern change between analyze() and factorize(), non-finite
///    entries, solving without a successful factorisation, or a right-hand side of the wrong size
///    throw efg::Error.
///
/// The relative pivot d_k / A_kk is the fraction of the diagonal left after elimination: 1 for a
/// diagonal matrix, about 1/cond for the weakest direction of an ill-conditioned one.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "efg/config.hpp"
#include "efg/error.hpp"

namespace efg {

/// The sparse matrix type of every efg assembler and solver (column-major, int indices).
using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

/// The outcome of a factorisation (none: not yet factorised). not_converged: an iterative
/// solve built on a factorisation (NearSymmetricSolver) stopped short of its tolerance.
enum class FactorStatus { none, success, not_positive_definite, singular, not_converged };

/// @param s a status.
/// @return its name for messages ("success", "not positive definite", ...); never null.
inline const char* to_string(FactorStatus s) {
  switch (s) {
    case FactorStatus::none: return "not factorized";
    case FactorStatus::success: return "success";
    case FactorStatus::not_positive_definite: return "not positive definite";
    case FactorStatus::not_converged: return "not converged";
    default: return "singular";
  }
}

/// What a factorisation found. `column` is in the numbering of the input matrix.
struct FactorReport {
  FactorStatus status = FactorStatus::none;
  Index column = -1;                  ///< the failing (or, on success, the weakest) column
  double pivot = 0;                   ///< its pivot d_k (LDLT) or L_kk^2 (LLT)
  double relative_pivot = 0;          ///< pivot / A_kk; on success the smallest over all columns
  std::string message;                ///< a sentence for a person; empty on success
};

/// The tolerances of SparseSPDSolver (and of the solvers built on it).
struct SPDSolverOptions {
  /// Pivots with d_k / A_kk below this count as zero (singular matrix). About 100 eps: an exact
  /// null space leaves round-off of order eps there, while the stiffest penalty systems met in
  /// practice keep d_k / A_kk above 1e-13.
  double singular_tolerance = 1e-14;
  /// factorize() throws efg::Error for a matrix with entries above the diagonal that is not
  /// symmetric: |A_ij - A_ji| > symmetry_tolerance sqrt(|A_ii A_jj|) (or of max(|A_ij|, |A_ji|)
  /// where a diagonal entry is 0). Only the lower triangle is factored, so a non-symmetric or
  /// upper-triangle-only matrix would otherwise be solved as a different one. A matrix stored
  /// as its lower triangle only passes. A negative value turns the O(nnz) check off.
  double symmetry_tolerance = 1e-10;
};

namespace detail {

template <class Who>
void check_square(const SparseMatrix& A, const Who& who) {
  EFG_REQUIRE(A.rows() == A.cols(), who, ": the matrix is ", A.rows(), " x ", A.cols(), "; expected a square matrix");
  EFG_REQUIRE(A.rows() > 0, who, ": the matrix is empty; expected at least one row");
}

template <class Who>
void check_finite(const SparseMatrix& A, const Who& who) {
  for (Index k = 0; k < A.outerSize(); ++k)
    for (SparseMatrix::InnerIterator it(A, k); it; ++it)
      EFG_REQUIRE(std::isfinite(it.value()), who, ": matrix entry (", it.row(), ", ", it.col(), ") = ", it.value(),
                  "; expected finite values");
}

/// Throws unless A is stored as its lower triangle only or is symmetric to `tolerance` (see
/// SPDSolverOptions::symmetry_tolerance); one pass over A, with one cursor per column and no
/// copy of A (a transpose would double the memory of a 1M-DOF EFG matrix for a check).
template <class Who>
void check_symmetric(const SparseMatrix& A, double tolerance, const Who& who) {
  if (tolerance < 0) return;
  bool upper = false;
  for (Index k = 0; k < A.outerSize() && !upper; ++k)
    for (SparseMatrix::InnerIterator it(A, k); it; ++it)
      if (it.row() < it.col()) {
        upper = true;
        break;
      }
  if (!upper) return;  // lower-triangle storage
  const Eigen::VectorXd diag = A.diagonal().cwiseAbs();
  const Index n = A.outerSize();
  const auto* outer = A.outerIndexPtr();
  const auto* inner = A.innerIndexPtr();
  const auto* nnz = A.innerNonZeroPtr();  // null when compressed
  const double* value = A.valuePtr();
  const auto column_end = [&](Index k) -> Index { return nnz ? outer[k] + nnz[k] : outer[k + 1]; };
  // The pair (r, c), r < c: a_rc stored above the diagonal, a_cr below (0 when not stored).
  const auto check_pair = [&](Index r, Index c, double a_rc, double a_cr) {
    const double diagonal_scale = std::sqrt(diag[r] * diag[c]);
    const double scale = diagonal_scale > 0 ? diagonal_scale : std::max(std::abs(a_rc), std::abs(a_cr));
    EFG_REQUIRE(std::abs(a_cr - a_rc) <= tolerance * scale, who, ": the matrix is not symmetric: entry (", r, ", ",
                c, ") = ", a_rc, " but (", c, ", ", r, ") = ", a_cr, " (beyond symmetry_tolerance ", tolerance,
                " of ", scale, "); expected a symmetric matrix stored in full or as its lower triangle (only the "
                "lower triangle is read, so an upper triangle alone reads as its diagonal)");
  };
  // Column j's entries below the diagonal, (i, j) with i > j, meet their mirrors (j, i) in
  // column i in increasing j, so column i's cursor only moves forward; an entry above the
  // diagonal that a cursor passes, or that is left at the end, has no mirror below.
  std::vector<Index> cursor(static_cast<std::size_t>(n));
  for (Index k = 0; k < n; ++k) cursor[static_cast<std::size_t>(k)] = outer[k];
  for (Index j = 0; j < n; ++j)
    for (Index e = outer[j]; e < column_end(j); ++e) {
      const Index i = inner[e];
      if (i <= j) continue;
      Index& c = cursor[static_cast<std::size_t>(i)];
      const Index end = column_end(i);
      for (; c < end && inner[c] < j; ++c) check_pair(inner[c], i, value[c], 0.0);
      double a_ji = 0;
      if (c < end && inner[c] == j) a_ji = value[c++];
      check_pair(j, i, a_ji, value[e]);
    }
  for (Index i = 0; i < n; ++i)
    for (Index c = cursor[static_cast<std::size_t>(i)]; c < column_end(i) && inner[c] < i; ++c)
      check_pair(inner[c], i, value[c], 0.0);
}

/// FNV-1a over the sparsity pattern (sizes, column starts, row indices).
inline std::uint64_t pattern_hash(const SparseMatrix& A) {
  SparseMatrix compressed;
  const SparseMatrix* M = &A;
  if (!A.isCompressed()) {
    compressed = A;
    compressed.makeCompressed();
    M = &compressed;
  }
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&h](std::uint64_t v) {
    h ^= v;
    h *= 1099511628211ull;
  };
  mix(static_cast<std::uint64_t>(M->rows()));
  mix(static_cast<std::uint64_t>(M->nonZeros()));
  for (Index k = 0; k <= M->outerSize(); ++k) mix(static_cast<std::uint64_t>(M->outerIndexPtr()[k]));
  for (Index k = 0; k < M->nonZeros(); ++k) mix(static_cast<std::uint64_t>(M->innerIndexPtr()[k]));
  return h;
}

/// Fills `report` from the pivots d (in elimination order), the matrix diagonal in the same
/// order, and the map from elimination order to input numbering.
template <class Pivots, class Diagonal, class ToInput>
void classify_pivots(const Pivots& d, const Diagonal& diag, const ToInput& to_input, double tolerance,
                     const char* who, FactorReport& report) {
  report = FactorReport{};
  report.status = FactorStatus::success;
  report.relative_pivot = std::numeric_limits<double>::infinity();
  for (Index k = 0; k < d.size(); ++k) {
    const double a = diag[k];
    const double r = a > 0 ? d[k] / a : -1.0;
    if (!(d[k] > 0) || !(a > 0)) {
      report.status = d[k] == 0 ? FactorStatus::singular : FactorStatus::not_positive_definite;
      report.column = to_input(k);
      report.pivot = d[k];
      report.relative_pivot = r;
      report.message = detail::concat(who, ": the matrix is ", to_string(report.status), ": pivot ", d[k],
                                      " at column ", report.column, " (diagonal entry ", a,
                                      "); expected a symmetric positive definite matrix (check the essential "
                                      "boundary conditions, the penalty factor or the Nitsche parameter)");
      return;
    }
    if (r < report.relative_pivot) {
      report.relative_pivot = r;
      report.column = to_input(k);
      report.pivot = d[k];
    }
  }
  if (report.relative_pivot < tolerance) {
    report.status = FactorStatus::singular;
    report.message = detail::concat(who, ": the matrix is singular to working precision: pivot ", report.pivot,
                                    " at column ", report.column, " is ", report.relative_pivot,
                                    " of its diagonal entry (tolerance ", tolerance,
                                    "); expected a positive definite matrix (rigid-body modes left free?)");
  }
}

/// Unknowns per node of a matrix numbered node by node: 2 when every column pair (2j, 2j+1) has
/// one pattern (EFG and FEM elasticity) or, for a matrix stored as its lower triangle, when
/// column 2j is column 2j+1's pattern with row 2j in front; else 1. The block orderings and
/// AMG's systems coarsening use it.
/// @param A square.
/// @return 2 or 1.
inline int node_block_size(const SparseMatrix& A) {
  if (A.rows() % 2 != 0) return 1;
  const auto pairs_share_a_pattern = [&A](bool lower) {
    for (Index j = 0; j + 1 < A.cols(); j += 2) {
      SparseMatrix::InnerIterator a(A, j), b(A, j + 1);
      if (lower) {
        if (!a || a.row() != j) return false;
        ++a;
      }
      for (; a && b; ++a, ++b)
        if (a.row() != b.row()) return false;
      if (a || b) return false;
    }
    return true;
  };
  return pairs_share_a_pattern(false) || pairs_share_a_pattern(true) ? 2 : 1;
}

/// What every direct solver here shares: the analysed pattern (so compute() re-analyses only
/// when it changes), the last factorisation's report, the checks of analyze / factorize /
/// solve, and the counters tests use to see analysis reuse. Derived provides
/// `static constexpr const char* name`, analyze(A) and factorize(A), which call
/// record_analysis(A), check_factorizable(A) and finish_factorization().
template <class Derived>
class DirectSolverBase {
public:
  /// analyze() when the pattern is new, then factorize().
  /// @param A square; its pattern is hashed to decide whether to re-analyse.
  /// @return this solver; check info() (a numerical failure does not throw).
  Derived& compute(const SparseMatrix& A) {
    check_square(A, concat(Derived::name, "::compute"));
    if (!analysed_ || A.rows() != rows_ || pattern_hash(A) != pattern_) self().analyze(A);
    return self().factorize(A);
  }

  /// @return Eigen::Success after a successful factorisation, Eigen::NumericalIssue otherwise
  ///         (also before any: report() says which).
  Eigen::ComputationInfo info() const {
    return report_.status == FactorStatus::success ? Eigen::Success : Eigen::NumericalIssue;
  }
  /// @return what the last factorisation found (status none before any).
  const FactorReport& report() const { return report_; }
  /// @return the size of the analysed matrix (0 before analyze()).
  Index rows() const { return rows_; }
  /// @return how often a pattern was analysed (to check analysis reuse).
  int analyses() const { return analyses_; }
  /// @return how often values were factorised, successfully or not.
  int factorizations() const { return factorizations_; }

protected:
  void record_analysis(const SparseMatrix& A) {
    pattern_ = pattern_hash(A);
    rows_ = A.rows();
    analysed_ = true;
    factorized_ = false;
    report_ = FactorReport{};
    ++analyses_;
  }

  void check_factorizable(const SparseMatrix& A) const {
    check_square(A, concat(Derived::name, "::factorize"));
    EFG_REQUIRE(analysed_, Derived::name, "::factorize: no pattern analysed; call analyze() or compute() first");
    EFG_REQUIRE(A.rows() == rows_ && pattern_hash(A) == pattern_, Derived::name, "::factorize: the matrix (", A.rows(),
                " x ", A.cols(), ", ", A.nonZeros(),
                " stored entries) does not have the analysed sparsity pattern; call analyze() or compute()");
    check_finite(A, concat(Derived::name, "::factorize"));
  }

  /// After report_ is filled by the derived factorize().
  void finish_factorization() {
    ++factorizations_;
    factorized_ = report_.status == FactorStatus::success;
  }

  template <class Rhs>
  void check_solvable(const Eigen::MatrixBase<Rhs>& b) const {
    EFG_REQUIRE(factorized_, Derived::name, "::solve: no successful factorisation (",
                report_.status == FactorStatus::none ? std::string("none was computed") : report_.message, ")");
    EFG_REQUIRE(b.rows() == rows_, Derived::name, "::solve: right-hand side has ", b.rows(), " rows; expected ", rows_);
    EFG_REQUIRE(b.allFinite(), Derived::name, "::solve: the right-hand side has non-finite entries");
  }

  bool analysed() const { return analysed_; }
  FactorReport report_;

private:
  Derived& self() { return static_cast<Derived&>(*this); }

  std::uint64_t pattern_ = 0;
  Index rows_ = 0;
  bool analysed_ = false, factorized_ = false;
  int analyses_ = 0, factorizations_ = 0;
};

}  // namespace detail

/// A template only so that a translation unit that includes this header and never solves does
/// not instantiate SimplicialLDLT (compile time). Use the alias SparseSPDSolver. compute(),
/// info(), report(), rows() and the counters are as described in the file comment.
/// @tparam Ordering Eigen's fill-reducing ordering: AMDOrdering<int> (default) or
///         NaturalOrdering<int> (no permutation, for tests or banded matrices).
template <class Ordering = Eigen::AMDOrdering<int>>
class BasicSparseSPDSolver : public detail::DirectSolverBase<BasicSparseSPDSolver<Ordering>> {
  using Base = detail::DirectSolverBase<BasicSparseSPDSolver<Ordering>>;

public:
  static constexpr const char* name = "SparseSPDSolver";

  /// A solver with nothing analysed yet.
  /// @param options tolerances; efg::Error unless 0 <= singular_tolerance < 1.
  explicit BasicSparseSPDSolver(SPDSolverOptions options = {}) : options_(options) { check_options(); }
  /// compute(A) at once; check info(), as a failed factorisation does not throw.
  /// @param A square, symmetric (full or lower-triangle storage), finite.
  /// @param options as for the other constructor.
  explicit BasicSparseSPDSolver(const SparseMatrix& A, SPDSolverOptions options = {}) : options_(options) {
    check_options();
    this->compute(A);
  }

  /// Symbolic analysis of A's pattern (values ignored); forgets any earlier factorisation.
  /// @param A square and non-empty (efg::Error otherwise).
  /// @return this solver.
  BasicSparseSPDSolver& analyze(const SparseMatrix& A) {
    detail::check_square(A, "SparseSPDSolver::analyze");
    ldlt_.analyzePattern(A);
    this->record_analysis(A);
    return *this;
  }

  /// Numeric factorisation of A, which must have the analysed pattern.
  /// @param A the analysed pattern with finite values, symmetric to
  ///        SPDSolverOptions::symmetry_tolerance; efg::Error otherwise.
  /// @return this solver; info() / report() say whether A was positive definite and
  ///         non-singular (a numerical failure does not throw).
  BasicSparseSPDSolver& factorize(const SparseMatrix& A) {
    this->check_factorizable(A);
    detail::check_symmetric(A, options_.symmetry_tolerance, "SparseSPDSolver::factorize");
    ldlt_.factorize(A);
    const Eigen::VectorXd diag = A.diagonal();
    const auto& pinv = ldlt_.permutationPinv();
    const Index n = this->rows();
    // Row k of P A P^T is row pinv(k) of A.
    Eigen::VectorXd permuted_diag(n);
    for (Index k = 0; k < n; ++k) permuted_diag[k] = diag[pinv.indices()[k]];
    const Eigen::VectorXd d = ldlt_.vectorD();
    FactorReport& report = this->report_;
    detail::classify_pivots(
        d, permuted_diag, [&](Index k) { return static_cast<Index>(pinv.indices()[k]); }, options_.singular_tolerance,
        "SparseSPDSolver", report);
    if (ldlt_.info() != Eigen::Success && report.status == FactorStatus::success) {
      report.status = FactorStatus::singular;
      report.message = "SparseSPDSolver: SimplicialLDLT met a zero pivot; the matrix is singular";
    }
    this->finish_factorization();
    return *this;
  }

  /// A^-1 b by the factorisation.
  /// @tparam Rhs an Eigen vector or matrix expression.
  /// @param b rows() rows, finite; any number of columns (one solve each).
  /// @return x with A x = b, of b's shape.
  /// @throws efg::Error without a successful factorisation or for a wrong-sized or
  ///         non-finite b.
  template <class Rhs>
  Eigen::Matrix<double, Eigen::Dynamic, Rhs::ColsAtCompileTime> solve(const Eigen::MatrixBase<Rhs>& b) const {
    this->check_solvable(b);
    return ldlt_.solve(b);
  }

private:
  void check_options() const {
    EFG_REQUIRE(options_.singular_tolerance >= 0 && options_.singular_tolerance < 1,
                "SparseSPDSolver: singular_tolerance = ", options_.singular_tolerance, ", expected 0 <= tolerance < 1");
  }

  SPDSolverOptions options_;
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Ordering> ldlt_;
};

/// The sparse SPD solver with the AMD ordering (the file comment says what it does).
using SparseSPDSolver = BasicSparseSPDSolver<>;

}  // namespace efg
