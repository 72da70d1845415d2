#include "efg/solve/cholmod.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "assembly/efg_problems.hpp"
#include "efg/solve/general.hpp"
#include "efg/solve/near_symmetric.hpp"
#include "support/error_of.hpp"
#include "support/fpe_guard.hpp"

namespace {

using efg::test::error_of;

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

// The cantilever system (K + K^b from EFG): CHOLMOD and SimplicialLDLT solve the same SPD
// system, so their solutions agree to a few digits less than the condition number allows.
TEST(CholmodSolver, AgreesWithSimplicialLDLTOnEfgSystem) {
  efg::test::CantileverSettings s;
  s.nx = 25;
  s.ny = 7;
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 48, -6, 6, s.nx, s.ny, 0.2);
  const auto mls = efg::test::make_mls<efg::LinearBasis<2>>(nodes, 2.0);
  const efg::Elasticity2D material{efg::PlaneStress{3e7, 0.3}};
  efg::ElasticityAssembler<std::decay_t<decltype(mls)>> assembler(
      mls, material, efg::test::rectangle_rule(0, 48, -6, 6, 24, 6, 4));
  const efg::SparseMatrix K = assembler.stiffness();
  const auto fixed = efg::test::segment_rule({0, -6}, {0, 6}, 6, 4, {-1, 0});
  const auto pen = assembler.penalty({efg::DisplacementCondition{fixed.points, fixed.weights, efg::zero_displacement()}},
                                     {}, efg::Penalty{}, K);
  const efg::SparseMatrix A = K + pen.K;
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(A.rows(), -1, 1) * 1e3;
  efg::CholmodSolver chol(A);
  efg::SparseSPDSolver ldlt(A);
  ASSERT_EQ(chol.info(), Eigen::Success) << chol.report().message;
  ASSERT_EQ(ldlt.info(), Eigen::Success) << ldlt.report().message;
  const Eigen::VectorXd x1 = chol.solve(b), x2 = ldlt.solve(b);
  EXPECT_LT((x1 - x2).norm(), 1e-8 * x2.norm());
  EXPECT_LT((A * x1 - b).norm(), 1e-9 * b.norm());
  EXPECT_GT(chol.report().relative_pivot, 0.0);
  // L holds at least the lower triangle of A.
  EXPECT_GE(chol.factor_nonzeros(), 0.5 * (A.nonZeros() + A.rows()));
  EXPECT_GT(chol.factor_flops(), chol.factor_nonzeros());
  // Stored as its lower triangle (what NearSymmetricSolver hands over): the same 2x2-block
  // analysis, the same factor and the same solution bit for bit, for both solvers.
  const efg::SparseMatrix lower = A.triangularView<Eigen::Lower>();
  efg::CholmodSolver chol_lower(lower);
  efg::SparseSPDSolver ldlt_lower(lower);
  ASSERT_EQ(chol_lower.info(), Eigen::Success) << chol_lower.report().message;
  ASSERT_EQ(ldlt_lower.info(), Eigen::Success) << ldlt_lower.report().message;
  EXPECT_EQ(chol_lower.factor_nonzeros(), chol.factor_nonzeros());
  const Eigen::VectorXd x1_lower = chol_lower.solve(b), x2_lower = ldlt_lower.solve(b);
  for (efg::Index i = 0; i < b.size(); ++i) {
    ASSERT_EQ(x1_lower[i], x1[i]) << i;
    ASSERT_EQ(x2_lower[i], x2[i]) << i;
  }
  // Every ordering (scalar or 2x2-block graph) gives the same solution to round-off.
  for (auto ordering : {efg::CholmodOrdering::automatic, efg::CholmodOrdering::amd, efg::CholmodOrdering::metis})
    for (int block : {0, 1, 2}) {
      efg::CholmodOptions o;
      o.ordering = ordering;
      o.block_size = block;
      efg::CholmodSolver other(A, o);
      ASSERT_EQ(other.info(), Eigen::Success) << other.report().message;
      EXPECT_LT((other.solve(b) - x2).norm(), 1e-8 * x2.norm()) << static_cast<int>(ordering) << " " << block;
    }
  // Supernode relaxation changes the stored zeros, not the solution: none (exact supernodes) and
  // a wider one than CHOLMOD's default.
  const efg::CholmodOptions defaults;
  for (int wide : {0, 1}) {
    efg::CholmodOptions o;
    for (int k = 0; k < 3; ++k) {
      o.relax_columns[k] = wide ? 4 * defaults.relax_columns[k] : 0;
      o.relax_zeros[k] = wide ? std::min(1.0, 2 * defaults.relax_zeros[k]) : 0.0;
    }
    efg::CholmodSolver other(A, o);
    ASSERT_EQ(other.info(), Eigen::Success) << other.report().message;
    EXPECT_LT((other.solve(b) - x2).norm(), 1e-8 * x2.norm()) << wide;
    if (wide) EXPECT_GE(other.factor_nonzeros(), chol.factor_nonzeros());
    else EXPECT_LE(other.factor_nonzeros(), chol.factor_nonzeros());
  }
}

