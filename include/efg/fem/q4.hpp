#pragma once
/// @file
/// Q4: the four-node bilinear quadrilateral. Reference cell [-1, 1]^2; nodes (-1,-1), (1,-1),
/// (1,1), (-1,1), counter-clockwise. Full 2 x 2 Gauss integration (no reduced integration, so it
/// locks in bending of nearly incompressible material, like P1). See efg/fem/mesh.hpp.

#include <array>

#include <Eigen/Core>

#include "efg/fem/quadrature.hpp"

namespace efg::fem {

/// The bilinear quadrilateral (an Element) on [-1, 1]^2, vertices counter-clockwise from (-1, -1).
struct Q4 {
  static constexpr const char* name = "Q4";
  static constexpr int num_nodes = 4;
  static constexpr int num_vertices = 4;
  static constexpr int order = 1;
  static constexpr bool is_simplex = false;
  static constexpr int num_sides = 4;
  static constexpr int side_nodes = 2;
  static constexpr std::array<std::array<int, 2>, 4> sides{{{0, 1}, {1, 2}, {2, 3}, {3, 0}}};

  using Values = Eigen::Matrix<double, num_nodes, 1>;
  using Gradients = Eigen::Matrix<double, 2, num_nodes>;

  static Values shape(const Eigen::Vector2d& xi) {
    const double a = xi.x(), b = xi.y();
    return {(1 - a) * (1 - b) / 4, (1 + a) * (1 - b) / 4, (1 + a) * (1 + b) / 4, (1 - a) * (1 + b) / 4};
  }
  static Gradients shape_gradients(const Eigen::Vector2d& xi) {
    const double a = xi.x(), b = xi.y();
    Gradients g;
    g << -(1 - b) / 4, (1 - b) / 4, (1 + b) / 4, -(1 + b) / 4,  //
        -(1 - a) / 4, -(1 + a) / 4, (1 + a) / 4, (1 - a) / 4;
    return g;
  }
  /// @return 2 x 2 Gauss: exact for the stiffness of a parallelogram, the standard choice otherwise.
  static QuadratureRule stiffness_rule(bool /*affine*/) { return square_rule(2); }
  /// @param n Gauss points per direction, 1..64.
  /// @return the n x n Gauss rule, exact to degree 2n - 1 per direction, for error norms.
  static QuadratureRule accurate_rule(int n) { return square_rule(n); }
};

}  // namespace efg::fem
