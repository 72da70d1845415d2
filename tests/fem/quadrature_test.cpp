// Quadrature rules are exact to their stated degree (monomials integrated to round-off) and
// reject bad point counts.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "efg/fem/quadrature.hpp"

namespace {

double factorial(int n) { return n <= 1 ? 1.0 : n * factorial(n - 1); }

// Integral of x^p y^q over the reference triangle: p! q! / (p + q + 2)!.
double triangle_moment(int p, int q) { return factorial(p) * factorial(q) / factorial(p + q + 2); }

double integrate(const efg::fem::QuadratureRule& rule, int p, int q) {
  double sum = 0;
  for (efg::Index k = 0; k < rule.size(); ++k)
    sum += rule.weights[k] * std::pow(rule.points(0, k), p) * std::pow(rule.points(1, k), q);
  return sum;
}

TEST(Quadrature, LineRuleIsExactToDegree2nMinus1) {
  // int_{-1}^{1} x^k = 2 / (k + 1) for even k, 0 for odd k; round-off tolerance.
  for (int n : {1, 2, 3, 4, 7}) {
    const auto rule = efg::fem::line_rule(n);
    ASSERT_EQ(rule.size(), n);
    for (int k = 0; k <= 2 * n - 1; ++k)
      EXPECT_NEAR(integrate(rule, k, 0), k % 2 == 0 ? 2.0 / (k + 1) : 0.0, 1e-14) << "n " << n << " degree " << k;
    // Degree 2n is not integrated exactly: the rule is what it claims, no more.
    EXPECT_GT(std::abs(integrate(rule, 2 * n, 0) - 2.0 / (2 * n + 1)), 1e-6) << "n " << n;
    EXPECT_EQ(rule.points.row(1).norm(), 0.0);
  }
}

TEST(Quadrature, TriangleRulesAreExactToTheirDegree) {
  // Degree-2 rule, degree-4 rule (published to 15 digits, hence 1e-14), collapsed n x n rule
  // to degree 2n - 2 (the Duffy Jacobian 1 - u costs one degree in u).
  auto check = [](const efg::fem::QuadratureRule& rule, int degree, const char* name) {
    for (int p = 0; p <= degree; ++p)
      for (int q = 0; p + q <= degree; ++q)
        EXPECT_NEAR(integrate(rule, p, q), triangle_moment(p, q), 1e-14) << name << " x^" << p << " y^" << q;
  };
  check(efg::fem::triangle_rule_degree2(), 2, "degree-2");
  check(efg::fem::triangle_rule_degree4(), 4, "degree-4");
  for (int n : {1, 3, 5, 8}) check(efg::fem::triangle_rule(n), 2 * n - 2, "collapsed");
  // The degree-2 rule misses a cubic.
  EXPECT_GT(std::abs(integrate(efg::fem::triangle_rule_degree2(), 3, 0) - triangle_moment(3, 0)), 1e-4);
}

TEST(Quadrature, SquareRuleIsTensorGauss) {
  // int over [-1, 1]^2 of x^p y^q = (2/(p+1)) (2/(q+1)) for even p, q.
  const auto rule = efg::fem::square_rule(3);
  ASSERT_EQ(rule.size(), 9);
  for (int p = 0; p <= 5; ++p)
    for (int q = 0; q <= 5; ++q) {
      const double exact = (p % 2 ? 0.0 : 2.0 / (p + 1)) * (q % 2 ? 0.0 : 2.0 / (q + 1));
      EXPECT_NEAR(integrate(rule, p, q), exact, 1e-14) << p << " " << q;
    }
}

TEST(Quadrature, BadPointCountIsNamed) {
  try {
    efg::fem::line_rule(0);
    ADD_FAILURE() << "n = 0 accepted";
  } catch (const efg::Error& e) {
    EXPECT_NE(std::string(e.what()).find("line_rule: n = 0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(efg::fem::triangle_rule(65), efg::Error);
}

}  // namespace
