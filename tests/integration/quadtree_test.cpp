// Background cells: the seed's cell count and Gauss rule, density refinement, and the
// visibility scheme's accuracy on curved domains (area and moments against the polygon).
#include "efg/integration/quadtree.hpp"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "support/fpe_guard.hpp"

#include "efg/geometry/node_generators.hpp"
#include "support/expect_error.hpp"

namespace {

using efg::BackgroundCellOptions;
using efg::BackgroundCells;
using efg::Domain2D;
using efg::Index;
using Eigen::Vector2d;

using efg::test::expect_error;

// Exact moments of the polygon domain: integral of x^p y^q for p + q <= 2, as a sum of signed
// triangles (origin, a, b) with the edge-midpoint rule (exact for quadratics).
double polygon_moment(const Domain2D& d, int p, int q) {
  double sum = 0;
  for (const auto& s : d.segments()) {
    const Vector2d o(0, 0), a = s.start, b = s.end;
    const double area = 0.5 * (a.x() * b.y() - a.y() * b.x());
    const Vector2d mids[3] = {0.5 * (o + a), 0.5 * (a + b), 0.5 * (b + o)};
    for (const auto& m : mids) sum += area / 3 * std::pow(m.x(), p) * std::pow(m.y(), q);
  }
  return sum;
}

double quadrature_moment(const efg::QuadraturePoints2D& q, int p, int r) {
  double sum = 0;
  for (Index k = 0; k < q.size(); ++k) sum += q.weights[k] * std::pow(q.points(0, k), p) * std::pow(q.points(1, k), r);
  return sum;
}

TEST(BackgroundCells, SeedCellCountAndFixedGaussOnARectangle) {
  // 48 x 12 cantilever with 49 x 13 grid nodes (637): m_c^2 ~ 637 split by the 4:1 aspect
  // ratio gives round(sqrt(637 * 4)) = 50 by round(sqrt(637 / 4)) = 13 nearly square cells.
  const Domain2D beam = Domain2D::rectangle({0, -6}, {48, 6});
  const Eigen::Matrix2Xd nodes = efg::grid_nodes(beam, 1.0);
  ASSERT_EQ(nodes.cols(), 49 * 13);
  const BackgroundCells cells(beam, nodes);
  EXPECT_EQ(cells.cells_x(), 50);
  EXPECT_EQ(cells.cells_y(), 13);
  // No cell is cut (the sides lie along cell edges): every cell keeps its 4 x 4 points.
  EXPECT_EQ(cells.cells().size(), 50u * 13u);
  for (const auto& c : cells.cells()) {
    EXPECT_FALSE(c.cut);
    EXPECT_EQ(c.gauss_order, 4);
    EXPECT_EQ(c.point_count, 16);
  }
  const auto& q = cells.quadrature();
  EXPECT_EQ(q.size(), 50 * 13 * 16);
  EXPECT_EQ(q.cell.size(), static_cast<std::size_t>(q.size()));
  // Moments up to degree 7 per axis are exact for 4 x 4 Gauss; relative round-off 1e-13.
  EXPECT_NEAR(quadrature_moment(q, 0, 0), 576.0, 1e-13 * 576);
  EXPECT_NEAR(quadrature_moment(q, 1, 0), 576.0 * 24, 1e-13 * 576 * 24);
  EXPECT_NEAR(quadrature_moment(q, 2, 0), 48.0 * 48 * 48 / 3 * 12, 1e-13 * 48 * 48 * 48 * 4);
  EXPECT_NEAR(quadrature_moment(q, 1, 1), 0.0, 1e-13 * 576 * 24 * 6);
  EXPECT_NEAR(quadrature_moment(q, 0, 2), 48.0 * 2 * 216 / 3, 1e-13 * 48 * 144);
  // Every point's cell holds it.
  for (Index k = 0; k < q.size(); ++k)
    EXPECT_TRUE(cells.cells()[static_cast<std::size_t>(q.cell[static_cast<std::size_t>(k)])].box.contains(
        Vector2d(q.points.col(k))));
}

TEST(BackgroundCells, SeedGaussRuleDependsOnNodesPerCell) {
  // 4 x 4 cells over a 9 x 9 node grid on the unit square: the seed's n_Q = ceil(sqrt(m)) + 2.
  const Domain2D square = Domain2D::rectangle({0, 0}, {1, 1});
  const Eigen::Matrix2Xd nodes = efg::grid_nodes(square, 0.125);
  ASSERT_EQ(nodes.cols(), 81);
  BackgroundCellOptions o;
  o.cells_x = 4;
  o.gauss_order = 0;
  const BackgroundCells cells(square, nodes, o);
  EXPECT_EQ(cells.cells_y(), 4);
  Index total = 0;
  for (const auto& c : cells.cells()) {
    const int expected = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(c.node_count)) - 1e-12)) + 2;
    EXPECT_EQ(c.gauss_order, expected);
    // Half-open cells: interior cells hold 2 x 2 nodes, the last row / column 3 (closed edge).
    EXPECT_GE(c.node_count, 4);
    EXPECT_LE(c.node_count, 9);
    total += c.node_count;
  }
  EXPECT_EQ(total, 81);  // every node in exactly one cell
  EXPECT_NEAR(cells.quadrature().weights.sum(), 1.0, 1e-14);
}

