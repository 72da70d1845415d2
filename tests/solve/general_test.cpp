// SparseLUSolver (general square matrices) and NearSymmetricSolver (SPD up to a small skew part):
// accuracy, analysis reuse, failure reporting and bad input.

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "efg/solve/general.hpp"
#include "efg/solve/near_symmetric.hpp"
#include "support/error_of.hpp"
#include "support/fpe_guard.hpp"

namespace {

using efg::SparseMatrix;
using efg::test::error_of;

// 2D five-point Laplacian on an n x n grid (SPD) plus `skew` times a random skew-symmetric
// matrix on the same pattern, plus `drift` times a one-sided (upwind) term: non-symmetric.
SparseMatrix grid_matrix(int n, double skew, double drift = 0, unsigned seed = 3) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Triplet<double>> t;
  auto id = [n](int i, int j) { return i + n * j; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = id(i, j);
      t.emplace_back(a, a, 4.0 + drift);
      const int nb[2][2] = {{i + 1, j}, {i, j + 1}};
      for (const auto& q : nb) {
        if (q[0] >= n || q[1] >= n) continue;
        const int b = id(q[0], q[1]);
        const double s = skew * u(rng);
        t.emplace_back(a, b, -1.0 + s);
        t.emplace_back(b, a, -1.0 - s - drift);
      }
    }
  SparseMatrix A(n * n, n * n);
  A.setFromTriplets(t.begin(), t.end());
  return A;
}

// A non-symmetric, well-conditioned system is solved to round-off; the report names the
// weakest pivot.
TEST(SparseLUSolver, SolvesNonSymmetricSystem) {
  const SparseMatrix A = grid_matrix(12, 0.5, 1.5);
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(A.rows(), -1, 3);
  efg::SparseLUSolver lu(A);
  ASSERT_EQ(lu.info(), Eigen::Success) << lu.report().message;
  EXPECT_LT((lu.solve(A * x) - x).norm(), 1e-12 * x.norm());
  EXPECT_GT(lu.report().relative_pivot, 1e-3);
  EXPECT_GE(lu.report().column, 0);
}

// New values on the same pattern reuse the analysis; a new pattern is analysed again.
TEST(SparseLUSolver, ReusesAnalysis) {
  efg::SparseLUSolver lu;
  lu.compute(grid_matrix(8, 0.2));
  lu.compute(grid_matrix(8, 0.7, 0.3));
  EXPECT_EQ(lu.analyses(), 1);
  EXPECT_EQ(lu.factorizations(), 2);
  lu.compute(grid_matrix(9, 0.2));
  EXPECT_EQ(lu.analyses(), 2);
}

// An exactly singular matrix (a zero column) and one singular to working precision (two rows
// equal up to 1e-17 of their size) are reported, and solve() refuses.
TEST(SparseLUSolver, ReportsSingularMatrices) {
  SparseMatrix Z = grid_matrix(4, 0.3);
  for (SparseMatrix::InnerIterator it(Z, 5); it; ++it) it.valueRef() = 0;
  efg::SparseLUSolver lu(Z);
  EXPECT_EQ(lu.info(), Eigen::NumericalIssue);
  EXPECT_NE(lu.report().message.find("singular"), std::string::npos) << lu.report().message;
  EXPECT_NE(error_of([&] { lu.solve(Eigen::VectorXd::Ones(16)); }).find("no successful factorisation"), std::string::npos);

  std::vector<Eigen::Triplet<double>> t{{0, 0, 1.0}, {0, 1, 2.0}, {1, 0, 1.0}, {1, 1, 2.0 + 1e-17}, {2, 2, 3.0}};
  SparseMatrix N(3, 3);
  N.setFromTriplets(t.begin(), t.end());
  efg::SparseLUSolver near(N);
  EXPECT_EQ(near.info(), Eigen::NumericalIssue);
  EXPECT_NE(near.report().message.find("singular"), std::string::npos) << near.report().message;
}

