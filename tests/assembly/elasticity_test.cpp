// The EFG weak form of 2D elasticity: matrix properties, structural "pay for what you use",
// thread independence, load resultants, the patch test and bad input.
#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "assembly/efg_problems.hpp"
#include "support/error_of.hpp"
#include "support/fpe_guard.hpp"

namespace {

using efg::Index;
using Linear = efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline>;

using efg::test::error_of;

struct UnitSquare {
  Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 1, 0, 1, 9, 9, 0.3);
  Linear mls = efg::test::make_mls<efg::LinearBasis<2>>(nodes, 2.0);
  efg::Elasticity2D material{efg::PlaneStress{200.0, 0.25}, 3.0};
  efg::WeightedPoints2D cells = efg::test::rectangle_rule(0, 1, 0, 1, 8, 8, 4);
};

using efg::test::max_abs;

// K is symmetric, and the rigid-body motions (reproduced exactly by a linear MLS basis) are in
// its null space: K U_rigid = 0 up to round-off of the sums (1e-12 relative).
TEST(ElasticityAssembler, StiffnessSymmetricWithRigidBodyNullSpace) {
  UnitSquare s;
  efg::ElasticityAssembler<Linear> a(s.mls, s.material, s.cells);
  const efg::SparseMatrix K = a.stiffness();
  EXPECT_EQ(K.rows(), 2 * s.nodes.cols());
  const efg::SparseMatrix Kt = K.transpose();
  EXPECT_LT(max_abs(K - Kt), 1e-13 * max_abs(K));
  for (int mode = 0; mode < 3; ++mode) {
    Eigen::VectorXd U(K.rows());
    for (Index I = 0; I < s.nodes.cols(); ++I) {
      const Eigen::Vector2d x = s.nodes.col(I);
      const Eigen::Vector2d u = mode == 0 ? Eigen::Vector2d(1, 0) : mode == 1 ? Eigen::Vector2d(0, 1)
                                                                              : Eigen::Vector2d(-x.y(), x.x());
      U.segment<2>(2 * I) = u;
    }
    EXPECT_LT((K * U).norm(), 1e-12 * max_abs(K) * U.norm()) << "rigid mode " << mode;
  }
  // Positive semi-definite: a random vector has positive energy.
  const Eigen::VectorXd v = Eigen::VectorXd::LinSpaced(K.rows(), -1, 1).array().sin();
  EXPECT_GT(v.dot(K * v), 0.0);
}

// Each entry is summed by one thread in point order: K and M are bitwise identical for 1, 2
// and 3 threads and any chunk size.
TEST(ElasticityAssembler, ResultsIndependentOfThreadsAndChunks) {
  UnitSquare s;
  efg::ElasticityAssembler<Linear> serial(s.mls, s.material, s.cells);
  const efg::SparseMatrix K1 = serial.stiffness();
  efg::SparseMatrix M1v = serial.mass();
  const efg::SparseMatrix& M1 = M1v;
  for (int threads : {2, 3}) {
    efg::AssemblyOptions o;
    o.threads = threads;
    o.chunk = 37;
    efg::ElasticityAssembler<Linear> parallel(s.mls, s.material, s.cells, o);
    const efg::SparseMatrix K = parallel.stiffness(), M = parallel.mass();
    if (threads == 2) M1v = serial.mass();
    ASSERT_EQ(K.nonZeros(), K1.nonZeros());
    EXPECT_TRUE(std::equal(K.valuePtr(), K.valuePtr() + K.nonZeros(), K1.valuePtr())) << threads << " threads";
    EXPECT_TRUE(std::equal(M.valuePtr(), M.valuePtr() + M.nonZeros(), M1.valuePtr())) << threads << " threads";
  }
}

// A static problem (stiffness, traction, penalty) never builds a mass matrix; the mass matrix
// needs shape-function values only, so it adds no gradient evaluations.
TEST(ElasticityAssembler, StaticProblemBuildsNoMass) {
  UnitSquare s;
  efg::ElasticityAssembler<Linear> a(s.mls, s.material, s.cells);
  const efg::SparseMatrix K = a.stiffness();
  const auto edge = efg::test::segment_rule({1, 0}, {1, 1}, 8, 4, {1, 0});
  a.traction(edge, [](const Eigen::Vector2d&, const Eigen::Vector2d&) { return Eigen::Vector2d(1, 0); });
  const auto left = efg::test::segment_rule({0, 0}, {0, 1}, 8, 4, {-1, 0});
  a.penalty({efg::DisplacementCondition{left.points, left.weights, efg::zero_displacement()}}, {}, efg::Penalty{}, K);
  EXPECT_EQ(a.report().stiffness_assemblies, 1);
  EXPECT_EQ(a.report().mass_assemblies, 0);
  EXPECT_EQ(a.report().load_assemblies, 1);
  EXPECT_EQ(a.report().penalty_assemblies, 1);
  EXPECT_EQ(a.report().gradient_evaluations, s.cells.size());  // gradients only for K's points
  const Index gradients = a.report().gradient_evaluations;
  a.mass();
  EXPECT_EQ(a.report().mass_assemblies, 1);
  EXPECT_EQ(a.report().gradient_evaluations, gradients);
  EXPECT_GT(a.report().node_pairs, s.nodes.cols());
}

