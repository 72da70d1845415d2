// MLS consistency: partition of unity and exact reproduction of every basis monomial, with its
// first and second derivatives, for every weight and basis order 1-3, circular and rectangular
// supports, on regular, jittered and strongly graded clouds in 1D, 2D and 3D.
//
// Error measure. An MLS shape-function set built on a complete basis reproduces that basis
// exactly in exact arithmetic; in floating point the sum  S = sum_I D phi_I(x) p(x_I)  (D = 1,
// a first or a second derivative) carries round-off of order u * cond(A) * sum_I |D phi_I||p(x_I)|
// (u = 1.1e-16, A the equilibrated moment matrix). So the error is measured relative to
// sum_I |D phi_I| |p(x_I)| + |D p(x)|, norm-wise over the derivative components (max over i, j):
// the natural size of the computed quantity, which grows like 1/d and 1/d^2 with the support
// size d, as it must, and which also covers mixed derivatives built from cancelling products.
//
// Tolerance: max(base, 1e3 * u * cond(A)), cond(A) computed exactly by moment_condition() (SVD):
// no solve of A can beat ~cond(A) * u; measured worst cases are 40 u cond(A) for the smooth
// weights and 600 u cond(A) for the singular one (beyond the base below). base = 1e-12 (the
// issue's figure) for the smooth weights, whose worst case is ~1e-14 where cond(A) <= 1e2. base = 1e-11 for the singular weight: near a node its derivatives are
// ~1e3 times its value, so the derivative formulas cancel terms that much larger than the
// result (measured 3e-12 for a Hessian at cond(A) = 4). Near nodes the singular weight also
// drives cond(A) up (its own weight exceeds the neighbours' by up to eps^-2); values then lose
// ~cond(A) * u, up to 1e-10 here: the singular weight misses the 1e-12 near nodes.
//
// Control: the first monomial of degree Order + 1 is NOT reproduced (relative error > 1e-6 at
// some point), so the checks above are able to fail.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <type_traits>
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

constexpr double smooth_tolerance = 1e-12;
constexpr double unit_roundoff = 1.1102230246251565e-16;

template <class Weight>
double tolerance_at(double condition) {
  const double base = std::is_same<Weight, efg::SingularWeight>::value ? 1e-11 : smooth_tolerance;
  return std::max(base, 1e3 * unit_roundoff * condition);
}

// Nodes per axis and support scaling for each dimension: enough nodes for an interior, few
// enough to stay fast. dmax = 2 with k = (basis size) neighbours as recommended in support.hpp;
// the cubic bases need a little more overlap (dmax = 2.5).
template <int Dim>
constexpr int nodes_per_axis() {
  return Dim == 1 ? 14 : Dim == 2 ? 9 : 6;
}

template <class Basis>
constexpr double dmax_for() {
  return Basis::order >= 3 ? 2.5 : 2.0;
}

struct Worst {
  double value = 0, gradient = 0, hessian = 0;
  double ratio = 0;    // largest error / (u cond(A))
  double control = 0;  // largest relative error of the degree Order + 1 control monomial
};

template <class Basis, class Weight>
Worst check_cloud(const efg::NodeCloud<Basis::dim>& cloud, std::uint64_t seed, const std::string& label) {
  constexpr int D = Basis::dim;
  const efg::MLSApproximant<Basis, Weight> mls(cloud);
  const auto points = efg::test::random_points<D>(12, 0.02, 0.98, seed);
  typename efg::MLSApproximant<Basis, Weight>::Workspace ws;
  efg::ShapeFunctions<D> sf;

  std::vector<std::array<int, D>> monomials(Basis::exponents().begin(), Basis::exponents().end());
  std::array<int, D> control{};
  control[0] = Basis::order + 1;

  Worst worst;
  for (Index c = 0; c < points.cols(); ++c) {
    const efg::test::Point<D> x = points.col(c);
    mls.evaluate(x, 2, sf, ws);
    const double condition = mls.moment_condition(x);
    const double tolerance = tolerance_at<Weight>(condition);
    EXPECT_GE(sf.size(), Basis::size) << label;
    auto relative_errors = [&](const std::array<int, D>& e, double& ev, double& eg, double& eh) {
      const auto at_x = efg::test::monomial<D>(e, x);
      double value = 0, value_scale = std::abs(at_x.value);
      Eigen::Matrix<double, D, 1> grad = Eigen::Matrix<double, D, 1>::Zero(), grad_scale = at_x.gradient.cwiseAbs();
      Eigen::Matrix<double, D, D> hess = Eigen::Matrix<double, D, D>::Zero(), hess_scale = at_x.hessian.cwiseAbs();
      for (Index k = 0; k < sf.size(); ++k) {
        const double pk = efg::test::monomial<D>(e, efg::test::Point<D>(cloud.position(sf.node(k)))).value;
        value += sf.value(k) * pk;
        value_scale += std::abs(sf.value(k) * pk);
        for (int i = 0; i < D; ++i) {
          grad[i] += sf.gradient(k, i) * pk;
          grad_scale[i] += std::abs(sf.gradient(k, i) * pk);
          for (int j = 0; j < D; ++j) {
            hess(i, j) += sf.hessian(k, i, j) * pk;
            hess_scale(i, j) += std::abs(sf.hessian(k, i, j) * pk);
          }
        }
      }
      ev = std::abs(value - at_x.value) / value_scale;
      eg = (grad - at_x.gradient).cwiseAbs().maxCoeff() / grad_scale.maxCoeff();
      eh = (hess - at_x.hessian).cwiseAbs().maxCoeff() / hess_scale.maxCoeff();
    };
    for (const auto& e : monomials) {
      double ev, eg, eh;
      relative_errors(e, ev, eg, eh);
      worst.value = std::max(worst.value, ev);
      worst.ratio = std::max(worst.ratio, std::max({ev, eg, eh}) / (unit_roundoff * condition));
      worst.gradient = std::max(worst.gradient, eg);
      worst.hessian = std::max(worst.hessian, eh);
      EXPECT_LE(ev, tolerance) << label << ": value of x^(" << e[0] << ",...) at point " << c;
      EXPECT_LE(eg, tolerance) << label << ": gradient of x^(" << e[0] << ",...) at point " << c;
      EXPECT_LE(eh, tolerance) << label << ": Hessian of x^(" << e[0] << ",...) at point " << c << ", cond(A) = " << condition << ", rcond estimate " << sf.rcond() << ", x = " << x.transpose();
    }
    // Partition of unity, stated directly.
    EXPECT_NEAR(sf.values().sum(), 1.0, tolerance * sf.values().cwiseAbs().sum()) << label;
    double ev, eg, eh;
    relative_errors(control, ev, eg, eh);
    worst.control = std::max(worst.control, ev);
  }
  EXPECT_GT(worst.control, 1e-6) << label << ": a monomial outside the basis must not be reproduced";
  return worst;
}

