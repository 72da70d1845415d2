// Interpolating MLS with the singular weight: u^h(x_I) = u_I at every node, to the accuracy the
// regularisation eps allows; the error falls like eps^2; a regular weight does not interpolate.
// And the conditioning of the singular weight with rectangular supports.
//
// Tolerance. By the partition of unity, u^h(x_I) - u_I = sum_{J != I} phi_J(x_I) (u_J - u_I),
// and phi_J(x_I) = w_J(x_I) p_J . gamma with w_I(x_I) = 1 and, as weight.hpp documents, every
// neighbour weighing w_J(x_I) ~ eps^2 / r_J^4. So the error is bounded by
// C sum_{J != I} w_J(x_I) |u_J - u_I| with C = max |p_J . gamma|, a constant of the geometry.
// The test computes that sum from the weight itself and allows C = 10 (measured: the error is
// at most 1.3 times the sum), plus a round-off floor of 1e-12 max|u|.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "approx/clouds.hpp"
#include "efg/efg.hpp"

namespace {

using efg::Index;
using efg::SupportShape;
using efg::test::CloudKind;

using efg::test::smooth_field;

// w_J(x) for the cloud's support shape, computed directly from the weight function.
template <class Weight>
double weight_of(const efg::NodeCloud<2>& cloud, const Weight& w, Index J, const Eigen::Vector2d& x) {
  const Eigen::Vector2d dx = Eigen::Vector2d(cloud.position(J)) - x;
  if (cloud.shape() == SupportShape::circular) return w(dx.norm() / cloud.support_radius(J)).w;
  // Rectangular: the regular part per axis times one singular factor of t = sum_d r_d^2.
  double product = 1, t = 0;
  for (int d = 0; d < 2; ++d) {
    const double r = std::abs(dx[d]) / cloud.support_sizes()(d, J);
    product *= w.regular_part(r).w;
    t += r * r;
  }
  return product * w.singular_factor(t).w;
}

struct NodalErrors {
  double worst_error = 0, worst_ratio = 0;
};

template <class Basis>
NodalErrors check_nodal_values(CloudKind kind, SupportShape shape, double eps) {
  // dmax = 2.5: every node of the graded cloud must itself be covered by enough supports.
  const auto cloud = efg::test::make_cloud<2>(kind, 9, 600, Basis::size, 2.5, shape);
  const efg::SingularWeight w(eps);
  const efg::MLSApproximant<Basis, efg::SingularWeight> mls(cloud, w);
  Eigen::VectorXd u(cloud.size());
  for (Index i = 0; i < cloud.size(); ++i) u[i] = smooth_field(cloud.position(i));
  const double floor = 1e-12 * u.cwiseAbs().maxCoeff();
  NodalErrors result;
  for (Index I = 0; I < cloud.size(); ++I) {
    const Eigen::Vector2d x = cloud.position(I);
    const auto s = mls.evaluate(x, 0);
    double neighbours = 0;
    for (Index k = 0; k < s.size(); ++k)
      if (s.node(k) != I) neighbours += weight_of(cloud, w, s.node(k), x) * std::abs(u[s.node(k)] - u[I]);
    const double error = std::abs(s.interpolate(u) - u[I]);
    EXPECT_LE(error, 10 * neighbours + floor) << "node " << I << ", eps " << eps << ", " << efg::test::to_string(kind)
                                              << " " << efg::to_string(shape);
    result.worst_error = std::max(result.worst_error, error);
    result.worst_ratio = std::max(result.worst_ratio, error / (neighbours + floor));
  }
  return result;
}

template <class Basis>
void check_all_clouds() {
  for (SupportShape shape : {SupportShape::circular, SupportShape::rectangular})
    for (CloudKind kind : {CloudKind::regular, CloudKind::jittered, CloudKind::graded})
      for (double eps : {1e-3, 1e-5}) {
        const NodalErrors e = check_nodal_values<Basis>(kind, shape, eps);
        std::printf("order %d %s %s eps %g: worst |u^h(x_I) - u_I| %.2e, worst error / bound %.2f\n", Basis::order,
                    efg::test::to_string(kind), efg::to_string(shape), eps, e.worst_error, e.worst_ratio);
      }
}

TEST(InterpolatingMLS, ReproducesNodalValuesLinearBasis) { check_all_clouds<efg::LinearBasis<2>>(); }
TEST(InterpolatingMLS, ReproducesNodalValuesQuadraticBasis) { check_all_clouds<efg::QuadraticBasis<2>>(); }

TEST(InterpolatingMLS, ErrorFallsLikeEpsSquared) {
  // Neighbours weigh ~eps^2 / r^4, so dividing eps by 10 divides the nodal error by ~100
  // (accepted: 50 to 200; the error is 1e-5 .. 1e-7 here, far above round-off).
  for (CloudKind kind : {CloudKind::regular, CloudKind::jittered}) {
    const double coarse = check_nodal_values<efg::LinearBasis<2>>(kind, SupportShape::circular, 1e-3).worst_error;
    const double fine = check_nodal_values<efg::LinearBasis<2>>(kind, SupportShape::circular, 1e-4).worst_error;
    EXPECT_GT(coarse / fine, 50) << efg::test::to_string(kind);
    EXPECT_LT(coarse / fine, 200) << efg::test::to_string(kind);
  }
}

TEST(InterpolatingMLS, RegularWeightDoesNotInterpolate) {
  // Control: with the cubic spline, u^h(x_I) differs from u_I by O(h^2 u'') ~ 1e-3 here.
  const auto cloud = efg::test::make_cloud<2>(CloudKind::jittered, 9, 600, 3, 2.5, SupportShape::circular);
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> mls(cloud);
  Eigen::VectorXd u(cloud.size());
  for (Index i = 0; i < cloud.size(); ++i) u[i] = smooth_field(cloud.position(i));
  double worst = 0;
  for (Index I = 0; I < cloud.size(); ++I) worst = std::max(worst, std::abs(mls.approximate(cloud.position(I), u) - u[I]));
  EXPECT_GT(worst, 1e-4);
}

TEST(InterpolatingMLS, KroneckerDeltaAtNodes) {
  // phi_J(x_I) = delta_IJ up to the neighbours' relative weight: |phi_I(x_I) - 1| and |phi_J(x_I)|
  // are at most 1e3 * max_J w_J(x_I) (|p_J . gamma| measured <= 250 on these clouds) + 1e-12.
  const auto cloud = efg::test::make_cloud<2>(CloudKind::jittered, 9, 601, 6, 2.5, SupportShape::circular);
  const efg::SingularWeight w(1e-5);
  const efg::MLSApproximant<efg::QuadraticBasis<2>, efg::SingularWeight> mls(cloud, w);
  for (Index I = 0; I < cloud.size(); ++I) {
    const Eigen::Vector2d x = cloud.position(I);
    const auto s = mls.evaluate(x, 1);
    double largest_neighbour = 0;
    for (Index k = 0; k < s.size(); ++k)
      if (s.node(k) != I) largest_neighbour = std::max(largest_neighbour, weight_of(cloud, w, s.node(k), x));
    const double tol = 1e3 * largest_neighbour + 1e-12;
    for (Index k = 0; k < s.size(); ++k)
      EXPECT_NEAR(s.value(k), s.node(k) == I ? 1.0 : 0.0, tol) << "phi_" << s.node(k) << "(x_" << I << ")";
    // The neighbour weight is tiny: this is a real interpolation check.
    EXPECT_LT(largest_neighbour, 1e-5);
  }
}

// Largest 1-norm condition number 1 / rcond() of the equilibrated moment matrix over random
// interior points.
template <class Basis>
double worst_condition(CloudKind kind, SupportShape shape, std::uint64_t seed, std::string& failure) {
  const auto cloud = efg::test::make_cloud<2>(kind, 9, seed, Basis::size, 2.5, shape);
  const efg::MLSApproximant<Basis, efg::SingularWeight> mls(cloud);
  const auto points = efg::test::random_points<2>(300, 0.1, 0.9, seed + 1);
  double worst = 0;
  for (Index c = 0; c < points.cols(); ++c) {
    try {
      worst = std::max(worst, 1 / mls.evaluate(points.col(c), 1).rcond());
    } catch (const efg::Error& e) {
      if (failure.empty()) failure = e.what();
    }
  }
  return worst;
}

TEST(SingularWeightConditioning, RectangularSupportsAsWellConditionedAsCircular) {
  // With circular supports the singular weight keeps the condition estimate below 1e6 at
  // interior points of these clouds (measured <= 3e2): near a node the neighbours weigh
  // ~eps^2 / r^4 relative to it, as weight.hpp documents. Rectangular supports should do no
  // worse, and no interior point should be reported singular. But the tensor product
  // w(|dx| / d_x) w(|dy| / d_y) multiplies one singular factor per axis: near a node the
  // neighbours weigh ~eps^4 / (r_x r_y)^4 (~1e-17 with eps = 1e-5), and on the whole lines
  // x = x_I and y = y_I the weight is singular too, where collinear nodes outweigh all others.
  for (CloudKind kind : {CloudKind::jittered, CloudKind::graded}) {
    std::string circular_failure, rectangular_failure;
    const double circular = worst_condition<efg::LinearBasis<2>>(kind, SupportShape::circular, 700, circular_failure);
    const double rectangular =
        worst_condition<efg::LinearBasis<2>>(kind, SupportShape::rectangular, 700, rectangular_failure);
    std::printf("%s cloud, singular weight, linear basis: worst condition estimate circular %.2e, rectangular %.2e\n",
                efg::test::to_string(kind), circular, rectangular);
    EXPECT_LT(circular, 1e6) << efg::test::to_string(kind);
    EXPECT_TRUE(circular_failure.empty()) << circular_failure;
    EXPECT_LT(rectangular, 1e6) << efg::test::to_string(kind);
    EXPECT_TRUE(rectangular_failure.empty()) << rectangular_failure;
  }
}

}  // namespace
