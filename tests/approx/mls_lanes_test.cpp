// The batch kernel (evaluate_batch, orders 0 and 1, several points in SIMD lanes) against the
// scalar kernel (evaluate / evaluate_nodes, point by point): the same nodes, values, gradients
// and rconds to 1e-14 relative to the largest |phi| and |grad phi| of each point, for groups
// whose points have different covering counts and a point count that is not a multiple of the
// lane count; errors of the scalar kernel from inside a group; and the estimated rcond
// (RcondMethod::estimate) against the exact one, including degenerate covers.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "approx/clouds.hpp"
#include "efg/efg.hpp"

namespace {
namespace lanes_test {

using efg::Index;
using efg::SupportShape;
using efg::test::CloudKind;

// Largest difference between batch and scalar, relative to the point's largest |phi| (values)
// or |grad phi| (gradients); rconds relative to themselves.
struct Difference {
  double values = 0, gradients = 0, rconds = 0;
};

template <class MLS>
efg::ShapeFunctions<MLS::dim> scalar_at(const MLS& mls, const typename MLS::Points& points, Index p, int order,
                                        const std::vector<std::vector<Index>>* lists) {
  if (!lists) return mls.evaluate(points.col(p), order);
  typename MLS::Workspace ws;
  efg::ShapeFunctions<MLS::dim> out;
  mls.evaluate_nodes(points.col(p), (*lists)[static_cast<std::size_t>(p)], order, out, ws);
  return out;
}

template <class MLS>
Difference batch_against_scalar(const MLS& mls, const typename MLS::Points& points, int order,
                                const std::vector<std::vector<Index>>* lists = nullptr) {
  constexpr int D = MLS::dim;
  const auto table = lists ? mls.evaluate_batch(points, *lists, order) : mls.evaluate_batch(points, order);
  Difference diff;
  EXPECT_EQ(table.point_count(), points.cols());
  if (table.point_count() != points.cols()) return diff;
  for (Index p = 0; p < points.cols(); ++p) {
    const auto s = scalar_at(mls, points, p, order, lists);
    EXPECT_EQ(table.end(p) - table.begin(p), s.size()) << "point " << p;
    if (table.end(p) - table.begin(p) != s.size()) continue;
    double phi_scale = 0, grad_scale = 0;
    for (Index k = 0; k < s.size(); ++k) {
      phi_scale = std::max(phi_scale, std::abs(s.value(k)));
      for (int i = 0; i < D && order >= 1; ++i) grad_scale = std::max(grad_scale, std::abs(s.gradient(k, i)));
    }
    for (Index k = 0; k < s.size(); ++k) {
      const Index e = table.begin(p) + k;
      EXPECT_EQ(table.node(e), s.node(k)) << "point " << p << ", entry " << k;
      diff.values = std::max(diff.values, std::abs(table.value(e) - s.value(k)) / phi_scale);
      for (int i = 0; i < D && order >= 1; ++i)
        diff.gradients = std::max(diff.gradients, std::abs(table.gradient(e, i) - s.gradient(k, i)) / grad_scale);
    }
    const double rcond = table.rconds[static_cast<std::size_t>(p)];
    diff.rconds = std::max(diff.rconds, std::abs(rcond - s.rcond()) / s.rcond());
  }
  EXPECT_LE(diff.values, 1e-14);
  EXPECT_LE(diff.gradients, 1e-14);
  EXPECT_LE(diff.rconds, 1e-14);
  return diff;
}

// True when some group of `lanes` consecutive points mixes covering counts (so that the test
// exercises the padding of shorter lists).
template <class MLS>
bool groups_mix_covering_counts(const MLS& mls, const typename MLS::Points& points, int lanes) {
  for (Index first = 0; first + lanes <= points.cols(); first += lanes) {
    std::size_t low = std::numeric_limits<std::size_t>::max(), high = 0;
    for (Index p = first; p < first + lanes; ++p) {
      const std::size_t n = mls.cloud().covering(points.col(p)).size();
      low = std::min(low, n);
      high = std::max(high, n);
    }
    if (low != high) return true;
  }
  return false;
}

// The vector widths the batch kernel can run with on this machine: the AVX2 one (when built
// and the CPU has it) and the baseline one, which an AVX2 CPU would otherwise never test.
std::vector<bool> batch_widths() {
#if EFG_MLS_AVX2
  return {true, false};
#else
  return {false};
#endif
}

// Selects the baseline or the AVX2 batch kernel for a scope.
class BatchWidth {
public:
  explicit BatchWidth([[maybe_unused]] bool wide) {
#if EFG_MLS_AVX2
    efg::detail::mls_batch_allow_wide = wide;
#endif
  }
  ~BatchWidth() {
#if EFG_MLS_AVX2
    efg::detail::mls_batch_allow_wide = true;
#endif
  }
  BatchWidth(const BatchWidth&) = delete;
  BatchWidth& operator=(const BatchWidth&) = delete;
};

template <class MLS>
void expect_batch_equals_scalar(const MLS& mls, const typename MLS::Points& points) {
  ASSERT_NE(points.cols() % 4, 0) << "the point count should not be a multiple of the lane count";
  EXPECT_TRUE(groups_mix_covering_counts(mls, points, 4));
  for (const bool wide : batch_widths()) {
    const BatchWidth width(wide);
    for (int order : {0, 1}) {
      SCOPED_TRACE("order " + std::to_string(order) + (wide ? ", AVX2" : ", baseline"));
      const Difference d = batch_against_scalar(mls, points, order);
      testing::Test::RecordProperty("max_relative_difference_order" + std::to_string(order) + (wide ? "_avx2" : ""),
                                    efg::detail::concat(std::max(d.values, d.gradients)));
    }
  }
}

TEST(BatchKernel, EqualsScalarKernel2DLinearAndQuadratic) {
  for (SupportShape shape : {SupportShape::circular, SupportShape::rectangular}) {
    SCOPED_TRACE(efg::to_string(shape));
    const auto cloud = efg::test::make_cloud<2>(CloudKind::graded, 14, 900, 6, 2.0, shape);
    const auto points = efg::test::random_points<2>(103, 0.02, 0.98, 901);
    const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> linear(cloud);
    const efg::MLSApproximant<efg::QuadraticBasis<2>, efg::CubicSpline> quadratic(cloud);
    expect_batch_equals_scalar(linear, points);
    expect_batch_equals_scalar(quadratic, points);
  }
}

TEST(BatchKernel, EqualsScalarKernel1DAnd3DAndAnotherWeight) {
  const auto cloud1 = efg::test::make_cloud<1>(CloudKind::graded, 40, 910, 3, 2.0, SupportShape::circular);
  const efg::MLSApproximant<efg::LinearBasis<1>, efg::CubicSpline> line(cloud1);
  expect_batch_equals_scalar(line, efg::test::random_points<1>(57, 0.02, 0.98, 911));
  // The quartic spline takes the lane-by-lane path of a weight without a lane version.
  const auto cloud3 = efg::test::make_cloud<3>(CloudKind::jittered, 6, 912, 5, 2.0, SupportShape::circular);
  const efg::MLSApproximant<efg::LinearBasis<3>, efg::QuarticSpline> box(cloud3);
  expect_batch_equals_scalar(box, efg::test::random_points<3>(21, 0.05, 0.95, 913));
}

TEST(BatchKernel, CoveringListsGivenEqualEvaluateNodes) {
  const auto cloud = efg::test::make_cloud<2>(CloudKind::jittered, 10, 920, 6, 2.0, SupportShape::circular);
  const efg::MLSApproximant<efg::QuadraticBasis<2>, efg::CubicSpline> mls(cloud);
  const auto points = efg::test::random_points<2>(30, 0.05, 0.95, 921);
  std::vector<std::vector<Index>> lists(30);
  for (Index p = 0; p < 30; ++p) {
    auto& list = lists[static_cast<std::size_t>(p)];
    list = cloud.covering(points.col(p));
    // Every third point also lists nodes that do not cover it (documented to contribute zero).
    if (p % 3 == 0)
      for (Index extra : {Index(0), cloud.size() - 1})
        if (std::find(list.begin(), list.end(), extra) == list.end()) list.push_back(extra);
  }
  for (const bool wide : batch_widths()) {
    const BatchWidth width(wide);
    for (int order : {0, 1}) {
      SCOPED_TRACE("order " + std::to_string(order) + (wide ? ", AVX2" : ", baseline"));
      batch_against_scalar(mls, points, order, &lists);
    }
  }
  EFG_EXPECT_ERROR(mls.evaluate_batch(points, std::vector<std::vector<Index>>(29), 1), "29 node lists for 30 points");
  auto bad = lists;
  bad[5].back() = cloud.size();
  EFG_EXPECT_ERROR(mls.evaluate_batch(points, bad, 1), "node index " + std::to_string(cloud.size()), "out of range");
  bad = lists;
  bad[6].resize(2);
  EFG_EXPECT_ERROR(mls.evaluate_batch(points, bad, 0), "covered by 2 node", "at least 6");
}

TEST(BatchKernel, ErrorsOfAPointInsideAGroupNameIt) {
  const auto cloud = efg::test::make_cloud<2>(CloudKind::regular, 8, 0, 3, 2.0, SupportShape::circular);
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> mls(cloud);
  efg::test::Points<2> points = efg::test::random_points<2>(7, 0.1, 0.9, 930);
  points.col(5) << 10.0, -3.0;  // in the second, partial group
  for (int order : {0, 1}) EFG_EXPECT_ERROR(mls.evaluate_batch(points, order), "(10, -3)", "covered by 0 node");
  // Collinear nodes: every group's moment matrices are singular.
  efg::test::Points<2> line(2, 10);
  for (int i = 0; i < 10; ++i) line.col(i) << 0.1 * i, 0.1 * i;
  const efg::NodeCloud<2> on_line(line, Eigen::VectorXd::Constant(10, 0.5));
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> degenerate(on_line);
  efg::test::Points<2> near_line(2, 5);
  near_line << 0.25, 0.3, 0.5, 0.6, 0.2, 0.25, 0.3, 0.5, 0.6, 0.25;
  EFG_EXPECT_ERROR(degenerate.evaluate_batch(near_line, 1), "(0.25, 0.25)", "singular", "collinear");
}

TEST(RcondEstimate, NeverBelowTheExactValueAndClose) {
  const auto cloud = efg::test::make_cloud<2>(CloudKind::graded, 14, 940, 6, 2.0, SupportShape::circular);
  efg::MLSOptions estimate;
  estimate.rcond = efg::RcondMethod::estimate;
  const efg::MLSApproximant<efg::QuadraticBasis<2>, efg::CubicSpline> exact_mls(cloud);
  const efg::MLSApproximant<efg::QuadraticBasis<2>, efg::CubicSpline> estimate_mls(cloud, {}, estimate);
  const auto points = efg::test::random_points<2>(200, 0.02, 0.98, 941);
  const auto exact_table = exact_mls.evaluate_batch(points, 1);
  const auto estimate_table = estimate_mls.evaluate_batch(points, 1);
  double worst = 1;
  for (std::size_t p = 0; p < exact_table.rconds.size(); ++p) {
    const double ratio = estimate_table.rconds[p] / exact_table.rconds[p];
    EXPECT_GE(ratio, 1 - 1e-12) << "point " << p;  // |S^{-1} b| / |b| <= |S^{-1}|
    worst = std::max(worst, ratio);
  }
  EXPECT_LE(worst, 10.0);  // measured 2.9 on this cloud
  testing::Test::RecordProperty("worst_estimate_over_exact", efg::detail::concat(worst));
  // Only the guard differs: the shape functions are the same.
  EXPECT_EQ(exact_table.values, estimate_table.values);
  EXPECT_EQ(exact_table.gradients, estimate_table.gradients);
  // The scalar kernel reports the same estimate.
  EXPECT_EQ(estimate_mls.evaluate(points.col(7), 1).rcond(), estimate_table.rconds[7]);
}

TEST(RcondEstimate, RejectsDegenerateCovers) {
  efg::MLSOptions estimate;
  estimate.rcond = efg::RcondMethod::estimate;
  // Exactly collinear nodes, and nodes 1e-9 off the line (the exact rcond is about 1e-17).
  for (double offset : {0.0, 1e-9}) {
    SCOPED_TRACE("offset " + std::to_string(offset));
    efg::test::Points<2> line(2, 10);
    for (int i = 0; i < 10; ++i) line.col(i) << 0.1 * i, 0.1 * i + (i % 2 ? offset : -offset);
    const efg::NodeCloud<2> cloud(line, Eigen::VectorXd::Constant(10, 0.5));
    const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> mls(cloud, {}, estimate);
    const Eigen::Vector2d x(0.375, 0.5);
    for (int order : {0, 1, 2}) EFG_EXPECT_ERROR(mls.evaluate(x, order), "(0.375, 0.5)", "singular", "reciprocal condition number");
    EFG_EXPECT_ERROR(mls.evaluate_batch(efg::test::Points<2>(x), 1), "(0.375, 0.5)", "singular");
  }
  const auto cloud = efg::test::make_cloud<2>(CloudKind::regular, 5, 0, 3, 2.0, SupportShape::circular);
  efg::MLSOptions invalid;
  invalid.rcond = static_cast<efg::RcondMethod>(7);
  EFG_EXPECT_ERROR((efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline>(cloud, {}, invalid)), "rcond method 7",
                   "RcondMethod::exact or RcondMethod::estimate");
}

}  // namespace lanes_test
}  // namespace
