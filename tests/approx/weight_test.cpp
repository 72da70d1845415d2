// Weight functions: values at the node, compact support, positivity, derivatives against finite
// differences, and continuity at r = 1/2 (cubic spline pieces) and r = 1 exactly as far as each
// weight's `continuity` constant claims (and, where it claims less than C^2, a real jump).
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "approx/clouds.hpp"
#include "efg/approx/weight.hpp"
#include "support/fpe_guard.hpp"
#include "support/type_names.hpp"

namespace {

using efg::WeightDerivatives;

double component(const WeightDerivatives& w, int k) { return k == 0 ? w.w : k == 1 ? w.dw : w.d2w; }

template <class W>
struct WeightCase;
template <>
struct WeightCase<efg::CubicSpline> {
  static efg::CubicSpline make() { return {}; }
  static constexpr double at_zero = 2.0 / 3.0;
};
template <>
struct WeightCase<efg::QuarticSpline> {
  static efg::QuarticSpline make() { return {}; }
  static constexpr double at_zero = 1.0;
};
template <>
struct WeightCase<efg::TruncatedGaussian> {
  static efg::TruncatedGaussian make() { return efg::TruncatedGaussian(0.4); }
  static constexpr double at_zero = 1.0;
};
template <>
struct WeightCase<efg::SingularWeight> {
  // eps = 0.05 keeps the singular factor's features (width sqrt(eps) ~ 0.22) resolvable by the
  // finite differences below; the default eps is covered by the sampling-only checks.
  static efg::SingularWeight make() { return efg::SingularWeight(0.05); }
  static constexpr double at_zero = 1.0;
};

template <class W>
class WeightTest : public ::testing::Test {};
using Weights = ::testing::Types<efg::CubicSpline, efg::QuarticSpline, efg::TruncatedGaussian, efg::SingularWeight>;
TYPED_TEST_SUITE(WeightTest, Weights, efg::test::NamedTypes);

// r sampled densely on [0, 1), including points close to 1 and to 1/2.
std::vector<double> inside_samples() {
  std::vector<double> r;
  for (int i = 0; i < 1000; ++i) r.push_back(i / 1000.0);
  for (double d : {1e-3, 1e-6, 1e-9, 1e-12}) {
    r.push_back(1 - d);
    r.push_back(0.5 - d);
    r.push_back(0.5 + d);
  }
  return r;
}

TYPED_TEST(WeightTest, ValueAtNodeAndFlatThere) {
  // w(0) is the documented constant; dw/dr(0) = 0 exactly (the weight is smooth at the node).
  const auto w = WeightCase<TypeParam>::make()(0.0);
  EXPECT_NEAR(w.w, WeightCase<TypeParam>::at_zero, 1e-15);
  EXPECT_EQ(w.dw, 0.0);
  // The default-constructed weight agrees at the node as well.
  EXPECT_NEAR(TypeParam{}(0.0).w, WeightCase<TypeParam>::at_zero, 1e-15);
}

TYPED_TEST(WeightTest, CompactSupport) {
  // w, dw/dr and d2w/dr2 are exactly zero for r >= 1.
  const auto weight = WeightCase<TypeParam>::make();
  const TypeParam default_weight{};
  for (double r : {1.0, std::nextafter(1.0, 2.0), 1.0 + 1e-12, 1.5, 2.0, 10.0, 1e300,
                   std::numeric_limits<double>::infinity()}) {
    for (const auto& w : {weight(r), default_weight(r)}) {
      EXPECT_EQ(w.w, 0.0) << "r = " << r;
      EXPECT_EQ(w.dw, 0.0) << "r = " << r;
      EXPECT_EQ(w.d2w, 0.0) << "r = " << r;
    }
  }
}

TYPED_TEST(WeightTest, PositiveInside) {
  // w(r) > 0 on [0, 1) and finite derivatives, for the tested and the default parameters.
  const auto weight = WeightCase<TypeParam>::make();
  const TypeParam default_weight{};
  for (double r : inside_samples()) {
    for (const auto& w : {weight(r), default_weight(r)}) {
      EXPECT_GT(w.w, 0.0) << "r = " << r;
      EXPECT_TRUE(std::isfinite(w.dw) && std::isfinite(w.d2w)) << "r = " << r;
    }
  }
}

TYPED_TEST(WeightTest, DerivativesMatchCentralDifferences) {
  // Central differences with step h have error h^2/6 max|f'''| + u max|f| / h. With h = 1e-5
  // and derivatives of these weights bounded by ~1e3 on [0, 1) (the singular one with eps = 0.05
  // is the steepest), both terms are below 1e-7; the tolerance 1e-6 (relative to the size of the
  // derivative, at least 1) keeps a margin of ten. Points within 2h of the break points r = 1/2
  // and r = 1 are skipped: a difference across a break is not a derivative.
  const auto weight = WeightCase<TypeParam>::make();
  const double h = 1e-5;
  for (int i = 1; i < 400; ++i) {
    const double r = i / 400.0;
    if (std::abs(r - 0.5) < 2 * h || std::abs(r - 1.0) < 2 * h) continue;
    const auto w = weight(r), wp = weight(r + h), wm = weight(r - h);
    const double dw_fd = (wp.w - wm.w) / (2 * h);
    const double d2w_fd = (wp.dw - wm.dw) / (2 * h);
    EXPECT_NEAR(w.dw, dw_fd, 1e-6 * std::max(1.0, std::abs(w.dw))) << "r = " << r;
    EXPECT_NEAR(w.d2w, d2w_fd, 1e-6 * std::max(1.0, std::abs(w.d2w))) << "r = " << r;
  }
}

TEST(SingularWeightDefault, DerivativesMatchCentralDifferencesAwayFromNode) {
  // With the default eps = 1e-5 the weight falls like eps^2 / r^4 and its features near r = 0 are
  // sqrt(eps) ~ 3e-3 wide. For r >= 0.05, |w'''| / |w'| <= ~30 / r^2 ~ 1.2e4, so with h = 1e-6
  // the relative truncation error is ~ h^2 * 2e3 < 1e-8; round-off ~ u / h * (w / w') < 1e-9.
  // Tolerance 1e-6 relative.
  const efg::SingularWeight weight;
  const double h = 1e-6;
  for (int i = 1; i < 200; ++i) {
    const double r = 0.05 + 0.95 * i / 200.0;
    if (std::abs(r - 1.0) < 2 * h) continue;
    const auto w = weight(r), wp = weight(r + h), wm = weight(r - h);
    EXPECT_NEAR(w.dw, (wp.w - wm.w) / (2 * h), 1e-6 * std::abs(w.dw)) << "r = " << r;
    // d2w may pass through zero; dw / r is its natural size (same units), so it joins the scale.
    EXPECT_NEAR(w.d2w, (wp.dw - wm.dw) / (2 * h), 1e-6 * (std::abs(w.d2w) + std::abs(w.dw) / r)) << "r = " << r;
  }
  // Interpolating property the MLS relies on: w(0) = 1 and a neighbour at r weighs about
  // eps^2 / r^4 (within the quartic factor q(r) <= 1 and the (1 + eps / r^2)^-2 regularisation).
  for (double r : {0.1, 0.3, 0.6}) {
    const double bound = 1e-10 / std::pow(r, 4);
    EXPECT_LE(weight(r).w, bound) << "r = " << r;
    EXPECT_GE(weight(r).w, 0.5 * efg::QuarticSpline{}(r).w * bound) << "r = " << r;
  }
}

// Jump of derivative k of the weight across r0, measured with one-sided offsets delta.
template <class W>
double jump(const W& weight, double r0, int k, double delta) {
  return std::abs(component(weight(r0 + delta), k) - component(weight(r0 - delta), k));
}

// A derivative is continuous at r0 when its jump across r0 vanishes with the offset: for a
// function with bounded next derivative, shrinking delta from 1e-4 to 1e-6 shrinks the jump by
// at least a factor 100 (we accept 50), down to round-off (1e-12 of the size of that derivative
// nearby). A derivative that jumps keeps a jump that does not shrink (we require at least half).
template <class W>
void expect_continuity(const W& weight, double r0, int continuity, const char* where) {
  for (int k = 0; k <= 2; ++k) {
    const double coarse = jump(weight, r0, k, 1e-4);
    const double fine = jump(weight, r0, k, 1e-6);
    const double size = std::abs(component(weight(r0 - 1e-2), k)) + std::abs(component(weight(r0 - 1e-1), k));
    if (k <= continuity) {
      EXPECT_LE(fine, coarse / 50 + 1e-12 * size)
          << W::name << ": derivative " << k << " should be continuous at " << where << " (C^" << continuity << ")";
    } else {
      EXPECT_GT(fine, 0.5 * coarse) << W::name << ": derivative " << k << " is claimed not continuous at " << where;
      EXPECT_GT(fine, 1e-3 * size) << W::name << ": derivative " << k << " should jump at " << where;
    }
  }
}

TYPED_TEST(WeightTest, ContinuityAtSupportBoundaryAsDeclared) {
  const auto weight = WeightCase<TypeParam>::make();
  expect_continuity(weight, 1.0, TypeParam::continuity, "r = 1");
  // The left limits themselves: a weight of class C^k at r = 1 has w, ..., w^(k) -> 0 there,
  // because it is identically 0 beyond. Bound: |f(1 - d)| <= d * max|f'| with max|f'| <= 1e3.
  for (int k = 0; k <= TypeParam::continuity; ++k)
    EXPECT_LE(std::abs(component(weight(1 - 1e-9), k)), 1e-6) << "derivative " << k;
}

TYPED_TEST(WeightTest, SmoothInside) {
  // Away from r = 1 (and r = 1/2 for the cubic spline) each weight is smooth: no jumps anywhere.
  const auto weight = WeightCase<TypeParam>::make();
  for (double r0 : {0.1, 0.25, 0.4, 0.6, 0.75, 0.9}) expect_continuity(weight, r0, 2, "an interior point");
}

TEST(CubicSpline, PiecesMeetAtHalfWithTwoContinuousDerivatives) {
  // The two polynomial pieces meet at r = 1/2 with w = 1/6, w' = -1, w'' = 4 from both sides.
  const efg::CubicSpline w;
  expect_continuity(w, 0.5, 2, "r = 1/2");
  const auto left = w(0.5), right = w(std::nextafter(0.5, 1.0));
  EXPECT_NEAR(left.w, 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(left.dw, -1.0, 1e-15);
  EXPECT_NEAR(left.d2w, 4.0, 1e-14);
  EXPECT_NEAR(right.w, 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(right.dw, -1.0, 1e-15);
  EXPECT_NEAR(right.d2w, 4.0, 1e-14);
  // The third derivative does jump there (24 on the left, -8 on the right): the spline is
  // exactly C^2, so the check above could fail.
  const double h = 1e-6;
  EXPECT_NEAR((w(0.5 - h).d2w - w(0.5 - 2 * h).d2w) / h, 24.0, 1e-6);
  EXPECT_NEAR((w(0.5 + 2 * h).d2w - w(0.5 + h).d2w) / h, -8.0, 1e-6);
}

TEST(WeightFormulas, MatchTheStandardPolynomials) {
  // Spot values of the documented formulas (exact up to a few ulps).
  const efg::CubicSpline cubic;
  const efg::QuarticSpline quartic;
  for (double r : {0.0, 0.2, 0.45, 0.5, 0.7, 0.95}) {
    const double expected_cubic =
        r <= 0.5 ? 2.0 / 3.0 - 4 * r * r + 4 * r * r * r : 4.0 / 3.0 - 4 * r + 4 * r * r - 4.0 / 3.0 * r * r * r;
    EXPECT_NEAR(cubic(r).w, expected_cubic, 1e-15) << "r = " << r;
    EXPECT_NEAR(quartic(r).w, 1 - 6 * r * r + 8 * r * r * r - 3 * r * r * r * r, 1e-15) << "r = " << r;
  }
  // The truncated Gaussian is exp(-(r/alpha)^2) shifted and scaled to 1 at r = 0 and 0 at r = 1.
  const double alpha = 0.3;
  const efg::TruncatedGaussian gauss(alpha);
  EXPECT_EQ(gauss.alpha(), alpha);
  const double tail = std::exp(-1 / (alpha * alpha));
  for (double r : {0.1, 0.5, 0.9})
    EXPECT_NEAR(gauss(r).w, (std::exp(-r * r / (alpha * alpha)) - tail) / (1 - tail), 1e-15) << "r = " << r;
  // Singular weight = quartic * (eps / (r^2 + eps))^2.
  const efg::SingularWeight singular(1e-3);
  EXPECT_EQ(singular.eps(), 1e-3);
  for (double r : {0.0, 0.01, 0.3, 0.8}) {
    const double g = 1e-3 / (r * r + 1e-3);
    EXPECT_NEAR(singular(r).w, quartic(r).w * g * g, 1e-15) << "r = " << r;
  }
}

TEST(WeightParameters, InvalidParametersAreRejectedWithTheirValue) {
  efg::test::FpeTrapsOff guard;  // NaN parameters on purpose
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EFG_EXPECT_ERROR(efg::TruncatedGaussian(0.0), "alpha = 0", "positive");
  EFG_EXPECT_ERROR(efg::TruncatedGaussian(-0.5), "alpha = -0.5", "positive");
  EFG_EXPECT_ERROR(efg::TruncatedGaussian(nan), "alpha = nan");
  EFG_EXPECT_ERROR(efg::TruncatedGaussian(inf), "alpha = inf");
  EFG_EXPECT_ERROR(efg::SingularWeight(0.0), "eps = 0", "0 < eps < 1");
  EFG_EXPECT_ERROR(efg::SingularWeight(-1e-5), "eps = -1", "0 < eps < 1");
  EFG_EXPECT_ERROR(efg::SingularWeight(1.0), "eps = 1", "0 < eps < 1");
  EFG_EXPECT_ERROR(efg::SingularWeight(nan), "eps = nan");
  // Valid edge values construct.
  EXPECT_NO_THROW(efg::TruncatedGaussian(1e-2));
  EXPECT_NO_THROW(efg::SingularWeight(0.999));
}

}  // namespace
