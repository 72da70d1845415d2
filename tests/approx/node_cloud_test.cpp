// NodeCloud: covering() and nearest() against brute-force scans on random clouds whose support
// sizes vary over several octaves (several kd-tree levels), circular and rectangular supports,
// including query points placed just inside and just outside individual supports; the
// accessors; copies outliving the original; and make_node_cloud's eq. 14 against brute force.
// These are exact set comparisons: no tolerance.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "approx/clouds.hpp"
#include "efg/approx/node_cloud.hpp"
#include "efg/approx/support.hpp"
#include "support/error_of.hpp"

namespace {

using efg::Index;
using efg::SupportShape;
using efg::test::Random;

template <int Dim>
std::vector<Index> brute_force_covering(const efg::test::Points<Dim>& pos, const efg::test::Points<Dim>& half,
                                        SupportShape shape, const efg::test::Point<Dim>& x) {
  std::vector<Index> out;
  for (Index i = 0; i < pos.cols(); ++i) {
    bool inside = true;
    if (shape == SupportShape::circular) {
      inside = (x - pos.col(i)).squaredNorm() < half(0, i) * half(0, i);
    } else {
      for (int d = 0; d < Dim; ++d) inside = inside && std::abs(x[d] - pos(d, i)) < half(d, i);
    }
    if (inside) out.push_back(i);
  }
  return out;
}

// Random cloud in [0, 1]^Dim with support sizes log-uniform in [r0, r0 * 2^octaves]; for
// rectangular supports each axis draws its own size (aspect ratios up to 2^octaves).
template <int Dim>
std::pair<efg::test::Points<Dim>, efg::test::Points<Dim>> random_cloud(int n, double r0, double octaves,
                                                                      SupportShape shape, std::uint64_t seed) {
  Random rng(seed);
  efg::test::Points<Dim> pos(Dim, n), half(Dim, n);
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < Dim; ++d) pos(d, i) = rng.uniform();
    const double r = r0 * std::exp2(octaves * rng.uniform());
    for (int d = 0; d < Dim; ++d) half(d, i) = shape == SupportShape::circular ? r : r0 * std::exp2(octaves * rng.uniform());
  }
  return {pos, half};
}

template <int Dim>
efg::NodeCloud<Dim> build(const efg::test::Points<Dim>& pos, const efg::test::Points<Dim>& half, SupportShape shape) {
  if (shape == SupportShape::circular) return efg::NodeCloud<Dim>(pos, Eigen::VectorXd(half.row(0).transpose()));
  return efg::NodeCloud<Dim>(pos, half, shape);
}

// Query points: uniform in a box a little larger than the cloud, every node position, and for
// a sample of nodes, points just inside and just outside their support boundary (relative
// margin 2^-40, far above rounding, so brute force and the cloud must agree).
template <int Dim>
efg::test::Points<Dim> query_points(const efg::test::Points<Dim>& pos, const efg::test::Points<Dim>& half,
                                    SupportShape shape, std::uint64_t seed) {
  Random rng(seed);
  std::vector<efg::test::Point<Dim>> q;
  for (int c = 0; c < 300; ++c) {
    efg::test::Point<Dim> x;
    for (int d = 0; d < Dim; ++d) x[d] = rng.uniform(-0.2, 1.2);
    q.push_back(x);
  }
  for (Index i = 0; i < pos.cols(); ++i) q.push_back(pos.col(i));
  for (Index i = 0; i < pos.cols(); i += 7) {
    efg::test::Point<Dim> dir;
    for (int d = 0; d < Dim; ++d) dir[d] = rng.uniform(-1, 1);
    if (shape == SupportShape::circular) {
      dir.normalize();
      for (double f : {1 - 0x1.0p-40, 1 + 0x1.0p-40}) q.push_back(pos.col(i) + f * half(0, i) * dir);
    } else {
      // On a face: one axis at the boundary, the others well inside.
      const int axis = rng.integer(0, Dim - 1);
      for (double f : {1 - 0x1.0p-40, 1 + 0x1.0p-40}) {
        efg::test::Point<Dim> x = pos.col(i);
        for (int d = 0; d < Dim; ++d)
          x[d] += (d == axis ? f * (dir[d] < 0 ? -1 : 1) : 0.5 * dir[d]) * half(d, i);
        q.push_back(x);
      }
    }
  }
  efg::test::Points<Dim> out(Dim, static_cast<Index>(q.size()));
  for (std::size_t c = 0; c < q.size(); ++c) out.col(static_cast<Index>(c)) = q[c];
  return out;
}

