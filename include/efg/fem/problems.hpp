#pragma once
// The benchmark problems of issue 4 as FEM boundary-value problems:
//   cantilever_problem(beam)   Timoshenko cantilever on rectangle_mesh({0, -D/2}, {L, D/2}, ...):
//                              exact displacements on "left", the parabolic end load on "right".
//   plate_with_hole_problem(plate)   Kirsch plate on quarter_plate_with_hole_mesh(a, b, ...):
//                              symmetry on "left" (u_x = 0) and "bottom" (u_y = 0), exact
//                              tractions on "right" and "top", the hole traction-free.

#include "efg/fem/elasticity.hpp"
#include "efg/post/exact_solutions.hpp"

namespace efg::fem {

inline ElasticityProblem cantilever_problem(const TimoshenkoCantilever& beam) {
  beam.check(Eigen::Vector2d::Zero());
  ElasticityProblem problem;
  problem.displacements.push_back({"left", [beam](const Eigen::Vector2d& x) { return beam.fixed_end_displacement(x.y()); }});
  problem.tractions.push_back(
      {"right", [beam](const Eigen::Vector2d& x, const Eigen::Vector2d&) { return beam.end_traction(x.y()); }});
  return problem;
}

inline ElasticityProblem plate_with_hole_problem(const KirschPlate& plate) {
  ElasticityProblem problem;
  const auto zero = [](const Eigen::Vector2d&) { return Eigen::Vector2d::Zero().eval(); };
  problem.displacements.push_back({"left", zero, true, false});
  problem.displacements.push_back({"bottom", zero, false, true});
  const auto exact = [plate](const Eigen::Vector2d& x, const Eigen::Vector2d& n) { return plate.traction(x, n); };
  problem.tractions.push_back({"right", exact});
  problem.tractions.push_back({"top", exact});
  return problem;
}

/// The material of an exact solution, so FEM and exact share E, nu and the plane model.
template <class Exact>
Elasticity2D material_of(const Exact& exact) {
  return exact.plane_strain ? Elasticity2D(PlaneStrain{exact.E, exact.nu}) : Elasticity2D(PlaneStress{exact.E, exact.nu});
}

}  // namespace efg::fem
