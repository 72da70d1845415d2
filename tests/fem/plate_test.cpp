// Quarter plate with a hole (Kirsch) with P1, Q4 and P2: symmetry conditions, exact tractions
// on the outer edges; the energy error falls at the expected rate and the symmetry holds.
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "efg/fem/problems.hpp"

namespace {

using efg::Index;

template <class Element>
std::vector<double> plate_errors(const std::vector<Index>& ns, double* last_hole_stress = nullptr) {
  const efg::KirschPlate plate;  // a = 1, sigma = 1, E = 1e3, nu = 0.3, plane stress
  const efg::Elasticity2D material = efg::fem::material_of(plate);
  const auto problem = efg::fem::plate_with_hole_problem(plate);
  std::vector<double> energy;
  for (Index n : ns) {
    const auto mesh = efg::fem::quarter_plate_with_hole_mesh<Element>(5.0, plate.a, n, 2 * n, 1.0);
    const auto solution = efg::fem::solve(mesh, material, problem);
    const auto norms = efg::fem::error_norms(mesh, material, solution.u, plate, 5);
    std::printf("[ %s plate ] n %3ld dofs %6ld  L2 %.4e  energy %.4e\n", Element::name, long(n), long(mesh.num_dofs()),
                norms.relative_l2(), norms.relative_energy());
    energy.push_back(norms.relative_energy());
    // Symmetry conditions are imposed exactly.
    const auto& left = mesh.boundary(efg::boundary_tag::left);
    const auto& bottom = mesh.boundary(efg::boundary_tag::bottom);
    for (Index k = 0; k < left.size(); ++k) EXPECT_EQ(solution.u[2 * left(k)], 0.0);
    for (Index k = 0; k < bottom.size(); ++k) EXPECT_EQ(solution.u[2 * bottom(k) + 1], 0.0);
    if (last_hole_stress) {
      // sigma_xx in the element at the top of the hole, at its node (0, a).
      const Index top = mesh.nearest_node({0, plate.a});
      for (Index e = 0; e < mesh.num_elements(); ++e)
        for (int a = 0; a < Element::num_vertices; ++a)
          if (mesh.elements(a, e) == top) {
            Eigen::Vector2d xi = Element::is_simplex ? Eigen::Vector2d(a == 1, a == 2)
                                                     : Eigen::Vector2d(a == 1 || a == 2 ? 1 : -1, a >= 2 ? 1 : -1);
            *last_hole_stress = (material.D() * efg::fem::strain_at(mesh, solution.u, e, xi))(0);
          }
    }
  }
  return energy;
}

TEST(PlateWithHole, LinearElementsConvergeAtRateOne) {
  // Uniform mapped meshes n x 2n; the energy rate against h ~ 1/n approaches 1 from below
  // (measured from n = 16 to 32: Q4 0.935, P1 0.894): at least 0.85.
  const auto p1 = plate_errors<efg::fem::P1>({8, 16, 32});
  const auto q4 = plate_errors<efg::fem::Q4>({8, 16, 32});
  EXPECT_GT(std::log2(p1[1] / p1[2]), 0.85);
  EXPECT_GT(std::log2(q4[1] / q4[2]), 0.85);
  EXPECT_LT(q4[2], 0.03);
}

TEST(PlateWithHole, P2ConvergesAtRateNearTwoAndResolvesTheConcentration) {
  // Isoparametric P2 (curved hole sides): measured energy rate 1.83 from n = 16 to 32 (the
  // stress gradient at the hole keeps it pre-asymptotic): at least 1.7. The corner value of
  // sigma_xx at (0, a) must be near 3 sigma: within 3% on the n = 32 mesh (measured 3.009).
  double hole_stress = 0;
  const auto p2 = plate_errors<efg::fem::P2>({8, 16, 32}, &hole_stress);
  std::printf("[ P2 plate ] sigma_xx at (0, a): %.4f (exact 3)\n", hole_stress);
  EXPECT_GT(std::log2(p2[1] / p2[2]), 1.7);
  EXPECT_NEAR(hole_stress, 3.0, 0.09);
}

}  // namespace