template <int Dim>
void check_covering(const efg::test::Points<Dim>& pos, const efg::test::Points<Dim>& half, SupportShape shape,
                    std::uint64_t seed, int min_levels) {
  const auto cloud = build<Dim>(pos, half, shape);
  EXPECT_GE(cloud.level_count(), min_levels) << "the cloud should exercise several support levels";
  const auto queries = query_points<Dim>(pos, half, shape, seed);
  std::vector<Index> reused, candidates;
  efg::CoverQueryBuffer buffer;
  Index total = 0;
  for (Index c = 0; c < queries.cols(); ++c) {
    const efg::test::Point<Dim> x = queries.col(c);
    const auto expected = brute_force_covering<Dim>(pos, half, shape, x);
    const auto got = cloud.covering(x);
    ASSERT_EQ(got, expected) << "query " << c << " (" << x.transpose() << "), " << efg::to_string(shape);
    cloud.covering(x, reused, buffer);
    ASSERT_EQ(reused, expected) << "buffer-reusing overload, query " << c;
    for (Index i : got) EXPECT_TRUE(cloud.covers(i, x));
    // The candidates of a ball that holds x on its boundary (the worst case for rounding),
    // narrowed by the exact test, give the same set (what covering_lists does for a run).
    efg::test::Point<Dim> offset;
    for (int d = 0; d < Dim; ++d) offset[d] = 0.05 * std::sin(3.0 * static_cast<double>(c + d) + 1.0);
    const efg::test::Point<Dim> centre = x + offset;
    cloud.covering_candidates(centre, (x - centre).norm(), candidates, buffer);
    EXPECT_TRUE(std::is_sorted(candidates.begin(), candidates.end()));
    cloud.covering_among(x, candidates, reused);
    ASSERT_EQ(reused, expected) << "candidates of a ball through x, query " << c;
    total += static_cast<Index>(got.size());
  }
  // The test must not pass on empty sets only.
  EXPECT_GT(total, queries.cols());
}

TEST(NodeCloudCovering, MatchesBruteForceWithSupportsOverTwelveOctaves) {
  // 12 octaves of support size: at least 10 levels must be populated out of 13.
  for (SupportShape shape : {SupportShape::circular, SupportShape::rectangular}) {
    SCOPED_TRACE(efg::to_string(shape));
    {
      const auto [pos, half] = random_cloud<1>(200, 1e-3, 12, shape, 11);
      check_covering<1>(pos, half, shape, 12, 10);
    }
    {
      const auto [pos, half] = random_cloud<2>(400, 1e-3, 12, shape, 21);
      check_covering<2>(pos, half, shape, 22, 10);
    }
    {
      const auto [pos, half] = random_cloud<3>(400, 4e-3, 10, shape, 31);
      check_covering<3>(pos, half, shape, 32, 8);
    }
  }
}

TEST(NodeCloudCovering, MatchesBruteForceOnGradedCloudsFromTheSupportRule) {
  // Graded positions with eq. 14 supports: sizes follow the local spacing (factor ~55).
  for (SupportShape shape : {SupportShape::circular, SupportShape::rectangular}) {
    SCOPED_TRACE(efg::to_string(shape));
    const auto cloud = efg::test::make_cloud<2>(efg::test::CloudKind::graded, 20, 5, 6, 2.0, shape);
    check_covering<2>(cloud.positions(), cloud.support_sizes(), shape, 6, 4);
  }
}

TEST(NodeCloudCovering, UniformSupportsAndSingleNode) {
  // One level only, and a one-node cloud: covered exactly inside its support.
  const auto [pos, half] = random_cloud<2>(100, 0.1, 0, SupportShape::circular, 41);
  check_covering<2>(pos, half, SupportShape::circular, 42, 1);
  const efg::NodeCloud<2> one(efg::test::Points<2>::Zero(2, 1), Eigen::VectorXd::Constant(1, 0.5));
  EXPECT_EQ(one.covering(efg::test::Point<2>(0.3, 0.3)), std::vector<Index>{0});
  EXPECT_TRUE(one.covering(efg::test::Point<2>(0.5, 0.0)).empty());  // the boundary is outside
  EXPECT_TRUE(one.covering(efg::test::Point<2>(0.4, 0.4)).empty());
}