TEST(BackgroundCells, DensityRefinementSplitsCrowdedCells) {
  // A graded cloud crowded near the corner (0, 0): with max 8 nodes per cell, cells there are
  // split (deeper levels) while cells far away are not; every leaf obeys the limit unless the
  // level cap stopped it, and the area stays exact (the square is never cut).
  const Domain2D square = Domain2D::rectangle({0, 0}, {1, 1});
  const Eigen::Matrix2Xd nodes = efg::graded_nodes(square, 0.01, 0.1, efg::distance_to_point({0, 0}), 0.5, 7);
  BackgroundCellOptions o;
  o.cells_x = 4;
  o.max_nodes_per_cell = 8;
  const BackgroundCells cells(square, nodes, o);
  int deepest_near = 0, deepest_far = 0;
  Index total = 0;
  for (const auto& c : cells.cells()) {
    total += c.node_count;
    if (c.level < o.max_density_levels) {
      EXPECT_LE(c.node_count, 8);
    }
    if (c.box.center().norm() < 0.2) deepest_near = std::max(deepest_near, c.level);
    if (c.box.center().norm() > 1.0) deepest_far = std::max(deepest_far, c.level);
  }
  EXPECT_EQ(total, nodes.cols());
  EXPECT_GE(deepest_near, 3);
  EXPECT_LE(deepest_far, 1);
  EXPECT_NEAR(cells.quadrature().weights.sum(), 1.0, 1e-14);
}

// Relative area error of the visibility scheme for a given subdivision depth.
double relative_area_error(const Domain2D& d, const Eigen::Matrix2Xd& nodes, int levels) {
  BackgroundCellOptions o;
  o.boundary_subdivision_levels = levels;
  const BackgroundCells cells(d, nodes, o);
  return std::abs(cells.quadrature().weights.sum() - d.area()) / d.area();
}

TEST(BackgroundCells, VisibilitySchemeAreaErrorFallsWithSubdivision) {
  // Dropping outside points integrates the indicator of the domain in cut cells; the error is
  // that of the cut leaves and shrinks as they are split. Measured here (21 x 21 cells, plate
  // side 5, hole radius 1 with 256 chords; 14 x 14 cells on the annulus 1 < r < 2): plate
  // 1.6e-4, 7.3e-6, 3.2e-7 and annulus 1.3e-3, 1.5e-4, 1.0e-6 at 0, 3, 6 levels. Bounds are
  // those values rounded up by at most 2x (the error's sign and size vary with the exact cut).
  const Domain2D plate = Domain2D::quarter_plate_with_hole(5, 1, 256);
  const Domain2D ring = Domain2D::annulus({0, 0}, 1, 2, 512, 256);
  const Eigen::Matrix2Xd plate_nodes = efg::grid_nodes(plate, 0.25);
  const Eigen::Matrix2Xd ring_nodes = efg::grid_nodes(ring, 0.25);
  const double p0 = relative_area_error(plate, plate_nodes, 0), p3 = relative_area_error(plate, plate_nodes, 3),
               p6 = relative_area_error(plate, plate_nodes, 6);
  const double r0 = relative_area_error(ring, ring_nodes, 0), r3 = relative_area_error(ring, ring_nodes, 3),
               r6 = relative_area_error(ring, ring_nodes, 6);
  EXPECT_LT(p0, 3e-4);
  EXPECT_LT(p3, 1.5e-5);
  EXPECT_LT(p6, 6e-7);
  EXPECT_LT(r0, 2.5e-3);
  EXPECT_LT(r3, 3e-4);
  EXPECT_LT(r6, 2e-6);
  EXPECT_LT(p3, p0);
  EXPECT_LT(p6, p3);
  EXPECT_LT(r3, r0);
  EXPECT_LT(r6, r3);
  // No point outside the domain survives.
  BackgroundCellOptions o;
  const BackgroundCells cells(ring, ring_nodes, o);
  for (Index k = 0; k < cells.quadrature().size(); ++k) EXPECT_TRUE(ring.contains(cells.quadrature().points.col(k)));
}

