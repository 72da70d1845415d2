#pragma once
/// @file
/// MLS weight functions of the normalised distance r = |x - x_I| / d_I.
///
/// WeightFunction concept (what MLSApproximant requires of its Weight parameter):
/// ~~~
///   WeightDerivatives operator()(double r) const   w(r), dw/dr, d2w/dr2 for r >= 0;
///                                                   all three are 0 for r >= 1 (compact support)
///   static constexpr int continuity                 k such that w is C^k on [0, inf)
///   static constexpr const char* name               a short name for output
/// ~~~
/// and w(r) > 0 on [0, 1), dw/dr(0) = 0 (so the weight is smooth at the node).

#include <cmath>

#include "efg/error.hpp"

namespace efg {

/// w(r) and its first two derivatives with respect to r (all 0 outside the support).
struct WeightDerivatives {
  double w = 0, dw = 0, d2w = 0;
};

/// Standard cubic spline: 2/3 - 4r^2 + 4r^3 (r <= 1/2), 4/3 - 4r + 4r^2 - 4/3 r^3 (1/2 < r <= 1).
/// C^2 everywhere, including r = 1/2 and r = 1. (The seed's eq. 13 is garbled; this is the
/// formula of Belytschko et al.)
struct CubicSpline {
  static constexpr int continuity = 2;
  static constexpr const char* name = "cubic";
  WeightDerivatives operator()(double r) const {
    if (r >= 1.0) return {};
    if (r <= 0.5) return {2.0 / 3.0 - 4.0 * r * r + 4.0 * r * r * r, -8.0 * r + 12.0 * r * r, -8.0 + 24.0 * r};
    const double s = 1.0 - r;
    return {4.0 / 3.0 * s * s * s, -4.0 * s * s, 8.0 * s};
  }
};

/// Quartic spline 1 - 6r^2 + 8r^3 - 3r^4, C^2.
struct QuarticSpline {
  static constexpr int continuity = 2;
  static constexpr const char* name = "quartic";
  WeightDerivatives operator()(double r) const {
    if (r >= 1.0) return {};
    const double s = 1.0 - r;
    // 1 - 6r^2 + 8r^3 - 3r^4 = (1 - r)^3 (1 + 3r)
    return {s * s * s * (1.0 + 3.0 * r), -12.0 * r * s * s, -12.0 * s * (1.0 - 3.0 * r)};
  }
};

/// Gaussian exp(-(r/alpha)^2), shifted and rescaled so that w(0) = 1 and w(1) = 0.
/// Only C^0 at r = 1 (its slope jumps there), smooth inside.
class TruncatedGaussian {
public:
  static constexpr int continuity = 0;
  static constexpr const char* name = "gaussian";
  /// @param alpha width relative to the support radius, > 0; small alpha concentrates the weight
  ///              at the node, large alpha flattens it towards a top hat (0.4: w(1/2) ~ 0.2).
  /// @throws efg::Error when alpha is not a finite positive number.
  explicit TruncatedGaussian(double alpha = 0.4) : alpha_(alpha) {
    EFG_REQUIRE(std::isfinite(alpha) && alpha > 0, "TruncatedGaussian: shape parameter alpha = ", alpha,
                ", expected a finite positive number");
    tail_ = std::exp(-1.0 / (alpha_ * alpha_));
    scale_ = 1.0 / (1.0 - tail_);
  }
  /// @return the shape parameter alpha given to the constructor.
  double alpha() const { return alpha_; }
  WeightDerivatives operator()(double r) const {
    if (r >= 1.0) return {};
    const double a2 = alpha_ * alpha_;
    const double g = std::exp(-r * r / a2);
    return {(g - tail_) * scale_, -2.0 * r / a2 * g * scale_, (4.0 * r * r / a2 - 2.0) / a2 * g * scale_};
  }

private:
  double alpha_, tail_ = 0, scale_ = 1;
};

/// Regularised singular weight for interpolating MLS: the quartic spline q(r) times
/// (eps / (r^2 + eps))^2. At a node its own weight is 1 while every neighbour at distance r
/// weighs about eps^2 / r^4, so u^h(x_I) = u_I up to O(eps^2); C^2 like the quartic spline.
class SingularWeight {
public:
  static constexpr int continuity = 2;
  static constexpr const char* name = "singular";
  /// @param eps regularisation, 0 < eps < 1: the interpolation error at a node is O(eps^2),
  ///            and smaller eps makes the moment matrix more ill-conditioned.
  /// @throws efg::Error when eps is outside (0, 1).
  explicit SingularWeight(double eps = 1e-5) : eps_(eps) {
    EFG_REQUIRE(std::isfinite(eps) && eps > 0 && eps < 1, "SingularWeight: regularisation eps = ", eps,
                ", expected 0 < eps < 1");
  }
  /// @return the regularisation eps given to the constructor.
  double eps() const { return eps_; }
  WeightDerivatives operator()(double r) const {
    if (r >= 1.0) return {};
    const WeightDerivatives q = QuarticSpline{}(r);
    const WeightDerivatives g = singular_factor(r * r);
    // d/dr g(r^2) = 2 r g'(t), d2/dr2 g(r^2) = 2 g'(t) + 4 r^2 g''(t)
    const double dg = 2.0 * r * g.dw;
    const double d2g = 2.0 * g.dw + 4.0 * r * r * g.d2w;
    return {q.w * g.w, q.dw * g.w + q.w * dg, q.d2w * g.w + 2.0 * q.dw * dg + q.w * d2g};
  }

  // Rectangular (tensor-product) supports use the two factors separately: the quartic spline
  // per axis times ONE singular factor of t = sum_k r_k^2, so that the weight is singular at the
  // node only and not along every axis through it (a product of per-axis singular weights would
  // make neighbours weigh eps^4 / (r_x r_y)^4 and the moment matrix needlessly ill-conditioned).
  WeightDerivatives regular_part(double r) const { return QuarticSpline{}(r); }
  /// g(t) = (eps / (t + eps))^2 and its first two derivatives with respect to t = r^2.
  /// @param t squared normalised distance, >= 0 (not clipped at 1: the caller applies the support).
  /// @return g, dg/dt and d2g/dt2 in the fields w, dw, d2w.
  WeightDerivatives singular_factor(double t) const {
    const double inv = 1.0 / (t + eps_);
    const double e2 = eps_ * eps_;
    const double g = e2 * inv * inv;
    return {g, -2.0 * g * inv, 6.0 * g * inv * inv};
  }

private:
  double eps_;
};

}  // namespace efg