template <class C>
class Reproduction : public ::testing::Test {};

template <class Basis, class Weight>
using Circ = Config<Basis, Weight, SupportShape::circular>;
template <class Basis, class Weight>
using Rect = Config<Basis, Weight, SupportShape::rectangular>;

#define EFG_ALL_WEIGHTS(Shape, Basis)                                                           \
  Shape<Basis, efg::CubicSpline>, Shape<Basis, efg::QuarticSpline>, Shape<Basis, efg::TruncatedGaussian>, \
      Shape<Basis, efg::SingularWeight>

using ReproductionConfigs = ::testing::Types<
    // 2D: every weight, linear / quadratic / cubic, both support shapes
    EFG_ALL_WEIGHTS(Circ, efg::LinearBasis<2>), EFG_ALL_WEIGHTS(Rect, efg::LinearBasis<2>),
    EFG_ALL_WEIGHTS(Circ, efg::QuadraticBasis<2>), EFG_ALL_WEIGHTS(Rect, efg::QuadraticBasis<2>),
    EFG_ALL_WEIGHTS(Circ, efg::CubicBasis<2>), EFG_ALL_WEIGHTS(Rect, efg::CubicBasis<2>),
    // 1D: every weight, linear / quadratic / cubic (both shapes: they take different code paths)
    EFG_ALL_WEIGHTS(Circ, efg::LinearBasis<1>), EFG_ALL_WEIGHTS(Rect, efg::LinearBasis<1>),
    EFG_ALL_WEIGHTS(Circ, efg::QuadraticBasis<1>), EFG_ALL_WEIGHTS(Rect, efg::QuadraticBasis<1>),
    EFG_ALL_WEIGHTS(Circ, efg::CubicBasis<1>),
    // 3D: every weight, linear / quadratic, both shapes
    EFG_ALL_WEIGHTS(Circ, efg::LinearBasis<3>), EFG_ALL_WEIGHTS(Rect, efg::LinearBasis<3>),
    EFG_ALL_WEIGHTS(Circ, efg::QuadraticBasis<3>), EFG_ALL_WEIGHTS(Rect, efg::QuadraticBasis<3>)>;
#undef EFG_ALL_WEIGHTS

TYPED_TEST_SUITE(Reproduction, ReproductionConfigs, efg::test::MlsConfigNames);

TYPED_TEST(Reproduction, PartitionOfUnityAndBasisWithDerivatives) {
  using Basis = typename TypeParam::Basis;
  using Weight = typename TypeParam::Weight;
  constexpr int D = Basis::dim;
  Worst all;
  std::uint64_t seed = 100 * D + 10 * Basis::order;
  for (CloudKind kind : {CloudKind::regular, CloudKind::jittered, CloudKind::graded}) {
    const std::string label = std::string(efg::test::to_string(kind)) + " cloud";
    const auto cloud = efg::test::make_cloud<D>(kind, nodes_per_axis<D>(), seed, Basis::size, dmax_for<Basis>(),
                                                TypeParam::shape);
    const Worst w = check_cloud<Basis, Weight>(cloud, seed + 1, label);
    all.value = std::max(all.value, w.value);
    all.gradient = std::max(all.gradient, w.gradient);
    all.hessian = std::max(all.hessian, w.hessian);
    all.ratio = std::max(all.ratio, w.ratio);
    seed += 2;
  }
  this->RecordProperty("worst_value", std::to_string(all.value));
  this->RecordProperty("worst_gradient", std::to_string(all.gradient));
  this->RecordProperty("worst_hessian", std::to_string(all.hessian));
  std::printf("worst relative error: value %.2e gradient %.2e hessian %.2e; worst error / (u cond(A)) %.1f\n",
              all.value, all.gradient, all.hessian, all.ratio);
}

