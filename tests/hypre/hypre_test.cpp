// HypreSolver (efg/solve/hypre.hpp, component efg::hypre): CG + BoomerAMG against the direct
// solve of the same EFG systems, its iteration count as the cloud is refined, the storage it
// accepts, stiff and badly scaled systems, failures reported (not thrown, not NaN) and bad input.
#include "efg/solve/hypre.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "efg/post/exact_solutions.hpp"
#include "efg/problem/elasticity.hpp"
#include "support/expect_error.hpp"
#include "support/sanitizers.hpp"

#if EFG_TEST_ASAN
// OpenMPI keeps what its start-up (and its libevent progress thread) allocates until the process
// ends, and its finalisation drops a few strings: LeakSanitizer is told to skip allocations made
// inside those calls only, so a leak in efg's or hypre's code is still reported. The full
// unwinder is needed to see them: OpenMPI's plugins have no frame pointers, and they are
// unloaded before the report (their frames then read "unknown module").
extern "C" const char* __lsan_default_suppressions() {
  return "leak:MPI_Init_thread\nleak:ompi_mpi_init\nleak:ompi_mpi_finalize\nleak:event_base_loop\n";
}
extern "C" const char* __lsan_default_options() { return "fast_unwind_on_malloc=0"; }
#endif

namespace {

using efg::test::expect_error;
using testing::HasSubstr;

const efg::TimoshenkoCantilever kBeam;

efg::ElasticityProblem cantilever(double spacing, double nu = kBeam.nu, double penalty_factor = 0) {
  efg::ElasticityProblem p(efg::Domain2D::rectangle({0, -kBeam.D / 2}, {kBeam.L, kBeam.D / 2}),
                           efg::Elasticity2D{efg::PlaneStrain{kBeam.E, nu}});
  p.spacing = spacing;
  p.tractions.push_back(
      {efg::boundary_tag::right, [](const Eigen::Vector2d& x, const Eigen::Vector2d& n) { return kBeam.traction(x, n); }});
  p.displacements.push_back({efg::boundary_tag::left, [](const Eigen::Vector2d& x) { return kBeam.displacement(x); }});
  if (penalty_factor > 0) p.penalty.value = penalty_factor;
  return p;
}

using Model = efg::ElasticityModel<efg::LinearBasis<2>>;

// K + K^b and R + R^b of a model, as solve_with hands them to a solver.
struct System {
  efg::SparseMatrix A;
  Eigen::VectorXd b;
};
System system_of(Model& model) {
  const efg::PenaltyTerms terms = model.essential_terms();
  System s{model.stiffness() + terms.K, model.load() + terms.R};
  s.A.makeCompressed();
  return s;
}

efg::SparseMatrix laplacian_2d(int m) {  // 5-point, Dirichlet: SPD, one unknown per node
  std::vector<Eigen::Triplet<double>> t;
  const auto id = [m](int i, int j) { return i * m + j; };
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) {
      t.emplace_back(id(i, j), id(i, j), 4.0);
      if (i > 0) t.emplace_back(id(i, j), id(i - 1, j), -1.0);
      if (i + 1 < m) t.emplace_back(id(i, j), id(i + 1, j), -1.0);
      if (j > 0) t.emplace_back(id(i, j), id(i, j - 1), -1.0);
      if (j + 1 < m) t.emplace_back(id(i, j), id(i, j + 1), -1.0);
    }
  efg::SparseMatrix A(m * m, m * m);
  A.setFromTriplets(t.begin(), t.end());
  return A;
}

// Through solve_with, the same displacement as the direct solve to the accuracy of the residual
// reached (cond(K + K^b) ~ 1e9 here, so 1e-8 in the residual leaves a few 1e-6 in U).
TEST(HypreSolver, SolvesTheCantileverAsTheDirectSolverDoes) {
  Model model(cantilever(1.0));  // 49 x 13 nodes, 1274 DOFs
  efg::HypreSolver amg;
  const efg::ElasticitySolution s = model.solve_with(amg);
  ASSERT_TRUE(s.solved) << s.factor.message;
  const efg::ElasticitySolution direct = model.solve();
  ASSERT_TRUE(direct.solved);
  const double difference = (s.U - direct.U).norm() / direct.U.norm();
  std::printf("  1274 DOFs: %d iterations, residual %.2e, |U - U_direct| / |U| = %.2e, unknowns per node %d\n",
              amg.iterations(), amg.residual(), difference, amg.unknowns_per_node());
  EXPECT_EQ(amg.unknowns_per_node(), 2);
  EXPECT_LE(amg.residual(), 1e-8);
  EXPECT_LT(difference, 1e-5);
  EXPECT_GT(amg.iterations(), 1);
  EXPECT_EQ(s.factor.status, efg::FactorStatus::success);
}

