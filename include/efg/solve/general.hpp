#pragma once
/// @file
/// SparseLUSolver: sparse solves of square matrices that are not symmetric positive definite, by
/// Eigen's SparseLU.
///
/// For the Petrov-Galerkin stiffness of consistent integration and saddle-point systems: a
/// COLAMD ordering and partial pivoting. Same workflow and failure reporting as SparseSPDSolver
/// (efg/solve/linear.hpp): analyze() once per pattern, factorize() when values change, compute()
/// re-analyses only for a new pattern; a singular matrix is reported in info() / report(),
/// misuse throws efg::Error.
///
/// Singularity: SparseLU stops at an exactly zero pivot. A matrix singular only to working
/// precision (a free rigid-body mode lost in round-off) factors, so the factorisation is also
/// checked through the diagonal of U: a pivot |u_kk| below singular_tolerance times the smaller
/// of the largest entries of the row and the column it was eliminated from is reported as
/// singular. The scale is each pivot's own, so units do not count: diag(1e-20, 1, 1e20) is
/// regular, as in exact arithmetic, and so is a regular matrix whose rows or whose columns are
/// scaled by anything. (Equilibrating the matrix first was tried and dropped: row scaling
/// followed by column scaling made a column-scaled matrix look singular, pivot 1e-20 of its row
/// and column, and Ruiz's iteration converged to a worse-conditioned scaling of a bidiagonal-
/// dominant one.) A matrix scaled on both sides by independent factors spanning 1e30 can still
/// look singular: equilibrate it yourself.

#include <cmath>
#include <cstdint>
#include <string>
#include <type_traits>

#include <Eigen/Core>
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/solve/linear.hpp"

namespace efg {

/// The tolerance of SparseLUSolver.
struct LUSolverOptions {
  /// |u_kk| / min(largest of its row, largest of its column) below this counts as a zero pivot.
  double singular_tolerance = 1e-14;
};

/// A template only so that a translation unit that includes this header and never solves does
/// not instantiate Eigen's SparseLU (compile time). Use the alias SparseLUSolver. compute(),
/// info(), report(), rows() and the counters are SparseSPDSolver's.
/// @tparam Ordering Eigen's column ordering: COLAMDOrdering<int> (default), AMDOrdering<int>
///         or NaturalOrdering<int>.
template <class Ordering = Eigen::COLAMDOrdering<int>>
class BasicSparseLUSolver : public detail::DirectSolverBase<BasicSparseLUSolver<Ordering>> {
public:
  static constexpr const char* name = "SparseLUSolver";

  /// A solver with nothing analysed yet.
  /// @param options the tolerance; efg::Error unless 0 <= singular_tolerance < 1.
  explicit BasicSparseLUSolver(LUSolverOptions options = {}) : options_(options) { check_options(); }
  /// compute(A) at once; check info(), as a singular matrix does not throw.
  /// @param A square, finite (any symmetry).
  /// @param options as for the other constructor.
  explicit BasicSparseLUSolver(const SparseMatrix& A, LUSolverOptions options = {}) : options_(options) {
    check_options();
    this->compute(A);
  }

  /// Column ordering and symbolic analysis of A's pattern (values ignored); forgets any earlier
  /// factorisation.
  /// @param A square and non-empty (efg::Error otherwise); compressed internally if it is not.
  /// @return this solver.
  BasicSparseLUSolver& analyze(const SparseMatrix& A) {
    detail::check_square(A, "SparseLUSolver::analyze");
    compressed_ = A;
    compressed_.makeCompressed();
    lu_.analyzePattern(compressed_);
    this->record_analysis(compressed_);
    return *this;
  }

