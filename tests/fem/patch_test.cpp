// Patch test: a linear displacement field is reproduced to round-off by P1, Q4 and P2 on
// irregular meshes (perturbed interior nodes; curved P2 sides), both with the field prescribed
// on the whole boundary and with its constant-stress tractions on part of it. Isoparametric
// elements with these rules integrate adj(J) grad N exactly, so nothing but round-off remains.
#include <cmath>
#include <random>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "efg/fem/elasticity.hpp"

namespace {

using efg::Index;
using efg::fem::P1;
using efg::fem::P2;
using efg::fem::Q4;

struct LinearField {
  Eigen::Matrix2d gradient;
  Eigen::Vector2d offset;
  Eigen::Matrix3d D;
  Eigen::Vector2d displacement(const Eigen::Vector2d& x) const { return offset + gradient * x; }
  Eigen::Vector3d strain() const {
    return {gradient(0, 0), gradient(1, 1), gradient(0, 1) + gradient(1, 0)};
  }
  Eigen::Vector3d stress(const Eigen::Vector2d&) const { return D * strain(); }
};

// Moves interior vertices by up to 0.3 h (fixed seed), puts P2 middle nodes back at the side
// midpoints and, with `curve`, pushes interior middle nodes off them by up to 0.08 h.
template <class Element>
efg::fem::Mesh<Element> irregular_mesh(bool curve) {
  auto mesh = efg::fem::rectangle_mesh<Element>({0, 0}, {3, 2}, 6, 4);
  const double h = 0.5;
  std::set<Index> boundary;
  for (const auto& [tag, sides] : mesh.boundaries)
    for (Index k = 0; k < sides.size(); ++k) boundary.insert(sides(k));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-1, 1);
  std::set<Index> middles;
  for (Index e = 0; e < mesh.num_elements(); ++e)
    for (int a = Element::num_vertices; a < Element::num_nodes; ++a) middles.insert(mesh.elements(a, e));
  for (Index i = 0; i < mesh.num_nodes(); ++i)
    if (!boundary.count(i) && !middles.count(i)) mesh.nodes.col(i) += 0.3 * h * Eigen::Vector2d(jitter(rng), jitter(rng));
  if constexpr (Element::order == 2) {
    for (Index e = 0; e < mesh.num_elements(); ++e)
      for (const auto& side : Element::sides)
        mesh.nodes.col(mesh.elements(side[2], e)) =
            (mesh.nodes.col(mesh.elements(side[0], e)) + mesh.nodes.col(mesh.elements(side[1], e))) / 2;
    if (curve)
      for (Index i : middles)
        if (!boundary.count(i)) mesh.nodes.col(i) += 0.08 * h * Eigen::Vector2d(jitter(rng), jitter(rng));
  }
  efg::fem::validate(mesh);
  return mesh;
}

template <class Element>
void run_patch(bool curve, bool with_tractions) {
  const auto mesh = irregular_mesh<Element>(curve);
  const efg::Elasticity2D material(efg::PlaneStress{200.0, 0.3});
  LinearField field;
  field.gradient << 2e-3, -1e-3, 0.5e-3, 3e-3;
  field.offset << 1e-3, -2e-3;
  field.D = material.D();
  const auto exact_u = [&](const Eigen::Vector2d& x) { return field.displacement(x); };
  efg::fem::ElasticityProblem problem;
  if (with_tractions) {
    problem.displacements.push_back({efg::boundary_tag::left, exact_u});
    const auto traction = [&](const Eigen::Vector2d& x, const Eigen::Vector2d& n) {
      const Eigen::Vector3d s = field.stress(x);
      return Eigen::Vector2d(s(0) * n.x() + s(2) * n.y(), s(2) * n.x() + s(1) * n.y());
    };
    for (int tag : {efg::boundary_tag::right, efg::boundary_tag::bottom, efg::boundary_tag::top})
      problem.tractions.push_back({tag, traction});
  } else {
    for (const auto& [tag, sides] : mesh.boundaries) problem.displacements.push_back({tag, exact_u});
  }
  const auto solution = efg::fem::solve(mesh, material, problem);
  double worst = 0;
  for (Index i = 0; i < mesh.num_nodes(); ++i)
    worst = std::max(worst, (solution.u.template segment<2>(2 * i) - field.displacement(mesh.nodes.col(i))).norm());
  // Displacements are ~1e-2: round-off of a well-conditioned solve is ~1e-16 of that.
  EXPECT_LT(worst, 1e-14) << Element::name << " curve " << curve << " tractions " << with_tractions;
  const auto norms = efg::fem::error_norms(mesh, material, solution.u, field, 4);
  EXPECT_LT(norms.relative_energy(), 1e-11) << Element::name;
  EXPECT_LT(norms.relative_l2(), 1e-12) << Element::name;
  // Strain at an arbitrary interior point of an arbitrary element is the constant strain.
  EXPECT_LT((efg::fem::strain_at(mesh, solution.u, mesh.num_elements() / 2, {0.2, 0.3}) - field.strain()).norm(),
            1e-12 * field.strain().norm());
}

