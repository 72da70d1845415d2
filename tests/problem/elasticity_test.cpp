// The problem layer (efg/problem/elasticity.hpp): the Timoshenko cantilever stated once and
// solved with each essential-condition method, the same answer as a set-up wired by hand from
// the assembler and the test rules of tests/assembly/efg_problems.hpp, replaceable parts, the
// caller's solver with the solve timed by parts, the mass matrix, and bad input.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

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

using LinearMLS = efg::MLSApproximant<efg::LinearBasis<2>>;

Measured measure(const LinearMLS& mls, const efg::Elasticity2D& material, const Eigen::VectorXd& U) {
  Measured m;
  m.nodes = mls.cloud().size();
  const efg::ElasticField<LinearMLS> field(mls, material, U);
  m.tip_error = std::abs(field.displacement({kBeam.L, 0}).y() / kBeam.tip_deflection() - 1);
  const efg::WeightedPoints2D q = efg::test::rectangle_rule(0, kBeam.L, -kBeam.D / 2, kBeam.D / 2, 32, 8, 5);
  m.energy_error = efg::error_norms(field, q.points, q.weights, [](const Eigen::Vector2d& x) { return kBeam.displacement(x); },
                                    [](const Eigen::Vector2d& x) { return kBeam.stress(x); })
                       .relative_energy();
  std::printf("  nodes=%td tip_error=%.3e energy_error=%.3e\n", m.nodes, m.tip_error, m.energy_error);
  return m;
}

Measured solve(const efg::ElasticityProblem& p) {
  efg::ElasticityModel<efg::LinearBasis<2>> model(p);
  const efg::ElasticitySolution s = model.solve();
  EXPECT_TRUE(s.solved) << s.factor.message;
  if (!s.solved) return {};
  return measure(model.approximant(), p.material, s.U);
}

// The reference the layer is checked against: 33 x 9 nodes, 32 x 8 cells of 4 x 4 Gauss points,
// the end traction and the penalty on x = 0 on 8 pieces of 4 points, assembled and solved by hand.
Measured hand_wired() {
  const double L = kBeam.L, D = kBeam.D;
  const LinearMLS mls = efg::test::make_mls<efg::LinearBasis<2>>(efg::test::grid_cloud(0, L, -D / 2, D / 2, 33, 9), 2.0);
  const efg::Elasticity2D material{efg::PlaneStress{kBeam.E, kBeam.nu}};
  efg::ElasticityAssembler<LinearMLS> assembler(mls, material, efg::test::rectangle_rule(0, L, -D / 2, D / 2, 32, 8, 4));
  const efg::SparseMatrix K = assembler.stiffness();
  const Eigen::VectorXd R =
      assembler.traction(efg::test::segment_rule({L, -D / 2}, {L, D / 2}, 8, 4, {1, 0}),
                         [](const Eigen::Vector2d& x, const Eigen::Vector2d& n) { return kBeam.traction(x, n); });
  const efg::WeightedPoints2D fixed = efg::test::segment_rule({0, -D / 2}, {0, D / 2}, 8, 4, {-1, 0});
  const efg::PenaltyTerms pen = assembler.penalty(
      {efg::DisplacementCondition{fixed.points, fixed.weights, [](const Eigen::Vector2d& x) { return kBeam.displacement(x); }}},
      {}, efg::Penalty{}, K);
  efg::SparseSPDSolver solver(K + pen.K);
  EXPECT_EQ(solver.info(), Eigen::Success) << solver.report().message;
  std::printf("  hand-wired:");
  return measure(mls, material, solver.solve(R + pen.R));
}

TEST(ElasticityProblem, CantileverByPenaltyMatchesTheHandWiredSetUp) {
  const Measured m = solve(cantilever(EssentialMethod::penalty));
  EXPECT_EQ(m.nodes, 33 * 9);
  const Measured hand = hand_wired();
  // Same nodes, cells and conditions; the two Gauss-rule implementations agree to round-off.
  EXPECT_NEAR(m.tip_error, hand.tip_error, 1e-6);
  EXPECT_NEAR(m.energy_error, hand.energy_error, 1e-6);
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
  const Measured m = solve(p);
  EXPECT_NEAR(m.tip_error, hand_wired().tip_error, 1e-6);
}