TEST(BackgroundCells, MomentsOfThePlateWithAHole) {
  // First and second moments against the polygon's exact moments, default 3 subdivision levels:
  // relative errors of the same size as the area's (below 2e-5; measured about 1e-5).
  const Domain2D plate = Domain2D::quarter_plate_with_hole(5, 1, 256);
  const BackgroundCells cells(plate, efg::grid_nodes(plate, 0.25));
  const auto& q = cells.quadrature();
  for (auto [p, r] : {std::pair{0, 0}, {1, 0}, {0, 1}, {2, 0}, {1, 1}}) {
    const double exact = polygon_moment(plate, p, r);
    EXPECT_NEAR(quadrature_moment(q, p, r), exact, 2e-5 * std::abs(exact)) << "x^" << p << " y^" << r;
  }
}

TEST(BackgroundCells, ClipRuleIntegratesThePolygonExactly) {
  // CutCellRule::clip integrates each cut leaf on its clipped, triangulated polygon: area and
  // moments up to degree 2 are exact to round-off (relative 1e-12) at any subdivision depth,
  // where dropping points leaves 1e-4..1e-6. Every cut leaf of these domains is crossed by one
  // chain, so every one is clipped; all points lie inside the domain.
  const Domain2D plate = Domain2D::quarter_plate_with_hole(5, 1, 256);
  const Domain2D ring = Domain2D::annulus({0.5, -0.25}, 1, 2, 512, 256);
  for (const Domain2D* d : {&plate, &ring}) {
    const Eigen::Matrix2Xd nodes = efg::grid_nodes(*d, 0.25);
    for (int levels : {0, 2}) {
      BackgroundCellOptions o;
      o.cut_cells = efg::CutCellRule::clip;
      o.boundary_subdivision_levels = levels;
      const BackgroundCells cells(*d, nodes, o);
      const auto& q = cells.quadrature();
      Index cut = 0, clipped = 0;
      for (const auto& c : cells.cells()) {
        cut += c.cut;
        clipped += c.clipped;
        const double cell_weight = q.weights.segment(c.first_point, c.point_count).sum();
        EXPECT_LE(cell_weight, c.box.volume() * (1 + 1e-12));
      }
      EXPECT_GT(cut, 0);
      EXPECT_EQ(clipped, cut);
      for (auto [p, r] : {std::pair{0, 0}, {1, 0}, {0, 1}, {2, 0}, {1, 1}, {0, 2}}) {
        const double exact = polygon_moment(*d, p, r);
        EXPECT_NEAR(quadrature_moment(q, p, r), exact, 1e-12 * std::max(1.0, std::abs(exact)))
            << "levels " << levels << " x^" << p << " y^" << r;
      }
      for (Index k = 0; k < q.size(); ++k) EXPECT_EQ(d->locate(q.points.col(k)), efg::PointLocation::inside);
    }
  }
}

TEST(BackgroundCells, ClipRuleFallsBackWhereTheCutIsNotOneChain) {
  // One cell over the whole annulus holds both circles: not one chain, so the leaf falls back
  // to dropping outside points and reports clipped = false (same result as the seed's rule).
  const Domain2D ring = Domain2D::annulus({0, 0}, 1, 2, 64, 32);
  BackgroundCellOptions o;
  o.cells_x = 1;
  o.boundary_subdivision_levels = 0;
  o.cut_cells = efg::CutCellRule::clip;
  const BackgroundCells clipped(ring, Eigen::Matrix2Xd(2, 0), o);
  ASSERT_EQ(clipped.cells().size(), 1u);
  EXPECT_TRUE(clipped.cells()[0].cut);
  EXPECT_FALSE(clipped.cells()[0].clipped);
  o.cut_cells = efg::CutCellRule::drop_outside_points;
  const BackgroundCells dropped(ring, Eigen::Matrix2Xd(2, 0), o);
  EXPECT_EQ(clipped.quadrature().weights, dropped.quadrature().weights);
}