TEST(PatchTest, P1ReproducesLinearFields) {
  run_patch<P1>(false, false);
  run_patch<P1>(false, true);
}
TEST(PatchTest, Q4ReproducesLinearFields) {
  run_patch<Q4>(false, false);
  run_patch<Q4>(false, true);
}
TEST(PatchTest, P2ReproducesLinearFieldsOnStraightAndCurvedElements) {
  run_patch<P2>(false, false);
  run_patch<P2>(false, true);
  run_patch<P2>(true, false);
  run_patch<P2>(true, true);
}

TEST(PatchTest, P2ReproducesQuadraticFieldsWithBodyForce) {
  // A quadratic field is in P2's space: with the matching body force b = -div(D eps(u)) and the
  // exact values on the boundary, the nodal values are exact to round-off (straight sides).
  const auto mesh = irregular_mesh<P2>(false);
  const efg::Elasticity2D material(efg::PlaneStrain{100.0, 0.25});
  const Eigen::Matrix3d& D = material.D();
  // u = (x^2 + x y, y^2 - 2 x y) * 1e-3: strain (2x + y, 2y - 2x, x - 2y) * 1e-3.
  const auto u = [](const Eigen::Vector2d& x) -> Eigen::Vector2d {
    return Eigen::Vector2d(x.x() * x.x() + x.x() * x.y(), x.y() * x.y() - 2 * x.x() * x.y()) * 1e-3;
  };
  // d(strain)/dx = (2, -2, 1) 1e-3, d(strain)/dy = (1, 2, -2) 1e-3.
  const Eigen::Vector3d dsdx = D * Eigen::Vector3d(2, -2, 1) * 1e-3, dsdy = D * Eigen::Vector3d(1, 2, -2) * 1e-3;
  const Eigen::Vector2d body(-(dsdx(0) + dsdy(2)), -(dsdx(2) + dsdy(1)));
  efg::fem::ElasticityProblem problem;
  problem.body_force = [&](const Eigen::Vector2d&) { return body; };
  for (const auto& [tag, sides] : mesh.boundaries) problem.displacements.push_back({tag, u});
  const auto solution = efg::fem::solve(mesh, material, problem);
  double worst = 0;
  for (Index i = 0; i < mesh.num_nodes(); ++i) worst = std::max(worst, (solution.u.segment<2>(2 * i) - u(mesh.nodes.col(i))).norm());
  EXPECT_LT(worst, 1e-14);  // |u| ~ 1e-2
}

TEST(ElasticSupport, ConstantTractionOnSupportedBoundariesGivesTheTranslation) {
  // Traction t0 and support stiffness k on both boundaries of a free ring: the translation
  // u = t0 / k makes K u = 0 and k M u = F exactly, so it is the solution (any mesh, any element).
  const auto mesh = efg::fem::ring_mesh<P1>([](double t) { return 2 + 0.3 * std::sin(3 * t); },
                                            [](double) { return 5.0; }, {1, 2}, 3, 20);
  const Eigen::Vector2d t0(0.7, -0.2);
  const double k = 3.5;
  efg::fem::ElasticityProblem problem;
  for (int tag : {efg::boundary_tag::inner, efg::boundary_tag::outer}) {
    problem.tractions.push_back({tag, [t0](const Eigen::Vector2d&, const Eigen::Vector2d&) { return t0; }});
    problem.supports.push_back({tag, k});
  }
  const auto solution = efg::fem::solve(mesh, efg::Elasticity2D(efg::PlaneStress{10.0, 0.3}), problem);
  for (Index I = 0; I < mesh.num_nodes(); ++I)
    EXPECT_NEAR((solution.u.segment<2>(2 * I) - t0 / k).norm(), 0.0, 1e-12) << I;
  // Without the supports the free ring is singular, and a negative stiffness is refused.
  problem.supports.clear();
  EXPECT_THROW(efg::fem::solve(mesh, efg::Elasticity2D(efg::PlaneStress{10.0, 0.3}), problem), efg::Error);
  problem.supports.push_back({efg::boundary_tag::outer, -1.0});
  try {
    efg::fem::assemble(mesh, efg::Elasticity2D(efg::PlaneStress{10.0, 0.3}), problem);
    ADD_FAILURE() << "no error";
  } catch (const efg::Error& e) {
    EXPECT_NE(std::string(e.what()).find("stiffness = -1"), std::string::npos) << e.what();
  }
}

}  // namespace