// Multigrid's point: the iterations do not grow as the cloud is refined (CHOLMOD's cost per DOF
// grows instead). Measured 1274 -> 18 914 DOFs: 29 -> 28 iterations. Without multigrid, CG's
// iterations grow as sqrt(cond) ~ 1/h: 4x over these two halvings of h.
TEST(HypreSolver, IterationsBarelyGrowUnderRefinement) {
  std::vector<int> iterations;
  for (double spacing : {1.0, 0.25}) {
    Model model(cantilever(spacing));
    System s = system_of(model);
    efg::HypreSolver amg(s.A);
    ASSERT_EQ(amg.info(), Eigen::Success) << amg.report().message;
    const Eigen::VectorXd x = amg.solve(s.b);
    ASSERT_EQ(amg.info(), Eigen::Success) << amg.report().message;
    EXPECT_LE((s.A * x - s.b).norm(), 1e-8 * s.b.norm());
    std::printf("  h = %.2f: %td DOFs, %d iterations\n", spacing, s.A.rows(), amg.iterations());
    iterations.push_back(amg.iterations());
  }
  EXPECT_LE(iterations[1], iterations[0] + 8);
}

// A symmetric matrix stored as its lower triangle reads as the full one; one unknown per node is
// detected for a scalar problem.
TEST(HypreSolver, LowerTriangleStorageAndScalarProblems) {
  const efg::SparseMatrix A = laplacian_2d(40);
  const efg::SparseMatrix lower = A.triangularView<Eigen::Lower>();
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(A.rows(), -1, 2);
  efg::HypreSolver full_solver(A), lower_solver(lower);
  EXPECT_EQ(full_solver.unknowns_per_node(), 1);
  const Eigen::VectorXd x_full = full_solver.solve(b), x_lower = lower_solver.solve(b);
  ASSERT_EQ(lower_solver.info(), Eigen::Success) << lower_solver.report().message;
  EXPECT_LE((A * x_lower - b).norm(), 1e-8 * b.norm());
  EXPECT_LT((x_full - x_lower).norm(), 1e-12 * x_full.norm());
  EXPECT_EQ(full_solver.iterations(), lower_solver.iterations());
}

// compute() on new values of one pattern re-uses the analysis, and a second solve reuses the
// hierarchy; a zero right-hand side gives zero at once.
TEST(HypreSolver, ReusesTheAnalysisAndTheHierarchy) {
  efg::SparseMatrix A = laplacian_2d(30);
  efg::HypreSolver amg;
  amg.compute(A);
  A *= 3.0;
  amg.compute(A);
  EXPECT_EQ(amg.analyses(), 1);
  EXPECT_EQ(amg.factorizations(), 2);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(A.rows());
  const Eigen::VectorXd x1 = amg.solve(b), x2 = amg.solve(2 * b);
  EXPECT_LE((A * x1 - b).norm(), 1e-8 * b.norm());
  EXPECT_LT((x2 - 2 * x1).norm(), 1e-6 * x2.norm());
  const Eigen::VectorXd zero = amg.solve(Eigen::VectorXd::Zero(A.rows()));
  EXPECT_EQ(zero.norm(), 0.0);
  EXPECT_EQ(amg.iterations(), 0);
  EXPECT_EQ(amg.info(), Eigen::Success);
}

// The tolerance is relative: the system at coordinates scaled by 1e-6 and by 1e6 (entries scaled
// by 1e-12 and 1e12) takes the same iterations and gives the same, scaled, solution.
TEST(HypreSolver, ScaleOfTheEntriesDoesNotMatter) {
  Model model(cantilever(1.0));
  System s = system_of(model);
  efg::HypreSolver reference(s.A);
  const Eigen::VectorXd x = reference.solve(s.b);
  for (double scale : {1e-12, 1e12}) {
    const efg::SparseMatrix As = scale * s.A;
    efg::HypreSolver amg(As);
    const Eigen::VectorXd xs = amg.solve(s.b);
    ASSERT_EQ(amg.info(), Eigen::Success) << amg.report().message;
    EXPECT_NEAR(amg.iterations(), reference.iterations(), 1) << "scale " << scale;
    EXPECT_LT((scale * xs - x).norm(), 1e-6 * x.norm()) << "scale " << scale;
  }
}

