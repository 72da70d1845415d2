#include "efg/solve/linear.hpp"

#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/error_of.hpp"
#include "support/fpe_guard.hpp"

namespace {

using efg::test::error_of;

// 1D Laplacian with Dirichlet ends (SPD), scaled by `scale`, plus `shift` on the diagonal.
efg::SparseMatrix laplacian(int n, double scale = 1.0, double shift = 0.0) {
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < n; ++i) {
    t.emplace_back(i, i, scale * 2 + shift);
    if (i > 0) t.emplace_back(i, i - 1, -scale);
    if (i + 1 < n) t.emplace_back(i, i + 1, -scale);
  }
  efg::SparseMatrix A(n, n);
  A.setFromTriplets(t.begin(), t.end());
  return A;
}

// A well-conditioned SPD system is solved to round-off.
TEST(SparseSPDSolver, SolvesSPDSystem) {
  const efg::SparseMatrix A = laplacian(50);
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(50, -1, 2);
  const Eigen::VectorXd b = A * x;
  efg::SparseSPDSolver solver(A);
  ASSERT_EQ(solver.info(), Eigen::Success) << solver.report().message;
  EXPECT_LT((solver.solve(b) - x).norm(), 1e-10 * x.norm());
  EXPECT_GT(solver.report().relative_pivot, 0.0);
}

// New values on the same pattern reuse the symbolic analysis; a new pattern re-analyses.
TEST(SparseSPDSolver, ReusesAnalysisWhenOnlyValuesChange) {
  efg::SparseSPDSolver solver;
  solver.compute(laplacian(20));
  solver.compute(laplacian(20, 3.0, 0.5));
  EXPECT_EQ(solver.analyses(), 1);
  EXPECT_EQ(solver.factorizations(), 2);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(20);
  EXPECT_LT((laplacian(20, 3.0, 0.5) * solver.solve(b) - b).norm(), 1e-10);
  solver.compute(laplacian(21));
  EXPECT_EQ(solver.analyses(), 2);
  EXPECT_THROW(solver.factorize(laplacian(20)), efg::Error);
}

// An indefinite matrix is reported (status, column, message), not solved.
TEST(SparseSPDSolver, ReportsIndefiniteMatrix) {
  efg::SparseMatrix A = laplacian(10);
  A.coeffRef(4, 4) = -5.0;
  efg::SparseSPDSolver solver(A);
  EXPECT_EQ(solver.info(), Eigen::NumericalIssue);
  EXPECT_EQ(solver.report().status, efg::FactorStatus::not_positive_definite);
  EXPECT_NE(solver.report().message.find("not positive definite"), std::string::npos);
  const std::string e = error_of([&] { solver.solve(Eigen::VectorXd::Ones(10)); });
  EXPECT_NE(e.find("no successful factorisation"), std::string::npos);
}

// A Laplacian without Dirichlet ends has the constant null space: reported as singular.
TEST(SparseSPDSolver, ReportsSingularMatrix) {
  efg::SparseMatrix A = laplacian(10);
  A.coeffRef(0, 0) = 1.0;
  A.coeffRef(9, 9) = 1.0;
  efg::SparseSPDSolver solver(A);
  EXPECT_EQ(solver.info(), Eigen::NumericalIssue);
  EXPECT_EQ(solver.report().status, efg::FactorStatus::singular);
  EXPECT_NE(solver.report().message.find("singular"), std::string::npos);
}

