#pragma once
/// @file
/// Quadrature rules on the FEM reference cells:
/// ~~~
///   line      [-1, 1]                       Gauss-Legendre (efg/integration/gauss.hpp), n points,
///                                           exact to degree 2n - 1
///   square    [-1, 1]^2                     n x n Gauss-Legendre
///   triangle  (0,0), (1,0), (0,1)           the 3-point degree-2 and 6-point degree-4 symmetric
///                                           rules, and the collapsed (Duffy) n x n Gauss rule,
///                                           exact to degree 2n - 2, for error norms.
/// ~~~

#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/integration/gauss.hpp"

namespace efg::fem {

/// Points (one column each) and weights of a rule on a reference cell (the 2D rule type of
/// efg/integration/gauss.hpp, whose Gauss-Legendre points these rules are built from).
using QuadratureRule = QuadratureRule2D;

namespace detail {
inline GaussRule1D checked_gauss(int n, const char* who) {
  EFG_REQUIRE(n >= 1 && n <= 64, who, ": n = ", n, " points per direction, expected 1 <= n <= 64");
  return gauss_legendre(n);
}
}  // namespace detail

/// @param n Gauss points, 1..64 (else efg::Error).
/// @return Gauss-Legendre on [-1, 1] as a 2D rule with second coordinate 0 (boundary sides).
inline QuadratureRule line_rule(int n) {
  const GaussRule1D g = detail::checked_gauss(n, "line_rule");
  const Eigen::VectorXd &x = g.points, &w = g.weights;
  QuadratureRule rule;
  rule.points = Eigen::Matrix2Xd::Zero(2, n);
  rule.points.row(0) = x.transpose();
  rule.weights = w;
  return rule;
}

/// @param n Gauss points per direction, 1..64 (else efg::Error).
/// @return the n x n tensor Gauss rule on [-1, 1]^2.
inline QuadratureRule square_rule(int n) {
  const GaussRule1D g = detail::checked_gauss(n, "square_rule");
  const Eigen::VectorXd &x = g.points, &w = g.weights;
  QuadratureRule rule;
  rule.points.resize(2, n * n);
  rule.weights.resize(n * n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      rule.points.col(i + n * j) << x[i], x[j];
      rule.weights[i + n * j] = w[i] * w[j];
    }
  return rule;
}

/// Collapsed Gauss rule on the reference triangle: (u, v) in [0, 1]^2 maps to (u, v (1 - u)).
/// @param n Gauss points per direction, 1..64 (else efg::Error).
/// @return n^2 points, exact to degree 2n - 2 on the triangle.
inline QuadratureRule triangle_rule(int n) {
  const GaussRule1D g = detail::checked_gauss(n, "triangle_rule");
  const Eigen::VectorXd &x = g.points, &w = g.weights;
  QuadratureRule rule;
  rule.points.resize(2, n * n);
  rule.weights.resize(n * n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double u = (x[i] + 1) / 2, v = (x[j] + 1) / 2;
      rule.points.col(i + n * j) << u, v * (1 - u);
      rule.weights[i + n * j] = w[i] * w[j] / 4 * (1 - u);
    }
  return rule;
}

/// @return the symmetric 3-point rule, exact to degree 2 (the P2 stiffness of a straight-sided element).
inline QuadratureRule triangle_rule_degree2() {
  QuadratureRule rule;
  rule.points.resize(2, 3);
  rule.points << 1.0 / 6, 2.0 / 3, 1.0 / 6, 1.0 / 6, 1.0 / 6, 2.0 / 3;
  rule.weights = Eigen::Vector3d::Constant(1.0 / 6);
  return rule;
}

/// @return the symmetric 6-point rule, exact to degree 4 (Dunavant; curved P2 elements).
inline QuadratureRule triangle_rule_degree4() {
  const double a1 = 0.445948490915965, b1 = 1 - 2 * a1, w1 = 0.223381589678011 / 2;
  const double a2 = 0.091576213509771, b2 = 1 - 2 * a2, w2 = 0.109951743655322 / 2;
  QuadratureRule rule;
  rule.points.resize(2, 6);
  rule.points << a1, b1, a1, a2, b2, a2,  //
      a1, a1, b1, a2, a2, b2;
  rule.weights.resize(6);
  rule.weights << w1, w1, w1, w2, w2, w2;
  return rule;
}

}  // namespace efg::fem