TEST(BackgroundCells, ExtremeScalesAndAspectRatio) {
  // Scaling by 1e-6 or 1e6 scales the cells and points; the area follows to round-off
  // (relative 1e-12) of the unscaled scheme's result, so nothing depends on absolute size.
  const Domain2D unit = Domain2D::quarter_plate_with_hole(1, 0.3, 64);
  const Eigen::Matrix2Xd unit_nodes = efg::grid_nodes(unit, 0.05);
  const double unit_area = BackgroundCells(unit, unit_nodes).quadrature().weights.sum();
  for (double s : {1e-6, 1e6}) {
    const Domain2D scaled(efg::ClosedPolyline(s * unit.outer().vertices, unit.outer().tags));
    const Eigen::Matrix2Xd nodes = s * unit_nodes;
    const double a = BackgroundCells(scaled, nodes).quadrature().weights.sum();
    EXPECT_NEAR(a / (s * s), unit_area, 1e-12 * unit_area) << s;
  }
  // A 100:1 beam with a 401 x 5 cloud: nearly square cells (the seed's count split by the
  // aspect ratio), area exact.
  const Domain2D beam = Domain2D::rectangle({0, 0}, {100, 1});
  const Eigen::Matrix2Xd nodes = efg::grid_nodes(beam, 0.25);
  ASSERT_EQ(nodes.cols(), 401 * 5);
  const BackgroundCells cells(beam, nodes);
  EXPECT_EQ(cells.cells_x(), 448);  // round(sqrt(2005 * 100))
  EXPECT_EQ(cells.cells_y(), 4);    // round(sqrt(2005 / 100))
  EXPECT_NEAR(cells.quadrature().weights.sum(), 100.0, 1e-12 * 100);
}

// Options that would cost minutes and gigabytes are refused from an estimate before anything
// is allocated: a 100000 x 100000 grid (240 GB of buckets) and 20 subdivision levels of the cut
// cells (each level doubles them). Segments along the bounding box's sides cut no cell, so a
// rectangle with 20 levels still runs.
TEST(BackgroundCells, RefusesOptionsBeyondThePointBudget) {
  const Domain2D square = Domain2D::rectangle({0, 0}, {1, 1});
  BackgroundCellOptions o;
  o.cells_x = o.cells_y = 100000;
  expect_error([&] { BackgroundCells(square, Eigen::Matrix2Xd(2, 0), o); }, "100000 x 100000 grid cells");
  expect_error([&] { BackgroundCells(square, Eigen::Matrix2Xd(2, 0), o); }, "beyond max_points = 20000000");
  const Domain2D plate = Domain2D::quarter_plate_with_hole(5, 1, 256);
  const Eigen::Matrix2Xd nodes = efg::grid_nodes(plate, 0.25);
  o = {};
  o.boundary_subdivision_levels = 20;
  expect_error([&] { BackgroundCells(plate, nodes, o); }, "cut by the boundary and split 20 times");
  // The default 3 levels: 8,271 points measured against an estimate of 9,075 (10 cut grid
  // cells); a budget below the estimate refuses them.
  o = {};
  EXPECT_EQ(BackgroundCells(plate, nodes, o).quadrature().size(), 8271);
  o.max_points = 5000;
  expect_error([&] { BackgroundCells(plate, nodes, o); }, "10 of them cut by the boundary and split 3 times");
  expect_error([&] { BackgroundCells(plate, nodes, o); }, "about 9075 quadrature points, beyond max_points = 5000");
  o = {};
  o.boundary_subdivision_levels = 20;
  const BackgroundCells rectangle(square, efg::grid_nodes(square, 0.25), o);
  EXPECT_NEAR(rectangle.quadrature().weights.sum(), 1.0, 1e-14);
}

TEST(BackgroundCells, BadInputIsNamed) {
  efg::test::FpeTrapsOff guard;  // NaN is fed on purpose
  const Domain2D square = Domain2D::rectangle({0, 0}, {1, 1});
  const Eigen::Matrix2Xd nodes = efg::grid_nodes(square, 0.25);
  BackgroundCellOptions o;
  o.gauss_order = -1;
  expect_error([&] { BackgroundCells(square, nodes, o); }, "gauss_order = -1");
  o = {};
  o.cells_x = -2;
  expect_error([&] { BackgroundCells(square, nodes, o); }, "cells_x = -2");
  o = {};
  o.boundary_subdivision_levels = 99;
  expect_error([&] { BackgroundCells(square, nodes, o); }, "boundary_subdivision_levels = 99");
  o = {};
  o.max_nodes_per_cell = -1;
  expect_error([&] { BackgroundCells(square, nodes, o); }, "max_nodes_per_cell = -1");
  Eigen::Matrix2Xd bad = nodes;
  bad(0, 3) = std::nan("");
  expect_error([&] { BackgroundCells(square, bad, {}); }, "node 3");
  o = {};
  o.max_points = 0;
  expect_error([&] { BackgroundCells(square, nodes, o); }, "max_points = 0, expected >= 1");
  // Without nodes the seed's rules cannot be applied; fixed counts and order work.
  expect_error([&] { BackgroundCells(square, Eigen::Matrix2Xd(2, 0), {}); }, "no nodes given");
  o = {};
  o.cells_x = 3;
  const BackgroundCells fixed(square, Eigen::Matrix2Xd(2, 0), o);
  EXPECT_NEAR(fixed.quadrature().weights.sum(), 1.0, 1e-15);
}

}  // namespace
