#pragma once
/// @file
/// Gauss–Legendre rules of any order on [-1, 1], and their tensor products on rectangles.
///
/// The n points are the roots of the Legendre polynomial P_n, found by Newton's method from
/// the asymptotic guess cos(pi (i - 1/4) / (n + 1/2)); weights are 2 / ((1 - x^2) P_n'(x)^2).
/// A rule of order n integrates polynomials of degree up to 2n - 1 exactly (to round-off).

#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "efg/config.hpp"
#include "efg/error.hpp"

namespace efg {

/// A one-dimensional rule: points ascending in [-1, 1], positive weights summing to 2.
struct GaussRule1D {
  Eigen::VectorXd points;   ///< ascending
  Eigen::VectorXd weights;  ///< one per point
  /// @return the number of points n (the rule is exact to degree 2n - 1).
  int order() const { return static_cast<int>(points.size()); }
};

/// Points and weights of a 2D rule (one column per point).
struct QuadratureRule2D {
  Eigen::Matrix2Xd points;  ///< one column per point
  Eigen::VectorXd weights;  ///< one per point
  /// @return the number of points.
  Index size() const { return weights.size(); }
};

/// The n-point Gauss–Legendre rule on [-1, 1] (n >= 1; orders into the thousands are fine).
/// @param n points, 1..100000 (else efg::Error).
/// @return the rule, exact to degree 2n - 1.
inline GaussRule1D gauss_legendre(int n) {
  EFG_REQUIRE(n >= 1 && n <= 100000, "gauss_legendre: order n = ", n, ", expected 1 <= n <= 100000");
  GaussRule1D rule;
  rule.points.resize(n);
  rule.weights.resize(n);
  const int half = (n + 1) / 2;  // roots are symmetric: compute the non-negative ones
  for (int i = 0; i < half; ++i) {
    double x = std::cos(pi * (i + 0.75) / (n + 0.5));
    double dp = 0;
    for (int iteration = 0; iteration < 100; ++iteration) {
      // Three-term recurrence: P_0 = 1, P_1 = x, (k+1) P_{k+1} = (2k+1) x P_k - k P_{k-1}.
      double p0 = 1, p1 = x;
      for (int k = 1; k < n; ++k) {
        const double p2 = ((2.0 * k + 1) * x * p1 - k * p0) / (k + 1);
        p0 = p1;
        p1 = p2;
      }
      const double pn = n == 1 ? x : p1;
      const double pn_1 = n == 1 ? 1.0 : p0;
      dp = n * (x * pn - pn_1) / (x * x - 1);  // P_n'(x)
      const double step = pn / dp;
      x -= step;
      if (std::abs(step) <= 2 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(x))) break;
    }
    // Recompute the derivative at the converged root for the weight.
    {
      double p0 = 1, p1 = x;
      for (int k = 1; k < n; ++k) {
        const double p2 = ((2.0 * k + 1) * x * p1 - k * p0) / (k + 1);
        p0 = p1;
        p1 = p2;
      }
      dp = n == 1 ? 1.0 : n * (x * p1 - p0) / (x * x - 1);
    }
    if (n % 2 == 1 && i == half - 1) x = 0;  // the middle root is exactly 0
    const double w = 2 / ((1 - x * x) * dp * dp);
    rule.points[n - 1 - i] = x;
    rule.points[i] = -x;
    rule.weights[n - 1 - i] = w;
    rule.weights[i] = w;
  }
  return rule;
}

/// The n-point rule mapped to the interval [a, b] (weights include the Jacobian (b - a) / 2).
/// @param n points, >= 1.
/// @param a, b the interval's ends.
/// @return the mapped rule (points ascending when a < b).
inline GaussRule1D gauss_legendre(int n, double a, double b) {
  EFG_REQUIRE(std::isfinite(a) && std::isfinite(b) && b > a, "gauss_legendre: interval [", a, ", ", b,
              "], expected finite with b > a");
  GaussRule1D rule = gauss_legendre(n);
  const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
  rule.points = (mid + half * rule.points.array()).matrix();
  rule.weights *= half;
  return rule;
}