template <int Dim>
void check_nearest(std::uint64_t seed) {
  const auto data = random_cloud<Dim>(150, 0.05, 3, SupportShape::circular, seed);
  const auto& pos = data.first;
  const auto cloud = build<Dim>(pos, data.second, SupportShape::circular);
  Random rng(seed + 1);
  for (int c = 0; c < 40; ++c) {
    efg::test::Point<Dim> x;
    for (int d = 0; d < Dim; ++d) x[d] = rng.uniform(-0.1, 1.1);
    if (c % 4 == 0) x = pos.col(c);  // a node itself comes first
    std::vector<Index> order(static_cast<std::size_t>(pos.cols()));
    std::iota(order.begin(), order.end(), Index(0));
    std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) {
      return (pos.col(a) - x).squaredNorm() < (pos.col(b) - x).squaredNorm();
    });
    for (Index k : {Index(1), Index(5), Index(17), pos.cols()}) {
      const auto got = cloud.nearest(x, k);
      ASSERT_EQ(static_cast<Index>(got.size()), k);
      // Random distances have no ties, so the order is unique.
      EXPECT_EQ(got, std::vector<Index>(order.begin(), order.begin() + k)) << "k = " << k << ", query " << c;
    }
    if (c % 4 == 0) {
      EXPECT_EQ(cloud.nearest(x, 1).front(), c);
    }
  }
}

TEST(NodeCloudCovering, CandidateQueriesRefuseBadInputByName) {
  const auto [pos, half] = random_cloud<2>(50, 0.05, 2, SupportShape::circular, 41);
  const auto cloud = build<2>(pos, half, SupportShape::circular);
  std::vector<Index> out;
  efg::CoverQueryBuffer buffer;
  const Eigen::Vector2d inside(0.5, 0.5);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_THAT(efg::test::error_of([&] { cloud.covering_candidates(Eigen::Vector2d(nan, 0.5), 0.1, out, buffer); }),
              testing::HasSubstr("covering_candidates: centre is not finite"));
  for (const double radius : {-1.0, nan, inf})
    EXPECT_THAT(efg::test::error_of([&] { cloud.covering_candidates(inside, radius, out, buffer); }),
                testing::HasSubstr("expected a finite radius >= 0"))
        << radius;
  for (const Index bad : {Index(-1), Index(50)})
    EXPECT_THAT(efg::test::error_of([&] { cloud.covering_among(inside, {0, bad}, out); }),
                testing::HasSubstr("covering_among: node index " + std::to_string(bad)));
  cloud.covering_candidates(inside, 0.0, out, buffer);  // a ball of radius 0 is a point
  std::vector<Index> narrowed;
  cloud.covering_among(inside, out, narrowed);
  EXPECT_EQ(narrowed, cloud.covering(inside));
}

TEST(NodeCloudNearest, MatchesBruteForce) {
  check_nearest<1>(51);
  check_nearest<2>(52);
  check_nearest<3>(53);
}

