#pragma once
/// @file
/// PeriodicMLS<Basis, Weight>: 1D moving-least-squares shape functions over a periodic parameter
/// s in [0, period), e.g. the parameter of a closed contour.
///
/// ~~~
///   Basis   a 1D basis of efg/approx/basis.hpp (Basis::dim == 1), e.g. QuadraticBasis<1>
///   Weight  a weight of efg/approx/weight.hpp, e.g. CubicSpline (C^2: second derivatives exist)
/// ~~~
///
/// The periodic data are represented by their periodic extension: every particle s_I has ghost
/// copies at s_I - period and s_I + period (those whose support reaches into [0, period)) in an
/// ordinary NodeCloud<1>, so the exact MLS derivatives of MLSApproximant apply unchanged. The shape function of particle I is the sum of
/// the shape functions of its copies (the only difference from a plain cloud when a support is
/// wider than half the period, and then still the periodic MLS of the extended data). Supports
/// must not exceed the period, so the two ghost copies are all a point can see.

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include <Eigen/Core>

#include "efg/approx/basis.hpp"
#include "efg/approx/mls.hpp"
#include "efg/approx/node_cloud.hpp"
#include "efg/approx/shape_functions.hpp"
#include "efg/approx/support.hpp"
#include "efg/approx/weight.hpp"
#include "efg/error.hpp"

namespace efg {

/// Support radii by the seed's eq. 14 with the periodic distance: d_I = dmax * (distance from s_I
/// to its k-th nearest other particle, measured around the period). rule.neighbours = 0 means k = 1.
/// @param params particle parameters, finite, within one period, in any order.
/// @param period > 0, the length of the closed curve's parameter range.
/// @param rule dmax and k (rule.shape is ignored: 1D); k must be below the particle count.
/// @return one radius per particle, in the order of params.
inline Eigen::VectorXd periodic_support_radii(const Eigen::VectorXd& params, double period, const SupportRule& rule) {
  const Index n = params.size();
  EFG_REQUIRE(std::isfinite(period) && period > 0, "periodic_support_radii: period = ", period,
              ", expected a finite positive number");
  EFG_REQUIRE(std::isfinite(rule.dmax) && rule.dmax > 0, "periodic_support_radii: dmax = ", rule.dmax,
              ", expected a finite positive number");
  const Index k = rule.neighbours > 0 ? rule.neighbours : 1;
  EFG_REQUIRE(n > k, "periodic_support_radii: ", n, " particles cannot give each particle ", k,
              " neighbours; expected more than ", k, " particles");
  for (Index i = 0; i < n; ++i)
    EFG_REQUIRE(std::isfinite(params[i]), "periodic_support_radii: parameter ", i, " = ", params[i],
                "; expected a finite number");
  // In sorted cyclic order the k nearest others of a particle are among its k predecessors and
  // k successors.
  std::vector<double> sorted(static_cast<std::size_t>(n));
  std::vector<Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Index(0));
  auto wrap = [period](double s) { return s - period * std::floor(s / period); };
  std::sort(order.begin(), order.end(), [&](Index a, Index b) { return wrap(params[a]) < wrap(params[b]); });
  for (Index j = 0; j < n; ++j) sorted[static_cast<std::size_t>(j)] = wrap(params[order[static_cast<std::size_t>(j)]]);
  Eigen::VectorXd radii(n);
  std::vector<double> dist;
  const Index reach = std::min(k, n - 1);
  for (Index j = 0; j < n; ++j) {
    dist.clear();
    for (Index step = 1; step <= reach; ++step) {
      for (Index neighbour : {(j + step) % n, (j - step + n) % n}) {
        const double d = std::abs(sorted[static_cast<std::size_t>(neighbour)] - sorted[static_cast<std::size_t>(j)]);
        dist.push_back(std::min(d, period - d));
      }
    }
    std::nth_element(dist.begin(), dist.begin() + (k - 1), dist.end());
    radii[order[static_cast<std::size_t>(j)]] = rule.dmax * dist[static_cast<std::size_t>(k - 1)];
  }
  return radii;
}

