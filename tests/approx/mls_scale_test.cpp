// Scale and translation invariance: multiplying every coordinate and support size by s (1e-6,
// 1e6) and shifting the whole cloud (coordinates around 1e6, 1e12, ...) leaves phi unchanged
// and scales the derivatives exactly, gradient by 1/s and Hessian by 1/s^2.
//
// Construction. The scaled cloud is X = s x + o, rounded to doubles. The reference cloud is
// recovered from it as x' = (X - o) / s; X - o is exact (Sterbenz, |o| >= 2 s |x|), so the
// only difference between the two inputs is one rounding of the division, a relative error
// u |x| / d ~ 1e-15 in the node offsets x_I - x. Both clouds thus describe the same geometry
// to ~1e-15, and the comparison measures what the library's arithmetic does with magnitudes.
// Tolerance 1e-10 (the figure) on phi, and on s grad phi and s^2 hess phi relative to
// their largest entry; measured differences are <= 4e-13 for the smooth weights. The geometry
// perturbation of ~1e-15 is amplified by up to ~100 cond(A), which for the singular weight
// reaches 1e6..1e8 near nodes, hence 1e-10 + 1e-13 cond(A) (measured 1.4e-10 at worst).
//
// Powers of two: scaling by 2^k is exact in floating point, so then phi and the scaled
// derivatives must agree bit for bit.
#include <algorithm>
#include <cmath>
#include <cstdio>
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
class ScaleInvariance : public ::testing::Test {};

using ScaleConfigs = ::testing::Types<Config<efg::LinearBasis<2>, efg::CubicSpline, SupportShape::circular>,
                                 Config<efg::QuadraticBasis<2>, efg::QuarticSpline, SupportShape::rectangular>,
                                 Config<efg::CubicBasis<2>, efg::TruncatedGaussian, SupportShape::circular>,
                                 Config<efg::QuadraticBasis<2>, efg::SingularWeight, SupportShape::circular>,
                                 Config<efg::QuadraticBasis<1>, efg::CubicSpline, SupportShape::circular>,
                                 Config<efg::LinearBasis<3>, efg::QuarticSpline, SupportShape::rectangular>,
                                 Config<efg::QuadraticBasis<3>, efg::CubicSpline, SupportShape::circular>>;

TYPED_TEST_SUITE(ScaleInvariance, ScaleConfigs, efg::test::MlsConfigNames);

struct Transform {
  double scale, offset;
};

template <class Config>
struct Setup {
  using Basis = typename Config::Basis;
  static constexpr int D = Basis::dim;
  efg::test::Points<D> positions, sizes, points;
};

// A graded cloud on [0, 10]^D with eq. 14 supports, and evaluation points inside.
template <class Config>
Setup<Config> base_setup() {
  using Basis = typename Config::Basis;
  constexpr int D = Basis::dim;
  const int n = D == 1 ? 14 : D == 2 ? 9 : 6;
  Setup<Config> s;
  const auto cloud = efg::test::make_cloud<D>(CloudKind::graded, n, 500 + D, Basis::size,
                                              Basis::order >= 3 ? 2.5 : 2.0, Config::shape);
  s.positions = 10.0 * cloud.positions();
  s.sizes = 10.0 * cloud.support_sizes();
  s.points = efg::test::random_points<D>(12, 0.5, 9.5, 501);
  return s;
}

template <int D>
efg::NodeCloud<D> cloud_of(const efg::test::Points<D>& pos, const efg::test::Points<D>& sizes, SupportShape shape) {
  return efg::NodeCloud<D>(pos, sizes, shape);
}

// phi, s grad phi and s^2 hess phi of the transformed cloud against the reference recovered
// from it (see the construction at the top).
template <class TypeParam>
void expect_transform_invariance(const Setup<TypeParam>& base, const std::vector<Transform>& transforms) {
  using Basis = typename TypeParam::Basis;
  using Weight = typename TypeParam::Weight;
  constexpr int D = Basis::dim;
  for (const Transform t : transforms) {
    SCOPED_TRACE("scale " + std::to_string(t.scale) + " (" + efg::detail::concat(t.scale) + "), offset " +
                 std::to_string(t.offset));
    const efg::test::Points<D> big = (t.scale * base.positions).array() + t.offset;
    const efg::test::Points<D> big_points = (t.scale * base.points).array() + t.offset;
    const efg::test::Points<D> big_sizes = t.scale * base.sizes;
    const efg::test::Points<D> ref = (big.array() - t.offset) / t.scale;
    const efg::test::Points<D> ref_points = (big_points.array() - t.offset) / t.scale;
    const efg::test::Points<D> ref_sizes = big_sizes / t.scale;
    const efg::MLSApproximant<Basis, Weight> scaled(cloud_of<D>(big, big_sizes, TypeParam::shape));
    const efg::MLSApproximant<Basis, Weight> reference(cloud_of<D>(ref, ref_sizes, TypeParam::shape));
    double worst_value = 0, worst_gradient = 0, worst_hessian = 0;
    for (Index c = 0; c < base.points.cols(); ++c) {
      const auto a = scaled.evaluate(big_points.col(c), 2);
      const auto b = reference.evaluate(ref_points.col(c), 2);
      ASSERT_EQ(a.nodes(), b.nodes()) << "point " << c;
      // The moment matrix is conditioned the same at any magnitude (local scaled coordinates).
      const double ka = scaled.moment_condition(big_points.col(c)), kb = reference.moment_condition(ref_points.col(c));
      EXPECT_NEAR(ka, kb, 1e-6 * kb) << "point " << c;
      const double value = (a.values() - b.values()).cwiseAbs().maxCoeff();
      const double gradient =
          (t.scale * a.gradients() - b.gradients()).cwiseAbs().maxCoeff() / b.gradients().cwiseAbs().maxCoeff();
      const double hessian = (t.scale * t.scale * a.hessians() - b.hessians()).cwiseAbs().maxCoeff() /
                             b.hessians().cwiseAbs().maxCoeff();
      const double tolerance = 1e-10 + 1e-13 * kb;
      EXPECT_LE(value, tolerance) << "point " << c << ", cond(A) = " << kb;
      EXPECT_LE(gradient, tolerance) << "point " << c << ", cond(A) = " << kb;
      EXPECT_LE(hessian, tolerance) << "point " << c << ", cond(A) = " << kb;
      worst_value = std::max(worst_value, value);
      worst_gradient = std::max(worst_gradient, gradient);
      worst_hessian = std::max(worst_hessian, hessian);
    }
    std::printf("scale %g offset %g: worst differences value %.1e gradient %.1e Hessian %.1e\n", t.scale, t.offset,
                worst_value, worst_gradient, worst_hessian);
  }
}