// Stiff cases. Near incompressibility (nu = 0.4999, plane strain: the bulk modulus 2500x the
// shear modulus) and a penalty factor 1e4 x the default both make K + K^b ill-conditioned; AMG
// still reaches 1e-8, in more iterations: measured 29 (nu = 0.3), 293 (nu = 0.4999), 80 (penalty
// x 1e4). The bounds leave room for another compiler's round-off, not for a change of regime.
TEST(HypreSolver, StiffSystemsConvergeInMoreIterations) {
  struct Case {
    double nu, penalty_factor;
    int at_most;
  };
  for (const Case c : {Case{0.3, 0, 40}, Case{0.4999, 0, 400}, Case{0.3, 1e4 * efg::default_penalty_factor, 120}}) {
    Model model(cantilever(1.0, c.nu, c.penalty_factor));
    System s = system_of(model);
    efg::HypreSolver amg(s.A);
    const Eigen::VectorXd x = amg.solve(s.b);
    std::printf("  nu %.4f penalty %.1e: %d iterations, residual %.2e\n", c.nu, model.problem().penalty.value,
                amg.iterations(), amg.residual());
    ASSERT_EQ(amg.info(), Eigen::Success) << amg.report().message;
    EXPECT_LE((s.A * x - s.b).norm(), 1e-8 * s.b.norm());
    EXPECT_LE(amg.iterations(), c.at_most);
  }
}

// An iteration that stops short is reported with the residual reached and the iterations, and
// returns its (finite) iterate; the next solve judges itself afresh.
TEST(HypreSolver, AnIterationThatStopsShortIsReported) {
  const efg::SparseMatrix A = laplacian_2d(40);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(A.rows());
  efg::HypreOptions o;
  o.max_iterations = 1;
  o.tolerance = 1e-12;
  efg::HypreSolver amg(A, o);
  ASSERT_EQ(amg.info(), Eigen::Success);
  const Eigen::VectorXd x = amg.solve(b);
  EXPECT_EQ(amg.info(), Eigen::NoConvergence);
  EXPECT_EQ(amg.report().status, efg::FactorStatus::not_converged);
  EXPECT_THAT(amg.report().message, HasSubstr("after 1 iteration(s) (max_iterations 1)"));
  EXPECT_THAT(amg.report().message, HasSubstr("stopped at a relative residual of"));
  EXPECT_GT(amg.residual(), 1e-11);
  EXPECT_TRUE(x.allFinite());
  EXPECT_NEAR(amg.residual(), (A * x - b).norm() / b.norm(), 1e-12);  // the residual of what is returned
  amg.solve(Eigen::VectorXd::Zero(A.rows()));
  EXPECT_EQ(amg.info(), Eigen::Success);
}

// A symmetric indefinite matrix whose diagonal is positive (the Laplacian shifted by -1.2): CG
// breaks down on it (measured: at its first step, x = 0), and that is reported, not returned as
// an answer and never as NaN.
TEST(HypreSolver, AnIndefiniteMatrixIsReportedNotSolved) {
  efg::SparseMatrix A = laplacian_2d(20);
  for (efg::Index k = 0; k < A.rows(); ++k) A.coeffRef(k, k) -= 1.2;
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(A.rows());
  efg::HypreOptions o;
  o.max_iterations = 200;
  efg::HypreSolver amg(A, o);
  ASSERT_EQ(amg.info(), Eigen::Success);
  const Eigen::VectorXd x = amg.solve(b);
  std::printf("  indefinite: %d iterations, residual %.2e\n", amg.iterations(), amg.residual());
  EXPECT_EQ(amg.info(), Eigen::NoConvergence);
  EXPECT_THAT(amg.report().message, HasSubstr("stopped at a relative residual of"));
  EXPECT_TRUE(x.allFinite());
}

// A diagonal entry that is not positive: reported by factorize() with its column; solve() throws.
TEST(HypreSolver, ANonPositiveDiagonalIsReportedWithItsColumn) {
  efg::SparseMatrix A = laplacian_2d(10);
  A.coeffRef(37, 37) = -4.0;
  efg::HypreSolver amg(A);
  EXPECT_EQ(amg.info(), Eigen::NumericalIssue);
  EXPECT_EQ(amg.report().status, efg::FactorStatus::not_positive_definite);
  EXPECT_EQ(amg.report().column, 37);
  EXPECT_THAT(amg.report().message, HasSubstr("diagonal entry -4 at column 37"));
  expect_error([&] { amg.solve(Eigen::VectorXd::Ones(A.rows())); }, "HypreSolver::solve: no successful factorisation");
}

