#pragma once
/// @file
/// P1: the three-node linear triangle (constant strain). Reference cell (0,0), (1,0), (0,1);
/// nodes are the vertices in counter-clockwise order. See efg/fem/mesh.hpp for the element
/// interface the FEM code expects.

#include <array>

#include <Eigen/Core>

#include "efg/fem/quadrature.hpp"

namespace efg::fem {

/// The linear triangle (an Element, see efg/fem/mesh.hpp): vertices (0, 0), (1, 0), (0, 1).
struct P1 {
  static constexpr const char* name = "P1";
  static constexpr int num_nodes = 3;
  static constexpr int num_vertices = 3;
  static constexpr int order = 1;
  static constexpr bool is_simplex = true;
  /// Each side as (start vertex, end vertex) in counter-clockwise order.
  static constexpr int num_sides = 3;
  static constexpr int side_nodes = 2;
  static constexpr std::array<std::array<int, 2>, 3> sides{{{0, 1}, {1, 2}, {2, 0}}};

  using Values = Eigen::Matrix<double, num_nodes, 1>;
  using Gradients = Eigen::Matrix<double, 2, num_nodes>;

  static Values shape(const Eigen::Vector2d& xi) { return {1 - xi.x() - xi.y(), xi.x(), xi.y()}; }
  static Gradients shape_gradients(const Eigen::Vector2d&) {
    Gradients g;
    g << -1, 1, 0, -1, 0, 1;
    return g;
  }
  /// The gradients are constant on an affine triangle: one point integrates the stiffness exactly.
  /// @return the one-point rule (a triangle is always affine).
  static QuadratureRule stiffness_rule(bool /*affine*/) {
    QuadratureRule rule;
    rule.points = Eigen::Vector2d(1.0 / 3, 1.0 / 3);
    rule.weights = Eigen::VectorXd::Constant(1, 0.5);
    return rule;
  }
  /// A rule exact to degree 2n - 2 for error norms.
  /// @param n Gauss points per direction of the collapsed rule, 1..64.
  /// @return the rule on the reference triangle.
  static QuadratureRule accurate_rule(int n) { return triangle_rule(n); }
};

}  // namespace efg::fem
