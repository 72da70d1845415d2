// Node generators: nodes inside the domain, no duplicates, expected counts, grading.
#include "efg/geometry/node_generators.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/fpe_guard.hpp"
#include "support/expect_error.hpp"

namespace {

using efg::Domain2D;
using efg::Index;
using Eigen::Vector2d;

using efg::test::expect_error;

// Smallest distance between two nodes (brute force; the clouds here are small).
double min_separation(const Eigen::Matrix2Xd& nodes) {
  double best = std::numeric_limits<double>::infinity();
  for (Index i = 0; i < nodes.cols(); ++i)
    for (Index j = i + 1; j < nodes.cols(); ++j) best = std::min(best, (nodes.col(i) - nodes.col(j)).norm());
  return best;
}

void expect_all_inside(const Domain2D& d, const Eigen::Matrix2Xd& nodes) {
  for (Index i = 0; i < nodes.cols(); ++i) EXPECT_TRUE(d.contains(nodes.col(i))) << "node " << i;
}

Index count_on_boundary(const Domain2D& d, const Eigen::Matrix2Xd& nodes) {
  Index n = 0;
  for (Index i = 0; i < nodes.cols(); ++i) n += d.locate(nodes.col(i)) == efg::PointLocation::on_boundary;
  return n;
}

TEST(NodeGenerators, GridOnARectangleIsTheFullGrid) {
  // 48 x 12 with spacing 3: exactly the 17 x 5 grid, 40 of them on the boundary, and every
  // node at a multiple of 3 (to round-off) with spacing 3 between neighbours.
  const Domain2D beam = Domain2D::rectangle({0, -6}, {48, 6});
  const Eigen::Matrix2Xd nodes = efg::grid_nodes(beam, 3.0);
  ASSERT_EQ(nodes.cols(), 17 * 5);
  EXPECT_EQ(count_on_boundary(beam, nodes), 2 * 17 + 2 * 3);
  expect_all_inside(beam, nodes);
  EXPECT_NEAR(min_separation(nodes), 3.0, 1e-12);
  for (Index i = 0; i < nodes.cols(); ++i) {
    EXPECT_NEAR(nodes(0, i) / 3, std::round(nodes(0, i) / 3), 1e-12);
    EXPECT_NEAR(nodes(1, i) / 3, std::round(nodes(1, i) / 3), 1e-12);
  }
  // A spacing that does not divide the sides is rounded to one that does, per axis.
  EXPECT_EQ(efg::grid_nodes(beam, 2.95).cols(), 17 * 5);  // 48 / 2.95 = 16.3, 12 / 2.95 = 4.07
}

TEST(NodeGenerators, BoundaryNodesKeepCornersAndSpacing) {
  // Rectangle 4 x 1 at spacing 0.5: 8 + 2 intervals per side pair, 20 nodes, corners included.
  const Domain2D r = Domain2D::rectangle({0, 0}, {4, 1});
  const Eigen::Matrix2Xd b = efg::boundary_nodes(r, 0.5);
  EXPECT_EQ(b.cols(), 20);
  EXPECT_EQ(count_on_boundary(r, b), 20);
  for (Vector2d corner : {Vector2d(0, 0), Vector2d(4, 0), Vector2d(4, 1), Vector2d(0, 1)}) {
    bool found = false;
    for (Index i = 0; i < b.cols(); ++i) found |= b.col(i) == corner;
    EXPECT_TRUE(found) << corner.transpose();
  }
  // A circle of radius 1 sampled by 512 chords (no corners) at spacing 0.1: round(2 pi / 0.1)
  // = 63 nodes evenly spread (neighbours 0.0997 apart, within 1e-3 of each other).
  const Domain2D ring = Domain2D::annulus({0, 0}, 1, 2, 1024, 512);
  const Eigen::Matrix2Xd rb = efg::boundary_nodes(ring, 0.1);
  EXPECT_EQ(rb.cols(), 126 + 63);
  EXPECT_NEAR(min_separation(rb), 2 * std::sin(std::acos(-1.0) / 63), 1e-3);
  // The plate's arc meets the straight sides at corners (tag changes): both arc ends present.
  const Domain2D plate = Domain2D::quarter_plate_with_hole(5, 1, 128);
  const Eigen::Matrix2Xd pb = efg::boundary_nodes(plate, 0.25);
  int arc_ends = 0;
  for (Index i = 0; i < pb.cols(); ++i) arc_ends += pb.col(i) == Vector2d(1, 0) || pb.col(i) == Vector2d(0, 1);
  EXPECT_EQ(arc_ends, 2);
}

TEST(NodeGenerators, GridOnCurvedDomainsStaysInsideWithoutCrowding) {
  // Interior nodes keep at least half a spacing from the boundary, so no two nodes are closer
  // than about half the spacing (boundary nodes along the arc are spacing apart).
  for (const Domain2D& d : {Domain2D::quarter_plate_with_hole(5, 1, 128), Domain2D::annulus({0, 0}, 1, 2, 512, 256)}) {
    const Eigen::Matrix2Xd nodes = efg::grid_nodes(d, 0.2);
    expect_all_inside(d, nodes);
    EXPECT_GT(min_separation(nodes), 0.45 * 0.2);
    // Count: about area / h^2 interior plus perimeter / h boundary nodes (within 10 %).
    const double expected = d.area() / 0.04 + 0.5 * d.perimeter() / 0.2;
    EXPECT_NEAR(static_cast<double>(nodes.cols()), expected, 0.1 * expected);
  }
}

TEST(NodeGenerators, JitteredNodesMoveButStayInside) {
  // Same count as the grid, boundary nodes unmoved, interior nodes moved by at most
  // amplitude x spacing per axis, different seeds give different clouds, same seed the same.
  const Domain2D plate = Domain2D::quarter_plate_with_hole(5, 1, 128);
  const Eigen::Matrix2Xd grid = efg::grid_nodes(plate, 0.25);
  const Eigen::Matrix2Xd a = efg::jittered_nodes(plate, 0.25, 0.3, 1);
  const Eigen::Matrix2Xd b = efg::jittered_nodes(plate, 0.25, 0.3, 2);
  ASSERT_EQ(a.cols(), grid.cols());
  EXPECT_EQ(a, efg::jittered_nodes(plate, 0.25, 0.3, 1));
  EXPECT_NE(a, b);
  expect_all_inside(plate, a);
  const Index nb = efg::boundary_nodes(plate, 0.25).cols();
  Index moved = 0;
  for (Index i = 0; i < a.cols(); ++i) {
    const Vector2d d = a.col(i) - grid.col(i);
    EXPECT_LE(d.cwiseAbs().maxCoeff(), 0.3 * 0.25 + 1e-15);
    if (i < nb) {
      EXPECT_EQ(d.norm(), 0.0);
    }
    moved += d.norm() > 0;
  }
  EXPECT_GT(moved, (a.cols() - nb) * 9 / 10);  // nearly all interior nodes moved
  // Neighbours at most 2 x 0.3 closer: separation >= 0.4 spacing minus the boundary gap rule.
  EXPECT_GT(min_separation(a), 0.2 * 0.25);
  // amplitude 0 is the grid.
  EXPECT_EQ(efg::jittered_nodes(plate, 0.25, 0.0, 5), grid);
}

TEST(NodeGenerators, GradedNodesAreDenserNearThePointOrCurve) {
  // Spacing 0.02 at the corner (0, 0) growing to 0.2 at distance 0.5: the node density near
  // the corner (within 0.1) is about (0.2 / 0.02)^2 = 100 times that far away; we ask for > 20
  // (the spacing within 0.1 is up to 0.056).
  const Domain2D square = Domain2D::rectangle({0, 0}, {1, 1});
  const Eigen::Matrix2Xd nodes = efg::graded_nodes(square, 0.02, 0.2, efg::distance_to_point({0, 0}), 0.5, 3);
  expect_all_inside(square, nodes);
  // No crowding relative to the local spacing: each node's nearest neighbour is at least
  // 0.25 h(x) away (measured 0.35: leaf centres moved by 0.2 leaf sizes, boundary gap h / 2).
  const efg::SpacingFunction h = efg::graded_spacing(0.02, 0.2, efg::distance_to_point({0, 0}), 0.5);
  for (Index i = 0; i < nodes.cols(); ++i) {
    double nearest = std::numeric_limits<double>::infinity();
    for (Index j = 0; j < nodes.cols(); ++j)
      if (j != i) nearest = std::min(nearest, (nodes.col(i) - nodes.col(j)).norm());
    EXPECT_GT(nearest, 0.25 * h(nodes.col(i))) << "node " << i;
  }
  Index near = 0, far = 0;
  for (Index i = 0; i < nodes.cols(); ++i) {
    const double r = nodes.col(i).norm();
    near += r < 0.1;
    far += r > 0.8 && nodes(0, i) < 0.9 && nodes(1, i) < 0.9;  // away from the outer boundary
  }
  const double near_area = std::acos(-1.0) / 4 * 0.01;
  const double far_area = 0.81 - std::acos(-1.0) / 4 * 0.64;
  EXPECT_GT(near / near_area, 20 * far / far_area) << near << " " << far;

  // Denser near a curve: the inner circle of an annulus.
  const Domain2D ring = Domain2D::annulus({0, 0}, 1, 2, 256, 256);
  const Eigen::Matrix2Xd rn = efg::graded_nodes(
      ring, 0.03, 0.15, efg::distance_to_polyline(efg::circle_polyline({0, 0}, 1, 256, 0).vertices, true), 0.5, 11);
  expect_all_inside(ring, rn);
  Index inner = 0, outer = 0;
  for (Index i = 0; i < rn.cols(); ++i) {
    const double r = rn.col(i).norm();
    inner += r < 1.1;
    outer += r > 1.8;
  }
  // Band areas pi (1.1^2 - 1) = 0.66 and pi (4 - 1.8^2) = 2.39; spacing 0.03..0.036 vs 0.15.
  EXPECT_GT(inner / 0.66, 10 * outer / 2.39) << inner << " " << outer;
  // Deterministic in the seed.
  EXPECT_EQ(rn, efg::graded_nodes(ring, 0.03, 0.15,
                                  efg::distance_to_polyline(efg::circle_polyline({0, 0}, 1, 256, 0).vertices, true),
                                  0.5, 11));
}

TEST(NodeGenerators, ExtremeScalesAndAspectRatio) {
  // The grid scales with the domain: the same count at 1e-6 and 1e6, inside.
  const Domain2D unit = Domain2D::quarter_plate_with_hole(1, 0.3, 64);
  const Index count = efg::grid_nodes(unit, 0.05).cols();
  for (double s : {1e-6, 1e6}) {
    const Domain2D scaled(efg::ClosedPolyline(s * unit.outer().vertices, unit.outer().tags));
    const Eigen::Matrix2Xd nodes = efg::grid_nodes(scaled, 0.05 * s);
    EXPECT_EQ(nodes.cols(), count) << s;
    expect_all_inside(scaled, nodes);
  }
  // 100:1 beam at spacing 0.25: 401 x 5 nodes.
  EXPECT_EQ(efg::grid_nodes(Domain2D::rectangle({0, 0}, {100, 1}), 0.25).cols(), 401 * 5);
}

TEST(NodeGenerators, BadInputIsNamed) {
  efg::test::FpeTrapsOff guard;  // NaN is fed on purpose
  const Domain2D d = Domain2D::rectangle({0, 0}, {1, 1});
  expect_error([&] { efg::grid_nodes(d, 0.0); }, "spacing = 0");
  expect_error([&] { efg::grid_nodes(d, std::nan("")); }, "spacing = nan");
  expect_error([&] { efg::grid_nodes(d, 1e-6); }, "at most 1e8 grid points");
  expect_error([&] { efg::boundary_nodes(d, -1.0); }, "spacing = -1");
  expect_error([&] { efg::jittered_nodes(d, 0.1, 0.5, 1); }, "amplitude = 0.5");
  expect_error([&] { efg::graded_nodes(d, 0.2, 0.1, efg::distance_to_point({0, 0}), 1.0, 1); }, "h_min = 0.2");
  expect_error([&] { efg::graded_nodes(d, 0.1, 0.2, efg::distance_to_point({0, 0}), 0.0, 1); },
               "transition_length = 0");
  expect_error([&] { efg::graded_nodes(d, [](const Vector2d&) { return -1.0; }, 1); }, "spacing function gives -1");
  expect_error([&] { efg::distance_to_polyline(Eigen::Matrix2Xd(2, 0)); }, "no points");
}

}  // namespace