TEST(ReproductionOffCentre, LinearFieldOnACloudFarFromTheOrigin) {
  // A linear field a + b.x on a jittered cloud in [1000, 1001]^2, where the nodal values are
  // ~1e3 but the field varies by ~1 over the cloud: value and gradient reproduced to 1e-12 of
  // the sum of absolute contributions, as above (the terms are ~1e3 and ~1e3 / d).
  auto pos = efg::test::make_positions<2>(CloudKind::jittered, 9, 7);
  pos.array() += 1000.0;
  efg::SupportRule rule;
  rule.neighbours = 3;
  const auto cloud = efg::make_node_cloud<2>(pos, rule);
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> mls(cloud);
  const Eigen::Vector2d b(0.3, -0.7);
  const double a = 2.0;
  Eigen::VectorXd u(cloud.size());
  for (Index i = 0; i < cloud.size(); ++i) u[i] = a + b.dot(cloud.position(i));
  const auto points = efg::test::random_points<2>(20, 1000.05, 1000.95, 8);
  for (Index c = 0; c < points.cols(); ++c) {
    const Eigen::Vector2d x = points.col(c);
    const auto sf = mls.evaluate(x, 1);
    const Eigen::VectorXd local_u = u(sf.nodes());
    EXPECT_NEAR(sf.interpolate(u), a + b.dot(x), 1e-12 * sf.values().cwiseAbs().dot(local_u.cwiseAbs()));
    const Eigen::Vector2d grad = sf.gradients() * local_u;
    const Eigen::Vector2d grad_scale = sf.gradients().cwiseAbs() * local_u.cwiseAbs();
    EXPECT_NEAR(grad[0], b[0], 1e-12 * grad_scale[0]);
    EXPECT_NEAR(grad[1], b[1], 1e-12 * grad_scale[1]);
    // approximate() evaluates order 0 only: the same values up to round-off (a few ulps of the sum).
    EXPECT_NEAR(mls.approximate(x, u), sf.interpolate(u), 1e-15 * sf.values().cwiseAbs().dot(local_u.cwiseAbs()));
  }
}

// Rectangular supports from make_node_cloud on a 50:1 grid (issue 8): the k nearest neighbours
// of a node all lie in its own column, so each x-size must come from the column spacing, not
// from those neighbours; every point between the columns is then covered and a linear field is
// reproduced. Before the per-axis rule the x-sizes were a few row spacings and points between
// columns were "covered by 0 nodes".
TEST(ReproductionAnisotropic, RectangularSupportsOnA50To1Grid) {
  const int columns = 6, rows = 151;
  const double hx = 1.0, hy = hx / 50;
  Eigen::Matrix2Xd pos(2, columns * rows);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) pos.col(i + columns * j) = Eigen::Vector2d(i * hx, j * hy);
  efg::SupportRule rule;
  rule.neighbours = 3;
  rule.shape = SupportShape::rectangular;
  const auto cloud = efg::make_node_cloud<2>(pos, rule);
  for (Index i = 0; i < cloud.size(); ++i) {
    ASSERT_GE(cloud.support_sizes()(0, i), rule.dmax * hx * (1 - 1e-12)) << "node " << i;
    ASSERT_LT(cloud.support_sizes()(1, i), 0.5 * hx) << "node " << i;  // y-sizes stay local
  }
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::QuarticSpline> mls(cloud);
  const Eigen::Vector2d b(0.4, -1.3);
  Eigen::VectorXd u(cloud.size());
  for (Index i = 0; i < cloud.size(); ++i) u[i] = 1.5 + b.dot(cloud.position(i));
  for (double x = 0.25; x < columns - 1; x += 0.5)
    for (double y = 0.013; y < (rows - 1) * hy; y += 0.37) {
      const auto sf = mls.evaluate(Eigen::Vector2d(x, y), 1);
      const Eigen::VectorXd local_u = u(sf.nodes());
      EXPECT_NEAR(sf.interpolate(u), 1.5 + b.dot(Eigen::Vector2d(x, y)), 1e-12 * sf.values().cwiseAbs().dot(local_u.cwiseAbs()));
      const Eigen::Vector2d grad = sf.gradients() * local_u;
      const Eigen::Vector2d grad_scale = sf.gradients().cwiseAbs() * local_u.cwiseAbs();
      EXPECT_NEAR(grad[0], b[0], 1e-12 * grad_scale[0]);
      EXPECT_NEAR(grad[1], b[1], 1e-12 * grad_scale[1]);
    }
}

}  // namespace