// The Petrov-Galerkin stiffness of consistent integration (jittered cantilever, quadratic basis,
// 3x3 Gauss, order 2) through NearSymmetricSolver on CHOLMOD (AMD and METIS): the same solution
// as Eigen's SparseLU to 1e-9, the residual below 1e-11, in a handful of BiCGSTAB iterations
// (the skew part is ~1e-3 of the matrix).
TEST(CholmodSolver, PreconditionsThePetrovGalerkinSystem) {
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 48, -6, 6, 33, 9, 0.3);
  const auto mls = efg::test::make_mls<efg::QuadraticBasis<2>>(nodes, 2.6);
  const efg::Elasticity2D material{efg::PlaneStress{3e7, 0.3}};
  efg::ElasticityAssembler<std::decay_t<decltype(mls)>> assembler(
      mls, material, efg::test::rectangle_rule(0, 48, -6, 6, 32, 8, 3));
  assembler.use_consistent_integration(efg::test::rectangle_boundary(0, 48, -6, 6, 32, 8, 3), 2);
  const efg::SparseMatrix K = assembler.stiffness();
  const auto fixed = efg::test::segment_rule({0, -6}, {0, 6}, 8, 3, {-1, 0});
  const auto pen = assembler.penalty({efg::DisplacementCondition{fixed.points, fixed.weights, efg::zero_displacement()}},
                                     {}, efg::Penalty{}, K);
  const efg::SparseMatrix A = K + pen.K;
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(A.rows(), -1, 1) * 1e3;
  const Eigen::VectorXd reference = efg::SparseLUSolver(A).solve(b);
  for (auto ordering : {efg::CholmodOrdering::amd, efg::CholmodOrdering::metis}) {
    efg::CholmodOptions o;
    o.ordering = ordering;
    efg::NearSymmetricSolver<efg::CholmodSolver> solver(efg::NearSymmetricOptions{}, o);
    solver.compute(A);
    ASSERT_EQ(solver.info(), Eigen::Success) << solver.report().message;
    const Eigen::VectorXd x = solver.solve(b);
    std::printf("  Petrov-Galerkin solve: skewness %.2e, %d iterations, residual %.1e\n", solver.skewness(),
                solver.iterations(), solver.residual());
    EXPECT_LE(solver.residual(), 1e-11);
    EXPECT_LE(solver.iterations(), 20);
    EXPECT_LT((x - reference).norm(), 1e-9 * reference.norm());
  }
}

// New values on the same pattern reuse CHOLMOD's symbolic analysis.
TEST(CholmodSolver, ReusesAnalysisWhenOnlyValuesChange) {
  efg::CholmodSolver solver;
  solver.compute(laplacian(30));
  solver.compute(laplacian(30, 2.0, 1.0));
  EXPECT_EQ(solver.analyses(), 1);
  EXPECT_EQ(solver.factorizations(), 2);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(30);
  EXPECT_LT((laplacian(30, 2.0, 1.0) * solver.solve(b) - b).norm(), 1e-10);
  EXPECT_THROW(solver.factorize(laplacian(31)), efg::Error);
}

