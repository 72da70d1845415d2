// MLS derivatives: exact first and second derivatives against central differences of phi and of
// the analytic gradients; agreement between derivative orders; and convergence of the gradient
// and Hessian of the MLS fit of a smooth non-polynomial field at the rates the basis order
// predicts.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "approx/clouds.hpp"
#include "efg/efg.hpp"

namespace {

using efg::Index;
using efg::SupportShape;
using efg::test::CloudKind;

template <class B, class W, SupportShape S>
using Config = efg::test::MlsConfig<B, W, S>;

template <class C>
class FiniteDifferences : public ::testing::Test {};

template <class Basis, class Weight>
using Circ = Config<Basis, Weight, SupportShape::circular>;
template <class Basis, class Weight>
using Rect = Config<Basis, Weight, SupportShape::rectangular>;

using DerivativeConfigs = ::testing::Types<
    Circ<efg::LinearBasis<2>, efg::CubicSpline>, Rect<efg::LinearBasis<2>, efg::CubicSpline>,
    Circ<efg::LinearBasis<2>, efg::QuarticSpline>, Rect<efg::LinearBasis<2>, efg::QuarticSpline>,
    Circ<efg::LinearBasis<2>, efg::TruncatedGaussian>, Rect<efg::LinearBasis<2>, efg::TruncatedGaussian>,
    Circ<efg::LinearBasis<2>, efg::SingularWeight>, Rect<efg::LinearBasis<2>, efg::SingularWeight>,
    Circ<efg::QuadraticBasis<2>, efg::CubicSpline>, Rect<efg::QuadraticBasis<2>, efg::CubicSpline>,
    Circ<efg::QuadraticBasis<2>, efg::QuarticSpline>, Rect<efg::QuadraticBasis<2>, efg::QuarticSpline>,
    Circ<efg::QuadraticBasis<2>, efg::TruncatedGaussian>, Rect<efg::QuadraticBasis<2>, efg::TruncatedGaussian>,
    Circ<efg::QuadraticBasis<2>, efg::SingularWeight>, Rect<efg::QuadraticBasis<2>, efg::SingularWeight>,
    Circ<efg::CubicBasis<2>, efg::QuarticSpline>, Circ<efg::QuadraticBasis<1>, efg::CubicSpline>,
    Rect<efg::QuadraticBasis<1>, efg::SingularWeight>, Circ<efg::QuadraticBasis<3>, efg::CubicSpline>,
    Rect<efg::LinearBasis<3>, efg::QuarticSpline>>;

TYPED_TEST_SUITE(FiniteDifferences, DerivativeConfigs, efg::test::MlsConfigNames);

template <int D>
std::map<Index, Index> positions_of(const efg::ShapeFunctions<D>& s) {
  std::map<Index, Index> at;
  for (Index k = 0; k < s.size(); ++k) at[s.node(k)] = k;
  return at;
}

// Central differences with step h = 1e-5 d (d the smallest support size around x) have
// truncation error ~ (h / d)^2 = 1e-10 relative for the smooth weights; the singular weight
// varies on a scale sqrt(eps) d ~ 3e-3 d near nodes: truncation up to (h / 3e-3 d)^2 ~ 1e-5.
// Round-off: phi carries errors up to ~200 u cond(A) (see mls_reproduction_test.cpp), which
// the difference divides by h / d. Tolerance, relative to the largest derivative of that order
// among the covering nodes: 1e-7 (smooth; measured <= 2e-8) or 1e-5 (singular), plus
// 200 u cond(A) d / h with cond(A) = moment_condition(x).
// Points whose stencil changes the covering set (a support boundary within h) are skipped:
// the truncated Gaussian has a slope jump there and a difference across it is no derivative.
TYPED_TEST(FiniteDifferences, GradientsAndHessiansMatchCentralDifferences) {
  using Basis = typename TypeParam::Basis;
  using Weight = typename TypeParam::Weight;
  constexpr int D = Basis::dim;
  const bool singular = std::is_same<Weight, efg::SingularWeight>::value;
  const double base_tolerance = singular ? 1e-5 : 1e-7;
  const int n = D == 1 ? 14 : D == 2 ? 9 : 6;
  const auto cloud = efg::test::make_cloud<D>(CloudKind::jittered, n, 300 + D, Basis::size,
                                              Basis::order >= 3 ? 2.5 : 2.0, TypeParam::shape);
  const efg::MLSApproximant<Basis, Weight> mls(cloud);
  const auto candidates = efg::test::random_points<D>(40, 0.05, 0.95, 301);
  int accepted = 0;
  double worst_gradient = 0, worst_hessian = 0;
  for (Index c = 0; c < candidates.cols() && accepted < 10; ++c) {
    const efg::test::Point<D> x = candidates.col(c);
    const auto s = mls.evaluate(x, 2);
    double d = 1e300;
    for (Index k = 0; k < s.size(); ++k) d = std::min(d, cloud.support_sizes().col(s.node(k)).minCoeff());
    const double h = 1e-5 * d;
    bool same_cover = true;
    std::vector<efg::ShapeFunctions<D>> plus, minus;
    for (int j = 0; j < D; ++j) {
      efg::test::Point<D> xp = x, xm = x;
      xp[j] += h;
      xm[j] -= h;
      plus.push_back(mls.evaluate(xp, 1));
      minus.push_back(mls.evaluate(xm, 1));
      same_cover = same_cover && plus.back().nodes() == s.nodes() && minus.back().nodes() == s.nodes();
    }
    if (!same_cover) continue;
    ++accepted;
    const double tolerance = base_tolerance + 200 * 1.1e-16 * mls.moment_condition(x) * d / h;
    const double max_gradient = s.gradients().cwiseAbs().maxCoeff();
    const double max_hessian = s.hessians().cwiseAbs().maxCoeff();
    for (Index k = 0; k < s.size(); ++k) {
      for (int j = 0; j < D; ++j) {
        const double fd = (plus[static_cast<std::size_t>(j)].value(k) - minus[static_cast<std::size_t>(j)].value(k)) / (2 * h);
        const double e = std::abs(fd - s.gradient(k, j)) / max_gradient;
        worst_gradient = std::max(worst_gradient, e);
        EXPECT_LE(e, tolerance) << "d phi_" << s.node(k) << " / dx" << j << " at point " << c;
        for (int i = 0; i < D; ++i) {
          const double fd2 = (plus[static_cast<std::size_t>(j)].gradient(k, i) -
                              minus[static_cast<std::size_t>(j)].gradient(k, i)) / (2 * h);
          const double e2 = std::abs(fd2 - s.hessian(k, i, j)) / max_hessian;
          worst_hessian = std::max(worst_hessian, e2);
          EXPECT_LE(e2, tolerance) << "d2 phi_" << s.node(k) << " / dx" << i << " dx" << j << " at point " << c;
        }
      }
    }
  }
  EXPECT_GE(accepted, 8) << "too few points away from support boundaries";
  std::printf("worst relative difference: gradient %.2e hessian %.2e (%d points)\n", worst_gradient, worst_hessian,
              accepted);
}

TYPED_TEST(FiniteDifferences, DerivativeOrdersAgree) {
  // Asking for more derivatives does not change the lower ones: same formulas, so equal up to
  // round-off (each order is a separate instantiation the compiler may vectorise differently,
  // so A can differ in its last bits, amplified by cond(A)): 1e-14 + 10 u cond(A) relative.
  using Basis = typename TypeParam::Basis;
  using Weight = typename TypeParam::Weight;
  constexpr int D = Basis::dim;
  const int n = D == 1 ? 14 : D == 2 ? 9 : 6;
  const auto cloud = efg::test::make_cloud<D>(CloudKind::graded, n, 310 + D, Basis::size,
                                              Basis::order >= 3 ? 2.5 : 2.0, TypeParam::shape);
  const efg::MLSApproximant<Basis, Weight> mls(cloud);
  const auto points = efg::test::random_points<D>(10, 0.05, 0.95, 311);
  for (Index c = 0; c < points.cols(); ++c) {
    const efg::test::Point<D> x = points.col(c);
    const auto s0 = mls.evaluate(x, 0), s1 = mls.evaluate(x, 1), s2 = mls.evaluate(x, 2);
    EXPECT_EQ(s0.order(), 0);
    EXPECT_EQ(s1.order(), 1);
    EXPECT_EQ(s2.order(), 2);
    ASSERT_EQ(s0.nodes(), s2.nodes());
    ASSERT_EQ(s1.nodes(), s2.nodes());
    const double vmax = s2.values().cwiseAbs().maxCoeff(), gmax = s2.gradients().cwiseAbs().maxCoeff();
    const double tol = 1e-14 + 10 * 1.1e-16 * mls.moment_condition(x);
    EXPECT_LE((s0.values() - s2.values()).cwiseAbs().maxCoeff(), tol * vmax);
    EXPECT_LE((s1.values() - s2.values()).cwiseAbs().maxCoeff(), tol * vmax);
    EXPECT_LE((s1.gradients() - s2.gradients()).cwiseAbs().maxCoeff(), tol * gmax);
  }
}

// A smooth non-polynomial field and its exact derivatives.
using efg::test::smooth_field;
Eigen::Vector2d field_gradient(const Eigen::Vector2d& x) {
  return {2 * std::cos(2 * x[0] + 1) * std::exp(x[1]), std::sin(2 * x[0] + 1) * std::exp(x[1])};
}
Eigen::Matrix2d field_hessian(const Eigen::Vector2d& x) {
  const double s = std::sin(2 * x[0] + 1), c = std::cos(2 * x[0] + 1), e = std::exp(x[1]);
  Eigen::Matrix2d h;
  h << -4 * s * e, 2 * c * e, 2 * c * e, s * e;
  return h;
}

struct FitErrors {
  double value = 0, gradient = 0, hessian = 0;
};

template <class Basis, class Weight>
FitErrors fit_errors(int n, SupportShape shape) {
  // Jittered n x n cloud on [0, 1]^2; errors are maxima over interior points (boundary layers
  // converge at the same rate but with larger constants).
  const auto cloud = efg::test::make_cloud<2>(CloudKind::jittered, n, 400, Basis::size, 2.0, shape);
  const efg::MLSApproximant<Basis, Weight> mls(cloud);
  Eigen::VectorXd u(cloud.size());
  for (Index i = 0; i < cloud.size(); ++i) u[i] = smooth_field(cloud.position(i));
  const auto points = efg::test::random_points<2>(40, 0.3, 0.7, 401);
  FitErrors e;
  for (Index c = 0; c < points.cols(); ++c) {
    const Eigen::Vector2d x = points.col(c);
    const auto s = mls.evaluate(x, 2);
    const Eigen::VectorXd local = u(s.nodes());
    e.value = std::max(e.value, std::abs(s.values().dot(local) - smooth_field(x)));
    e.gradient = std::max(e.gradient, (s.gradients() * local - field_gradient(x)).cwiseAbs().maxCoeff());
    const Eigen::Vector3d packed = s.hessians() * local;
    const Eigen::Matrix2d hx = field_hessian(x);
    e.hessian = std::max(e.hessian, std::max({std::abs(packed[0] - hx(0, 0)), std::abs(packed[1] - hx(0, 1)),
                                              std::abs(packed[2] - hx(1, 1))}));
  }
  return e;
}

// Least-squares slope of log(error) against log(spacing).
double observed_rate(const std::vector<double>& spacing, const std::vector<double>& error) {
  double mx = 0, my = 0;
  const double m = static_cast<double>(spacing.size());
  for (std::size_t i = 0; i < spacing.size(); ++i) {
    mx += std::log(spacing[i]) / m;
    my += std::log(error[i]) / m;
  }
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < spacing.size(); ++i) {
    sxy += (std::log(spacing[i]) - mx) * (std::log(error[i]) - my);
    sxx += (std::log(spacing[i]) - mx) * (std::log(spacing[i]) - mx);
  }
  return sxy / sxx;
}

