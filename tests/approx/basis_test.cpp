// Monomial bases: the number of terms, the documented order of terms, that the terms are exactly
// the complete set of monomials of degree <= Order, the index helpers, and eval / eval_gradient
// against direct products of powers.
#include <array>
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "approx/clouds.hpp"
#include "efg/approx/basis.hpp"
#include "support/type_names.hpp"

namespace {

// Sizes binomial(Dim + Order, Dim), checked at compile time.
static_assert(efg::LinearBasis<1>::size == 2 && efg::QuadraticBasis<1>::size == 3 && efg::CubicBasis<1>::size == 4);
static_assert(efg::LinearBasis<2>::size == 3 && efg::QuadraticBasis<2>::size == 6 && efg::CubicBasis<2>::size == 10);
static_assert(efg::LinearBasis<3>::size == 4 && efg::QuadraticBasis<3>::size == 10 && efg::CubicBasis<3>::size == 20);
static_assert(efg::QuadraticBasis<2>::dim == 2 && efg::QuadraticBasis<2>::order == 2);

template <class B>
class BasisTest : public ::testing::Test {};
using Bases = ::testing::Types<efg::Monomial<1, 1>, efg::Monomial<1, 2>, efg::Monomial<1, 3>, efg::Monomial<2, 1>,
                               efg::Monomial<2, 2>, efg::Monomial<2, 3>, efg::Monomial<3, 1>, efg::Monomial<3, 2>,
                               efg::Monomial<3, 3>>;
TYPED_TEST_SUITE(BasisTest, Bases, efg::test::BasisNames);

TYPED_TEST(BasisTest, TermsAreTheCompleteMonomialsOrderedByDegreeThenPowerOfX) {
  using B = TypeParam;
  constexpr int D = B::dim;
  std::set<std::array<int, D>> seen;
  int previous_degree = 0;
  for (int k = 0; k < B::size; ++k) {
    const auto& e = B::exponents()[static_cast<std::size_t>(k)];
    int degree = 0;
    for (int d = 0; d < D; ++d) {
      EXPECT_GE(e[d], 0);
      degree += e[d];
    }
    EXPECT_LE(degree, B::order) << "term " << k;
    EXPECT_GE(degree, previous_degree) << "term " << k << ": terms must be ordered by degree";
    if (k > 0 && degree == previous_degree) {
      // Same degree: decreasing lexicographic order (first the higher power of y_0).
      EXPECT_TRUE(B::exponents()[static_cast<std::size_t>(k - 1)] > e) << "term " << k;
    }
    previous_degree = degree;
    EXPECT_TRUE(seen.insert(e).second) << "term " << k << " repeats an exponent vector";
  }
  // Distinct, of degree <= Order, and binomial(Dim + Order, Dim) of them: the complete space.
  EXPECT_EQ(static_cast<int>(seen.size()), B::size);
  EXPECT_EQ(B::exponents()[0], (std::array<int, D>{}));
}

TYPED_TEST(BasisTest, IndexHelpersPointToTheRightTerms) {
  using B = TypeParam;
  constexpr int D = B::dim;
  for (int i = 0; i < D; ++i) {
    const int k = B::linear_term(i);
    ASSERT_GE(k, 0);
    std::array<int, D> e{};
    e[static_cast<std::size_t>(i)] = 1;
    EXPECT_EQ(B::exponents()[static_cast<std::size_t>(k)], e);
    EXPECT_EQ(k, 1 + i);  // {1, x, y, z, ...}
    for (int j = 0; j < D; ++j) {
      const int q = B::quadratic_term(i, j);
      EXPECT_EQ(q, B::quadratic_term(j, i));
      if (B::order < 2) {
        EXPECT_EQ(q, -1);
        continue;
      }
      ASSERT_GE(q, 0);
      std::array<int, D> f{};
      f[static_cast<std::size_t>(i)] += 1;
      f[static_cast<std::size_t>(j)] += 1;
      EXPECT_EQ(B::exponents()[static_cast<std::size_t>(q)], f);
    }
  }
}

TYPED_TEST(BasisTest, EvalAndGradientMatchProductsOfPowers) {
  // eval is a product of at most Order powers of numbers in [-1.5, 1.5]: exact to a few ulps,
  // so 1e-14 relative (values up to 1.5^3) is generous and still catches any wrong exponent.
  using B = TypeParam;
  constexpr int D = B::dim;
  const auto ys = efg::test::random_points<D>(20, -1.5, 1.5, 7);
  for (Eigen::Index c = 0; c < ys.cols(); ++c) {
    const typename B::Point y = ys.col(c);
    typename B::Vector p;
    B::eval(y, p);
    Eigen::Matrix<double, B::size, D> g;
    B::eval_gradient(y, g);
    for (int k = 0; k < B::size; ++k) {
      const auto m = efg::test::monomial<D>(B::exponents()[static_cast<std::size_t>(k)], y);
      EXPECT_NEAR(p[k], m.value, 1e-14 * (1 + std::abs(m.value))) << "term " << k;
      for (int i = 0; i < D; ++i)
        EXPECT_NEAR(g(k, i), m.gradient[i], 1e-14 * (1 + std::abs(m.gradient[i]))) << "term " << k << " d/dy" << i;
    }
  }
  // At the origin p = e_0 exactly: MLS relies on p(0) = (1, 0, ..., 0) in local coordinates.
  typename B::Vector p0;
  B::eval(B::Point::Zero(), p0);
  EXPECT_EQ(p0, B::Vector::Unit(0));
}

TEST(Basis, DocumentedOrderIn2D) {
  // {1, x, y, x^2, xy, y^2, x^3, x^2 y, x y^2, y^3} as in the seed's eqs. 11-12.
  const std::array<std::array<int, 2>, 10> expected{
      {{0, 0}, {1, 0}, {0, 1}, {2, 0}, {1, 1}, {0, 2}, {3, 0}, {2, 1}, {1, 2}, {0, 3}}};
  for (std::size_t k = 0; k < expected.size(); ++k) EXPECT_EQ(efg::CubicBasis<2>::exponents()[k], expected[k]);
  efg::QuadraticBasis<2>::Vector p;
  efg::QuadraticBasis<2>::eval(efg::QuadraticBasis<2>::Point(2.0, 3.0), p);
  EXPECT_EQ(p, (efg::QuadraticBasis<2>::Vector() << 1, 2, 3, 4, 6, 9).finished());
}

}  // namespace