// Singularity is judged relative to each pivot's row and column (issue 8): diag(1e-20, 1, 1e20,
// 3) and a regular matrix with its rows or its columns scaled by 1e-15 ... 1e15 are regular,
// while a singular matrix stays singular however it is scaled.
TEST(SparseLUSolver, SingularityIsRelativeToTheScale) {
  std::vector<Eigen::Triplet<double>> d{{0, 0, 1e-20}, {1, 1, 1.0}, {2, 2, 1e20}, {3, 3, 3.0}};
  SparseMatrix D(4, 4);
  D.setFromTriplets(d.begin(), d.end());
  efg::SparseLUSolver diagonal(D);
  ASSERT_EQ(diagonal.info(), Eigen::Success) << diagonal.report().message;
  const Eigen::Vector4d x(2, -1, 0.5, 7);
  const Eigen::VectorXd xd = diagonal.solve(Eigen::VectorXd(D * x));
  EXPECT_LT((xd - x).norm(), 1e-15 * x.norm());

  // Rows scaled by 1e-15 ... 1e15 (equations in mixed units), or columns (unknowns in mixed
  // units): regular, pivots as for the unscaled matrix, backward-stable solutions (componentwise
  // accuracy of the unknowns is not to be had when their scales span 1e30).
  const SparseMatrix A = grid_matrix(6, 0.4, 0.7);
  Eigen::VectorXd s(A.rows());
  for (efg::Index i = 0; i < A.rows(); ++i) s[i] = std::pow(10.0, static_cast<double>(i % 7) * 5 - 15);
  const Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(A.rows(), -2, 5);
  const SparseMatrix rows = s.asDiagonal() * A, columns = A * s.asDiagonal();
  efg::SparseLUSolver by_rows(rows), by_columns(columns);
  ASSERT_EQ(by_rows.info(), Eigen::Success) << by_rows.report().message;
  ASSERT_EQ(by_columns.info(), Eigen::Success) << by_columns.report().message;
  EXPECT_GT(by_rows.report().relative_pivot, 1e-3);
  EXPECT_GT(by_columns.report().relative_pivot, 1e-3);
  EXPECT_LT((by_rows.solve(Eigen::VectorXd(rows * y)) - y).norm(), 1e-11 * y.norm());
  const Eigen::VectorXd xc = by_columns.solve(Eigen::VectorXd(columns * y));
  EXPECT_LT((s.asDiagonal() * (xc - y)).norm(), 1e-12 * (s.asDiagonal() * y).norm());

  std::vector<Eigen::Triplet<double>> t{{0, 0, 1e-20}, {0, 1, 2e-20}, {1, 0, 1e20}, {1, 1, 2e20}, {2, 2, 3.0}};
  SparseMatrix N(3, 3);
  N.setFromTriplets(t.begin(), t.end());
  efg::SparseLUSolver singular(N);
  EXPECT_EQ(singular.info(), Eigen::NumericalIssue);
  EXPECT_NE(singular.report().message.find("singular"), std::string::npos) << singular.report().message;
}

TEST(SparseLUSolver, RejectsBadInput) {
  efg::test::FpeTrapsOff guard;
  EXPECT_NE(error_of([] { efg::SparseLUSolver(SparseMatrix(3, 4)); }).find("3 x 4"), std::string::npos);
  EXPECT_NE(error_of([] { efg::SparseLUSolver(SparseMatrix(0, 0)); }).find("empty"), std::string::npos);
  SparseMatrix A = grid_matrix(4, 0.2);
  A.coeffRef(2, 2) = std::nan("");
  EXPECT_NE(error_of([&] { efg::SparseLUSolver{A}; }).find("nan"), std::string::npos);
  efg::SparseLUSolver lu(grid_matrix(4, 0.2));
  EXPECT_NE(error_of([&] { lu.solve(Eigen::VectorXd::Ones(5)); }).find("5 rows; expected 16"), std::string::npos);
  EXPECT_NE(error_of([&] { lu.solve(Eigen::VectorXd::Constant(16, std::nan(""))); }).find("non-finite"),
            std::string::npos);
  EXPECT_NE(error_of([&] { lu.factorize(grid_matrix(5, 0.2)); }).find("analysed sparsity pattern"), std::string::npos);
  EXPECT_NE(error_of([] { efg::SparseLUSolver().factorize(grid_matrix(3, 0)); }).find("no pattern analysed"),
            std::string::npos);
  EXPECT_NE(error_of([] { efg::SparseLUSolver(efg::LUSolverOptions{1.5}); }).find("singular_tolerance = 1.5"),
            std::string::npos);
}

