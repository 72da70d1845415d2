#pragma once
// Quadrature rules on the FEM reference cells:
//   line      [-1, 1]                       Gauss-Legendre, n points, exact to degree 2n - 1
//   square    [-1, 1]^2                     n x n Gauss-Legendre
//   triangle  (0,0), (1,0), (0,1)           the 3-point degree-2 and 6-point degree-4 symmetric
//                                           rules, and the collapsed (Duffy) n x n Gauss rule,
//                                           exact to degree 2n - 2, for error norms.

#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/error.hpp"

namespace efg::fem {

/// Points (one column each) and weights of a rule on a reference cell.
struct QuadratureRule {
  Eigen::Matrix2Xd points;
  Eigen::VectorXd weights;
  Index size() const { return weights.size(); }
};

namespace detail {
/// P_n(x) and P_n'(x) by the three-term recurrence (|x| < 1).
inline void legendre(int n, double x, double& p, double& dp) {
  double p0 = 1, p1 = x;
  for (int k = 2; k <= n; ++k) {
    const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
    p0 = p1;
    p1 = p2;
  }
  p = n == 0 ? 1.0 : p1;
  dp = n == 0 ? 0.0 : n * (x * p1 - p0) / (x * x - 1);
}
}  // namespace detail

/// Gauss-Legendre points (ascending) and weights on [-1, 1]: Newton on P_n from the usual
/// cosine guesses, converged to round-off.
inline void gauss_legendre(int n, Eigen::VectorXd& points, Eigen::VectorXd& weights) {
  EFG_REQUIRE(n >= 1 && n <= 64, "gauss_legendre: n = ", n, " points, expected 1 <= n <= 64");
  points.resize(n);
  weights.resize(n);
  const double pi = 3.14159265358979323846;
  for (int i = 0; i < n / 2; ++i) {
    double x = std::cos(pi * (i + 0.75) / (n + 0.5)), p = 0, dp = 1;
    for (int iteration = 0; iteration < 100; ++iteration) {
      detail::legendre(n, x, p, dp);
      const double step = p / dp;
      x -= step;
      if (std::abs(step) < 1e-16) break;
    }
    detail::legendre(n, x, p, dp);
    points[i] = -x;
    points[n - 1 - i] = x;
    weights[i] = weights[n - 1 - i] = 2 / ((1 - x * x) * dp * dp);
  }
  if (n % 2 == 1) {
    double p = 0, dp = 1;
    detail::legendre(n, 0.0, p, dp);
    points[n / 2] = 0;
    weights[n / 2] = 2 / (dp * dp);
  }
}

inline QuadratureRule line_rule(int n) {
  Eigen::VectorXd x, w;
  gauss_legendre(n, x, w);
  QuadratureRule rule;
  rule.points = Eigen::Matrix2Xd::Zero(2, n);
  rule.points.row(0) = x.transpose();
  rule.weights = w;
  return rule;
}

inline QuadratureRule square_rule(int n) {
  Eigen::VectorXd x, w;
  gauss_legendre(n, x, w);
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
inline QuadratureRule triangle_rule(int n) {
  Eigen::VectorXd x, w;
  gauss_legendre(n, x, w);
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

/// Symmetric 3-point rule, exact to degree 2 (the P2 stiffness of a straight-sided element).
inline QuadratureRule triangle_rule_degree2() {
  QuadratureRule rule;
  rule.points.resize(2, 3);
  rule.points << 1.0 / 6, 2.0 / 3, 1.0 / 6, 1.0 / 6, 1.0 / 6, 2.0 / 3;
  rule.weights = Eigen::Vector3d::Constant(1.0 / 6);
  return rule;
}

/// Symmetric 6-point rule, exact to degree 4 (Dunavant; curved P2 elements).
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
