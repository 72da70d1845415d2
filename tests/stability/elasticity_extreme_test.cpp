// Stiff and extreme cases of EFG elasticity: the penalty factor swept over twelve decades,
// near-incompressibility, a 50:1 compressed cloud, coordinates scaled by 1e-6 and 1e6, and a
// beam of aspect ratio 100. Each test states what it expects.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "assembly/efg_problems.hpp"

namespace {

using Linear = efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline>;

// Penalty factor f from 1e1 to 1e13 on the cantilever (65 x 17 nodes). Expected: every system
// is factorised or its failure is reported (status + message, never NaN); solutions are finite;
// the accuracy curve (printed) has its best energy error at moderate f, the default f is within
// 10% of that best, and very large f over-constrains the non-interpolating boundary trace
// (energy error at f = 1e9 at least 5x the best). Measured curve in efg/assembly/penalty.hpp.
TEST(ElasticityExtreme, PenaltySweep) {
  double best = 1e300, at_default = 0, at_1e9 = 0;
  std::printf("   f        status        rel.pivot   L2 error   energy error  tip\n");
  for (int e = 1; e <= 13; ++e) {
    const double f = std::pow(10.0, e);
    efg::test::CantileverSettings s;
    s.nx = 65;
    s.ny = 17;
    s.penalty = efg::Penalty::relative(f);
    s.threads = 2;
    const auto r = efg::test::solve_cantilever<efg::LinearBasis<2>>(s);
    std::printf("  1e%-2d  %-22s %.2e  %.3e  %.3e  %.6e\n", e, efg::to_string(r.factor.status),
                r.factor.relative_pivot, r.errors.relative_l2(), r.errors.relative_energy(), r.tip_deflection);
    if (!r.solved) {
      EXPECT_FALSE(r.factor.message.empty());
      continue;
    }
    EXPECT_TRUE(std::isfinite(r.errors.relative_energy()) && std::isfinite(r.tip_deflection));
    best = std::min(best, r.errors.relative_energy());
    if (e == 9) at_1e9 = r.errors.relative_energy();
  }
  efg::test::CantileverSettings s;
  s.nx = 65;
  s.ny = 17;
  s.threads = 2;
  at_default = efg::test::solve_cantilever<efg::LinearBasis<2>>(s).errors.relative_energy();
  EXPECT_LE(at_default, 1.1 * best);
  EXPECT_GE(at_1e9, 5 * best);
}

// A matrix that stops being SPD is reported: a stiffness with nothing fixed is singular
// (rigid-body modes), and the solver says so instead of returning garbage.
TEST(ElasticityExtreme, UnconstrainedStiffnessReportedSingular) {
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 4, 0, 1, 17, 5);
  const Linear mls = efg::test::make_mls<efg::LinearBasis<2>>(nodes, 2.0);
  efg::ElasticityAssembler<Linear> a(mls, efg::Elasticity2D{efg::PlaneStress{1e3, 0.3}},
                                     efg::test::rectangle_rule(0, 4, 0, 1, 16, 4, 4));
  efg::SparseSPDSolver solver(a.stiffness());
  EXPECT_EQ(solver.info(), Eigen::NumericalIssue);
  EXPECT_NE(solver.report().status, efg::FactorStatus::success);
  EXPECT_FALSE(solver.report().message.empty());
  std::printf("  unconstrained K: %s\n", solver.report().message.c_str());
}

// nu = 0.4999 in plane strain (65 x 17 nodes, dmax 2). Measured: the quadratic basis stays
// accurate (energy error 7.0e-3, tip within 0.06%); the linear basis locks partly (energy error
// 0.47 against 6.4e-3 at nu = 0.3, dominated by the pressure; tip 2.3% stiff; dmax 3 gives 0.12
// and 1.1%) but stays bounded, unlike P1 elements. Asserted: quadratic energy error <= 2e-2 and
// tip within 0.5%; linear tip within 5% and energy error < 1 (bounded, not locked solid).
TEST(ElasticityExtreme, NearlyIncompressiblePlaneStrainStaysBounded) {
  efg::test::CantileverSettings s;
  s.nx = 65;
  s.ny = 17;
  s.plane_strain = true;
  s.nu = 0.4999;
  s.threads = 2;
  const auto linear = efg::test::solve_cantilever<efg::LinearBasis<2>>(s);
  const auto quadratic = efg::test::solve_cantilever<efg::QuadraticBasis<2>>(s);
  ASSERT_TRUE(linear.solved && quadratic.solved);
  std::printf("  nu = 0.4999 plane strain: energy error linear %.3e, quadratic %.3e; tip linear %.6e, quadratic %.6e "
              "(exact %.6e)\n", linear.errors.relative_energy(), quadratic.errors.relative_energy(),
              linear.tip_deflection, quadratic.tip_deflection, linear.exact_tip);
  EXPECT_LE(quadratic.errors.relative_energy(), 2e-2);
  EXPECT_NEAR(quadratic.tip_deflection, quadratic.exact_tip, 5e-3 * std::abs(quadratic.exact_tip));
  EXPECT_NEAR(linear.tip_deflection, linear.exact_tip, 5e-2 * std::abs(linear.exact_tip));
  EXPECT_LT(linear.errors.relative_energy(), 1.0);
}