// SPD plus a skew part of 1 % (the size of consistent-integration corrections): BiCGSTAB on the
// Cholesky factor of the symmetric part converges to 1e-12 in a few iterations and agrees with
// the LU solution.
TEST(NearSymmetricSolver, ConvergesForSmallSkewParts) {
  const SparseMatrix A = grid_matrix(20, 0.01);
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(A.rows(), 2, -1);
  const Eigen::VectorXd b = A * x;
  efg::NearSymmetricSolver<> solver(A);
  ASSERT_EQ(solver.info(), Eigen::Success) << solver.report().message;
  const Eigen::VectorXd y = solver.solve(b);
  EXPECT_LE(solver.residual(), 1e-11);
  EXPECT_LE(solver.iterations(), 6);
  EXPECT_GT(solver.skewness(), 1e-3);
  EXPECT_LT(solver.skewness(), 1e-2);
  EXPECT_LT((y - efg::SparseLUSolver(A).solve(b)).norm(), 1e-10 * x.norm());
  EXPECT_TRUE(solver.solve(Eigen::VectorXd::Zero(A.rows())).isZero(0.0));
}

// A symmetric matrix needs no iteration at all.
TEST(NearSymmetricSolver, SymmetricMatrixIsOneSolve) {
  const SparseMatrix A = grid_matrix(10, 0.0);
  const Eigen::VectorXd x = Eigen::VectorXd::Ones(A.rows());
  efg::NearSymmetricSolver<> solver(A);
  EXPECT_LT((solver.solve(A * x) - x).norm(), 1e-12 * x.norm());
  EXPECT_EQ(solver.iterations(), 0);
  EXPECT_EQ(solver.skewness(), 0.0);
}

// Failure is reported: an indefinite symmetric part in info()/report() (and solve refuses); a
// matrix far from symmetric with too few iterations allowed returns its best iterate with
// info() = NoConvergence and report() naming the residual reached and SparseLUSolver.
TEST(NearSymmetricSolver, ReportsFailure) {
  efg::test::FpeTrapsOff guard;
  SparseMatrix I(4, 4);
  I.setIdentity();
  I.coeffRef(2, 2) = -1;
  efg::NearSymmetricSolver<> indefinite(I);
  EXPECT_EQ(indefinite.info(), Eigen::NumericalIssue);
  EXPECT_NE(indefinite.report().message.find("not positive definite"), std::string::npos) << indefinite.report().message;
  EXPECT_NE(error_of([&] { indefinite.solve(Eigen::VectorXd::Ones(4)); }).find("symmetric part"), std::string::npos);

  const SparseMatrix far = grid_matrix(20, 3.0);
  efg::NearSymmetricOptions few;
  few.max_iterations = 2;
  efg::NearSymmetricSolver<> solver(far, few);
  ASSERT_EQ(solver.info(), Eigen::Success);
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(far.rows());
  const Eigen::VectorXd x = solver.solve(ones);
  EXPECT_EQ(solver.info(), Eigen::NoConvergence);
  EXPECT_EQ(solver.report().status, efg::FactorStatus::not_converged);
  const std::string& m = solver.report().message;
  EXPECT_NE(m.find("relative residual of"), std::string::npos) << m;
  EXPECT_NE(m.find("after 2 iteration(s)"), std::string::npos) << m;
  EXPECT_NE(m.find("far from symmetric"), std::string::npos) << m;
  EXPECT_NE(m.find("SparseLUSolver"), std::string::npos) << m;
  EXPECT_TRUE(x.allFinite());
  EXPECT_GT(solver.residual(), 1e-11);
  // The iterate returned is no worse than the symmetric part's solution it started from.
  EXPECT_LE((ones - far * x).norm(), (ones - far * solver.symmetric_part_solver().solve(ones)).norm() * (1 + 1e-12));
  // The factorisation is intact: another solve with a loose enough tolerance succeeds.
  efg::NearSymmetricOptions enough;
  enough.max_iterations = 1000;
  efg::NearSymmetricSolver<> patient(far, enough);
  patient.solve(ones);
  EXPECT_EQ(patient.info(), Eigen::Success) << patient.report().message;
}