// Partition of unity: sum_IJ M_(2I)(2J) = rho * area for each component (exact up to round-off,
// the Gauss weights sum to the area); M is symmetric positive definite-looking (v^T M v > 0).
TEST(ElasticityAssembler, MassMatrixHoldsTotalMass) {
  UnitSquare s;
  efg::ElasticityAssembler<Linear> a(s.mls, s.material, s.cells);
  const efg::SparseMatrix M = a.mass();
  Eigen::VectorXd ex = Eigen::VectorXd::Zero(M.rows()), ey = ex;
  for (Index I = 0; I < s.nodes.cols(); ++I) {
    ex[2 * I] = 1;
    ey[2 * I + 1] = 1;
  }
  EXPECT_NEAR(ex.dot(M * ex), 3.0, 1e-12);
  EXPECT_NEAR(ey.dot(M * ey), 3.0, 1e-12);
  EXPECT_NEAR(ex.dot(M * ey), 0.0, 1e-14);
}

// Load resultants (partition of unity): a constant body force b gives sum R = b * area, a
// constant traction t on an edge of length 1 gives sum R = t (exact up to round-off).
TEST(ElasticityAssembler, LoadResultants) {
  UnitSquare s;
  efg::ElasticityAssembler<Linear> a(s.mls, s.material, s.cells);
  const Eigen::VectorXd Rb = a.body_force([](const Eigen::Vector2d&) { return Eigen::Vector2d(2.0, -5.0); });
  const Eigen::VectorXd Rt = a.traction(efg::test::segment_rule({0, 1}, {1, 1}, 8, 3, {0, 1}),
                                        [](const Eigen::Vector2d&, const Eigen::Vector2d& n) { return Eigen::Vector2d(0.5, 7.0 * n.y()); });
  double bx = 0, by = 0, tx = 0, ty = 0;
  for (Index I = 0; I < s.nodes.cols(); ++I) {
    bx += Rb[2 * I];
    by += Rb[2 * I + 1];
    tx += Rt[2 * I];
    ty += Rt[2 * I + 1];
  }
  EXPECT_NEAR(bx, 2.0, 1e-12);
  EXPECT_NEAR(by, -5.0, 1e-12);
  EXPECT_NEAR(tx, 0.5, 1e-12);
  EXPECT_NEAR(ty, 7.0, 1e-12);
}