/// The n x n tensor-product rule on the rectangle `box`, points ordered x fastest.
/// @param reference an n-point rule on [-1, 1] (gauss_legendre(n)), used along both axes.
/// @param box the rectangle.
/// @return n^2 points with weights including the Jacobian.
inline QuadratureRule2D tensor_gauss_rule(const GaussRule1D& reference, const Eigen::AlignedBox2d& box) {
  const int n = reference.order();
  EFG_REQUIRE(n >= 1, "tensor_gauss_rule: empty reference rule");
  const Eigen::Vector2d lo = box.min(), hi = box.max();
  const bool finite = std::isfinite(lo.x()) && std::isfinite(lo.y()) && std::isfinite(hi.x()) && std::isfinite(hi.y());
  EFG_REQUIRE(finite && hi.x() > lo.x() && hi.y() > lo.y(), "tensor_gauss_rule: box [(", lo.x(), ", ", lo.y(), "), (",
              hi.x(), ", ", hi.y(), ")], expected finite with positive extent");
  const Eigen::Vector2d half = 0.5 * (hi - lo), mid = 0.5 * (hi + lo);
  const double jacobian = half.x() * half.y();
  QuadratureRule2D q;
  q.points.resize(2, n * n);
  q.weights.resize(n * n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const Index k = static_cast<Index>(j) * n + i;
      q.points(0, k) = mid.x() + half.x() * reference.points[i];
      q.points(1, k) = mid.y() + half.y() * reference.points[j];
      q.weights[k] = jacobian * reference.weights[i] * reference.weights[j];
    }
  return q;
}

/// tensor_gauss_rule(gauss_legendre(n), box).
/// @param n points per direction, >= 1.
/// @param box the rectangle.
/// @return n^2 points.
inline QuadratureRule2D tensor_gauss_rule(int n, const Eigen::AlignedBox2d& box) {
  return tensor_gauss_rule(gauss_legendre(n), box);
}

/// An n x n collapsed (Duffy) rule on the triangle (a, b, c): the square [0,1]^2 mapped by
/// x = a + u (b - a) + u v (c - b), Jacobian 2 |T| u. All n^2 points lie inside the triangle,
/// weights are positive and sum to its area, and polynomials of degree <= 2n - 2 are exact.
/// @param reference an n-point rule on [-1, 1].
/// @param a, b, c the vertices, either orientation.
/// @return n^2 points.
inline QuadratureRule2D triangle_gauss_rule(const GaussRule1D& reference, const Eigen::Vector2d& a,
                                            const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const int n = reference.order();
  EFG_REQUIRE(n >= 1, "triangle_gauss_rule: empty reference rule");
  EFG_REQUIRE(std::isfinite(a.x()) && std::isfinite(a.y()) && std::isfinite(b.x()) && std::isfinite(b.y()) &&
                  std::isfinite(c.x()) && std::isfinite(c.y()), "triangle_gauss_rule: non-finite vertex");
  const double twice_area = std::abs((b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x()));
  EFG_REQUIRE(twice_area > 0, "triangle_gauss_rule: degenerate triangle (zero area)");
  QuadratureRule2D q;
  q.points.resize(2, n * n);
  q.weights.resize(n * n);
  for (int i = 0; i < n; ++i) {
    const double u = 0.5 * (1 + reference.points[i]), wu = 0.5 * reference.weights[i];
    for (int j = 0; j < n; ++j) {
      const double v = 0.5 * (1 + reference.points[j]), wv = 0.5 * reference.weights[j];
      const Index k = static_cast<Index>(i) * n + j;
      q.points.col(k) = a + u * (b - a) + u * v * (c - b);
      q.weights[k] = twice_area * u * wu * wv;
    }
  }
  return q;
}

/// triangle_gauss_rule(gauss_legendre(n), a, b, c).
/// @param n points per direction, >= 1.
/// @param a, b, c the vertices.
/// @return n^2 points.
inline QuadratureRule2D triangle_gauss_rule(int n, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                            const Eigen::Vector2d& c) {
  return triangle_gauss_rule(gauss_legendre(n), a, b, c);
}

}  // namespace efg