// Only the lower triangle is factored: a non-symmetric matrix, or an SPD matrix stored as its
// upper triangle, used to factor "successfully" and solve a different system (residual 4.9).
// Both are refused; lower-triangle storage and round-off asymmetry pass.
TEST(SparseSPDSolver, RefusesNonSymmetricMatrices) {
  efg::SparseMatrix skewed = laplacian(6);
  skewed.coeffRef(1, 2) = -0.5;
  EXPECT_NE(error_of([&] { efg::SparseSPDSolver s(skewed); })
                .find("SparseSPDSolver::factorize: the matrix is not symmetric: entry (1, 2) = -0.5 but (2, 1) = -1"),
            std::string::npos);
  const efg::SparseMatrix upper = laplacian(6).triangularView<Eigen::Upper>();
  EXPECT_NE(error_of([&] { efg::SparseSPDSolver s(upper); }).find("entry (0, 1) = -1 but (1, 0) = 0"),
            std::string::npos);
  const efg::SparseMatrix lower = laplacian(6).triangularView<Eigen::Lower>();
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(6, 1, 2);
  efg::SparseSPDSolver from_lower(lower);
  ASSERT_EQ(from_lower.info(), Eigen::Success);
  EXPECT_LT((laplacian(6) * from_lower.solve(laplacian(6) * x) - laplacian(6) * x).norm(), 1e-12);
  efg::SparseMatrix rounded = laplacian(6);
  rounded.coeffRef(1, 2) *= 1 + 1e-14;
  EXPECT_EQ(efg::SparseSPDSolver(rounded).info(), Eigen::Success);
  efg::SPDSolverOptions unchecked;
  unchecked.symmetry_tolerance = -1;
  EXPECT_EQ(efg::SparseSPDSolver(skewed, unchecked).info(), Eigen::Success);  // the caller's choice
  // An entry below the diagonal whose mirror is not stored (the insertion also leaves the matrix
  // uncompressed): the check walks the stored entries, it does not assume a symmetric pattern.
  efg::SparseMatrix unmatched = laplacian(6);
  unmatched.coeffRef(3, 1) = 0.05;
  ASSERT_FALSE(unmatched.isCompressed());
  EXPECT_NE(error_of([&] { efg::SparseSPDSolver s(unmatched); }).find("entry (1, 3) = 0 but (3, 1) = 0.05"),
            std::string::npos);
  unmatched.makeCompressed();
  EXPECT_NE(error_of([&] { efg::SparseSPDSolver s(unmatched); }).find("entry (1, 3) = 0 but (3, 1) = 0.05"),
            std::string::npos);
  // and its mirror stored above the diagonal, equal within the tolerance: accepted.
  unmatched.coeffRef(1, 3) = 0.05 * (1 + 1e-14);
  EXPECT_EQ(efg::SparseSPDSolver(unmatched).info(), Eigen::Success);
}

// Two unknowns per node are detected in full storage and in lower-triangle storage (where
// column 2j holds row 2j above column 2j+1's pattern); a pattern that breaks the blocks, a
// scalar problem and an odd size give one.
TEST(NodeBlockSize, FullAndLowerTriangleStorage) {
  const efg::SparseMatrix nodes = laplacian(7);
  std::vector<Eigen::Triplet<double>> t;
  for (efg::Index J = 0; J < nodes.outerSize(); ++J)
    for (efg::SparseMatrix::InnerIterator it(nodes, J); it; ++it)
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) t.emplace_back(2 * it.row() + a, 2 * J + b, it.value() * (a == b ? 2.0 : 0.5));
  efg::SparseMatrix blocked(14, 14);
  blocked.setFromTriplets(t.begin(), t.end());
  const efg::SparseMatrix lower = blocked.triangularView<Eigen::Lower>();
  EXPECT_EQ(efg::detail::node_block_size(blocked), 2);
  EXPECT_EQ(efg::detail::node_block_size(lower), 2);
  // Entry (9, 6) removed from the lower triangle: columns 6 and 7 no longer share rows 8 and 9.
  efg::SparseMatrix broken = lower;
  broken.coeffRef(9, 6) = 0;
  broken.prune([](efg::Index r, efg::Index c, double) { return !(r == 9 && c == 6); });
  EXPECT_EQ(efg::detail::node_block_size(broken), 1);
  EXPECT_EQ(efg::detail::node_block_size(laplacian(8)), 1);
  EXPECT_EQ(efg::detail::node_block_size(efg::SparseMatrix(laplacian(8).triangularView<Eigen::Lower>())), 1);
  EXPECT_EQ(efg::detail::node_block_size(laplacian(7)), 1);
}

TEST(SparseSPDSolver, BadInputNamed) {
  efg::test::FpeTrapsOff guard;
  efg::SparseMatrix rect(3, 4);
  EXPECT_NE(error_of([&] { efg::SparseSPDSolver s(rect); }).find("3 x 4"), std::string::npos);
  efg::SparseMatrix A = laplacian(5);
  A.coeffRef(2, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of([&] { efg::SparseSPDSolver s(A); }).find("entry (2, 2)"), std::string::npos);
  efg::SparseSPDSolver ok(laplacian(5));
  EXPECT_NE(error_of([&] { ok.solve(Eigen::VectorXd::Ones(4)); }).find("4 rows; expected 5"), std::string::npos);
  efg::SparseSPDSolver fresh;
  EXPECT_NE(error_of([&] { fresh.factorize(laplacian(5)); }).find("no pattern analysed"), std::string::npos);
  EXPECT_NE(error_of([] { efg::SparseSPDSolver s(efg::SPDSolverOptions{-1}); }).find("singular_tolerance = -1"),
            std::string::npos);
}

}  // namespace