// Patch test: a linear displacement field on an irregular cloud (11 x 11 nodes, each interior
// node moved by up to 0.35 spacings), prescribed on two edges by the penalty, exact tractions on
// the other two. The linear basis reproduces the field, so what remains is (a) the penalty's
// consistency error, O(1/f) (the reactions must come from the penalty), kept below the rest here
// by f = 1e8, and (b) the quadrature error of the background cells: MLS shape functions are
// not polynomials and their gradients have kinks where supports end. Measured (relative energy
// error): cells of one node spacing, 4x4 Gauss 1.1e-3, 8x8 9.3e-5; cells of a third of the
// spacing, 4x4 2.3e-5, 8x8 2.0e-6. Asserted with a factor 2 margin, and that the error falls
// with the Gauss order. Plain Gauss cannot reach 1e-5 at 4x4 with cells of one spacing on an
// irregular cloud; variationally consistent integration does (consistent_integration_test.cpp).
double patch_error(int gauss, double jitter, double dmax, double f, int cells) {
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 1, 0, 1, 11, 11, jitter, 3);
  const Linear mls = efg::test::make_mls<efg::LinearBasis<2>>(nodes, dmax);
  const efg::Elasticity2D material{efg::PlaneStrain{1000.0, 0.3}};
  auto exact_u = [](const Eigen::Vector2d& x) -> Eigen::Vector2d {
    return {1e-3 * (1 + 2 * x.x() - 3 * x.y()), 1e-3 * (-2 + 0.5 * x.x() + 4 * x.y())};
  };
  const Eigen::Vector3d strain(2e-3, 4e-3, (-3 + 0.5) * 1e-3);
  const Eigen::Vector3d stress = material.stress(strain);
  auto exact_s = [&](const Eigen::Vector2d&) -> Eigen::Vector3d { return stress; };
  auto traction = [&](const Eigen::Vector2d&, const Eigen::Vector2d& n) -> Eigen::Vector2d {
    return {stress[0] * n.x() + stress[2] * n.y(), stress[2] * n.x() + stress[1] * n.y()};
  };
  efg::ElasticityAssembler<Linear> a(mls, material, efg::test::rectangle_rule(0, 1, 0, 1, cells, cells, gauss));
  const efg::SparseMatrix K = a.stiffness();
  const Eigen::VectorXd R = a.traction(efg::test::segment_rule({1, 0}, {1, 1}, cells, gauss, {1, 0}), traction) +
                            a.traction(efg::test::segment_rule({0, 1}, {1, 1}, cells, gauss, {0, 1}), traction);
  const auto left = efg::test::segment_rule({0, 0}, {0, 1}, cells, gauss, {-1, 0});
  const auto bottom = efg::test::segment_rule({0, 0}, {1, 0}, cells, gauss, {0, -1});
  const auto pen = a.penalty({efg::DisplacementCondition{left.points, left.weights, exact_u},
                              efg::DisplacementCondition{bottom.points, bottom.weights, exact_u}},
                             {}, efg::Penalty::relative(f), K);
  efg::SparseSPDSolver solver(efg::SparseMatrix(K + pen.K));
  EXPECT_EQ(solver.info(), Eigen::Success) << solver.report().message;
  Eigen::VectorXd Uex(2 * nodes.cols());
  for (Index I = 0; I < nodes.cols(); ++I) Uex.segment<2>(2 * I) = exact_u(nodes.col(I));
  // The penalty is consistent with the exact field: K^b U_exact = R^b to round-off.
  EXPECT_LT((pen.K * Uex - pen.R).norm(), 1e-10 * pen.R.norm());
  const efg::ElasticField<Linear> field(mls, material, solver.solve(R + pen.R));
  const auto q = efg::test::rectangle_rule(0, 1, 0, 1, 30, 30, 6);
  return efg::error_norms(field, q.points, q.weights, exact_u, exact_s).relative_energy();
}

TEST(ElasticityAssembler, PatchTestLinearField) {
  const double coarse4 = patch_error(4, 0.35, 2.0, 1e8, 10), coarse8 = patch_error(8, 0.35, 2.0, 1e8, 10);
  const double fine4 = patch_error(4, 0.35, 2.0, 1e8, 30), fine8 = patch_error(8, 0.35, 2.0, 1e8, 30);
  std::printf("patch test, relative energy error: cells = spacing %.3e (4x4) %.3e (8x8); cells = spacing/3 %.3e (4x4) "
              "%.3e (8x8)\n", coarse4, coarse8, fine4, fine8);
  EXPECT_LE(coarse4, 2.5e-3);
  EXPECT_LT(coarse8, coarse4 / 5);
  EXPECT_LE(fine4, 5e-5);
  EXPECT_LE(fine8, 5e-6);
  EXPECT_LT(fine8, fine4 / 5);
}

// Uniaxial tension of a unit square held by a one-component symmetry condition (u_x = 0 on
// x = 0) and an isolated point condition (u_y = 0 at the origin, which removes the last rigid
// mode): the exact field u = (s x / E, -nu s y / E) is linear, so the error is the penalty's
// O(1/f) and the quadrature's: displacements within 1e-3 of s/E (measured 1.2e-4).
TEST(ElasticityAssembler, SymmetryAndPointConditions) {
  UnitSquare s;
  efg::ElasticityAssembler<Linear> a(s.mls, s.material, s.cells);
  const efg::SparseMatrix K = a.stiffness();
  const double E = 200.0, nu = 0.25, stress = 2.0;
  const Eigen::VectorXd R = a.traction(efg::test::segment_rule({1, 0}, {1, 1}, 8, 4, {1, 0}),
                                       [&](const Eigen::Vector2d&, const Eigen::Vector2d&) { return Eigen::Vector2d(stress, 0); });
  const auto left = efg::test::segment_rule({0, 0}, {0, 1}, 8, 4, {-1, 0});
  const auto pen = a.penalty(
      {efg::DisplacementCondition{left.points, left.weights, efg::zero_displacement(), efg::ComponentMask::only_x()}},
      {efg::PointDisplacement{{0, 0}, {0, 0}, efg::ComponentMask::only_y()}}, efg::Penalty{}, K);
  efg::SparseSPDSolver solver(efg::SparseMatrix(K + pen.K));
  ASSERT_EQ(solver.info(), Eigen::Success) << solver.report().message;
  const efg::ElasticField<Linear> field(s.mls, s.material, solver.solve(R + pen.R));
  const double scale = stress / E;
  double worst = 0;
  for (double x : {0.0, 0.3, 0.7, 1.0})
    for (double y : {0.0, 0.5, 1.0}) {
      const Eigen::Vector2d exact(stress * x / E, -nu * stress * y / E);
      worst = std::max(worst, (field.displacement({x, y}) - exact).norm() / scale);
    }
  std::printf("  symmetry + point conditions: max displacement error %.2e of s/E\n", worst);
  EXPECT_LT(worst, 1e-3);
}