  /// Numeric LU factorisation of A, which must have the analysed pattern. On success,
  /// report().relative_pivot is the smallest pivot against its row's or column's scale (see the
  /// file comment) and report().column its input column.
  /// @param A the analysed pattern with finite values; efg::Error otherwise.
  /// @return this solver; info() / report() say whether A was singular (exactly, or to
  ///         singular_tolerance); a singular matrix does not throw.
  BasicSparseLUSolver& factorize(const SparseMatrix& A) {
    this->check_factorizable(A);
    compressed_ = A;
    compressed_.makeCompressed();
    lu_.factorize(compressed_);
    FactorReport& report = this->report_;
    report = FactorReport{};
    if (lu_.info() != Eigen::Success) {
      report.status = FactorStatus::singular;
      report.message = detail::concat("SparseLUSolver: the matrix is singular (SparseLU: ", lu_.lastErrorMessage(),
                                      "); expected a non-singular matrix (check the essential boundary conditions)");
    } else {
      classify_u_diagonal();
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
    return lu_.solve(b);
  }

private:
  void check_options() const {
    EFG_REQUIRE(options_.singular_tolerance >= 0 && options_.singular_tolerance < 1,
                "SparseLUSolver: singular_tolerance = ", options_.singular_tolerance, ", expected 0 <= tolerance < 1");
  }

  // The diagonal of U, stored in the supernodes of L (as SparseLU::absDeterminant reads it).
  void classify_u_diagonal() {
    const Index n = this->rows();
    Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
    const auto& supernodal = lu_.matrixL().m_mapL;
    using Supernodal = std::decay_t<decltype(supernodal)>;
    for (Index col = 0; col < n; ++col)
      for (typename Supernodal::InnerIterator it(supernodal, col); it; ++it)
        if (it.index() == col) {
          u[col] = std::abs(it.value());
          break;
        }
    // Each pivot against the scale of the row and the column it was eliminated from: the
    // smaller of the two, so that rows or columns small only by their units are not singular.
    Eigen::VectorXd row_largest = Eigen::VectorXd::Zero(n), column_largest = Eigen::VectorXd::Zero(n);
    for (Index j = 0; j < compressed_.outerSize(); ++j)
      for (SparseMatrix::InnerIterator it(compressed_, j); it; ++it) {
        row_largest[it.row()] = std::max(row_largest[it.row()], std::abs(it.value()));
        column_largest[j] = std::max(column_largest[j], std::abs(it.value()));
      }
    // Row / column k of the factored matrix P_r A P_c^-1 is input row / column P^-1(k).
    const Eigen::VectorXi from_row = lu_.rowsPermutation().inverse().eval().indices();
    const Eigen::VectorXi from_column = lu_.colsPermutation().inverse().eval().indices();
    Eigen::VectorXd relative(n);
    for (Index k = 0; k < n; ++k) {
      const double scale = std::min(row_largest[from_row[k]], column_largest[from_column[k]]);
      relative[k] = scale > 0 ? u[k] / scale : 0;
    }
    Index worst = 0;
    for (Index k = 1; k < n; ++k)
      if (relative[k] < relative[worst]) worst = k;
    FactorReport& report = this->report_;
    report.status = FactorStatus::success;
    report.column = static_cast<Index>(from_column[worst]);
    report.pivot = u[worst];
    report.relative_pivot = relative[worst];
    if (!(report.relative_pivot >= options_.singular_tolerance)) {
      report.status = FactorStatus::singular;
      report.message = detail::concat("SparseLUSolver: the matrix is singular to working precision: pivot ",
                                      report.pivot, " of column ", report.column, " is ", report.relative_pivot,
                                      " of its row's or column's largest entry (tolerance ", options_.singular_tolerance,
                                      "); expected a non-singular matrix (rigid-body modes left free?)");
    }
  }

  LUSolverOptions options_;
  Eigen::SparseLU<SparseMatrix, Ordering> lu_;
  SparseMatrix compressed_;
};

/// The sparse LU solver with the COLAMD ordering (the file comment says what it does).
using SparseLUSolver = BasicSparseLUSolver<>;

}  // namespace efg