TEST(ElasticityProblem, NodesOnATag) {
  efg::ElasticityModel<efg::LinearBasis<2>> model(cantilever(EssentialMethod::multipliers));
  const std::vector<efg::Index> left = model.nodes_on(efg::boundary_tag::left);
  EXPECT_EQ(left.size(), 9u);
  for (efg::Index I : left) EXPECT_EQ(model.nodes()(0, I), 0.0);
  // The statement as built: the cell counts the spacing gave.
  EXPECT_EQ(model.problem().cells.cells_x, 32);
  EXPECT_EQ(model.problem().cells.cells_y, 8);
}

TEST(ElasticityProblem, SolveWithTheCallersSolverTimesItsParts) {
  efg::ElasticityModel<efg::LinearBasis<2>> model(cantilever(EssentialMethod::penalty));
  const efg::ElasticitySolution by_default = model.solve();
  efg::SparseSPDSolver spd;
  const efg::ElasticitySolution s = model.solve_with(spd);
  ASSERT_TRUE(s.solved) << s.factor.message;
  EXPECT_EQ((s.U - by_default.U).norm(), 0.0);  // the same solver on the same matrix
  EXPECT_EQ(spd.info(), Eigen::Success);        // the caller's solver keeps its factorisation
  EXPECT_GT(s.nonzeros, model.nodes().cols() * 4);
  const efg::ProblemTimes& t = s.times;
  EXPECT_GT(t.factor, 0.0);
  EXPECT_LE(t.analyse + t.factor + t.backsolve, t.solve);
  EXPECT_EQ(t.assembly, model.times().assembly);

  // Consistent integration: a general solver as it is, or the NearSymmetricSolver of solve().
  efg::ElasticityProblem p = cantilever(EssentialMethod::penalty);
  p.consistency = 1;
  efg::ElasticityModel<efg::LinearBasis<2>> consistent(p);
  efg::SparseLUSolver lu;
  const efg::ElasticitySolution by_lu = consistent.solve_with(lu);
  const efg::ElasticitySolution near = consistent.solve();
  ASSERT_TRUE(by_lu.solved && near.solved) << by_lu.factor.message << near.factor.message;
  EXPECT_LT((by_lu.U - near.U).norm(), 1e-9 * near.U.norm());
  EXPECT_GT(near.times.factor, 0.0);  // NearSymmetricSolver: compute() counted as factor
}

TEST(ElasticityProblem, MassAndStiffnessFromOnePass) {
  efg::ElasticityModel<efg::LinearBasis<2>> model(cantilever(EssentialMethod::penalty));
  const efg::SparseMatrix M = model.mass();
  const int passes = model.assembler().report().stiffness_assemblies;
  const efg::SparseMatrix K = model.stiffness();
  EXPECT_EQ(model.assembler().report().stiffness_assemblies, passes);  // K came with M
  efg::ElasticityModel<efg::LinearBasis<2>> alone(cantilever(EssentialMethod::penalty));
  EXPECT_LT(efg::SparseMatrix(K - alone.stiffness()).norm(), 1e-12 * K.norm());
  // MLS reproduces constants: a unit x translation carries the whole mass, density 1 x area.
  Eigen::VectorXd ex = Eigen::VectorXd::Zero(M.rows());
  for (efg::Index I = 0; I < model.nodes().cols(); ++I) ex[2 * I] = 1;
  EXPECT_NEAR(ex.dot(M * ex), kBeam.L * kBeam.D, 1e-9 * kBeam.L * kBeam.D);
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
  p = cantilever(EssentialMethod::penalty);
  p.consistency = 1;
  efg::ElasticityModel<efg::LinearBasis<2>> consistent(p);
  efg::SparseSPDSolver spd;
  EXPECT_THAT(efg::test::error_of([&] { consistent.solve_with(spd); }),
              HasSubstr("consistency = 1 makes K non-symmetric, which SparseSPDSolver does not factor"));
  efg::ElasticityModel<efg::LinearBasis<2>> multipliers(cantilever(EssentialMethod::multipliers));
  EXPECT_THAT(efg::test::error_of([&] { multipliers.solve_with(spd); }), HasSubstr("multipliers"));
}

