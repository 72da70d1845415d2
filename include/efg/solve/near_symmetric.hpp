#pragma once
/// @file
/// NearSymmetricSolver: A x = b for A symmetric positive definite up to a small skew part
/// (consistent integration), by BiCGSTAB preconditioned with SPDSolver's factor of (A + A^T) / 2.
/// The SPDSolver requirements are in the header's own comment (the source listing).
// NearSymmetricSolver<SPDSolver>: solves A x = b for a matrix that is symmetric positive
// definite up to a small non-symmetric part, such as the Petrov-Galerkin stiffness of
// variationally consistent integration (ElasticityAssembler::use_consistent_integration, whose
// test-function corrections are of the size of the quadrature error).
//
// The symmetric part M = (A + A^T) / 2 is factored by SPDSolver (SparseSPDSolver, or
// CholmodSolver from the efg::cholmod component) and preconditions BiCGSTAB on A. With
// A = M + S and S skew, the preconditioned operator is I + M^-1 S, whose eigenvalues are
// 1 + i mu with mu real: when S is small the iteration converges in a few steps, each one costing
// two triangular solves and two products with A, so the whole solve costs about one Cholesky
// factorisation (a sparse LU of the same matrix costs several times more: see
// docs/convergence.md). A general matrix far from symmetric is SparseLUSolver's job
// (efg/solve/general.hpp).
//
// Failure is reported, not hidden, and not thrown: a symmetric part that is not positive
// definite is in info() and report() (from SPDSolver); a solve whose iteration stops short of
// `tolerance` (after `max_iterations`, or stalled at a round-off floor) returns the best iterate
// it found with info() = NoConvergence and report() naming the residual reached, the
// iterations, the skewness and the likely cause: far from symmetric (use SparseLUSolver), or
// nearly symmetric and ill-conditioned (nu near 0.5, a huge penalty), where the residual cannot
// go below about eps cond(A) and only a looser tolerance helps.
//
// SPDSolver requirements: analyze(A), factorize(A), compute(A), info(), report(), solve(b), as
// SparseSPDSolver has them, for A stored as its lower triangle (which SparseSPDSolver,
// CholmodSolver and HypreSolver all accept).

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>

#include <Eigen/Core>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/solve/linear.hpp"

namespace efg {

struct NearSymmetricOptions {
  double tolerance = 1e-12;  ///< relative residual |b - A x| / |b| to reach
  int max_iterations = 100;  ///< BiCGSTAB iterations before giving up
};

/// See the file comment; SPDSolver is SparseSPDSolver or CholmodSolver.
template <class SPDSolver = SparseSPDSolver>
class NearSymmetricSolver {
public:
  /// @param options tolerance and iteration limit (checked).
  explicit NearSymmetricSolver(NearSymmetricOptions options = {}) : NearSymmetricSolver(options, spd_tag{}) {}
  /// As the default constructor, then compute(A).
  /// @param A square.
  /// @param options tolerance and iteration limit.
  explicit NearSymmetricSolver(const SparseMatrix& A, NearSymmetricOptions options = {})
      : NearSymmetricSolver(options, spd_tag{}) {
    compute(A);
  }
  /// `spd_args` construct the SPDSolver (e.g. CholmodOptions with an ordering).
  /// @param options tolerance and iteration limit.
  /// @param first, rest the SPDSolver's constructor arguments.
  template <class First, class... Rest>
  NearSymmetricSolver(NearSymmetricOptions options, First&& first, Rest&&... rest) : options_(options) {
    check_options();
    bicg_.preconditioner().spd = std::make_unique<SPDSolver>(std::forward<First>(first), std::forward<Rest>(rest)...);
  }
  // The iteration refers to the stored matrix: not copyable.
  NearSymmetricSolver(const NearSymmetricSolver&) = delete;
  NearSymmetricSolver& operator=(const NearSymmetricSolver&) = delete;

  /// Factors the symmetric part of A (re-analysing only for a new pattern) and keeps A.
  /// @param A square, finite.
  /// @return this solver; check info() before solve().
  NearSymmetricSolver& compute(const SparseMatrix& A) {
    detail::check_square(A, "NearSymmetricSolver::compute");
    detail::check_finite(A, "NearSymmetricSolver::compute");
    A_ = A;
    A_.makeCompressed();
    const SparseMatrix At = A_.transpose();
    // The lower triangle only: all that SPDSolver reads, and half the entries for it to copy,
    // hash and check (the symmetric part's factorisation 10-17 % faster at 1.3k-8.5k DOFs,
    // measured; the same factor).
    SparseMatrix M = (0.5 * (A_ + At)).template triangularView<Eigen::Lower>();
    M.makeCompressed();
    const double a = A_.norm();
    skew_ = a > 0 ? (A_ - At).norm() / (2 * a) : 0;
    stalled_ = false;
    bicg_.preconditioner().spd->compute(M);
    if (bicg_.preconditioner().spd->info() == Eigen::Success) bicg_.compute(A_);
    factorized_ = bicg_.preconditioner().spd->info() == Eigen::Success;
    return *this;
  }

