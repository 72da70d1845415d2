// The problem layer (efg/problem/elasticity.hpp): the Timoshenko cantilever stated once and
// solved with each essential-condition method, the same answer as the hand-wired set-up of
// tests/assembly/efg_problems.hpp, replaceable parts, and bad input.
#include <cmath>
#include <cstdio>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "assembly/efg_problems.hpp"
#include "efg/problem/elasticity.hpp"
#include "support/error_of.hpp"

namespace {

using efg::EssentialMethod;
using testing::HasSubstr;

const efg::TimoshenkoCantilever kBeam;

efg::ElasticityProblem cantilever(EssentialMethod method) {
  efg::ElasticityProblem p(efg::Domain2D::rectangle({0, -kBeam.D / 2}, {kBeam.L, kBeam.D / 2}),
                           efg::Elasticity2D{efg::PlaneStress{kBeam.E, kBeam.nu}});
  p.spacing = 1.5;  // 33 x 9 nodes
  p.tractions.push_back(
      {efg::boundary_tag::right, [](const Eigen::Vector2d& x, const Eigen::Vector2d& n) { return kBeam.traction(x, n); }});
  p.displacements.push_back({efg::boundary_tag::left, [](const Eigen::Vector2d& x) { return kBeam.displacement(x); }});
  p.essential = method;
  return p;
}

struct Measured {
  double tip_error = 0, energy_error = 0;
  efg::Index nodes = 0;
};

Measured solve(const efg::ElasticityProblem& p) {
  efg::ElasticityModel<efg::LinearBasis<2>> model(p);
  const efg::ElasticitySolution s = model.solve();
  EXPECT_TRUE(s.solved) << s.factor.message;
  Measured m;
  m.nodes = model.nodes().cols();
  if (!s.solved) return m;
  const efg::ElasticField<efg::ElasticityModel<efg::LinearBasis<2>>::MLS> field(model.approximant(), p.material, s.U);
  m.tip_error = std::abs(field.displacement({kBeam.L, 0}).y() / kBeam.tip_deflection() - 1);
  const efg::WeightedPoints2D q = efg::test::rectangle_rule(0, kBeam.L, -kBeam.D / 2, kBeam.D / 2, 32, 8, 5);
  m.energy_error = efg::error_norms(field, q.points, q.weights, [](const Eigen::Vector2d& x) { return kBeam.displacement(x); },
                                    [](const Eigen::Vector2d& x) { return kBeam.stress(x); })
                       .relative_energy();
  std::printf("  nodes=%td tip_error=%.3e energy_error=%.3e\n", m.nodes, m.tip_error, m.energy_error);
  return m;
}

TEST(ElasticityProblem, CantileverByPenaltyMatchesTheHandWiredSetUp) {
  const Measured m = solve(cantilever(EssentialMethod::penalty));
  EXPECT_EQ(m.nodes, 33 * 9);
  const efg::test::CantileverResult hand = efg::test::solve_cantilever<efg::LinearBasis<2>>({});
  ASSERT_TRUE(hand.solved);
  const double hand_tip = std::abs(hand.tip_deflection / hand.exact_tip - 1);
  std::printf("  hand-wired: tip_error=%.3e energy_error=%.3e\n", hand_tip, hand.errors.relative_energy());
  // Same nodes, cells and conditions; the two Gauss-rule implementations agree to round-off.
  EXPECT_NEAR(m.tip_error, hand_tip, 1e-6);
  EXPECT_NEAR(m.energy_error, hand.errors.relative_energy(), 1e-6);
}

TEST(ElasticityProblem, CantileverByNitscheAndByMultipliers) {
  for (EssentialMethod method : {EssentialMethod::nitsche, EssentialMethod::multipliers}) {
    const Measured m = solve(cantilever(method));
    // Measured: tip 2.6e-4 (Nitsche), 1.9e-4 (multipliers); energy 1.39e-2, 1.40e-2.
    EXPECT_LT(m.tip_error, 1e-3);
    EXPECT_LT(m.energy_error, 2e-2);
  }
}

TEST(ElasticityProblem, EveryPartIsReplaceable) {
  efg::ElasticityProblem p = cantilever(EssentialMethod::penalty);
  p.nodes = efg::test::grid_cloud(0, kBeam.L, -kBeam.D / 2, kBeam.D / 2, 33, 9);
  p.domain_points = efg::test::rectangle_rule(0, kBeam.L, -kBeam.D / 2, kBeam.D / 2, 32, 8, 4);
  p.tractions[0].points = efg::test::segment_rule({kBeam.L, -kBeam.D / 2}, {kBeam.L, kBeam.D / 2}, 8, 4, {1, 0});
  p.displacements[0].points = efg::test::segment_rule({0, -kBeam.D / 2}, {0, kBeam.D / 2}, 8, 4, {-1, 0});
  p.spacing = 0;  // nothing is generated
  const efg::test::CantileverResult hand = efg::test::solve_cantilever<efg::LinearBasis<2>>({});
  const Measured m = solve(p);
  EXPECT_NEAR(m.tip_error, std::abs(hand.tip_deflection / hand.exact_tip - 1), 1e-6);
}

TEST(ElasticityProblem, NodesOnATag) {
  efg::ElasticityModel<efg::LinearBasis<2>> model(cantilever(EssentialMethod::multipliers));
  const std::vector<efg::Index> left = model.nodes_on(efg::boundary_tag::left);
  EXPECT_EQ(left.size(), 9u);
  for (efg::Index I : left) EXPECT_EQ(model.nodes()(0, I), 0.0);
}

TEST(ElasticityProblem, BadInputIsNamed) {
  auto error = [](efg::ElasticityProblem p) {
    return efg::test::error_of([&] { efg::ElasticityModel<efg::LinearBasis<2>> model(std::move(p)); });
  };
  efg::ElasticityProblem p = cantilever(EssentialMethod::penalty);
  p.spacing = 0;
  EXPECT_THAT(error(p), HasSubstr("spacing = 0"));
  p = cantilever(EssentialMethod::penalty);
  p.tractions[0].tag = 42;
  EXPECT_THAT(error(p), HasSubstr("traction on tag 42, which the domain's boundary does not use"));
  p = cantilever(EssentialMethod::penalty);
  p.displacements[0].value = nullptr;
  EXPECT_THAT(error(p), HasSubstr("displacement on tag 4 has no value function"));
  p = cantilever(EssentialMethod::penalty);
  p.boundary_gauss = 0;
  EXPECT_THAT(error(p), HasSubstr("boundary_gauss = 0"));
  p = cantilever(EssentialMethod::penalty);
  p.consistency = 3;
  EXPECT_THAT(error(p), HasSubstr("consistency = 3"));
}

}  // namespace
