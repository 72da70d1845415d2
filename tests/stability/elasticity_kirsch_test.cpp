// Infinite plate with a circular hole under uniaxial tension (Kirsch): the quarter model of
// efg/geometry (quarter plate of side 5, hole radius 1), graded nodes, background cells with
// clipped cut cells, symmetry conditions u_x = 0 on x = 0 and u_y = 0 on y = 0 by the penalty
// (one component each), the exact Kirsch tractions on the outer edges x = 5 and y = 5, and a
// traction-free hole. The finite model with exact tractions reproduces the infinite plate.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "assembly/efg_problems.hpp"
#include "efg/geometry/domain.hpp"
#include "efg/geometry/node_generators.hpp"
#include "efg/integration/boundary.hpp"
#include "efg/integration/quadtree.hpp"
#include "efg/problem/elasticity.hpp"
#include "support/sanitizers.hpp"

namespace {

template <class Basis>
struct KirschResult {
  double sigma_top = 0;       ///< sigma_xx at (0, a), the top of the hole
  double sigma_side = 0;      ///< sigma_yy at (a, 0), the side of the hole (exact -sigma)
  double u_error = 0;         ///< max relative displacement error at probe points
  efg::Index nodes = 0;
};

template <class Basis>
KirschResult<Basis> solve_kirsch(double h_min, double h_max) {
  namespace tag = efg::boundary_tag;
  const efg::KirschPlate plate;  // a = 1, sigma = 1, E = 1e3, nu = 0.3, plane stress
  const efg::Domain2D domain = efg::Domain2D::quarter_plate_with_hole(5.0, plate.a, 96);
  const Eigen::Matrix2Xd nodes = efg::graded_nodes(
      domain, h_min, h_max, [&](const Eigen::Vector2d& x) { return std::max(0.0, x.norm() - plate.a); }, 3.0, 11);
  const efg::Elasticity2D material{efg::PlaneStress{plate.E, plate.nu}};
  // The problem layer with this test's own rules: clipped cut cells refined to 2 nodes per cell,
  // tractions in pieces of h_max, the symmetry conditions in pieces of h_min (= spacing).
  efg::BackgroundCellOptions cells;
  cells.gauss_order = 4;
  cells.max_nodes_per_cell = 2;
  cells.cut_cells = efg::CutCellRule::clip;
  efg::ElasticityProblem problem(domain, material);
  problem.nodes = nodes;
  problem.spacing = h_min;
  problem.support.dmax = 2.0;
  problem.domain_points = efg::WeightedPoints2D::from(efg::domain_quadrature(domain, nodes, cells));
  problem.assembly.threads = 2;
  auto traction = [plate](const Eigen::Vector2d& x, const Eigen::Vector2d& n) { return plate.traction(x, n); };
  for (int t : {tag::right, tag::top})
    problem.tractions.push_back({t, traction, efg::WeightedPoints2D::from(efg::boundary_quadrature(domain, {t}, 4, h_max))});
  problem.displacements.push_back({tag::left, efg::zero_displacement(), efg::ComponentMask::only_x()});
  problem.displacements.push_back({tag::bottom, efg::zero_displacement(), efg::ComponentMask::only_y()});
  efg::ElasticityModel<Basis> model(std::move(problem));
  const efg::ElasticitySolution solution = model.solve();
  EXPECT_TRUE(solution.solved) << solution.factor.message;
  const efg::ElasticField<typename efg::ElasticityModel<Basis>::MLS> field(model.approximant(), material, solution.U);
  KirschResult<Basis> r;
  r.nodes = nodes.cols();
  r.sigma_top = field.stress({0.0, plate.a})[0];
  r.sigma_side = field.stress({plate.a, 0.0})[1];
  for (double t = 0; t <= 1.0; t += 0.125) {
    const Eigen::Vector2d x = 2.5 * Eigen::Vector2d(std::cos(t * M_PI / 2), std::sin(t * M_PI / 2));
    r.u_error = std::max(r.u_error, (field.displacement(x) - plate.displacement(x)).norm() / plate.displacement(x).norm());
  }
  return r;
}

// sigma_xx at the top of the hole = 3 sigma (Kirsch). Measured, graded spacing h_min at the
// hole to h_max away (nodes; sigma_xx(0, a), sigma_yy(a, 0) [exact -1], displacement error at r = 2.5):
//   0.04..0.4 (1087):  linear 2.887, -0.910, 5.5e-4   quadratic 2.986, -0.943, 1.3e-4
//   0.02..0.3 (2544):  linear 2.887, -0.900, 2.3e-4   quadratic 3.020, -0.991, 8.7e-5
//   0.01..0.2 (7363):  linear 2.972, -0.981, 1.5e-4   quadratic 3.006, -0.997, 3.5e-5
// Asserted on the fine quadratic cloud (0.02..0.3; 0.04..0.4 in sanitizer builds, which run
// ~20x slower): sigma_xx(0, a) within 2% of 3, sigma_yy(a, 0) within 6% of -1, displacements
// within 1e-3.
#if EFG_TEST_ASAN
constexpr double h_min = 0.04, h_max = 0.4;
#else
constexpr double h_min = 0.02, h_max = 0.3;
#endif

TEST(Kirsch, StressConcentrationAtTheHole) {
  const auto r = solve_kirsch<efg::QuadraticBasis<2>>(h_min, h_max);
  std::printf("  Kirsch, quadratic basis, %ld nodes: sigma_xx(0, a) = %.4f (exact 3), sigma_yy(a, 0) = %.4f (exact -1), "
              "displacement error at r = 2.5: %.2e\n",
              static_cast<long>(r.nodes), r.sigma_top, r.sigma_side, r.u_error);
  EXPECT_NEAR(r.sigma_top, 3.0, 0.02 * 3.0);
  EXPECT_NEAR(r.sigma_side, -1.0, 0.06);
  EXPECT_LT(r.u_error, 1e-3);
}

}  // namespace