// A graded cloud (a 12 x 12 cluster of nodes in one of 5 x 5 coarse cells, 2 x 2 Gauss) is
// under-integrated around the cluster: K is not positive definite however the body is held.
// The failure names the node, its support's counts and the remedy (issue 8: it used to blame
// the essential boundary conditions alone); the remedy, cells split by node count, solves it.
TEST(ElasticityProblem, UnderIntegrationIsNamedWhereItHappens) {
  efg::ElasticityProblem p(efg::Domain2D::rectangle({0, 0}, {1, 1}), efg::Elasticity2D{efg::PlaneStress{1.0, 0.3}});
  std::vector<Eigen::Vector2d> nodes;
  for (int j = 0; j <= 5; ++j)
    for (int i = 0; i <= 5; ++i) nodes.emplace_back(i * 0.2, j * 0.2);
  for (int j = 0; j < 12; ++j)
    for (int i = 0; i < 12; ++i) nodes.emplace_back(0.81 + i * 0.015, 0.81 + j * 0.015);
  p.nodes.resize(2, static_cast<efg::Index>(nodes.size()));
  for (std::size_t i = 0; i < nodes.size(); ++i) p.nodes.col(static_cast<efg::Index>(i)) = nodes[i];
  p.spacing = 0.2;
  p.cells.cells_x = p.cells.cells_y = 5;
  p.cells.gauss_order = 2;
  p.displacements.push_back({efg::boundary_tag::left, [](const Eigen::Vector2d&) { return Eigen::Vector2d(0, 0); }});
  p.tractions.push_back({efg::boundary_tag::right, [](const Eigen::Vector2d&, const Eigen::Vector2d&) {
                           return Eigen::Vector2d(1, 0);
                         }});
  const efg::ElasticitySolution coarse = efg::ElasticityModel<efg::LinearBasis<2>>(p).solve();
  ASSERT_FALSE(coarse.solved);
  EXPECT_THAT(coarse.factor.message, HasSubstr("under-integrated there"));
  EXPECT_THAT(coarse.factor.message, HasSubstr("max_nodes_per_cell"));
  const efg::Index I = coarse.factor.column / 2;
  EXPECT_GE(I, 36);  // a node of the cluster
  EXPECT_THAT(coarse.factor.message, HasSubstr("of node " + std::to_string(I) + " at ("));

  p.cells.max_nodes_per_cell = 4;
  const efg::ElasticitySolution refined = efg::ElasticityModel<efg::LinearBasis<2>>(p).solve();
  EXPECT_TRUE(refined.solved) << refined.factor.message;
}

// A body with tractions and no displacement condition has three rigid-body modes. Its pivots
// are round-off of the stiffness's own size, which the factorisation did not flag (SparseSPDSolver
// reported the free cantilever solved): the layer reports it before factoring.
TEST(ElasticityProblem, AFreeBodyIsReportedNotSolved) {
  efg::ElasticityProblem free_body = cantilever(EssentialMethod::penalty);
  free_body.displacements.clear();
  efg::ElasticityModel<efg::LinearBasis<2>> model(free_body);
  const efg::ElasticitySolution s = model.solve();
  EXPECT_FALSE(s.solved);
  EXPECT_EQ(s.factor.status, efg::FactorStatus::singular);
  EXPECT_THAT(s.factor.message, HasSubstr("no displacement conditions"));
  efg::SparseLUSolver lu;
  EXPECT_FALSE(model.solve_with(lu).solved);
  EXPECT_GT(model.stiffness().rows(), 0);  // the parts are still there for a caller's own use
}

}  // namespace
