// Bad input: each case raises efg::Error whose message names the offending value and what was
// expected (checked by substrings), never a crash, a NaN or undefined behaviour.
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "approx/clouds.hpp"
#include "efg/efg.hpp"
#include "support/fpe_guard.hpp"

namespace {

using efg::Index;
using efg::SupportShape;
using Points2 = efg::test::Points<2>;

const double nan = std::numeric_limits<double>::quiet_NaN();
const double inf = std::numeric_limits<double>::infinity();

Points2 grid(int n) { return efg::test::make_positions<2>(efg::test::CloudKind::regular, n, 0); }

efg::NodeCloud<2> good_cloud() {
  efg::SupportRule rule;
  rule.neighbours = 6;
  return efg::make_node_cloud<2>(grid(6), rule);
}

TEST(BadInput, NonFiniteCoordinates) {
  efg::test::FpeTrapsOff guard;  // NaN and inf on purpose
  for (double bad : {nan, inf, -inf}) {
    Points2 p = grid(4);
    p(1, 5) = bad;
    const Eigen::VectorXd r = Eigen::VectorXd::Constant(p.cols(), 0.5);
    EFG_EXPECT_ERROR(efg::NodeCloud<2>(p, r), "node 5", "coordinate 1", "finite");
    EFG_EXPECT_ERROR(efg::NodeCloud<2>(p, Points2::Constant(2, p.cols(), 0.5), SupportShape::rectangular), "node 5",
                     "coordinate 1", "finite");
    efg::SupportRule rule;
    rule.neighbours = 3;
    EFG_EXPECT_ERROR(efg::make_node_cloud<2>(p, rule), "node 5", "coordinate 1", "finite");
  }
}

TEST(BadInput, DuplicateNodes) {
  Points2 p = grid(4);
  p.col(9) = p.col(2);
  EFG_EXPECT_ERROR(efg::NodeCloud<2>(p, Eigen::VectorXd::Constant(p.cols(), 0.5)), "nodes 2 and 9", "coincide",
                   "distinct");
  efg::SupportRule rule;
  rule.neighbours = 3;
  EFG_EXPECT_ERROR(efg::make_node_cloud<2>(p, rule), "nodes 2 and 9", "coincide");
  // Nearly coincident (1e-14 of the support) counts as a duplicate too.
  p.col(9) = p.col(2) + Eigen::Vector2d(1e-15, 0);
  EFG_EXPECT_ERROR(efg::NodeCloud<2>(p, Eigen::VectorXd::Constant(p.cols(), 0.5)), "coincide");
  // Distinct nodes under supports 1e13 times the spacing used to be reported as coinciding "at
  // distance 0.33"; the message now says why they count as one.
  EFG_EXPECT_ERROR(efg::NodeCloud<2>(grid(4), Eigen::VectorXd::Constant(16, 1e13)), "apart, below 1e-12 of node",
                   "support radius 10000000000000", "smaller supports");
}

TEST(BadInput, SupportSizes) {
  efg::test::FpeTrapsOff guard;
  const Points2 p = grid(4);
  for (double bad : {0.0, -0.3, nan, inf}) {
    Eigen::VectorXd r = Eigen::VectorXd::Constant(p.cols(), 0.5);
    r[7] = bad;
    EFG_EXPECT_ERROR(efg::NodeCloud<2>(p, r), "node 7", "support size", "finite positive");
    Points2 h = Points2::Constant(2, p.cols(), 0.5);
    h(1, 7) = bad;
    EFG_EXPECT_ERROR(efg::NodeCloud<2>(p, h, SupportShape::rectangular), "node 7", "support size", "axis 1");
  }
  // Circular supports given per axis must be equal.
  Points2 h = Points2::Constant(2, p.cols(), 0.5);
  h(1, 3) = 0.6;
  EFG_EXPECT_ERROR(efg::NodeCloud<2>(p, h, SupportShape::circular), "node 3", "unequal sizes");
}

TEST(BadInput, EmptyCloud) {
  EFG_EXPECT_ERROR(efg::NodeCloud<2>(Points2(2, 0), Eigen::VectorXd(0)), "empty");
  EFG_EXPECT_ERROR(efg::NodeCloud<2>(Points2(2, 0), Points2(2, 0), SupportShape::rectangular), "empty");
  using MLS = efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline>;
  EFG_EXPECT_ERROR(MLS(efg::NodeCloud<2>()), "empty");
  efg::SupportRule rule;
  rule.neighbours = 3;
  EFG_EXPECT_ERROR(efg::make_node_cloud<2>(Points2(2, 0), rule), "0 nodes", "neighbours");
}

TEST(BadInput, MismatchedSizes) {
  const Points2 p = grid(4);  // 16 nodes
  EFG_EXPECT_ERROR(efg::NodeCloud<2>(p, Eigen::VectorXd::Constant(15, 0.5)), "16 node positions", "15 support radii");
  EFG_EXPECT_ERROR(efg::NodeCloud<2>(p, Points2::Constant(2, 17, 0.5), SupportShape::rectangular),
                   "16 node positions", "17 support columns");
  const auto cloud = good_cloud();
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> mls(cloud);
  EFG_EXPECT_ERROR(mls.approximate(Eigen::Vector2d(0.5, 0.5), Eigen::VectorXd::Zero(cloud.size() - 1)),
                   std::to_string(cloud.size() - 1) + " nodal values", std::to_string(cloud.size()) + " nodes");
}

TEST(BadInput, TooFewCoveringNodes) {
  const auto cloud = good_cloud();
  const efg::MLSApproximant<efg::QuadraticBasis<2>, efg::CubicSpline> mls(cloud);
  // Far outside: no node covers the point.
  EFG_EXPECT_ERROR(mls.evaluate(Eigen::Vector2d(5.0, 5.0), 0), "(5, 5)", "covered by 0 node", "at least 6");
  // Two nodes with small supports: a point covered by both only, for a 3-term linear basis.
  Points2 two(2, 3);
  two << 0, 0.1, 5, 0, 0, 5;
  const efg::NodeCloud<2> sparse(two, Eigen::VectorXd::Constant(3, 0.2));
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> linear(sparse);
  EFG_EXPECT_ERROR(linear.evaluate(Eigen::Vector2d(0.05, 0.0), 1), "covered by 2 node", "at least 3");
  // evaluate_nodes with a hand-made list that is too short or out of range.
  typename efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline>::Workspace ws;
  efg::ShapeFunctions<2> out;
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> on_grid(cloud);
  EFG_EXPECT_ERROR(on_grid.evaluate_nodes(Eigen::Vector2d(0.5, 0.5), {0, 1}, 0, out, ws), "covered by 2 node");
  EFG_EXPECT_ERROR(on_grid.evaluate_nodes(Eigen::Vector2d(0.5, 0.5), {0, 1, 2, cloud.size()}, 0, out, ws),
                   "node index " + std::to_string(cloud.size()), "out of range");
  EFG_EXPECT_ERROR(on_grid.evaluate_nodes(Eigen::Vector2d(0.5, 0.5), {0, 1, -1}, 0, out, ws), "node index -1",
                   "out of range");
}

TEST(BadInput, CollinearNodesMakeASingularMomentMatrix) {
  // Ten nodes on the line y = x with large supports: a 2D linear basis cannot be fitted.
  Points2 line(2, 10);
  for (int i = 0; i < 10; ++i) line.col(i) << 0.1 * i, 0.1 * i;
  const efg::NodeCloud<2> cloud(line, Eigen::VectorXd::Constant(10, 0.5));
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> mls(cloud);
  for (const Eigen::Vector2d& x : {Eigen::Vector2d(0.45, 0.45), Eigen::Vector2d(0.45, 0.5)}) {
    for (int order : {0, 1, 2}) {
      SCOPED_TRACE("order " + std::to_string(order) + ", x = (" + std::to_string(x[0]) + ", " + std::to_string(x[1]) + ")");
      EFG_EXPECT_ERROR(mls.evaluate(x, order), "moment matrix", "singular", "collinear");
    }
  }
  // The same nodes in 1D are fine: the failure is about geometry, not the node count.
  const efg::NodeCloud<1> on_axis(line.row(0), Eigen::VectorXd::Constant(10, 0.5));
  const efg::MLSApproximant<efg::LinearBasis<1>, efg::CubicSpline> mls1(on_axis);
  EXPECT_NO_THROW(mls1.evaluate(Eigen::Matrix<double, 1, 1>::Constant(0.45), 2));
}

TEST(BadInput, InvalidDerivativeOrder) {
  const auto cloud = good_cloud();
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> mls(cloud);
  const Eigen::Vector2d x(0.5, 0.5);
  for (int order : {-1, 3, 7}) {
    EFG_EXPECT_ERROR(mls.evaluate(x, order), "derivative order " + std::to_string(order), "0, 1 or 2");
    EFG_EXPECT_ERROR(mls.evaluate_batch(Points2::Constant(2, 3, 0.5), order, 1),
                     "derivative order " + std::to_string(order));
  }
  // Asking a value-only result for derivatives is also an error, not garbage.
  const auto values_only = mls.evaluate(x, 0);
  EFG_EXPECT_ERROR(values_only.gradients(), "order 0", "order >= 1");
  EFG_EXPECT_ERROR(mls.evaluate(x, 1).hessians(), "order 1", "order 2");
}

TEST(BadInput, InvalidWeightParameters) {
  efg::test::FpeTrapsOff guard;
  EFG_EXPECT_ERROR(efg::TruncatedGaussian(0.0), "alpha = 0");
  EFG_EXPECT_ERROR(efg::TruncatedGaussian(-1.0), "alpha = -1");
  EFG_EXPECT_ERROR(efg::TruncatedGaussian(nan), "alpha = nan");
  EFG_EXPECT_ERROR(efg::SingularWeight(0.0), "eps = 0");
  EFG_EXPECT_ERROR(efg::SingularWeight(2.0), "eps = 2");
  EFG_EXPECT_ERROR(efg::SingularWeight(nan), "eps = nan");
}

TEST(BadInput, InvalidApproximantOptions) {
  efg::test::FpeTrapsOff guard;
  for (double bad : {-1e-3, 1.0, nan}) {
    efg::MLSOptions options;
    options.min_rcond = bad;
    using MLS = efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline>;
    EFG_EXPECT_ERROR(MLS(good_cloud(), efg::CubicSpline{}, options), "min_rcond");
  }
}

TEST(BadInput, NonFiniteEvaluationPoint) {
  efg::test::FpeTrapsOff guard;
  const auto cloud = good_cloud();
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> mls(cloud);
  typename efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline>::Workspace ws;
  efg::ShapeFunctions<2> out;
  for (const Eigen::Vector2d& x : {Eigen::Vector2d(nan, 0.5), Eigen::Vector2d(0.5, inf), Eigen::Vector2d(-inf, nan)}) {
    EFG_EXPECT_ERROR(mls.evaluate(x, 1), "evaluation point", "not finite");
    EFG_EXPECT_ERROR(mls.evaluate(x, 0, out, ws), "evaluation point", "not finite");
    EFG_EXPECT_ERROR(mls.evaluate_nodes(x, {0, 1, 2, 3}, 0, out, ws), "evaluation point", "not finite");
    EFG_EXPECT_ERROR(mls.moment_condition(x), "evaluation point", "not finite");
    EFG_EXPECT_ERROR(mls.approximate(x, Eigen::VectorXd::Zero(cloud.size())), "not finite");
  }
  Points2 batch = Points2::Constant(2, 5, 0.5);
  batch(0, 3) = nan;
  EFG_EXPECT_ERROR(mls.evaluate_batch(batch, 0, 2), "evaluation point", "not finite");
}

TEST(BadInput, SupportRuleParameters) {
  efg::test::FpeTrapsOff guard;
  const Points2 p = grid(3);  // 9 nodes
  efg::SupportRule rule;
  for (Index k : {Index(9), Index(12)}) {
    rule.neighbours = k;
    EFG_EXPECT_ERROR(efg::make_node_cloud<2>(p, rule), "9 nodes", std::to_string(k) + " neighbours",
                     "more than " + std::to_string(k));
  }
  rule.neighbours = 0;  // the default "basis size" placeholder must be set by the caller
  EFG_EXPECT_ERROR(efg::make_node_cloud<2>(p, rule), "neighbours = 0", "at least 1");
  rule.neighbours = 3;
  for (double dmax : {0.0, -2.0, nan, inf}) {
    rule.dmax = dmax;
    EFG_EXPECT_ERROR(efg::make_node_cloud<2>(p, rule), "dmax", "finite positive");
  }
}

TEST(BadInput, NearestNeighbourCount) {
  const auto cloud = good_cloud();  // 36 nodes
  EFG_EXPECT_ERROR(cloud.nearest(Eigen::Vector2d(0.5, 0.5), 0), "k = 0", "1 <= k <= 36");
  EFG_EXPECT_ERROR(cloud.nearest(Eigen::Vector2d(0.5, 0.5), 37), "k = 37", "1 <= k <= 36");
}

TEST(BadInput, BatchThreadCount) {
  const auto cloud = good_cloud();
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> mls(cloud);
  // Above 1024: one thread per point used to start until the system refused one (std::terminate).
  for (int threads : {0, -2, 1025, std::numeric_limits<int>::max()}) {
    EFG_EXPECT_ERROR(mls.evaluate_batch(Points2::Constant(2, 3, 0.5), 0, threads),
                     "threads = " + std::to_string(threads), "expected 1 <= threads <= 1024");
  }
}

}  // namespace
