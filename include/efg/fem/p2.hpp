#pragma once
/// @file
/// P2: the six-node quadratic triangle, isoparametric (a side may be curved through its middle
/// node). Reference cell (0,0), (1,0), (0,1); nodes: vertices 0, 1, 2 counter-clockwise, then the
/// middle nodes of sides 0-1, 1-2, 2-0. See efg/fem/mesh.hpp.

#include <array>

#include <Eigen/Core>

#include "efg/fem/quadrature.hpp"

namespace efg::fem {

/// The quadratic triangle (an Element): P1's vertices, then the side midpoints 3 (0-1), 4 (1-2), 5 (2-0).
struct P2 {
  static constexpr const char* name = "P2";
  static constexpr int num_nodes = 6;
  static constexpr int num_vertices = 3;
  static constexpr int order = 2;
  static constexpr bool is_simplex = true;
  /// Each side as (start vertex, end vertex, middle node).
  static constexpr int num_sides = 3;
  static constexpr int side_nodes = 3;
  static constexpr std::array<std::array<int, 3>, 3> sides{{{0, 1, 3}, {1, 2, 4}, {2, 0, 5}}};

  using Values = Eigen::Matrix<double, num_nodes, 1>;
  using Gradients = Eigen::Matrix<double, 2, num_nodes>;

  static Values shape(const Eigen::Vector2d& xi) {
    const double l1 = xi.x(), l2 = xi.y(), l0 = 1 - l1 - l2;
    Values n;
    n << l0 * (2 * l0 - 1), l1 * (2 * l1 - 1), l2 * (2 * l2 - 1), 4 * l0 * l1, 4 * l1 * l2, 4 * l2 * l0;
    return n;
  }
  static Gradients shape_gradients(const Eigen::Vector2d& xi) {
    const double l1 = xi.x(), l2 = xi.y(), l0 = 1 - l1 - l2;
    Gradients g;
    // d/dxi and d/deta, with dl0 = (-1, -1), dl1 = (1, 0), dl2 = (0, 1).
    g << -(4 * l0 - 1), 4 * l1 - 1, 0, 4 * (l0 - l1), 4 * l2, -4 * l2,  //
        -(4 * l0 - 1), 0, 4 * l2 - 1, -4 * l1, 4 * l1, 4 * (l0 - l2);
    return g;
  }
  /// Straight-sided: the stiffness integrand is quadratic, the 3-point rule is exact. Curved:
  /// the integrand is rational; the 6-point degree-4 rule.
  /// @param affine whether the element is straight-sided (midside nodes at the midpoints).
  /// @return the rule on the reference triangle.
  static QuadratureRule stiffness_rule(bool affine) {
    return affine ? triangle_rule_degree2() : triangle_rule_degree4();
  }
  /// @param n Gauss points per direction of the collapsed rule, 1..64.
  /// @return a rule exact to degree 2n - 2 on the reference triangle, for error norms.
  static QuadratureRule accurate_rule(int n) { return triangle_rule(n); }
};

}  // namespace efg::fem