TYPED_TEST(ScaleInvariance, ScaledAndShiftedCloudsGiveTheSameShapeFunctions) {
  expect_transform_invariance(base_setup<TypeParam>(), {Transform{1e-6, 0}, Transform{1e6, 0}, Transform{1, 1e6},
                                                        Transform{1e-6, 1.0}, Transform{1e6, 1e12},
                                                        Transform{1e-3, -5e3}});
}

// Extreme scales. The weight derivatives used to form 1 / (rho d) in x: at 1e-160 gradients
// were NaN, below 1e-78 Hessians NaN, above 1e82 Hessians wrong (6.71 against -14.02), all
// with a good rcond and no error. They are now computed in local coordinates x / s and scaled
// at the end, so 1e-140 ... 1e140 meet the same tolerance as 1e-6; clouds whose squared
// distances would leave the double range are refused by NodeCloud.
TYPED_TEST(ScaleInvariance, ExtremeScalesAreExactOrRefused) {
  constexpr int D = TypeParam::Basis::dim;
  const auto base = base_setup<TypeParam>();
  expect_transform_invariance(base, {Transform{1e-140, 0}, Transform{1e-100, 0}, Transform{1e-78, 0},
                                     Transform{1e82, 0}, Transform{1e100, 0}, Transform{1e140, 0}});
  for (double scale : {1e-300, 1e-160}) {
    const efg::test::Points<D> positions = scale * base.positions, sizes = scale * base.sizes;
    try {
      cloud_of<D>(positions, sizes, TypeParam::shape);
      ADD_FAILURE() << "scale " << scale << " accepted";
    } catch (const efg::Error& e) {
      EXPECT_NE(std::string(e.what()).find("expected a size within [1e-150, 1e150]"),
                std::string::npos)
          << e.what();
    }
  }
  for (double scale : {1e160, 1e300}) {
    const efg::test::Points<D> positions = scale * base.positions, sizes = scale * base.sizes;
    try {
      cloud_of<D>(positions, sizes, TypeParam::shape);
      ADD_FAILURE() << "scale " << scale << " accepted";
    } catch (const efg::Error& e) {
      EXPECT_NE(std::string(e.what()).find("expected |coordinate| <= 1e150"), std::string::npos)
          << e.what();
    }
  }
}

TYPED_TEST(ScaleInvariance, PowerOfTwoScalingIsBitwiseExact) {
  using Basis = typename TypeParam::Basis;
  using Weight = typename TypeParam::Weight;
  constexpr int D = Basis::dim;
  const auto base = base_setup<TypeParam>();
  const efg::MLSApproximant<Basis, Weight> reference(cloud_of<D>(base.positions, base.sizes, TypeParam::shape));
  for (int k : {-20, 20}) {
    const double s = std::ldexp(1.0, k);
    const efg::MLSApproximant<Basis, Weight> scaled(cloud_of<D>(s * base.positions, s * base.sizes, TypeParam::shape));
    for (Index c = 0; c < base.points.cols(); ++c) {
      const auto a = scaled.evaluate(s * base.points.col(c), 2);
      const auto b = reference.evaluate(base.points.col(c), 2);
      ASSERT_EQ(a.nodes(), b.nodes());
      EXPECT_EQ(a.values(), b.values()) << "2^" << k << ", point " << c;
      EXPECT_EQ((s * a.gradients()).eval(), b.gradients()) << "2^" << k << ", point " << c;
      EXPECT_EQ((s * s * a.hessians()).eval(), b.hessians()) << "2^" << k << ", point " << c;
    }
  }
}

TEST(ScaleInvarianceOfSupports, SupportRuleScalesWithTheCloud) {
  // make_node_cloud's eq. 14 sizes are distances, so they scale with the cloud: 1e-14 relative.
  const auto pos = efg::test::make_positions<2>(CloudKind::graded, 8, 510);
  for (SupportShape shape : {SupportShape::circular, SupportShape::rectangular}) {
    efg::SupportRule rule;
    rule.neighbours = 6;
    rule.shape = shape;
    const auto a = efg::make_node_cloud<2>(pos, rule);
    for (double s : {1e-6, 1e6}) {
      const auto b = efg::make_node_cloud<2>(s * pos, rule);
      EXPECT_LE((b.support_sizes() / s - a.support_sizes()).cwiseAbs().maxCoeff(),
                1e-14 * a.support_sizes().maxCoeff());
    }
  }
}

}  // namespace