TEST(NodeCloudAccessors, ReportPositionsAndSupports) {
  const auto [pos, half] = random_cloud<2>(30, 0.1, 4, SupportShape::rectangular, 61);
  const efg::NodeCloud<2> rect(pos, half, SupportShape::rectangular);
  EXPECT_EQ(rect.size(), 30);
  EXPECT_FALSE(rect.empty());
  EXPECT_EQ(rect.shape(), SupportShape::rectangular);
  EXPECT_EQ(rect.positions(), pos);
  EXPECT_EQ(rect.support_sizes(), half);
  double max_radius = 0;
  for (Index i = 0; i < 30; ++i) {
    EXPECT_EQ(efg::test::Point<2>(rect.position(i)), efg::test::Point<2>(pos.col(i)));
    // The smallest ball containing the box |x_k - x_Ik| < d_Ik has radius |d_I|.
    EXPECT_NEAR(rect.support_radius(i), half.col(i).norm(), 1e-15 * half.col(i).norm());
    max_radius = std::max(max_radius, rect.support_radius(i));
  }
  EXPECT_EQ(rect.max_support_radius(), max_radius);

  const Eigen::VectorXd radii = half.row(0).transpose();
  const efg::NodeCloud<2> circ(pos, radii);
  EXPECT_EQ(circ.shape(), SupportShape::circular);
  for (Index i = 0; i < 30; ++i) {
    EXPECT_EQ(circ.support_radius(i), radii[i]);
    EXPECT_EQ(circ.support_sizes().col(i), efg::test::Point<2>::Constant(radii[i]));
  }
  // The explicit-shape constructor with equal sizes per axis is the same circular cloud.
  const efg::NodeCloud<2> circ2(pos, radii.transpose().replicate(2, 1), SupportShape::circular);
  for (Index c = 0; c < 20; ++c) {
    const efg::test::Point<2> x = pos.col(c) + efg::test::Point<2>(0.01, -0.02);
    EXPECT_EQ(circ.covering(x), circ2.covering(x));
  }
  const efg::NodeCloud<2> none;
  EXPECT_EQ(none.size(), 0);
  EXPECT_TRUE(none.empty());
  EXPECT_TRUE(none.covering(efg::test::Point<2>::Zero()).empty());
}

// A default-constructed cloud used to dereference a null pointer in every accessor but size().
TEST(NodeCloudAccessors, EmptyCloudAnswersForZeroNodes) {
  const efg::NodeCloud<2> none;
  EXPECT_EQ(none.positions().cols(), 0);
  EXPECT_EQ(none.support_sizes().cols(), 0);
  EXPECT_EQ(none.max_support_radius(), 0.0);
  EXPECT_EQ(none.level_count(), 0);
  EXPECT_THAT(efg::test::error_of([&] { none.position(0); }),
              testing::HasSubstr("NodeCloud::position: node index 0, expected 0 <= index < 0 (the cloud is empty)"));
  EXPECT_THAT(efg::test::error_of([&] { none.support_radius(0); }),
              testing::HasSubstr("NodeCloud::support_radius: node index 0"));
  EXPECT_THAT(efg::test::error_of([&] { none.covers(0, efg::test::Point<2>::Zero()); }),
              testing::HasSubstr("NodeCloud::covers: node index 0"));
  EXPECT_THAT(efg::test::error_of([&] { none.nearest(efg::test::Point<2>::Zero(), 1); }),
              testing::HasSubstr("k = 1, expected 1 <= k <= 0"));
  const efg::NodeCloud<2> one(efg::test::Point<2>::Zero(), Eigen::VectorXd::Constant(1, 1.0));
  EXPECT_THAT(efg::test::error_of([&] { one.position(1); }), testing::HasSubstr("node index 1, expected 0 <= index < 1"));
  EXPECT_THAT(efg::test::error_of([&] { one.support_radius(-1); }), testing::HasSubstr("node index -1"));
}

TEST(NodeCloudCopies, OutliveTheOriginal) {
  // Copies share the immutable data; a copy keeps working after the original is gone (ASan
  // would flag a kd-tree left pointing into freed positions).
  const auto [pos, half] = random_cloud<2>(200, 0.02, 6, SupportShape::circular, 71);
  efg::NodeCloud<2> copy;
  {
    const auto original = build<2>(pos, half, SupportShape::circular);
    copy = original;
  }
  const auto queries = query_points<2>(pos, half, SupportShape::circular, 72);
  for (Index c = 0; c < queries.cols(); ++c) {
    const efg::test::Point<2> x = queries.col(c);
    ASSERT_EQ(copy.covering(x), brute_force_covering<2>(pos, half, SupportShape::circular, x));
  }
  EXPECT_EQ(copy.nearest(pos.col(3), 1).front(), 3);
}

