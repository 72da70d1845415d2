// PeriodicMLS and curve_support_radii (efg/approx/periodic.hpp): 1D MLS over a periodic
// parameter, the building block of the closed EFG snake.
#include <cmath>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "efg/approx/periodic.hpp"
#include "support/fpe_guard.hpp"

namespace {

using efg::Index;
using efg::PeriodicMLS;
using testing::HasSubstr;

using efg::pi;

Eigen::VectorXd uniform_params(Index n, double period) {
  Eigen::VectorXd s(n);
  for (Index i = 0; i < n; ++i) s[i] = period * static_cast<double>(i) / static_cast<double>(n);
  return s;
}

// Sorted, strictly increasing, spacings between 0.3 and 1.7 times the mean (like a contour
// after the particles drifted).
Eigen::VectorXd uneven_params(Index n, double period, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> gap(0.3, 1.7);
  std::vector<double> g(static_cast<std::size_t>(n));
  double total = 0;
  for (double& x : g) total += (x = gap(rng));
  Eigen::VectorXd s(n);
  double acc = 0.1;
  for (Index i = 0; i < n; ++i) {
    s[i] = acc * period / total;
    acc += g[static_cast<std::size_t>(i)];
  }
  return s;
}

PeriodicMLS<> make(const Eigen::VectorXd& s, double period, double dmax = 1.5) {
  return PeriodicMLS<>(s, period, efg::curve_support_radii(s, period, 2, dmax));
}

// Partition of unity and its derivatives hold to rounding for any node set (MLS reproduces the
// constant), including points whose supports wrap around the period.
TEST(PeriodicMLS, PartitionOfUnityAcrossTheWrap) {
  const double period = 7.0;
  for (const Eigen::VectorXd& s : {uniform_params(20, period), uneven_params(23, period, 3)}) {
    const auto mls = make(s, period);
    for (double x = -1.0; x < period + 1.0; x += 0.0371) {
      const auto sh = mls.evaluate(x, 2);
      double sum = 0, d1 = 0, d2 = 0;
      for (Index k = 0; k < sh.size(); ++k) {
        sum += sh.value(k);
        d1 += sh.gradient(k, 0);
        d2 += sh.hessian(k, 0, 0);
      }
      EXPECT_NEAR(sum, 1.0, 1e-12) << "s = " << x;
      EXPECT_NEAR(d1, 0.0, 1e-9) << "s = " << x;
      EXPECT_NEAR(d2, 0.0, 1e-6) << "s = " << x;
    }
  }
}

// The quadratic basis is reproduced in the unwrapped coordinate: with s_I replaced by its copy
// nearest to s, sum phi_I (s_I - s)^j = 0 for j = 1, 2, and the derivatives follow. Exact up to
// rounding because supports are below half the period (one copy per particle).
TEST(PeriodicMLS, ReproducesQuadraticsInTheUnwrappedParameter) {
  const double period = 5.0;
  const Eigen::VectorXd s = uneven_params(30, period, 11);
  const auto mls = make(s, period);
  for (double x = 0.0; x < period; x += 0.0613) {
    const auto sh = mls.evaluate(x, 2);
    double m1 = 0, m2 = 0, dm1 = 0, ddm2 = 0;
    for (Index k = 0; k < sh.size(); ++k) {
      double d = s[sh.node(k)] - x;
      d -= period * std::round(d / period);
      ASSERT_LT(std::abs(d), period / 2);
      m1 += sh.value(k) * d;
      m2 += sh.value(k) * d * d;
      // d/dx sum phi_I(x) (s_I)  = 1  and  d2/dx2 sum phi_I(x) (s_I - c)^2 = 2 for fixed c.
      dm1 += sh.gradient(k, 0) * d;
      ddm2 += sh.hessian(k, 0, 0) * d * d;
    }
    EXPECT_NEAR(m1, 0.0, 1e-12) << x;
    EXPECT_NEAR(m2, 0.0, 1e-12) << x;
    EXPECT_NEAR(dm1, 1.0, 1e-9) << x;
    EXPECT_NEAR(ddm2, 2.0, 1e-7) << x;
  }
}

// Evaluating at s and at s + k * period gives the same shape functions (to rounding of the wrap).
TEST(PeriodicMLS, IsPeriodic) {
  const double period = 3.0;
  const auto mls = make(uneven_params(17, period, 5), period);
  for (double x : {0.0, 0.01, 1.3, 2.99}) {
    const auto a = mls.evaluate(x, 2);
    for (double shift : {-period, period, 4 * period}) {
      const auto b = mls.evaluate(x + shift, 2);
      ASSERT_EQ(a.size(), b.size());
      for (Index k = 0; k < a.size(); ++k) {
        EXPECT_EQ(a.node(k), b.node(k));
        EXPECT_NEAR(a.value(k), b.value(k), 1e-12);
        EXPECT_NEAR(a.hessian(k, 0, 0), b.hessian(k, 0, 0), 1e-8);
      }
    }
  }
}

// Approximating sin(2 pi s / P) from nodal values: MLS with a quadratic basis converges at
// O(h^3) in value (the consistency order + 1), so halving h cuts the error by about 8; we require
// more than 5 to leave room for the pre-asymptotic range.
TEST(PeriodicMLS, ConvergesOnASmoothPeriodicFunction) {
  const double period = 2 * pi;
  double previous = 0;
  for (Index n : {16, 32, 64}) {
    const Eigen::VectorXd s = uniform_params(n, period);
    const auto mls = make(s, period);
    Eigen::VectorXd u(n);
    for (Index i = 0; i < n; ++i) u[i] = std::sin(s[i]);
    double worst = 0;
    for (double x = 0; x < period; x += 0.01) {
      const auto sh = mls.evaluate(x, 0);
      worst = std::max(worst, std::abs(sh.interpolate(u) - std::sin(x)));
    }
    if (previous > 0) {
      EXPECT_GT(previous / worst, 5.0) << "n = " << n;
    }
    previous = worst;
  }
  EXPECT_LT(previous, 1e-3);
}

// A support wider than half the period: a point sees both copies of a particle, whose shape
// functions are summed; partition of unity still holds.
TEST(PeriodicMLS, MergesCopiesOfWideSupports) {
  const double period = 1.0;
  const Eigen::VectorXd s = uniform_params(5, period);
  const PeriodicMLS<> mls(s, period, Eigen::VectorXd::Constant(5, 0.9));
  const auto sh = mls.evaluate(0.3, 1);
  EXPECT_EQ(sh.size(), 5);
  double sum = 0;
  for (Index k = 0; k < sh.size(); ++k) sum += sh.value(k);
  EXPECT_NEAR(sum, 1.0, 1e-12);
}

// curve_support_radii covers every point by at least 2k particles whatever the spacing (dense
// clusters beside wide gaps), which eq. 14's k-th nearest neighbour does not guarantee.
TEST(CurveSupportRadii, CoversUnevenSpacing) {
  const double period = 10.0;
  Eigen::VectorXd s(12);
  s << 0.0, 0.2, 0.4, 0.6, 3.0, 3.1, 3.2, 3.3, 6.5, 6.6, 9.0, 9.1;
  const Eigen::VectorXd radii = efg::curve_support_radii(s, period, 2, 1.2);
  const PeriodicMLS<> mls(s, period, radii);
  for (double x = 0; x < period; x += 0.01) {
    int covering = 0;
    for (Index i = 0; i < s.size(); ++i) {
      double d = std::abs(x - s[i]);
      d = std::min(d, period - d);
      if (d < radii[i]) ++covering;
    }
    EXPECT_GE(covering, 4) << "s = " << x;
    EXPECT_NO_THROW(mls.evaluate(x, 2)) << "s = " << x;
  }
  // Open curve: clamped at the ends, every point still covered by >= k + 1 = 3 particles.
  Eigen::VectorXd open(6);
  open << 0.0, 0.1, 0.2, 4.0, 4.1, 8.0;
  const Eigen::VectorXd r = efg::curve_support_radii(open, 0.0, 2, 1.2);
  for (double x = 0; x <= 8.0; x += 0.01) {
    int covering = 0;
    for (Index i = 0; i < open.size(); ++i)
      if (std::abs(x - open[i]) < r[i]) ++covering;
    EXPECT_GE(covering, 3) << "s = " << x;
  }
}

// Bad input: each a clear efg::Error that names the problem.
TEST(PeriodicMLS, RejectsBadInput) {
  efg::test::FpeTrapsOff guard;
  const Eigen::VectorXd s = uniform_params(8, 1.0);
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const efg::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message([&] { PeriodicMLS<>(s.head(2), 1.0, Eigen::VectorXd::Constant(2, 0.5)); }),
              HasSubstr("needs at least 3"));
  EXPECT_THAT(message([&] { PeriodicMLS<>(s, 1.0, Eigen::VectorXd::Constant(8, 1.5)); }),
              HasSubstr("expected 0 < radius <= period"));
  EXPECT_THAT(message([&] { PeriodicMLS<>(s, 0.0, Eigen::VectorXd::Constant(8, 0.3)); }), HasSubstr("period = 0"));
  Eigen::VectorXd dup = s;
  dup[3] = dup[2] + 1.0;  // same place modulo the period
  EXPECT_THAT(message([&] { PeriodicMLS<>(dup, 1.0, Eigen::VectorXd::Constant(8, 0.3)); }),
              HasSubstr("share the parameter"));
  const auto mls = make(s, 1.0);
  EXPECT_THAT(message([&] { mls.evaluate(std::nan(""), 0); }), HasSubstr("is not finite"));
  EXPECT_THAT(message([&] { efg::curve_support_radii(s, 1.0, 2, 1.0); }), HasSubstr("dmax = 1"));
  Eigen::VectorXd back = s;
  std::swap(back[1], back[2]);
  EXPECT_THAT(message([&] { efg::curve_support_radii(back, 1.0, 2, 1.5); }), HasSubstr("must increase"));
  EXPECT_THAT(message([&] { efg::periodic_support_radii(s.head(2), 1.0, efg::SupportRule{1.5, 3}); }),
              HasSubstr("expected more than 3"));
}

// with_support_rule (eq. 14 in the periodic distance) gives the expected radius on a uniform set:
// the k-th nearest other particle of a uniform set with spacing h lies at ceil(k / 2) h.
TEST(PeriodicMLS, SupportRuleOnUniformSpacing) {
  const double period = 4.0;
  const Eigen::VectorXd s = uniform_params(16, period);
  const auto mls = PeriodicMLS<>::with_support_rule(s, period, efg::SupportRule{1.5, 3});
  for (Index i = 0; i < 16; ++i) EXPECT_NEAR(mls.support_radius(i), 1.5 * 2 * 0.25, 1e-12);
}

}  // namespace