/// Support radii for particles on a curve parameter (ascending params), robust to uneven spacing:
/// d_I = dmax * max(s_{I+k} - s_I, s_I - s_{I-k}), the distance to the k-th neighbour on either
/// side (indices wrap around `period` when it is > 0, and are clamped to the ends otherwise).
/// With dmax > 1 every point between s_i and s_{i+1} is then covered by the 2k particles
/// i-k+1 .. i+k (at least k+1 next to an open end), whatever the spacing; k = ceil((m+1)/2) gives
/// a basis of m terms at least m+1 (m at an open end) covering particles. Unlike eq. 14's k-th
/// nearest neighbour, a dense cluster next to a wide gap cannot leave the gap under-covered.
/// @param params particle parameters, finite and strictly increasing, spanning less than `period`.
/// @param period > 0 for a closed curve, 0 for an open one.
/// @param per_side k >= 1; a closed curve needs more than k particles, an open one at least 2.
/// @param dmax > 1, so that neighbouring supports overlap.
/// @return one radius per particle.
inline Eigen::VectorXd curve_support_radii(const Eigen::VectorXd& params, double period, Index per_side, double dmax) {
  const Index n = params.size();
  EFG_REQUIRE(std::isfinite(dmax) && dmax > 1, "curve_support_radii: dmax = ", dmax,
              ", expected a finite value > 1 (supports must overlap)");
  EFG_REQUIRE(per_side >= 1, "curve_support_radii: per_side = ", per_side, ", expected >= 1");
  EFG_REQUIRE(std::isfinite(period) && period >= 0, "curve_support_radii: period = ", period,
              ", expected > 0 (closed curve) or 0 (open curve)");
  const bool closed = period > 0;
  EFG_REQUIRE(n > (closed ? per_side : 1), "curve_support_radii: ", n, " particle(s), expected more than ",
              closed ? per_side : 1);
  for (Index i = 0; i < n; ++i) {
    EFG_REQUIRE(std::isfinite(params[i]), "curve_support_radii: parameter ", i, " = ", params[i],
                "; expected a finite number");
    EFG_REQUIRE(i == 0 || params[i] > params[i - 1], "curve_support_radii: parameters must increase; s_", i, " = ",
                params[i], " after ", params[i - 1]);
  }
  if (closed)
    EFG_REQUIRE(params[n - 1] - params[0] < period, "curve_support_radii: parameters span ",
                params[n - 1] - params[0], ", expected less than the period ", period);
  // Parameter of particle index j, unwrapped for closed curves (j may lie outside [0, n)).
  auto at = [&](Index j) {
    if (!closed) return params[std::clamp<Index>(j, 0, n - 1)];
    const Index laps = j >= 0 ? j / n : -((-j + n - 1) / n);
    return params[j - laps * n] + static_cast<double>(laps) * period;
  };
  Eigen::VectorXd radii(n);
  for (Index i = 0; i < n; ++i) radii[i] = dmax * std::max(at(i + per_side) - params[i], params[i] - at(i - per_side));
  return radii;
}

/// 1D MLS on a closed curve: particles at parameters s_I in [0, period), each with ghost copies at
/// s_I -/+ period where its support wraps around, so shape functions are periodic in s.
/// Basis is one-dimensional; Basis and Weight as for MLSApproximant.
template <class Basis = QuadraticBasis<1>, class Weight = CubicSpline>
class PeriodicMLS {
  static_assert(Basis::dim == 1, "PeriodicMLS: the basis must be one-dimensional (e.g. QuadraticBasis<1>)");
  using Approximant = MLSApproximant<Basis, Weight>;

public:
  static constexpr int basis_size = Basis::size;
  using Shape = ShapeFunctions<1>;
  using Point = Eigen::Matrix<double, 1, 1>;

  struct Workspace {
    typename Approximant::Workspace mls;
    Shape copies;                 // shape functions of the ghost copies
    std::vector<Index> permutation;
  };