  /// @return Success when the symmetric part is positive definite and the last solve (if any)
  ///         reached the tolerance; NumericalIssue from the factorisation; NoConvergence after a
  ///         solve that stopped short.
  Eigen::ComputationInfo info() const {
    const Eigen::ComputationInfo factor = bicg_.preconditioner().spd->info();
    return factor == Eigen::Success && stalled_ ? Eigen::NoConvergence : factor;
  }
  /// @return the symmetric part's factorisation report, or after a solve that stopped short
  ///         status not_converged with a message naming the residual, iterations and skewness.
  const FactorReport& report() const { return stalled_ ? solve_report_ : bicg_.preconditioner().spd->report(); }
  const SPDSolver& symmetric_part_solver() const { return *bicg_.preconditioner().spd; }
  /// @return |A - A^T|_F / (2 |A|_F): how far A is from symmetric.
  double skewness() const { return skew_; }
  /// @return the iterations of the last solve (0: the preconditioner alone was accurate enough).
  int iterations() const { return iterations_; }
  /// @return the relative residual of the last solve.
  double residual() const { return residual_; }

  /// @param b right-hand side, A.rows() entries, finite.
  /// @return x with |b - A x| <= 10 tolerance |b|; when the iteration stopped short, the iterate
  ///         of smallest residual found, with info() = NoConvergence and report() saying why.
  /// @throws efg::Error without a successful compute() or for a bad right-hand side.
  Eigen::VectorXd solve(const Eigen::VectorXd& b) {
    stalled_ = false;
    EFG_REQUIRE(factorized_, "NearSymmetricSolver::solve: no successful factorisation of the symmetric part (",
                report().status == FactorStatus::none ? std::string("none was computed") : report().message, ")");
    EFG_REQUIRE(b.size() == A_.rows(), "NearSymmetricSolver::solve: right-hand side has ", b.size(),
                " rows; expected ", A_.rows());
    EFG_REQUIRE(b.allFinite(), "NearSymmetricSolver::solve: the right-hand side has non-finite entries");
    const double bn = b.norm();
    if (bn == 0) {
      iterations_ = 0;
      residual_ = 0;
      return Eigen::VectorXd::Zero(b.size());
    }
    // Start from the symmetric part's solution: already within |M^-1 S| of the answer.
    const Eigen::VectorXd x0 = bicg_.preconditioner().solve(b);
    residual_ = (b - A_ * x0).norm() / bn;
    iterations_ = 0;
    if (residual_ <= options_.tolerance) return x0;
    Eigen::VectorXd x = bicg_.solveWithGuess(b, x0);
    iterations_ = static_cast<int>(bicg_.iterations());
    const double start = residual_;
    residual_ = x.allFinite() ? (b - A_ * x).norm() / bn : std::numeric_limits<double>::infinity();
    if (!(residual_ <= start)) {  // BiCGSTAB made it worse (or broke down): keep the start
      x = x0;
      residual_ = start;
    }
    if (!(residual_ <= 10 * options_.tolerance)) report_stall();
    return x;
  }

private:
  // Below this skewness the symmetric part is a near-exact preconditioner (|M^-1 S| small), so a
  // stall is the round-off floor of an ill-conditioned A rather than the skew part.
  static constexpr double nearly_symmetric = 1e-3;

  void report_stall() {
    stalled_ = true;
    solve_report_ = bicg_.preconditioner().spd->report();
    solve_report_.status = FactorStatus::not_converged;
    const std::string cause =
        skew_ <= nearly_symmetric
            ? detail::concat("A is nearly symmetric (skewness ", skew_, " <= ", nearly_symmetric,
                             "), so the residual is at the round-off floor of an ill-conditioned matrix (nu near "
                             "0.5, a huge penalty factor): loosen the tolerance to about ", residual_,
                             " or accept this solution")
            : detail::concat("A is far from symmetric (skewness ", skew_, " > ", nearly_symmetric,
                             "), so its symmetric part preconditions it poorly: use SparseLUSolver");
    solve_report_.message = detail::concat("NearSymmetricSolver::solve: BiCGSTAB stopped at a relative residual of ",
                                           residual_, " after ", iterations_, " iteration(s) (max_iterations ",
                                           options_.max_iterations, "), expected <= ", options_.tolerance, "; ",
                                           cause);
  }

  // Eigen preconditioner interface around SPDSolver; the factorisation is done by compute() above.
  struct spd_tag {};
  NearSymmetricSolver(NearSymmetricOptions options, spd_tag) : options_(options) {
    check_options();
    bicg_.preconditioner().spd = std::make_unique<SPDSolver>();
  }

  struct SymmetricPartPreconditioner {
    std::unique_ptr<SPDSolver> spd;
    template <class Mat>
    SymmetricPartPreconditioner& analyzePattern(const Mat&) { return *this; }
    template <class Mat>
    SymmetricPartPreconditioner& factorize(const Mat&) { return *this; }
    template <class Mat>
    SymmetricPartPreconditioner& compute(const Mat&) { return *this; }
    template <class Rhs>
    Eigen::VectorXd solve(const Rhs& b) const { return spd->solve(Eigen::VectorXd(b)); }
    Eigen::ComputationInfo info() const { return spd->info(); }
  };

  void check_options() {
    EFG_REQUIRE(options_.tolerance > 0 && options_.tolerance < 1, "NearSymmetricSolver: tolerance = ",
                options_.tolerance, ", expected 0 < tolerance < 1");
    EFG_REQUIRE(options_.max_iterations >= 1, "NearSymmetricSolver: max_iterations = ", options_.max_iterations,
                ", expected >= 1");
    bicg_.setTolerance(options_.tolerance);
    bicg_.setMaxIterations(options_.max_iterations);
  }

  NearSymmetricOptions options_;
  SparseMatrix A_;
  Eigen::BiCGSTAB<SparseMatrix, SymmetricPartPreconditioner> bicg_;
  double skew_ = 0, residual_ = 0;
  int iterations_ = 0;
  bool factorized_ = false, stalled_ = false;
  FactorReport solve_report_;  // the last solve's, when it stopped short
};

}  // namespace efg