template <int Dim>
void check_support_rule(efg::test::CloudKind kind, int n, Index k, double dmax, std::uint64_t seed) {
  // Eq. 14 by brute force: c_I = distance to the k-th nearest other node (circular), or per axis
  // the largest offset among those k neighbours, the cone spacing on an aligned axis
  // (rectangular); d_I = dmax * c_I. Same arithmetic
  // up to summation order, so 1e-14 relative.
  const auto pos = efg::test::make_positions<Dim>(kind, n, seed);
  for (SupportShape shape : {SupportShape::circular, SupportShape::rectangular}) {
    SCOPED_TRACE(efg::to_string(shape));
    efg::SupportRule rule;
    rule.dmax = dmax;
    rule.neighbours = k;
    rule.shape = shape;
    const auto cloud = efg::make_node_cloud<Dim>(pos, rule);
    ASSERT_EQ(cloud.size(), pos.cols());
    EXPECT_EQ(cloud.shape(), shape);
    for (Index i = 0; i < pos.cols(); ++i) {
      std::vector<std::pair<double, Index>> by_distance;
      for (Index j = 0; j < pos.cols(); ++j)
        if (j != i) by_distance.emplace_back((pos.col(j) - pos.col(i)).norm(), j);
      std::sort(by_distance.begin(), by_distance.end());
      const double ck = by_distance[static_cast<std::size_t>(k - 1)].first;
      if (shape == SupportShape::circular) {
        EXPECT_NEAR(cloud.support_radius(i), dmax * ck, 1e-14 * dmax * ck) << "node " << i;
      } else {
        efg::test::Point<Dim> c = efg::test::Point<Dim>::Zero();
        for (Index m = 0; m < k; ++m)
          c = c.cwiseMax((pos.col(by_distance[static_cast<std::size_t>(m)].second) - pos.col(i)).cwiseAbs());
        for (int d = 0; d < Dim; ++d) {
          if (!(c[d] > 1e-3 * ck)) {  // an aligned axis: the spacing to the nearest node in its cone, else ck
            c[d] = ck;
            for (const auto& [distance, j] : by_distance) {
              const efg::test::Point<Dim> offset = (pos.col(j) - pos.col(i)).cwiseAbs();
              if (offset[d] > 0 && offset[d] >= offset.maxCoeff()) {
                c[d] = offset[d];
                break;
              }
            }
          }
          EXPECT_NEAR(cloud.support_sizes()(d, i), dmax * c[d], 1e-14 * dmax * c[d]) << "node " << i << " axis " << d;
        }
      }
      // With k neighbours inside and dmax > 1, node i's support holds at least k other nodes.
      const auto at_node = cloud.covering(pos.col(i));
      EXPECT_TRUE(std::binary_search(at_node.begin(), at_node.end(), i)) << "node " << i << " covers itself";
      Index inside = 0;
      for (Index j = 0; j < pos.cols(); ++j) inside += (j != i && cloud.covers(i, pos.col(j))) ? 1 : 0;
      EXPECT_GE(inside, k) << "node " << i;
    }
  }
}

TEST(SupportRule, MatchesEquation14ByBruteForce) {
  check_support_rule<1>(efg::test::CloudKind::jittered, 15, 3, 2.0, 81);
  check_support_rule<2>(efg::test::CloudKind::jittered, 8, 6, 1.8, 82);
  check_support_rule<2>(efg::test::CloudKind::graded, 8, 3, 2.5, 83);
  check_support_rule<3>(efg::test::CloudKind::jittered, 5, 10, 2.0, 84);
}

TEST(SupportRule, RegularGridUsesTheAlignedAxisFallback) {
  // On a regular 1D-like row of 2D nodes (one row), every neighbour lies on the x axis: the y
  // size falls back to the radial distance instead of 0.
  efg::test::Points<2> row(2, 6);
  for (int i = 0; i < 6; ++i) row.col(i) << 0.5 * i, 1.0;
  efg::SupportRule rule;
  rule.dmax = 2;
  rule.neighbours = 2;
  rule.shape = SupportShape::rectangular;
  const auto cloud = efg::make_node_cloud<2>(row, rule);
  // Node 0: neighbours at 0.5 and 1.0 -> x size 2 * 1.0; y size falls back to 2 * 1.0.
  EXPECT_DOUBLE_EQ(cloud.support_sizes()(0, 0), 2.0);
  EXPECT_DOUBLE_EQ(cloud.support_sizes()(1, 0), 2.0);
  // Node 2: neighbours at distance 0.5 on both sides -> x size 2 * 0.5, y size 2 * 0.5.
  EXPECT_DOUBLE_EQ(cloud.support_sizes()(0, 2), 1.0);
  EXPECT_DOUBLE_EQ(cloud.support_sizes()(1, 2), 1.0);
}

}  // namespace