  /// Particles at params[I] (wrapped into [0, period)) with support radii radii[I] <= period.
  /// @param params finite parameters, distinct modulo the period, at least Basis::size of them.
  /// @param period > 0.
  /// @param radii one per particle, 0 < radius <= period (curve_support_radii,
  ///              periodic_support_radii or with_support_rule give them).
  /// @param weight as for MLSApproximant.
  /// @param options as for MLSApproximant.
  /// @throws efg::Error for any of the conditions above.
  PeriodicMLS(const Eigen::VectorXd& params, double period, const Eigen::VectorXd& radii, Weight weight = Weight{},
              MLSOptions options = {})
      : period_(period),
        params_(wrapped(params, period)),
        radii_(radii),
        mls_(ghost_cloud(params_, period, radii, owner_), weight, options) {}

  /// Supports by eq. 14 in the periodic distance (rule.neighbours = 0 means the basis size).
  /// @param params as for the constructor.
  /// @param period > 0.
  /// @param rule dmax and k for periodic_support_radii.
  /// @param weight as for MLSApproximant.
  /// @param options as for MLSApproximant.
  /// @return the approximant.
  static PeriodicMLS with_support_rule(const Eigen::VectorXd& params, double period, SupportRule rule,
                                       Weight weight = Weight{}, MLSOptions options = {}) {
    if (rule.neighbours == 0) rule.neighbours = basis_size;
    return PeriodicMLS(params, period, periodic_support_radii(params, period, rule), weight, options);
  }

  Index size() const { return params_.size(); }
  double period() const { return period_; }
  const Eigen::VectorXd& parameters() const { return params_; }
  double position(Index i) const { return params_[i]; }
  double support_radius(Index i) const { return radii_[i]; }
  /// @return the underlying approximant over the particles and their ghost copies; node c of its
  ///         cloud is a copy of particle owner(c).
  const Approximant& extended() const { return mls_; }
  Index owner(Index c) const { return owner_[static_cast<std::size_t>(c)]; }

  /// @param s any finite parameter.
  /// @return s - period * floor(s / period), in [0, period).
  double wrap(double s) const { return wrap_value(s, period_); }

  /// Shape functions of the particles covering s (any finite s; it is wrapped), with
  /// derivatives up to `order` (0..2) with respect to s. Node indices are particle indices.
  /// @param s curve parameter, finite.
  /// @param order 0, 1 or 2.
  /// @param[out] out the merged shape functions, ascending particle index.
  /// @param ws the calling thread's scratch space.
  void evaluate(double s, int order, Shape& out, Workspace& ws) const {
    EFG_REQUIRE(std::isfinite(s), "PeriodicMLS: evaluation parameter s = ", s, " is not finite");
    Point x;
    x[0] = wrap(s);
    mls_.evaluate(x, order, ws.copies, ws.mls);
    const Index m = ws.copies.size();
    ws.permutation.resize(static_cast<std::size_t>(m));
    std::iota(ws.permutation.begin(), ws.permutation.end(), Index(0));
    const auto particle = [&](Index k) { return owner_[static_cast<std::size_t>(ws.copies.node(k))]; };
    std::sort(ws.permutation.begin(), ws.permutation.end(),
              [&](Index a, Index b) { return particle(a) < particle(b); });
    // Merge the copies of one particle by summing their shape functions.
    Index count = 0;
    for (Index k = 0; k < m; ++k)
      if (k == 0 || particle(ws.permutation[static_cast<std::size_t>(k)]) !=
                        particle(ws.permutation[static_cast<std::size_t>(k - 1)]))
        ++count;
    out.resize(count, order);
    out.set_rcond(ws.copies.rcond());
    Index slot = -1;
    for (Index k = 0; k < m; ++k) {
      const Index c = ws.permutation[static_cast<std::size_t>(k)];
      const bool fresh = k == 0 || particle(c) != particle(ws.permutation[static_cast<std::size_t>(k - 1)]);
      if (fresh) {
        ++slot;
        out.mutable_nodes()[static_cast<std::size_t>(slot)] = particle(c);
        out.value_data()[slot] = 0;
        if (order >= 1) out.gradient_data()[slot] = 0;
        if (order >= 2) out.hessian_data()[slot] = 0;
      }
      out.value_data()[slot] += ws.copies.value(c);
      if (order >= 1) out.gradient_data()[slot] += ws.copies.gradient(c, 0);
      if (order >= 2) out.hessian_data()[slot] += ws.copies.hessian(c, 0, 0);
    }
  }