// A nearly symmetric matrix (skewness 1e-7, as consistent integration at nu = 0.4999 gave) whose
// tolerance is below the round-off floor stalls: the best iterate comes back, accurate to that
// floor, with info() = NoConvergence and report() blaming the conditioning, not the asymmetry.
TEST(NearSymmetricSolver, ReportsAStallAtTheRoundOffFloor) {
  const SparseMatrix A = grid_matrix(20, 1e-7);
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(A.rows(), 2, -1);
  const Eigen::VectorXd b = A * x;
  efg::NearSymmetricOptions below_round_off;
  below_round_off.tolerance = 1e-19;
  efg::NearSymmetricSolver<> solver(A, below_round_off);
  const Eigen::VectorXd y = solver.solve(b);
  EXPECT_EQ(solver.info(), Eigen::NoConvergence);
  EXPECT_EQ(solver.report().status, efg::FactorStatus::not_converged);
  const std::string& m = solver.report().message;
  EXPECT_NE(m.find("nearly symmetric"), std::string::npos) << m;
  EXPECT_NE(m.find("round-off floor"), std::string::npos) << m;
  EXPECT_EQ(m.find("SparseLUSolver"), std::string::npos) << m;
  EXPECT_LT(solver.skewness(), 1e-6);
  EXPECT_LT(solver.residual(), 1e-14);
  EXPECT_LT((y - x).norm(), 1e-12 * x.norm());
  // A new compute() clears the report.
  solver.compute(A);
  EXPECT_EQ(solver.info(), Eigen::Success);
  EXPECT_EQ(solver.report().status, efg::FactorStatus::success);
}

// Arguments after the options construct the symmetric-part solver: a singular tolerance of 0.75
// makes this matrix (relative pivots down to 0.61) "singular", which proves the options reached it.
TEST(NearSymmetricSolver, ForwardsSolverOptions) {
  const SparseMatrix A = grid_matrix(6, 0.01);
  efg::SPDSolverOptions strict;
  strict.singular_tolerance = 0.75;
  efg::NearSymmetricSolver<> solver(efg::NearSymmetricOptions{}, strict);
  solver.compute(A);
  EXPECT_EQ(solver.info(), Eigen::NumericalIssue);
  EXPECT_NE(solver.report().message.find("tolerance 0.75"), std::string::npos) << solver.report().message;
  efg::NearSymmetricSolver<> plain(efg::NearSymmetricOptions{}, efg::SPDSolverOptions{});
  plain.compute(A);
  EXPECT_EQ(plain.info(), Eigen::Success);
}

TEST(NearSymmetricSolver, RejectsBadInput) {
  efg::test::FpeTrapsOff guard;
  EXPECT_NE(error_of([] { efg::NearSymmetricSolver<>(efg::NearSymmetricOptions{0.0, 10}); }).find("tolerance = 0"),
            std::string::npos);
  EXPECT_NE(error_of([] { efg::NearSymmetricSolver<>(efg::NearSymmetricOptions{1e-10, 0}); }).find("max_iterations = 0"),
            std::string::npos);
  EXPECT_NE(error_of([] { efg::NearSymmetricSolver<>(SparseMatrix(2, 3)); }).find("2 x 3"), std::string::npos);
  efg::NearSymmetricSolver<> none;
  EXPECT_NE(error_of([&] { none.solve(Eigen::VectorXd::Ones(2)); }).find("none was computed"), std::string::npos);
  efg::NearSymmetricSolver<> s(grid_matrix(3, 0.01));
  EXPECT_NE(error_of([&] { s.solve(Eigen::VectorXd::Ones(4)); }).find("4 rows; expected 9"), std::string::npos);
}

}  // namespace