TEST(ElasticityAssembler, BadInputNamed) {
  efg::test::FpeTrapsOff guard;
  UnitSquare s;
  efg::WeightedPoints2D bad = s.cells;
  bad.weights.conservativeResize(bad.weights.size() - 1);
  EXPECT_NE(error_of([&] { efg::ElasticityAssembler<Linear> a(s.mls, s.material, bad); }).find("weights; expected one weight per point"),
            std::string::npos);
  bad = s.cells;
  bad.points(0, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of([&] { efg::ElasticityAssembler<Linear> a(s.mls, s.material, bad); }).find("point 3 is not finite"),
            std::string::npos);
  bad = s.cells;
  bad.weights[2] = -1;
  EXPECT_NE(error_of([&] { efg::ElasticityAssembler<Linear> a(s.mls, s.material, bad); }).find("weight 2 = -1"),
            std::string::npos);
  bad = s.cells;
  bad.points.col(5) = Eigen::Vector2d(10, 10);  // far outside every support
  EXPECT_NE(error_of([&] { efg::ElasticityAssembler<Linear> a(s.mls, s.material, bad); }).find("domain point 5 (10, 10) is covered by 0"),
            std::string::npos);
  efg::AssemblyOptions o;
  o.threads = 0;
  EXPECT_NE(error_of([&] { efg::ElasticityAssembler<Linear> a(s.mls, s.material, s.cells, o); }).find("threads = 0"),
            std::string::npos);

  efg::ElasticityAssembler<Linear> a(s.mls, s.material, s.cells);
  auto edge = efg::test::segment_rule({0, 0}, {0, 1}, 4, 2, {-1, 0});
  auto t = [](const Eigen::Vector2d&, const Eigen::Vector2d&) { return Eigen::Vector2d(1, 0); };
  efg::WeightedPoints2D no_normals{edge.points, edge.weights, {}};
  EXPECT_NE(error_of([&] { a.traction(no_normals, t); }).find("0 normals"), std::string::npos);
  EXPECT_NE(error_of([&] {
              a.traction(edge, [](const Eigen::Vector2d&, const Eigen::Vector2d&) {
                return Eigen::Vector2d(std::numeric_limits<double>::quiet_NaN(), 0);
              });
            }).find("traction at (0, "),
            std::string::npos);
  const efg::DisplacementCondition fixed{edge.points, edge.weights, efg::zero_displacement()};
  EXPECT_NE(error_of([&] { a.penalty({fixed}, {}, efg::Penalty::relative(1e5)); }).find("relative penalty needs the stiffness"),
            std::string::npos);
  EXPECT_NE(error_of([&] { a.penalty({fixed}, {}, efg::Penalty::absolute(-3)); }).find("absolute alpha = -3"),
            std::string::npos);
  efg::DisplacementCondition no_value{edge.points, edge.weights, nullptr};
  EXPECT_NE(error_of([&] { a.penalty({no_value}, {}, efg::Penalty::absolute(1)); }).find("condition 0 has no value function"),
            std::string::npos);
  efg::DisplacementCondition none{edge.points, edge.weights, efg::zero_displacement(), {false, false}};
  EXPECT_NE(error_of([&] { a.penalty({none}, {}, efg::Penalty::absolute(1)); }).find("prescribes no component"),
            std::string::npos);
  efg::PointDisplacement far{{5, 5}, {0, 0}};
  EXPECT_NE(error_of([&] { a.penalty({}, {far}, efg::Penalty::absolute(1)); }).find("constraint point (5, 5) is covered by 0"),
            std::string::npos);
  EXPECT_NE(error_of([&] { efg::ElasticField<Linear> f(s.mls, s.material, Eigen::VectorXd::Zero(3)); }).find("3 nodal parameters"),
            std::string::npos);
}

}  // namespace