  /// As evaluate(s, order, out, ws), allocating its own buffers.
  /// @param s curve parameter, finite.
  /// @param order 0, 1 or 2.
  /// @return the shape functions of the particles covering s.
  Shape evaluate(double s, int order = 0) const {
    Shape out;
    Workspace ws;
    evaluate(s, order, out, ws);
    return out;
  }

private:
  static double wrap_value(double s, double period) {
    const double w = s - period * std::floor(s / period);
    return w < period ? w : 0.0;  // guards the rounding of s just below a multiple of the period
  }

  static Eigen::VectorXd wrapped(const Eigen::VectorXd& params, double period) {
    EFG_REQUIRE(std::isfinite(period) && period > 0, "PeriodicMLS: period = ", period,
                ", expected a finite positive number");
    Eigen::VectorXd out(params.size());
    for (Index i = 0; i < params.size(); ++i) {
      EFG_REQUIRE(std::isfinite(params[i]), "PeriodicMLS: parameter of particle ", i, " = ", params[i],
                  "; expected a finite number");
      out[i] = wrap_value(params[i], period);
    }
    // Two particles at the same place (modulo the period) make the moment matrix singular.
    std::vector<double> sorted(out.data(), out.data() + out.size());
    std::sort(sorted.begin(), sorted.end());
    const double tol = 1e-12 * period;
    for (std::size_t j = 0; j + 1 < sorted.size(); ++j)
      EFG_REQUIRE(sorted[j + 1] - sorted[j] > tol, "PeriodicMLS: two particles share the parameter ", sorted[j],
                  " (modulo the period ", period, "); expected distinct parameters");
    if (sorted.size() > 1)
      EFG_REQUIRE(sorted.front() + period - sorted.back() > tol, "PeriodicMLS: particles at ", sorted.front(),
                  " and ", sorted.back(), " coincide modulo the period ", period, "; expected distinct parameters");
    return out;
  }

  static NodeCloud<1> ghost_cloud(const Eigen::VectorXd& params, double period, const Eigen::VectorXd& radii,
                                  std::vector<Index>& owner) {
    const Index n = params.size();
    EFG_REQUIRE(n >= basis_size, "PeriodicMLS: ", n, " particle(s); the basis of ", basis_size,
                " terms needs at least ", basis_size);
    EFG_REQUIRE(radii.size() == n, "PeriodicMLS: ", n, " particles but ", radii.size(),
                " support radii; expected one radius per particle");
    for (Index i = 0; i < n; ++i)
      EFG_REQUIRE(std::isfinite(radii[i]) && radii[i] > 0 && radii[i] <= period, "PeriodicMLS: particle ", i,
                  " has support radius ", radii[i], "; expected 0 < radius <= period = ", period);
    // Each particle, plus its copy at -period (+period) when its support reaches into [0, period)
    // from there.
    std::vector<double> positions, sizes;
    owner.clear();
    for (Index i = 0; i < n; ++i) {
      for (double shift : {0.0, -period, period}) {
        const double x = params[i] + shift;
        if (shift != 0.0 && !(x + radii[i] > 0 && x - radii[i] < period)) continue;
        positions.push_back(x);
        sizes.push_back(radii[i]);
        owner.push_back(i);
      }
    }
    const Index m = static_cast<Index>(positions.size());
    return NodeCloud<1>(Eigen::Map<const Eigen::Matrix<double, 1, Eigen::Dynamic>>(positions.data(), 1, m),
                        Eigen::Map<const Eigen::VectorXd>(sizes.data(), m));
  }

  double period_;
  Eigen::VectorXd params_;
  Eigen::VectorXd radii_;
  std::vector<Index> owner_;  // declared before mls_: filled while mls_ is built
  Approximant mls_;
};

}  // namespace efg
