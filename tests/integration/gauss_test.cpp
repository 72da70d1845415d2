// Gauss–Legendre rules: exactness for polynomials up to degree 2n - 1, known values, tensor rules.
#include "efg/integration/gauss.hpp"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "support/fpe_guard.hpp"
#include "support/expect_error.hpp"

namespace {

using efg::test::expect_error;

// Integral of x^k over [-1, 1].
double monomial_integral(int k) { return k % 2 ? 0.0 : 2.0 / (k + 1); }

TEST(Gauss, KnownLowOrderRules) {
  // Textbook values: n = 1 -> {0; 2}; n = 2 -> {+-1/sqrt3; 1}; n = 3 -> {0, +-sqrt(3/5); 8/9, 5/9}.
  const auto r1 = efg::gauss_legendre(1);
  EXPECT_EQ(r1.points[0], 0.0);
  EXPECT_NEAR(r1.weights[0], 2.0, 1e-15);
  const auto r2 = efg::gauss_legendre(2);
  EXPECT_NEAR(r2.points[1], 1 / std::sqrt(3.0), 3e-16);  // within two ulps
  EXPECT_NEAR(r2.points[0], -1 / std::sqrt(3.0), 3e-16);  // within two ulps
  EXPECT_NEAR(r2.weights[0], 1.0, 1e-15);
  const auto r3 = efg::gauss_legendre(3);
  EXPECT_EQ(r3.points[1], 0.0);
  EXPECT_NEAR(r3.points[2], std::sqrt(0.6), 3e-16);  // within two ulps
  EXPECT_NEAR(r3.weights[1], 8.0 / 9.0, 1e-15);
  EXPECT_NEAR(r3.weights[2], 5.0 / 9.0, 1e-15);
}

TEST(Gauss, ExactForPolynomialsUpToDegree2nMinus1) {
  // Every monomial x^k with k <= 2n - 1 is integrated to round-off (a few ulps times the order
  // count, hence 1e-14 absolute on values of order 1); x^(2n) is not (the rule's error term is
  // positive and of a known size, so the failure shows the test can fail).
  for (int n : {1, 2, 3, 4, 5, 8, 13, 20, 32, 50}) {
    const auto rule = efg::gauss_legendre(n);
    ASSERT_EQ(rule.order(), n);
    for (int i = 1; i < n; ++i) EXPECT_LT(rule.points[i - 1], rule.points[i]);  // ascending, distinct
    for (int i = 0; i < n; ++i) {
      EXPECT_GT(rule.weights[i], 0.0);
      EXPECT_NEAR(rule.points[i], -rule.points[n - 1 - i], 1e-15);  // symmetric
    }
    for (int k = 0; k <= 2 * n - 1; ++k) {
      const double q = (rule.weights.array() * rule.points.array().pow(k)).sum();
      EXPECT_NEAR(q, monomial_integral(k), 1e-14) << "n = " << n << ", k = " << k;
    }
    const double q2n = (rule.weights.array() * rule.points.array().pow(2 * n)).sum();
    if (n <= 8) {
      EXPECT_GT(std::abs(q2n - monomial_integral(2 * n)), 1e-6) << "n = " << n;
    }
  }
}

TEST(Gauss, HighOrderRulesStayAccurate) {
  // Orders in the hundreds: weights still sum to 2 and a smooth integrand (cos) is exact to
  // round-off; the largest root stays inside (-1, 1).
  for (int n : {100, 257, 1000}) {
    const auto rule = efg::gauss_legendre(n);
    EXPECT_NEAR(rule.weights.sum(), 2.0, 1e-13) << n;
    EXPECT_LT(rule.points[n - 1], 1.0);
    const double q = (rule.weights.array() * rule.points.array().cos()).sum();
    EXPECT_NEAR(q, 2 * std::sin(1.0), 1e-13) << n;
  }
}

TEST(Gauss, MappedIntervalAndTensorRuleOnARectangle) {
  // 3 points on [2, 5]: exact for x^5 (integral (5^6 - 2^6)/6).
  const auto r = efg::gauss_legendre(3, 2.0, 5.0);
  EXPECT_NEAR((r.weights.array() * r.points.array().pow(5)).sum(), (15625.0 - 64.0) / 6, 1e-10);
  // 4 x 4 on [1, 3] x [-2, 0.5]: exact for x^a y^b with a, b <= 7.
  const Eigen::AlignedBox2d box(Eigen::Vector2d(1, -2), Eigen::Vector2d(3, 0.5));
  const auto q = efg::tensor_gauss_rule(4, box);
  ASSERT_EQ(q.size(), 16);
  for (int a = 0; a <= 7; ++a)
    for (int b = 0; b <= 7; ++b) {
      double sum = 0;
      for (efg::Index k = 0; k < q.size(); ++k)
        sum += q.weights[k] * std::pow(q.points(0, k), a) * std::pow(q.points(1, k), b);
      const double exact =
          (std::pow(3.0, a + 1) - 1) / (a + 1) * (std::pow(0.5, b + 1) - std::pow(-2.0, b + 1)) / (b + 1);
      EXPECT_NEAR(sum, exact, 1e-12 * std::max(1.0, std::abs(exact))) << a << " " << b;
    }
}

TEST(Gauss, CollapsedTriangleRule) {
  // On the reference triangle (0,0), (1,0), (0,1): integral of x^p y^q = p! q! / (p + q + 2)!,
  // reproduced to round-off for p + q <= 2n - 2; all points strictly inside, weights positive.
  auto factorial = [](int k) { return std::tgamma(k + 1.0); };
  for (int n : {1, 2, 3, 4, 6}) {
    const auto q = efg::triangle_gauss_rule(n, {0, 0}, {1, 0}, {0, 1});
    ASSERT_EQ(q.size(), n * n);
    for (efg::Index k = 0; k < q.size(); ++k) {
      EXPECT_GT(q.weights[k], 0.0);
      EXPECT_GT(q.points(0, k), 0.0);
      EXPECT_GT(q.points(1, k), 0.0);
      EXPECT_LT(q.points(0, k) + q.points(1, k), 1.0);
    }
    for (int p = 0; p <= 2 * n - 2; ++p)
      for (int r = 0; p + r <= 2 * n - 2; ++r) {
        double sum = 0;
        for (efg::Index k = 0; k < q.size(); ++k)
          sum += q.weights[k] * std::pow(q.points(0, k), p) * std::pow(q.points(1, k), r);
        EXPECT_NEAR(sum, factorial(p) * factorial(r) / factorial(p + r + 2), 1e-15) << n << " " << p << " " << r;
      }
  }
  // Any vertex order and size: area and centroid of (2,1), (-1,3), (0,-2) (area 6.5).
  const auto q = efg::triangle_gauss_rule(3, {2, 1}, {-1, 3}, {0, -2});
  EXPECT_NEAR(q.weights.sum(), 6.5, 1e-14);
  EXPECT_NEAR((q.points.row(0).transpose().array() * q.weights.array()).sum(), 6.5 * 1.0 / 3, 1e-13);
  EXPECT_NEAR((q.points.row(1).transpose().array() * q.weights.array()).sum(), 6.5 * 2.0 / 3, 1e-13);
  expect_error([] { efg::triangle_gauss_rule(2, {0, 0}, {1, 1}, {2, 2}); }, "degenerate triangle");
}

TEST(Gauss, BadInputIsNamed) {
  efg::test::FpeTrapsOff guard;  // NaN is fed on purpose
  expect_error([] { efg::gauss_legendre(0); }, "order n = 0");
  expect_error([] { efg::gauss_legendre(-3); }, "order n = -3");
  expect_error([] { efg::gauss_legendre(2, 1.0, 1.0); }, "interval [1, 1]");
  expect_error([] { efg::gauss_legendre(2, 0.0, std::nan("")); }, "expected finite");
  const Eigen::AlignedBox2d flat(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0));
  expect_error([&] { efg::tensor_gauss_rule(2, flat); }, "positive extent");
}

}  // namespace
