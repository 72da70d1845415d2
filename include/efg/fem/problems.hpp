#pragma once
/// @file
/// The benchmark problems of issue 4 as FEM boundary-value problems:
/// ~~~
///   cantilever_problem(beam)   Timoshenko cantilever on rectangle_mesh({0, -D/2}, {L, D/2}, ...):
///                              exact displacements on the left side, the parabolic end load on
///                              the right one.
///   plate_with_hole_problem(plate)   Kirsch plate on quarter_plate_with_hole_mesh(side, a, ...):
///                              symmetry on the left (u_x = 0) and bottom (u_y = 0) sides, exact
///                              tractions on the right and top ones, the hole traction-free.
/// ~~~
/// Tags are those of the default RectangleTags (efg/geometry/domain.hpp).

#include "efg/fem/elasticity.hpp"
#include "efg/post/exact_solutions.hpp"

namespace efg::fem {

/// The Timoshenko cantilever as an FEM problem: the exact displacement prescribed on the left
/// end, the exact traction on the right (mesh it with rectangle_mesh over the beam).
/// @param beam the exact solution (checked).
/// @return the problem's conditions, tagged as Domain2D::rectangle tags the sides.
inline ElasticityProblem cantilever_problem(const TimoshenkoCantilever& beam) {
  beam.check(Eigen::Vector2d::Zero());
  ElasticityProblem problem;
  problem.displacements.push_back(
      {boundary_tag::left, [beam](const Eigen::Vector2d& x) { return beam.fixed_end_displacement(x.y()); }});
  problem.tractions.push_back({boundary_tag::right, [beam](const Eigen::Vector2d& x, const Eigen::Vector2d&) {
                                 return beam.end_traction(x.y());
                               }});
  return problem;
}

/// The quarter plate with a hole (Kirsch) as an FEM problem: symmetry on the left and bottom,
/// the exact traction on the right and top (mesh it with quarter_plate_with_hole_mesh).
/// @param plate the exact solution.
/// @return the problem's conditions.
inline ElasticityProblem plate_with_hole_problem(const KirschPlate& plate) {
  ElasticityProblem problem;
  problem.displacements.push_back({boundary_tag::left, zero_displacement(), ComponentMask::only_x()});
  problem.displacements.push_back({boundary_tag::bottom, zero_displacement(), ComponentMask::only_y()});
  const auto exact = [plate](const Eigen::Vector2d& x, const Eigen::Vector2d& n) { return plate.traction(x, n); };
  problem.tractions.push_back({boundary_tag::right, exact});
  problem.tractions.push_back({boundary_tag::top, exact});
  return problem;
}

/// The material of an exact solution, so FEM and exact share E, nu and the plane model.
/// @param exact anything with E, nu and plane_strain (TimoshenkoCantilever, KirschPlate, LameRing).
/// @return the plane-strain or plane-stress material, density 1.
template <class Exact>
Elasticity2D material_of(const Exact& exact) {
  return exact.plane_strain ? Elasticity2D(PlaneStrain{exact.E, exact.nu}) : Elasticity2D(PlaneStress{exact.E, exact.nu});
}

}  // namespace efg::fem
