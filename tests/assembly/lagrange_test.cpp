// Essential conditions by Lagrange multipliers (point collocation, SparseLU on the saddle point).
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "assembly/efg_problems.hpp"
#include "support/error_of.hpp"
#include "support/fpe_guard.hpp"

namespace {

using Linear = efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline>;

using efg::test::error_of;

// The cantilever with the exact displacements imposed at the nodes of x = 0 by multipliers:
// collocation enforces u^h = u at those points exactly (no penalty over-constraint, no penalty
// parameter), so the result is as accurate as the penalty's best: tip deflection within 1e-3
// relative of -8.900e-3 and energy error within 20% of the penalty solution's (measured printed).
TEST(Lagrange, CantileverMatchesPenalty) {
  efg::test::CantileverSettings s;
  s.nx = 65;
  s.ny = 17;
  s.threads = 2;
  const auto penalty = efg::test::solve_cantilever<efg::LinearBasis<2>>(s);
  s.lagrange = true;
  const auto lagrange = efg::test::solve_cantilever<efg::LinearBasis<2>>(s);
  ASSERT_TRUE(lagrange.solved);
  std::printf("  multipliers: tip %.7e energy %.3e L2 %.3e; penalty: tip %.7e energy %.3e L2 %.3e\n",
              lagrange.tip_deflection, lagrange.errors.relative_energy(), lagrange.errors.relative_l2(),
              penalty.tip_deflection, penalty.errors.relative_energy(), penalty.errors.relative_l2());
  EXPECT_NEAR(lagrange.tip_deflection, lagrange.exact_tip, 1e-3 * std::abs(lagrange.exact_tip));
  EXPECT_LT(lagrange.errors.relative_energy(), 1.2 * penalty.errors.relative_energy());
}

// Constraints are met to round-off: G U = g.
TEST(Lagrange, ConstraintsHoldExactly) {
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 2, 0, 1, 9, 5);
  const Linear mls = efg::test::make_mls<efg::LinearBasis<2>>(nodes, 2.0);
  efg::ElasticityAssembler<Linear> a(mls, efg::Elasticity2D{efg::PlaneStress{100, 0.3}},
                                     efg::test::rectangle_rule(0, 2, 0, 1, 8, 4, 4));
  const efg::SparseMatrix K = a.stiffness();
  const Eigen::VectorXd R = a.body_force([](const Eigen::Vector2d&) { return Eigen::Vector2d(0, -1); });
  std::vector<efg::PointDisplacement> at;
  for (int j = 0; j < 5; ++j) at.push_back({{0.0, 0.25 * j}, {0.0, 0.0}, efg::ComponentMask::both()});
  at.push_back({{2.0, 0.5}, {0.01, 0.0}, efg::ComponentMask::only_x()});  // one component only
  const auto c = efg::collocation_constraints(mls, at);
  EXPECT_EQ(c.count(), 11);
  const auto sol = efg::solve_saddle_point(K, R, c);
  ASSERT_EQ(sol.info, Eigen::Success) << sol.message;
  EXPECT_LT((c.G * sol.U - c.g).norm(), 1e-12);
  const efg::ElasticField<Linear> field(mls, a.material(), sol.U);
  EXPECT_NEAR(field.displacement({2.0, 0.5}).x(), 0.01, 1e-12);
  // Equilibrium: the reactions (minus the multipliers) balance the body force, -1 on an area
  // of 2: sum of y-multipliers = -2 (round-off level).
  double multiplier_y = 0;
  for (int k = 0; k < 5; ++k) multiplier_y += sol.multipliers[2 * k + 1];
  EXPECT_NEAR(multiplier_y, -2.0, 1e-9);
}

// Conflicting dependent constraints (the same point twice, with different values) make the
// saddle point singular and inconsistent: reported, not returned as a solution.
TEST(Lagrange, DependentConstraintsReported) {
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 1, 0, 1, 5, 5);
  const Linear mls = efg::test::make_mls<efg::LinearBasis<2>>(nodes, 2.0);
  efg::ElasticityAssembler<Linear> a(mls, efg::Elasticity2D{efg::PlaneStress{100, 0.3}},
                                     efg::test::rectangle_rule(0, 1, 0, 1, 4, 4, 4));
  const efg::SparseMatrix K = a.stiffness();
  std::vector<efg::PointDisplacement> at;
  for (int j = 0; j < 5; ++j) at.push_back({{0.0, 0.25 * j}, {0.0, 0.0}});
  at.push_back(at[2]);
  at.back().value = Eigen::Vector2d(0.1, 0);
  const auto sol = efg::solve_saddle_point(K, Eigen::VectorXd::Ones(K.rows()), efg::collocation_constraints(mls, at));
  EXPECT_NE(sol.info, Eigen::Success);
  EXPECT_FALSE(sol.message.empty());
  std::printf("  dependent constraints: %s\n", sol.message.c_str());
}

TEST(Lagrange, BadInputNamed) {
  efg::test::FpeTrapsOff guard;
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 1, 0, 1, 5, 5);
  const Linear mls = efg::test::make_mls<efg::LinearBasis<2>>(nodes, 2.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of([&] { efg::collocation_constraints(mls, {{{nan, 0}, {0, 0}}}); }).find("is not finite"),
            std::string::npos);
  EXPECT_NE(error_of([&] { efg::collocation_constraints(mls, {{{0, 0}, {0, 0}, {false, false}}}); })
                .find("prescribes no component"),
            std::string::npos);
  efg::SparseMatrix K(50, 50);
  K.setIdentity();
  const auto c = efg::collocation_constraints(mls, {{{0, 0}, {0, 0}}});
  EXPECT_NE(error_of([&] { efg::solve_saddle_point(K, Eigen::VectorXd::Ones(49), c); }).find("R has 49 rows"),
            std::string::npos);
  efg::SparseMatrix K2(10, 10);
  K2.setIdentity();
  EXPECT_NE(error_of([&] { efg::solve_saddle_point(K2, Eigen::VectorXd::Ones(10), c); }).find("G has 50 columns"),
            std::string::npos);
}

}  // namespace
