#pragma once
// SparseLUSolver: a sparse solve for square matrices that are not symmetric positive definite
// (the Petrov-Galerkin stiffness of consistent integration, saddle-point systems), through
// Eigen's SparseLU with a COLAMD ordering and partial pivoting. Same workflow and failure
// reporting as SparseSPDSolver (efg/solve/linear.hpp): analyze() once per pattern,
// factorize() when values change, compute() re-analyses only for a new pattern; a singular
// matrix is reported in info() / report(), misuse throws efg::Error.
//
// Singularity: SparseLU stops at an exactly zero pivot. A matrix singular only to working
// precision (a free rigid-body mode lost in round-off) factors, so the factorisation is also
// checked through the diagonal of U: a pivot |u_kk| below singular_tolerance * max_k |u_kk|
// is reported as singular.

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

struct LUSolverOptions {
  /// |u_kk| / max |u_jj| below this counts as a zero pivot.
  double singular_tolerance = 1e-14;
};

class SparseLUSolver : public detail::DirectSolverBase<SparseLUSolver> {
public:
  static constexpr const char* name = "SparseLUSolver";

  explicit SparseLUSolver(LUSolverOptions options = {}) : options_(options) { check_options(); }
  explicit SparseLUSolver(const SparseMatrix& A, LUSolverOptions options = {}) : options_(options) {
    check_options();
    compute(A);
  }

  SparseLUSolver& analyze(const SparseMatrix& A) {
    detail::check_square(A, "SparseLUSolver::analyze");
    compressed_ = A;
    compressed_.makeCompressed();
    lu_.analyzePattern(compressed_);
    record_analysis(compressed_);
    return *this;
  }

  SparseLUSolver& factorize(const SparseMatrix& A) {
    check_factorizable(A);
    compressed_ = A;
    compressed_.makeCompressed();
    lu_.factorize(compressed_);
    report_ = FactorReport{};
    if (lu_.info() != Eigen::Success) {
      report_.status = FactorStatus::singular;
      report_.message = detail::concat("SparseLUSolver: the matrix is singular (SparseLU: ", lu_.lastErrorMessage(),
                                       "); expected a non-singular matrix (check the essential boundary conditions)");
    } else {
      classify_u_diagonal();
    }
    finish_factorization();
    return *this;
  }

  /// On success, report().relative_pivot is the smallest |u_kk| / max |u_jj| and column its column.
  template <class Rhs>
  Eigen::Matrix<double, Eigen::Dynamic, Rhs::ColsAtCompileTime> solve(const Eigen::MatrixBase<Rhs>& b) const {
    check_solvable(b);
    return lu_.solve(b);
  }

private:
  void check_options() const {
    EFG_REQUIRE(options_.singular_tolerance >= 0 && options_.singular_tolerance < 1,
                "SparseLUSolver: singular_tolerance = ", options_.singular_tolerance, ", expected 0 <= tolerance < 1");
  }

  // The diagonal of U, stored in the supernodes of L (as SparseLU::absDeterminant reads it).
  void classify_u_diagonal() {
    const Index n = rows();
    Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
    const auto& supernodal = lu_.matrixL().m_mapL;
    using Supernodal = std::decay_t<decltype(supernodal)>;
    for (Index col = 0; col < n; ++col)
      for (typename Supernodal::InnerIterator it(supernodal, col); it; ++it)
        if (it.index() == col) {
          u[col] = std::abs(it.value());
          break;
        }
    const double top = u.maxCoeff();
    Index worst = 0;
    for (Index k = 1; k < n; ++k)
      if (u[k] < u[worst]) worst = k;
    report_.status = FactorStatus::success;
    // Column k of the factored matrix is input column p^-1(k) (SparseLU factors A P_c^-1).
    report_.column = static_cast<Index>(lu_.colsPermutation().inverse().eval().indices()[worst]);
    report_.pivot = u[worst];
    report_.relative_pivot = top > 0 ? u[worst] / top : 0;
    if (!(report_.relative_pivot >= options_.singular_tolerance)) {
      report_.status = FactorStatus::singular;
      report_.message = detail::concat("SparseLUSolver: the matrix is singular to working precision: pivot ",
                                       report_.pivot, " is ", report_.relative_pivot, " of the largest (tolerance ",
                                       options_.singular_tolerance, "); expected a non-singular matrix (rigid-body "
                                       "modes left free?)");
    }
  }

  LUSolverOptions options_;
  Eigen::SparseLU<SparseMatrix, Eigen::COLAMDOrdering<int>> lu_;
  SparseMatrix compressed_;
};

}  // namespace efg
