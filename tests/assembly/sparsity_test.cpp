// Covering lists and the node-pair pattern: exact against brute force, thread-independent.
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "assembly/efg_problems.hpp"

namespace {

// The pattern holds exactly the pairs (I, J) that share a point (brute force over points and
// covering pairs), the block matrix has 2x2 blocks for each pair in the documented layout, and
// neither depends on the thread count.
TEST(NodePairPattern, ExactAgainstBruteForce) {
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 3, 0, 2, 13, 9, 0.3);
  const auto cloud = efg::make_node_cloud<2>(nodes, efg::SupportRule{2.0, 3, efg::SupportShape::circular});
  const auto q = efg::test::rectangle_rule(0, 3, 0, 2, 6, 4, 3);
  const efg::CoveringLists lists = efg::covering_lists(cloud, q.points, 1);
  const efg::CoveringLists lists3 = efg::covering_lists(cloud, q.points, 3);
  EXPECT_EQ(lists.nodes, lists3.nodes);
  EXPECT_EQ(lists.offsets, lists3.offsets);
  std::set<std::pair<int, int>> pairs;
  for (efg::Index p = 0; p < q.size(); ++p) {
    const auto cover = cloud.covering(q.points.col(p));
    ASSERT_EQ(static_cast<efg::Index>(cover.size()), lists.size(p));
    for (auto I : cover)
      for (auto J : cover) pairs.insert({static_cast<int>(I), static_cast<int>(J)});
  }
  const efg::NodePairPattern pattern(cloud.size(), {&lists}, 1), pattern2(cloud.size(), {&lists}, 2);
  EXPECT_EQ(pattern.pair_count(), static_cast<efg::Index>(pairs.size()));
  EXPECT_EQ(pattern2.pair_count(), pattern.pair_count());
  for (const auto& [I, J] : pairs) EXPECT_GE(pattern.find(I, J), 0);
  const efg::SparseMatrix A = pattern.block_matrix(2);
  EXPECT_EQ(A.nonZeros(), 4 * static_cast<efg::Index>(pairs.size()));
  for (efg::Index J = 0; J < cloud.size(); ++J)
    for (int c = 0; c < 2; ++c) {
      const efg::Index col = 2 * J + c;
      EXPECT_EQ(A.outerIndexPtr()[col], pattern.column_start(2, J, c));
      for (efg::Index k = 0; k < pattern.degree(J); ++k)
        for (int r = 0; r < 2; ++r)
          EXPECT_EQ(A.innerIndexPtr()[pattern.column_start(2, J, c) + 2 * k + r], 2 * pattern.neighbours(J)[k] + r);
    }
}

// covering_lists groups runs of nearby points (one candidate query per run, then the exact
// test per point): its lists must equal NodeCloud::covering point by point, for runs (Gauss
// points in cell order), for points in random order (runs of one), for circular and
// rectangular supports, and for clouds shifted to 1e6 or shrunk to 1e-6, where the candidate
// query's rounding margin matters.
TEST(CoveringLists, EqualPointwiseCoveringForRunsAndScatteredPoints) {
  const std::pair<double, double> placements[] = {{1.0, 0.0}, {1e-6, 0.0}, {1.0, 1e6}};  // scale, shift
  for (const auto shape : {efg::SupportShape::circular, efg::SupportShape::rectangular})
    for (const auto& [scale, shift] : placements) {
      SCOPED_TRACE(std::string(efg::to_string(shape)) + ", scale " + std::to_string(scale) + ", shift " +
                   std::to_string(shift));
      const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 3, 0, 2, 16, 11, 0.3);
      const auto cloud = efg::make_node_cloud<2>(((nodes.array() * scale) + shift).matrix(),
                                                 efg::SupportRule{1.7, 6, shape});
      const auto q = efg::test::rectangle_rule(0, 3, 0, 2, 15, 10, 3);  // runs of 9 points per cell
      const Eigen::Matrix2Xd points = ((q.points.array() * scale) + shift).matrix();
      Eigen::Matrix2Xd scattered = points;  // the same points, a cell's points far apart
      for (efg::Index p = 0; p < points.cols(); ++p)
        scattered.col(p) = points.col((p * 7919) % points.cols());
      for (const Eigen::Matrix2Xd* set : {&points, static_cast<const Eigen::Matrix2Xd*>(&scattered)})
        for (int threads : {1, 3}) {
          const efg::CoveringLists lists = efg::covering_lists(cloud, *set, threads);
          ASSERT_EQ(lists.point_count(), set->cols());
          for (efg::Index p = 0; p < set->cols(); ++p) {
            const auto cover = cloud.covering(set->col(p));
            const std::vector<efg::Index> listed(lists.data(p), lists.data(p) + lists.size(p));
            ASSERT_EQ(listed, cover) << "point " << p << ", threads " << threads;
          }
        }
    }
}

TEST(NodePairPattern, BadInputNamed) {
  efg::CoveringLists lists;
  lists.nodes = {0, 7};
  lists.offsets = {0, 2};
  try {
    efg::NodePairPattern p(5, {&lists}, 1);
    ADD_FAILURE();
  } catch (const efg::Error& e) {
    EXPECT_NE(std::string(e.what()).find("node index 7 out of range [0, 5)"), std::string::npos);
  }
  const efg::NodePairPattern ok(8, {&lists}, 1);
  EXPECT_THROW(ok.block_matrix(0), efg::Error);
}

}  // namespace