// Coordinates scaled by 1e-6 and 1e6 (load scaled so stresses stay): the relative penalty and
// MLS's local coordinates make the problem scale-free, so relative errors and the scaled tip
// deflection agree with the unscaled run to 1e-6 relative.
TEST(ElasticityExtreme, CoordinatesScaledBy1e6AndInverse) {
  efg::test::CantileverSettings s;
  s.nx = 33;
  s.ny = 9;
  const auto ref = efg::test::solve_cantilever<efg::LinearBasis<2>>(s);
  for (double scale : {1e-6, 1e6}) {
    s.scale = scale;
    const auto r = efg::test::solve_cantilever<efg::LinearBasis<2>>(s);
    ASSERT_TRUE(r.solved) << r.factor.message;
    EXPECT_NEAR(r.errors.relative_energy(), ref.errors.relative_energy(), 1e-6 * ref.errors.relative_energy()) << scale;
    EXPECT_NEAR(r.errors.relative_l2(), ref.errors.relative_l2(), 1e-6 * ref.errors.relative_l2()) << scale;
    EXPECT_NEAR(r.tip_deflection, ref.tip_deflection, 1e-6 * std::abs(ref.tip_deflection)) << scale;
  }
}

// A slender beam, L / D = 100 (L = 100, D = 1, 401 x 5 nodes): bending dominates; expected tip
// deflection within 1% of Timoshenko's (which includes shear) and energy error below 5%.
TEST(ElasticityExtreme, BeamOfAspectRatio100) {
  efg::test::CantileverSettings s;
  s.L = 100;
  s.D = 1;
  s.nx = 401;
  s.ny = 5;
  s.threads = 2;
  const auto r = efg::test::solve_cantilever<efg::LinearBasis<2>>(s);
  ASSERT_TRUE(r.solved) << r.factor.message;
  std::printf("  L/D = 100: tip %.6e (exact %.6e), energy error %.3e, L2 error %.3e, rel. pivot %.2e\n",
              r.tip_deflection, r.exact_tip, r.errors.relative_energy(), r.errors.relative_l2(),
              r.factor.relative_pivot);
  EXPECT_NEAR(r.tip_deflection, r.exact_tip, 0.01 * std::abs(r.exact_tip));
  EXPECT_LT(r.errors.relative_energy(), 0.05);
}

// A cloud compressed 50:1 (spacing 2 along x, 0.04 along y, on [0, 50] x [0, 1]).
// Circular supports sized by the 3rd neighbour (all in the same column) cannot cover the gaps
// between columns: expected a clear efg::Error naming an uncovered point, not NaN.
// Rectangular (per-axis) supports of two spacings per axis adapt: expected a patch-test-level solution of a linear
// field (relative energy error <= 1e-3, measured printed).
TEST(ElasticityExtreme, CloudCompressed50To1) {
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 50, 0, 1, 26, 26);
  const efg::Elasticity2D material{efg::PlaneStress{1e3, 0.3}};
  const auto cells = efg::test::rectangle_rule(0, 50, 0, 1, 25, 25, 4);
  const Linear circular = efg::test::make_mls<efg::LinearBasis<2>>(nodes, 2.0);
  try {
    efg::ElasticityAssembler<Linear> a(circular, material, cells);
    ADD_FAILURE() << "circular supports on a 50:1 cloud were accepted";
  } catch (const efg::Error& e) {
    EXPECT_NE(std::string(e.what()).find("is covered by"), std::string::npos) << e.what();
  }
  // make_node_cloud's per-axis rule also looks at the 3 nearest nodes (one column), so the
  // rectangular supports are given explicitly: 2 spacings along each axis.
  const Eigen::Matrix2Xd half_widths = Eigen::Vector2d(2 * 2.0, 2 * 0.04).replicate(1, nodes.cols());
  const Linear rect(efg::NodeCloud<2>(nodes, half_widths, efg::SupportShape::rectangular));
  auto exact_u = [](const Eigen::Vector2d& x) -> Eigen::Vector2d {
    return {1e-3 * (0.02 * x.x() + x.y()), 1e-3 * (-0.01 * x.x() + 0.5 * x.y())};
  };
  const Eigen::Vector3d stress = material.stress(Eigen::Vector3d(2e-5, 5e-4, 1e-3 - 1e-5));
  auto exact_s = [&](const Eigen::Vector2d&) -> Eigen::Vector3d { return stress; };
  efg::ElasticityAssembler<Linear> a(rect, material, cells);
  const efg::SparseMatrix K = a.stiffness();
  std::vector<efg::DisplacementCondition> edges;
  const Eigen::Vector2d corners[4] = {{0, 0}, {50, 0}, {50, 1}, {0, 1}};
  for (int k = 0; k < 4; ++k) {
    const auto q = efg::test::segment_rule(corners[k], corners[(k + 1) % 4], 25, 4, {0, 0});
    edges.push_back({q.points, q.weights, exact_u});
  }
  const auto pen = a.penalty(edges, {}, efg::Penalty::relative(1e8), K);
  efg::SparseSPDSolver solver(efg::SparseMatrix(K + pen.K));
  ASSERT_EQ(solver.info(), Eigen::Success) << solver.report().message;
  const efg::ElasticField<Linear> field(rect, material, solver.solve(pen.R));
  const auto q = efg::test::rectangle_rule(0, 50, 0, 1, 25, 25, 6);
  const double err = efg::error_norms(field, q.points, q.weights, exact_u, exact_s).relative_energy();
  std::printf("  50:1 cloud, rectangular supports: relative energy error %.3e\n", err);
  EXPECT_LE(err, 1e-3);
}

}  // namespace