// A negative diagonal makes CHOLMOD stop: reported with the column, no solve possible.
TEST(CholmodSolver, ReportsNotPositiveDefinite) {
  efg::SparseMatrix A = laplacian(12);
  A.coeffRef(5, 5) = -1.0;
  efg::CholmodSolver solver(A);
  EXPECT_EQ(solver.info(), Eigen::NumericalIssue);
  EXPECT_EQ(solver.report().status, efg::FactorStatus::not_positive_definite);
  EXPECT_NE(solver.report().message.find("not positive definite"), std::string::npos);
  EXPECT_NE(error_of([&] { solver.solve(Eigen::VectorXd::Ones(12)); }).find("no successful factorisation"),
            std::string::npos);
}

// The free-free Laplacian (constant null space) is singular: its last pivot is round-off of
// either sign, so CHOLMOD either stops (not positive definite) or the pivot test flags it.
TEST(CholmodSolver, ReportsSingular) {
  efg::SparseMatrix A = laplacian(12);
  A.coeffRef(0, 0) = 1.0;
  A.coeffRef(11, 11) = 1.0;
  efg::CholmodSolver solver(A);
  EXPECT_EQ(solver.info(), Eigen::NumericalIssue);
  EXPECT_NE(solver.report().status, efg::FactorStatus::success);
  const std::string& m = solver.report().message;
  EXPECT_TRUE(m.find("singular") != std::string::npos || m.find("not positive definite") != std::string::npos) << m;
}

// As SparseSPDSolver: only the lower triangle is factored, so a non-symmetric matrix or an SPD
// matrix stored as its upper triangle is refused (issue 8), and lower-triangle storage passes.
TEST(CholmodSolver, RefusesNonSymmetricMatrices) {
  efg::SparseMatrix skewed = laplacian(6);
  skewed.coeffRef(1, 2) = -0.5;
  EXPECT_NE(error_of([&] { efg::CholmodSolver s(skewed); }).find("not symmetric: entry (1, 2) = -0.5 but (2, 1) = -1"),
            std::string::npos);
  const efg::SparseMatrix upper = laplacian(6).triangularView<Eigen::Upper>();
  EXPECT_NE(error_of([&] { efg::CholmodSolver s(upper); }).find("entry (0, 1) = -1 but (1, 0) = 0"), std::string::npos);
  const efg::SparseMatrix lower = laplacian(6).triangularView<Eigen::Lower>();
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(6, 1, 2);
  efg::CholmodSolver from_lower(lower);
  ASSERT_EQ(from_lower.info(), Eigen::Success);
  EXPECT_LT((from_lower.solve(laplacian(6) * x) - x).norm(), 1e-12);
}

TEST(CholmodSolver, BadInputNamed) {
  efg::test::FpeTrapsOff guard;
  efg::SparseMatrix A = laplacian(5);
  A.coeffRef(1, 1) = std::numeric_limits<double>::infinity();
  EXPECT_NE(error_of([&] { efg::CholmodSolver s(A); }).find("entry (1, 1)"), std::string::npos);
  efg::CholmodSolver ok(laplacian(5));
  EXPECT_NE(error_of([&] { ok.solve(Eigen::VectorXd::Ones(6)); }).find("6 rows; expected 5"), std::string::npos);
  efg::SparseMatrix rect(2, 3);
  EXPECT_NE(error_of([&] { efg::CholmodSolver s(rect); }).find("2 x 3"), std::string::npos);
  efg::CholmodOptions o;
  o.block_size = -1;
  EXPECT_NE(error_of([&] { efg::CholmodSolver s(o); }).find("block_size = -1"), std::string::npos);
  efg::CholmodOptions relax;
  relax.relax_columns[1] = 2;  // below relax_columns[0] = 4
  EXPECT_NE(error_of([&] { efg::CholmodSolver s(relax); }).find("relax_columns[1] = 2"), std::string::npos);
  relax = efg::CholmodOptions{};
  relax.relax_zeros[2] = 1.5;
  EXPECT_NE(error_of([&] { efg::CholmodSolver s(relax); }).find("relax_zeros[2] = 1.5"), std::string::npos);
}

}  // namespace
