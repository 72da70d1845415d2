// Timoshenko cantilever with P1, Q4 and P2: measured convergence rates on a refinement ladder,
// tip deflection, P1 locking at nu = 0.4999 in plane strain, and bad input.
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "efg/fem/problems.hpp"
#include "support/fpe_guard.hpp"

namespace {

using efg::Index;
using efg::fem::P1;
using efg::fem::P2;
using efg::fem::Q4;

struct Level {
  Index dofs;
  double h, l2, energy, tip;
};

// Meshes of 4 ny x ny cells (square cells of size h = 12 / ny).
template <class Element>
std::vector<Level> ladder(const efg::TimoshenkoCantilever& beam, const std::vector<Index>& nys) {
  const efg::Elasticity2D material = efg::fem::material_of(beam);
  const auto problem = efg::fem::cantilever_problem(beam);
  std::vector<Level> levels;
  for (Index ny : nys) {
    const auto mesh = efg::fem::rectangle_mesh<Element>({0, -beam.D / 2}, {beam.L, beam.D / 2}, 4 * ny, ny);
    const auto solution = efg::fem::solve(mesh, material, problem);
    const auto norms = efg::fem::error_norms(mesh, material, solution.u, beam, 5);
    const Index tip = mesh.nearest_node({beam.L, 0});
    levels.push_back({mesh.num_dofs(), beam.D / double(ny), norms.relative_l2(), norms.relative_energy(),
                      solution.u[2 * tip + 1]});
  }
  return levels;
}

double rate(double coarse, double fine, double h_coarse, double h_fine) {
  return std::log(coarse / fine) / std::log(h_coarse / h_fine);
}

template <class Element>
void check_rates(const std::vector<Index>& nys, double energy_rate, double l2_rate_low, double l2_rate_high) {
  const efg::TimoshenkoCantilever beam;
  const auto levels = ladder<Element>(beam, nys);
  for (std::size_t k = 0; k < levels.size(); ++k) {
    std::printf("[ %s ] dofs %6ld  h %.4f  L2 %.4e  energy %.4e  tip %.6e\n", Element::name, long(levels[k].dofs),
                levels[k].h, levels[k].l2, levels[k].energy, levels[k].tip);
    if (k > 0) {
      EXPECT_LT(levels[k].energy, levels[k - 1].energy);
      EXPECT_LT(levels[k].l2, levels[k - 1].l2);
    }
  }
  const Level& a = levels[levels.size() - 2];
  const Level& b = levels.back();
  const double re = rate(a.energy, b.energy, a.h, b.h), rl = rate(a.l2, b.l2, a.h, b.h);
  std::printf("[ %s ] rates on the last step: energy %.3f, L2 %.3f\n", Element::name, re, rl);
  // Asymptotic theory: energy O(h^p), L2 O(h^(p+1)); measured within 0.1 of the energy rate.
  EXPECT_NEAR(re, energy_rate, 0.1) << Element::name;
  EXPECT_GT(rl, l2_rate_low) << Element::name;
  EXPECT_LT(rl, l2_rate_high) << Element::name;
  // The tip deflection converges to the exact -8.900e-3 (relative error below the energy error).
  EXPECT_LT(std::abs(b.tip / beam.tip_deflection() - 1), b.energy) << Element::name;
}

TEST(Cantilever, P1ConvergesAtRateOneInEnergyAndTwoInL2) {
  // Measured (ny = 4, 8, 16, 32; 8514 DOFs at the end): energy 0.99, L2 1.98.
  check_rates<P1>({4, 8, 16, 32}, 1.0, 1.85, 2.15);
}

TEST(Cantilever, Q4ConvergesAtRateOneInEnergyAndTwoInL2) {
  // Measured (same ladder): energy 0.999, L2 1.997.
  check_rates<Q4>({4, 8, 16, 32}, 1.0, 1.85, 2.15);
}

TEST(Cantilever, P2ConvergesAtRateTwoInEnergyAndThreeInL2) {
  // Measured (ny = 2, 4, 8, 16; 8514 DOFs at the end): energy 1.98, L2 3.39 (pre-asymptotic,
  // approaching 3 from above: 3.20 and 3.11 on the next two levels), so the L2 window is [2.8, 3.6].
  check_rates<P2>({2, 4, 8, 16}, 2.0, 2.8, 3.6);
}

TEST(Cantilever, P2At8514DofsMatchesTheReferenceAccuracy) {
  // 64 x 16 cells, 8514 DOFs: the relative energy error quoted for a Python P2 code on this
  // problem is 5.4e-4; ours is 5.402e-4 on the same mesh (same element, same mesh: same answer).
  const efg::TimoshenkoCantilever beam;
  const auto levels = ladder<P2>(beam, {16});
  EXPECT_EQ(levels[0].dofs, 8514);
  EXPECT_NEAR(levels[0].energy, 5.40e-4, 0.05e-4);
}

TEST(Cantilever, P1LocksForNearlyIncompressiblePlaneStrain) {
  // nu = 0.4999, plane strain: constant-strain triangles cannot bend without volume change, so
  // the tip deflection is a fraction of the exact one. Measured ratios: 0.117 (594 DOFs),
  // 0.174 (2210), 0.328 (8514); Q4 (full integration) 0.273 / 0.360 / 0.561; P2 1.0001 / 1.0000.
  // With nu = 0.3 the same P1 meshes give 0.948 / 0.986 / 0.997.
  efg::TimoshenkoCantilever beam;
  beam.plane_strain = true;
  beam.nu = 0.4999;
  const auto p1 = ladder<P1>(beam, {8, 16});
  const auto q4 = ladder<Q4>(beam, {8});
  const auto p2 = ladder<P2>(beam, {8});
  const double exact = beam.tip_deflection();
  for (const auto& level : p1) std::printf("[ P1 nu=0.4999 ] dofs %ld tip ratio %.4f\n", long(level.dofs), level.tip / exact);
  std::printf("[ Q4 nu=0.4999 ] dofs %ld tip ratio %.4f\n", long(q4[0].dofs), q4[0].tip / exact);
  std::printf("[ P2 nu=0.4999 ] dofs %ld tip ratio %.4f\n", long(p2[0].dofs), p2[0].tip / exact);
  EXPECT_LT(p1[0].tip / exact, 0.2);
  EXPECT_GT(p1[0].tip / exact, 0.0);  // locked, not wrong in sign
  EXPECT_LT(p1[1].tip / exact, 0.25);
  EXPECT_LT(q4[0].tip / exact, 0.4);
  EXPECT_NEAR(p2[0].tip / exact, 1.0, 1e-3);  // P2 does not lock here
  beam.nu = 0.3;
  const auto unlocked = ladder<P1>(beam, {16});
  EXPECT_GT(unlocked[0].tip / beam.tip_deflection(), 0.98);
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const efg::Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Cantilever, BadInputIsNamed) {
  const auto mesh = efg::fem::rectangle_mesh<P1>({0, -6}, {48, 6}, 8, 2);
  const efg::TimoshenkoCantilever beam;
  const efg::Elasticity2D material = efg::fem::material_of(beam);
  // nu out of range is refused by the shared material.
  std::string m = message_of([] { efg::Elasticity2D(efg::PlaneStrain{3e7, 0.5}); });
  EXPECT_NE(m.find("nu = 0.5"), std::string::npos) << m;
  m = message_of([] { efg::Elasticity2D(efg::PlaneStress{-1.0, 0.3}); });
  EXPECT_NE(m.find("E = -1"), std::string::npos) << m;
  // No displacement condition: rigid-body modes make K singular, reported by the solver.
  efg::fem::ElasticityProblem free_body;
  free_body.tractions = efg::fem::cantilever_problem(beam).tractions;
  m = message_of([&] { efg::fem::solve(mesh, material, free_body); });
  EXPECT_NE(m.find("fem solve (P1"), std::string::npos) << m;
  // (round-off makes the rigid-mode pivot tiny and of either sign: "singular" or "not positive
  // definite", both say "positive definite matrix")
  EXPECT_NE(m.find("positive definite"), std::string::npos) << m;
  // An unknown boundary tag is named.
  efg::fem::ElasticityProblem typo = efg::fem::cantilever_problem(beam);
  typo.tractions[0].boundary = efg::boundary_tag::hole;
  m = message_of([&] { efg::fem::solve(mesh, material, typo); });
  EXPECT_NE(m.find("no boundary tagged 5"), std::string::npos) << m;
  // Non-finite prescribed values and tractions are named with the boundary and the point.
  efg::test::FpeTrapsOff guard;  // NaN on purpose
  efg::fem::ElasticityProblem nan_value = efg::fem::cantilever_problem(beam);
  nan_value.displacements[0].value = [](const Eigen::Vector2d&) { return Eigen::Vector2d(std::nan(""), 0); };
  m = message_of([&] { efg::fem::solve(mesh, material, nan_value); });
  EXPECT_NE(m.find("displacement on boundary 4"), std::string::npos) << m;
  EXPECT_NE(m.find("expected finite values"), std::string::npos) << m;
  efg::fem::ElasticityProblem nan_traction = efg::fem::cantilever_problem(beam);
  nan_traction.tractions[0].value = [](const Eigen::Vector2d&, const Eigen::Vector2d&) {
    return Eigen::Vector2d(0, std::nan(""));
  };
  m = message_of([&] { efg::fem::solve(mesh, material, nan_traction); });
  EXPECT_NE(m.find("traction on boundary 2"), std::string::npos) << m;
  // A displacement vector of the wrong size is refused by the post-processing.
  m = message_of([&] { efg::fem::error_norms(mesh, material, Eigen::VectorXd::Zero(5), beam); });
  EXPECT_NE(m.find("has 5 entries"), std::string::npos) << m;
}

}  // namespace