// Linking hypre loads SuperLU_DIST, whose constructors turn glibc's mmap of large blocks off
// (hypre.hpp's file comment); the header turns it back on, so a freed 64 MB block goes back to
// the system instead of staying in the heap. Without the header's fix no block is mmapped
// (tried: hblkhd stays 0). ASan replaces malloc, so there is nothing to check under it.
TEST(HypreSolver, LargeBlocksAreMappedAsGlibcDoesByDefault) {
#if defined(__GLIBC__) && (__GLIBC__ > 2 || __GLIBC_MINOR__ >= 33) && !EFG_TEST_ASAN
  const std::size_t before = mallinfo2().hblkhd, size = std::size_t{64} << 20;
  void* block = std::malloc(size);
  ASSERT_NE(block, nullptr);
  const std::size_t during = mallinfo2().hblkhd;
  std::free(block);
  EXPECT_GE(during - before, size);
  EXPECT_EQ(mallinfo2().hblkhd, before);
#else
  GTEST_SKIP() << "glibc's mallinfo2 is not available or malloc is replaced by a sanitizer";
#endif
}

TEST(HypreSolver, BadInputIsNamed) {
  const auto options = [](auto change) {
    efg::HypreOptions o;
    change(o);
    return o;
  };
  expect_error([&] { efg::HypreSolver s(options([](efg::HypreOptions& o) { o.tolerance = 0; })); }, "tolerance = 0");
  expect_error([&] { efg::HypreSolver s(options([](efg::HypreOptions& o) { o.tolerance = 1; })); }, "tolerance = 1");
  expect_error([&] { efg::HypreSolver s(options([](efg::HypreOptions& o) { o.max_iterations = 0; })); },
               "max_iterations = 0");
  expect_error([&] { efg::HypreSolver s(options([](efg::HypreOptions& o) { o.unknowns_per_node = -1; })); },
               "unknowns_per_node = -1");
  expect_error([&] { efg::HypreSolver s(options([](efg::HypreOptions& o) { o.strong_threshold = 1.5; })); },
               "strong_threshold = 1.5");
  expect_error([&] { efg::HypreSolver s(options([](efg::HypreOptions& o) { o.aggressive_levels = 11; })); },
               "aggressive_levels = 11");
  expect_error([&] { efg::HypreSolver s(options([](efg::HypreOptions& o) { o.interpolation_entries = -2; })); },
               "interpolation_entries = -2");

  efg::HypreSolver amg;
  expect_error([&] { amg.analyze(efg::SparseMatrix(3, 4)); }, "3 x 4");
  efg::SparseMatrix A = laplacian_2d(5);
  efg::SparseMatrix uncompressed = A;
  uncompressed.insert(0, 24) = -0.5;
  expect_error([&] { amg.analyze(uncompressed); }, "not compressed");
  efg::HypreOptions three;
  three.unknowns_per_node = 3;
  efg::HypreSolver by_three(three);
  expect_error([&] { by_three.analyze(A); }, "25 rows are not a multiple of 3");
  expect_error([&] { amg.factorize(A); }, "no pattern analysed");
  amg.analyze(A);
  efg::SparseMatrix skew = A;
  skew.coeffRef(0, 1) = -2.0;
  expect_error([&] { amg.factorize(skew); }, "not symmetric");
  expect_error([&] { amg.factorize(laplacian_2d(6)); }, "does not have the analysed sparsity pattern");
  efg::SparseMatrix with_nan = A;
  with_nan.coeffRef(3, 3) = std::nan("");
  expect_error([&] { amg.factorize(with_nan); }, "expected finite values");
  expect_error([&] { amg.solve(Eigen::VectorXd::Ones(25)); }, "no successful factorisation (none was computed)");
  amg.factorize(A);
  expect_error([&] { amg.solve(Eigen::VectorXd::Ones(24)); }, "right-hand side has 24 rows; expected 25");
  Eigen::VectorXd b = Eigen::VectorXd::Ones(25);
  b[7] = std::numeric_limits<double>::infinity();
  expect_error([&] { amg.solve(b); }, "non-finite");
}

}  // namespace