template <class Basis, class Weight>
void check_convergence(SupportShape shape, double order) {
  // An MLS fit with a complete basis of order p approximates u to O(h^(p+1)), its gradient to
  // O(h^p) and its Hessian to O(h^(p-1)) (h the node spacing, supports ~ h). Spacings 1/8 ..
  // 1/64 on jittered clouds; the fitted slope of log(error) must reach the predicted rate
  // minus 0.3 (jitter makes single levels noisy), and the error must fall overall.
  std::vector<double> h, ev, eg, eh;
  for (int n : {9, 17, 33, 65}) {
    const FitErrors e = fit_errors<Basis, Weight>(n, shape);
    h.push_back(1.0 / (n - 1));
    ev.push_back(e.value);
    eg.push_back(e.gradient);
    eh.push_back(e.hessian);
  }
  const double rv = observed_rate(h, ev), rg = observed_rate(h, eg), rh = observed_rate(h, eh);
  std::printf("order %d %s: rates value %.2f gradient %.2f Hessian %.2f; finest errors %.2e %.2e %.2e\n",
              Basis::order, efg::to_string(shape), rv, rg, rh, ev.back(), eg.back(), eh.back());
  EXPECT_GE(rv, order + 1 - 0.3);
  EXPECT_GE(rg, order - 0.3);
  EXPECT_LT(eg.back(), eg.front());
  if (order >= 2) {
    EXPECT_GE(rh, order - 1 - 0.3);
    EXPECT_LT(eh.back(), eh.front());
  }
}

TEST(AnalyticField, GradientConvergesLinearBasis) {
  check_convergence<efg::LinearBasis<2>, efg::CubicSpline>(SupportShape::circular, 1);
  check_convergence<efg::LinearBasis<2>, efg::QuarticSpline>(SupportShape::rectangular, 1);
}

TEST(AnalyticField, GradientAndHessianConvergeQuadraticBasis) {
  check_convergence<efg::QuadraticBasis<2>, efg::CubicSpline>(SupportShape::circular, 2);
  check_convergence<efg::QuadraticBasis<2>, efg::QuarticSpline>(SupportShape::rectangular, 2);
}

TEST(AnalyticField, GradientAndHessianConvergeCubicBasis) {
  check_convergence<efg::CubicBasis<2>, efg::QuarticSpline>(SupportShape::circular, 3);
}

}  // namespace
