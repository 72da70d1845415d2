#pragma once
// Node clouds and helpers shared by the approx tests: regular, jittered and strongly graded
// clouds in 1D, 2D and 3D, random evaluation points, monomials with their derivatives, and a
// check for efg::Error messages. Every random choice takes an explicit seed; the generator
// uses no std distribution, so clouds are the same on every standard library.

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "efg/approx/node_cloud.hpp"
#include "efg/approx/support.hpp"
#include "efg/error.hpp"

namespace efg::test {

/// One MLS configuration of a typed test: basis, weight and support shape.
template <class B, class W, SupportShape S>
struct MlsConfig {
  using Basis = B;
  using Weight = W;
  static constexpr SupportShape shape = S;
};

/// Readable gtest names of MlsConfig type parameters: weight_<dim>d_order<k>_<shape>.
class MlsConfigNames {
public:
  template <class C>
  static std::string GetName(int) {
    return std::string(C::Weight::name) + "_" + std::to_string(C::Basis::dim) + "d_order" +
           std::to_string(C::Basis::order) + "_" + efg::to_string(C::shape);
  }
};

/// A smooth non-polynomial field for convergence checks: sin(2x + 1) e^y.
inline double smooth_field(const Eigen::Vector2d& x) { return std::sin(2 * x[0] + 1) * std::exp(x[1]); }

template <int Dim>
using Points = Eigen::Matrix<double, Dim, Eigen::Dynamic>;
template <int Dim>
using Point = Eigen::Matrix<double, Dim, 1>;

/// Uniform numbers in [0, 1) from a seeded 64-bit Mersenne twister (53 random bits each).
class Random {
public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int integer(int lo, int hi) { return lo + static_cast<int>(uniform() * (hi - lo + 1)); }

private:
  std::mt19937_64 engine_;
};

enum class CloudKind { regular, jittered, graded };

inline const char* to_string(CloudKind kind) {
  switch (kind) {
    case CloudKind::regular: return "regular";
    case CloudKind::jittered: return "jittered";
    default: return "graded";
  }
}

/// Tensor grid of n^Dim nodes with per-axis coordinates `ticks`.
template <int Dim>
Points<Dim> tensor_grid(const std::vector<double>& ticks) {
  const Index n = static_cast<Index>(ticks.size());
  Index count = 1;
  for (int d = 0; d < Dim; ++d) count *= n;
  Points<Dim> p(Dim, count);
  for (Index c = 0; c < count; ++c) {
    Index rest = c;
    for (int d = 0; d < Dim; ++d) {
      p(d, c) = ticks[static_cast<std::size_t>(rest % n)];
      rest /= n;
    }
  }
  return p;
}

/// n^Dim nodes in [0, 1]^Dim:
///  regular   spacing h = 1 / (n - 1);
///  jittered  the regular grid with every coordinate moved by up to +-0.3 h;
///  graded    ticks (e^(g t) - 1) / (e^g - 1) with g = 4, so the spacing grows by a factor
///            e^4 ~ 55 across the cloud, then jittered by up to +-0.25 of the local spacing.
template <int Dim>
Points<Dim> make_positions(CloudKind kind, int n, std::uint64_t seed) {
  std::vector<double> ticks(static_cast<std::size_t>(n));
  std::vector<double> local_spacing(ticks.size());
  const double g = 4.0;
  for (int i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / (n - 1);
    if (kind == CloudKind::graded) {
      ticks[static_cast<std::size_t>(i)] = std::expm1(g * t) / std::expm1(g);
      local_spacing[static_cast<std::size_t>(i)] = g * std::exp(g * t) / std::expm1(g) / (n - 1);
    } else {
      ticks[static_cast<std::size_t>(i)] = t;
      local_spacing[static_cast<std::size_t>(i)] = 1.0 / (n - 1);
    }
  }
  Points<Dim> p = tensor_grid<Dim>(ticks);
  if (kind == CloudKind::regular) return p;
  const double jitter = kind == CloudKind::jittered ? 0.3 : 0.25;
  Random rng(seed);
  for (Index c = 0; c < p.cols(); ++c)
    for (int d = 0; d < Dim; ++d) {
      // local spacing at this tick (the tick's index is recovered from the grid layout)
      Index rest = c;
      for (int e = 0; e < d; ++e) rest /= n;
      const double h = local_spacing[static_cast<std::size_t>(rest % n)];
      p(d, c) += rng.uniform(-jitter, jitter) * h;
    }
  return p;
}

/// A cloud with supports by eq. 14 (make_node_cloud).
template <int Dim>
NodeCloud<Dim> make_cloud(CloudKind kind, int n, std::uint64_t seed, Index neighbours, double dmax,
                          SupportShape shape) {
  SupportRule rule;
  rule.dmax = dmax;
  rule.neighbours = neighbours;
  rule.shape = shape;
  return make_node_cloud<Dim>(make_positions<Dim>(kind, n, seed), rule);
}

/// `count` uniform random points in the box [lo, hi]^Dim.
template <int Dim>
Points<Dim> random_points(int count, double lo, double hi, std::uint64_t seed) {
  Random rng(seed);
  Points<Dim> p(Dim, count);
  for (int c = 0; c < count; ++c)
    for (int d = 0; d < Dim; ++d) p(d, c) = rng.uniform(lo, hi);
  return p;
}

/// The monomial x^e (multi-index e) with its gradient and Hessian at x.
template <int Dim>
struct MonomialValue {
  double value = 0;
  Eigen::Matrix<double, Dim, 1> gradient = Eigen::Matrix<double, Dim, 1>::Zero();
  Eigen::Matrix<double, Dim, Dim> hessian = Eigen::Matrix<double, Dim, Dim>::Zero();
};

inline double integer_power(double x, int n) {
  double r = 1;
  for (int i = 0; i < n; ++i) r *= x;
  return r;
}

template <int Dim>
MonomialValue<Dim> monomial(const std::array<int, Dim>& e, const Point<Dim>& x) {
  // d^k/dx^k x^n = n!/(n-k)! x^(n-k), 0 when k > n
  auto derivative = [&](int d, int k) {
    if (k > e[d]) return 0.0;
    double c = 1;
    for (int j = 0; j < k; ++j) c *= e[d] - j;
    return c * integer_power(x[d], e[d] - k);
  };
  MonomialValue<Dim> m;
  m.value = 1;
  for (int d = 0; d < Dim; ++d) m.value *= derivative(d, 0);
  for (int i = 0; i < Dim; ++i) {
    double g = 1;
    for (int d = 0; d < Dim; ++d) g *= derivative(d, d == i ? 1 : 0);
    m.gradient[i] = g;
    for (int j = 0; j < Dim; ++j) {
      double h = 1;
      for (int d = 0; d < Dim; ++d) h *= derivative(d, (d == i ? 1 : 0) + (d == j ? 1 : 0));
      m.hessian(i, j) = h;
    }
  }
  return m;
}

/// Runs `statement`, expects an efg::Error whose message contains every one of `parts`.
template <class Statement>
::testing::AssertionResult throws_error_with(Statement&& statement, const std::vector<std::string>& parts) {
  try {
    statement();
  } catch (const efg::Error& e) {
    const std::string message = e.what();
    for (const auto& part : parts)
      if (message.find(part) == std::string::npos)
        return ::testing::AssertionFailure() << "message \"" << message << "\" does not contain \"" << part << "\"";
    return ::testing::AssertionSuccess() << message;
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "threw a non-efg exception: " << e.what();
  } catch (...) {
    return ::testing::AssertionFailure() << "threw something that is not a std::exception";
  }
  return ::testing::AssertionFailure() << "did not throw";
}

}  // namespace efg::test

/// EXPECT that `statement` throws efg::Error whose message contains each of the given substrings.
#define EFG_EXPECT_ERROR(statement, ...) \
  EXPECT_TRUE(::efg::test::throws_error_with([&] { (void)(statement); }, {__VA_ARGS__}))
