// Domain2D: construction, orientation, tags, areas, inside test and bad input.
#include "efg/geometry/domain.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "support/fpe_guard.hpp"
#include "support/expect_error.hpp"

namespace {

using efg::Domain2D;
using Eigen::Vector2d;
const double pi = std::acos(-1.0);

// Expects efg::Error whose message contains `part`.
using efg::test::expect_error;

Eigen::Matrix2Xd square(double lo, double hi, bool ccw = true) {
  Eigen::Matrix2Xd v(2, 4);
  if (ccw)
    v << lo, hi, hi, lo, lo, lo, hi, hi;
  else
    v << lo, lo, hi, hi, lo, hi, hi, lo;
  return v;
}

TEST(Domain, RectangleAreaBoxTagsAndNormals) {
  const Domain2D d = Domain2D::rectangle({0, -6}, {48, 6});
  // Polygon areas are computed by the shoelace formula: exact for these integers.
  EXPECT_EQ(d.area(), 48.0 * 12.0);
  EXPECT_EQ(d.perimeter(), 2 * (48.0 + 12.0));
  EXPECT_EQ(d.perimeter(efg::boundary_tag::left), 12.0);
  EXPECT_EQ(d.bounding_box().min(), Vector2d(0, -6));
  EXPECT_EQ(d.bounding_box().max(), Vector2d(48, 6));
  ASSERT_EQ(d.segments().size(), 4u);
  const std::vector<int> expected_tags{1, 2, 3, 4};
  EXPECT_EQ(d.tags(), expected_tags);
  // Outward normals of the four sides, exact for axis-aligned sides.
  for (const auto& s : d.segments()) {
    const Vector2d n = s.normal();
    if (s.tag == efg::boundary_tag::bottom) { EXPECT_EQ(n, Vector2d(0, -1)); }
    if (s.tag == efg::boundary_tag::right) { EXPECT_EQ(n, Vector2d(1, 0)); }
    if (s.tag == efg::boundary_tag::top) { EXPECT_EQ(n, Vector2d(0, 1)); }
    if (s.tag == efg::boundary_tag::left) { EXPECT_EQ(n, Vector2d(-1, 0)); }
  }
}

TEST(Domain, JunctionsOfTags) {
  // The cantilever's clamped edge x = 0 (left) meets the top and bottom at (0, 6) and (0, -6);
  // left and right never meet; the plate's arc meets the bottom at (1, 0).
  const Domain2D beam = Domain2D::rectangle({0, -6}, {48, 6});
  const Eigen::Matrix2Xd top_left = beam.junctions(efg::boundary_tag::left, efg::boundary_tag::top);
  ASSERT_EQ(top_left.cols(), 1);
  EXPECT_EQ(Vector2d(top_left.col(0)), Vector2d(0, 6));
  EXPECT_EQ(Vector2d(beam.junctions(efg::boundary_tag::bottom, efg::boundary_tag::left).col(0)), Vector2d(0, -6));
  EXPECT_EQ(beam.junctions(efg::boundary_tag::left, efg::boundary_tag::right).cols(), 0);
  const Domain2D plate = Domain2D::quarter_plate_with_hole(5, 1, 16);
  const Eigen::Matrix2Xd j = plate.junctions(efg::boundary_tag::hole, efg::boundary_tag::bottom);
  ASSERT_EQ(j.cols(), 1);
  EXPECT_EQ(Vector2d(j.col(0)), Vector2d(1, 0));
}

TEST(Domain, OrientationIsNormalisedWhateverTheInput) {
  // Outer given clockwise, hole given counter-clockwise: the domain flips both, keeping tags
  // on their segments, and the area is outer minus hole.
  Eigen::Matrix2Xd outer = square(0, 4, false);
  Eigen::Matrix2Xd hole = square(1, 2, true);
  const Domain2D d(efg::ClosedPolyline(outer, {10, 11, 12, 13}), {efg::ClosedPolyline(hole, 20)});
  EXPECT_EQ(d.area(), 16.0 - 1.0);
  EXPECT_GT(d.outer().signed_area(), 0);
  EXPECT_LT(d.loops()[1].signed_area(), 0);
  // Clockwise input (0,0)->(0,4) was tagged 10: the left side. After reversal the left side
  // runs (0,4)->(0,0) and must still carry tag 10 with outward normal (-1, 0).
  for (const auto& s : d.segments()) {
    if (s.loop == 0 && s.start.x() == 0 && s.end.x() == 0) {
      EXPECT_EQ(s.tag, 10);
      EXPECT_EQ(s.normal(), Vector2d(-1, 0));
    }
    // Hole normals point out of the material, i.e. into the hole: towards its centre.
    if (s.loop == 1) { EXPECT_GT(s.normal().dot(Vector2d(1.5, 1.5) - 0.5 * (s.start + s.end)), 0); }
  }
}

TEST(Domain, ContainsKnownPointsIncludingVerticesAndHoles) {
  const Domain2D d(efg::ClosedPolyline(square(0, 4), 1), {efg::ClosedPolyline(square(1, 2), 2)});
  EXPECT_TRUE(d.contains({0.5, 0.5}));
  EXPECT_TRUE(d.contains({3.0, 3.0}));
  EXPECT_FALSE(d.contains({1.5, 1.5}));  // inside the hole
  EXPECT_FALSE(d.contains({5, 1}));
  EXPECT_FALSE(d.contains({-1e-9, 2}));
  // Vertices and edges belong to the closed domain, on the outer loop and on the hole.
  EXPECT_EQ(d.locate({0, 0}), efg::PointLocation::on_boundary);
  EXPECT_EQ(d.locate({4, 4}), efg::PointLocation::on_boundary);
  EXPECT_EQ(d.locate({1, 1}), efg::PointLocation::on_boundary);
  EXPECT_EQ(d.locate({1.5, 2}), efg::PointLocation::on_boundary);
  EXPECT_TRUE(d.contains({2, 0}));
  // Rays through vertices (y equal to a vertex's y) are counted once: points level with the
  // hole's corners, either side of it.
  EXPECT_TRUE(d.contains({0.5, 1.0}));
  EXPECT_TRUE(d.contains({3.5, 1.0}));
  EXPECT_TRUE(d.contains({0.5, 2.0}));
  EXPECT_FALSE(d.contains({1.5, 1.0 + 1e-9}));
  // Just off a vertex, inside and outside (1e-9 is far above the 1e-12 relative tolerance).
  EXPECT_TRUE(d.contains({1e-9, 1e-9}));
  EXPECT_FALSE(d.contains({-1e-9, -1e-9}));
  EXPECT_FALSE(d.contains({1 + 1e-9, 1 + 1e-9}));
  EXPECT_TRUE(d.contains({1 - 1e-9, 1 - 1e-9}));
}

// Winding number of a closed polygon about x (independent of Domain2D's crossing rule).
int winding_number(const Eigen::Matrix2Xd& v, const Vector2d& x) {
  int w = 0;
  for (Eigen::Index i = 0; i < v.cols(); ++i) {
    const Vector2d a = v.col(i), b = v.col((i + 1) % v.cols());
    const double side = (b.x() - a.x()) * (x.y() - a.y()) - (x.x() - a.x()) * (b.y() - a.y());
    if (a.y() <= x.y()) {
      if (b.y() > x.y() && side > 0) ++w;
    } else if (b.y() <= x.y() && side < 0) {
      --w;
    }
  }
  return w;
}

TEST(Domain, ContainsAgreesWithWindingNumbersOnARandomStarWithHoles) {
  // A 300-vertex star-shaped outer loop (radius 1.5..2.5 by a fixed pseudo-random sequence)
  // with two holes; 20000 pseudo-random points (none within 1e-9 of the boundary in
  // practice) are classified as the winding numbers say: inside the outer and not in a hole.
  Eigen::Matrix2Xd star(2, 300);
  std::uint64_t state = 12345;
  auto uniform = [&state] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  for (int i = 0; i < 300; ++i) {
    const double r = 1.5 + uniform(), t = 2 * pi * i / 300;
    star.col(i) = r * Vector2d(std::cos(t), std::sin(t));
  }
  const efg::ClosedPolyline hole_a = efg::circle_polyline({0.5, 0.2}, 0.4, 50, 2);
  const efg::ClosedPolyline hole_b = efg::circle_polyline({-0.6, -0.5}, 0.3, 7, 3);
  const Domain2D d(efg::ClosedPolyline(star, 1), {hole_a, hole_b});
  int inside = 0;
  for (int k = 0; k < 20000; ++k) {
    const Vector2d x(5 * uniform() - 2.5, 5 * uniform() - 2.5);
    const bool expected = winding_number(star, x) != 0 && winding_number(hole_a.vertices, x) == 0 &&
                          winding_number(hole_b.vertices, x) == 0;
    ASSERT_EQ(d.contains(x), expected) << "point (" << x.x() << ", " << x.y() << ")";
    inside += expected;
  }
  EXPECT_GT(inside, 5000);  // both outcomes are exercised
  EXPECT_LT(inside, 15000);
}

TEST(Domain, ContainsOnAConcavePolygon) {
  // An L shape: the notch [1,2]x[1,2] is outside.
  Eigen::Matrix2Xd v(2, 6);
  v << 0, 2, 2, 1, 1, 0, 0, 0, 1, 1, 2, 2;
  const Domain2D d(efg::ClosedPolyline(v, 1));
  EXPECT_EQ(d.area(), 3.0);
  EXPECT_TRUE(d.contains({0.5, 1.5}));
  EXPECT_TRUE(d.contains({1.5, 0.5}));
  EXPECT_FALSE(d.contains({1.5, 1.5}));
  EXPECT_EQ(d.locate({1, 1}), efg::PointLocation::on_boundary);  // reflex vertex
  EXPECT_TRUE(d.contains({0.999, 1.001}));
  EXPECT_FALSE(d.contains({1.001, 1.001}));
}

TEST(Domain, PlateWithHoleAndAnnulusAreasConvergeToTheCurves) {
  // The polygon inscribed in a circle: area n/2 r^2 sin(2 pi / n) per full circle, so the
  // quarter arc of k chords removes k/2 r^2 sin(pi/(2k)).
  for (int k : {4, 16, 64}) {
    const Domain2D plate = Domain2D::quarter_plate_with_hole(5, 1, k);
    const double polygon = 25 - 0.5 * k * std::sin(pi / (2 * k));
    EXPECT_NEAR(plate.area(), polygon, 1e-13);
    EXPECT_EQ(plate.perimeter(efg::boundary_tag::left), 4.0);  // x = 0 from y = 1 to 5
    EXPECT_TRUE(plate.has_tag(efg::boundary_tag::hole));
  }
  // The arc ends exactly on the axes (no 6e-17 offsets), so the straight sides are exact.
  const Domain2D plate = Domain2D::quarter_plate_with_hole(5, 1, 7);
  for (const auto& s : plate.segments())
    if (s.tag == efg::boundary_tag::left) { EXPECT_EQ(s.start.x(), 0.0); }
  EXPECT_FALSE(plate.contains({0.5, 0.5}));
  EXPECT_TRUE(plate.contains({0.9, 0.9}));

  const Domain2D ring = Domain2D::annulus({1, 2}, 1, 2, 256, 128);
  const double ring_polygon = 128 * 4 * std::sin(2 * pi / 256) - 64 * std::sin(2 * pi / 128);
  EXPECT_NEAR(ring.area(), ring_polygon, 1e-12);
  // The chords' deficits r^2 pi x^2 / 6 (x = 2 pi / n) of the two circles are equal for these
  // counts; what is left is the O(x^4) term r^2 pi x^4 / 120, 1.1e-7 in all.
  EXPECT_NEAR(ring.area(), 3 * pi, 2e-7);
  EXPECT_FALSE(ring.contains({1, 2}));
  EXPECT_TRUE(ring.contains({2.5, 2}));
  EXPECT_FALSE(ring.contains({1, 4.1}));
  EXPECT_EQ(ring.hole_count(), 1);
}

TEST(Domain, PolylineBuilderArcsAndClosing) {
  // A half disc: diameter then a counter-clockwise arc back to the start.
  efg::PolylineBuilder b({-1, 0});
  b.line_to({1, 0}, 1).arc_to({0, 0}, {-1, 0}, 100, 2, true);
  const efg::ClosedPolyline half = b.close(2);
  EXPECT_EQ(half.size(), 101);  // the closing point equals the start and is dropped
  const Domain2D d(half);
  EXPECT_NEAR(d.area(), 50 * std::sin(pi / 100), 1e-14);
  EXPECT_NEAR(d.perimeter(1), 2.0, 1e-15);
  // An end point off the circle is refused.
  efg::PolylineBuilder bad({1, 0});
  expect_error([&] { bad.arc_to({0, 0}, {0, 2}, 8, 1, true); }, "radius");
}

TEST(Domain, ExtremeScalesGiveExactlyScaledAreasAndContainment) {
  // Scaling by s scales the shoelace area by s^2 up to round-off (s = 1e+-6 are not powers
  // of two): relative 1e-14. Tolerances are relative to the diameter, so contains() agrees.
  const Domain2D unit = Domain2D::quarter_plate_with_hole(1, 0.25, 32);
  for (double s : {1e-6, 1e6}) {
    Eigen::Matrix2Xd v = s * unit.outer().vertices;
    const Domain2D scaled(efg::ClosedPolyline(v, unit.outer().tags));
    EXPECT_NEAR(scaled.area() / (s * s), unit.area(), 1e-14 * unit.area());
    EXPECT_TRUE(scaled.contains(Vector2d(0.5, 0.5) * s));
    EXPECT_FALSE(scaled.contains(Vector2d(0.1, 0.1) * s));
    EXPECT_EQ(scaled.locate(Vector2d(1, 0.5) * s), efg::PointLocation::on_boundary);
    EXPECT_FALSE(scaled.contains(Vector2d(1 + 1e-9, 0.5) * s));
  }
  // A beam of aspect ratio 100.
  const Domain2D beam = Domain2D::rectangle({0, 0}, {100, 1});
  EXPECT_EQ(beam.area(), 100.0);
  EXPECT_TRUE(beam.contains({99.99, 0.99}));
  EXPECT_FALSE(beam.contains({50, 1.001}));
}

TEST(Domain, BadInputIsNamed) {
  efg::test::FpeTrapsOff guard;  // NaN is fed on purpose
  Eigen::Matrix2Xd two(2, 2);
  two << 0, 1, 0, 1;
  expect_error([&] { Domain2D(efg::ClosedPolyline(two, 1)); }, "2 vertices, expected at least 3");
  Eigen::Matrix2Xd nan = square(0, 1);
  nan(1, 2) = std::numeric_limits<double>::quiet_NaN();
  expect_error([&] { Domain2D(efg::ClosedPolyline(nan, 1)); }, "vertex 2");
  Eigen::Matrix2Xd inf = square(0, 1);
  inf(0, 1) = std::numeric_limits<double>::infinity();
  expect_error([&] { Domain2D(efg::ClosedPolyline(inf, 1)); }, "expected finite coordinates");
  Eigen::Matrix2Xd repeated(2, 5);
  repeated << 0, 1, 1, 0, 0, 0, 0, 1, 1, 0;
  expect_error([&] { Domain2D(efg::ClosedPolyline(repeated, 1)); }, "do not repeat the first vertex");
  Eigen::Matrix2Xd doubled(2, 5);
  doubled << 0, 1, 1, 1, 0, 0, 0, 1, 1, 1;
  expect_error([&] { Domain2D(efg::ClosedPolyline(doubled, 1)); }, "zero length");
  Eigen::Matrix2Xd line(2, 3);
  line << 0, 1, 2, 0, 1, 2;
  expect_error([&] { Domain2D(efg::ClosedPolyline(line, 1)); }, "zero area");
  Eigen::Matrix2Xd bowtie(2, 4);
  bowtie << 0, 2, 2, 0, 0, 2, 0, 1;  // (0,0) (2,2) (2,0) (0,1): signed area -1
  expect_error([&] { Domain2D(efg::ClosedPolyline(bowtie, 1)); }, "crosses");
  expect_error([&] { Domain2D(efg::ClosedPolyline(square(0, 1), {1, 2, 3})); }, "3 segment tags for 4 vertices");
  // A loop touching itself at a vertex (two triangles joined at (1, 1)) is not simple.
  Eigen::Matrix2Xd touching(2, 6);
  touching << 0, 1, 2, 2, 1, 0, 0, 1, 0, 2, 1, 2;
  expect_error([&] { Domain2D(efg::ClosedPolyline(touching, 1)); }, "crosses");
  // A triangle is fine; a spike folding back onto itself is not (its tip segment returns onto
  // the previous one, which the next segment then touches).
  Eigen::Matrix2Xd triangle(2, 3);
  triangle << 0, 1, 0, 0, 0, 1;
  EXPECT_EQ(Domain2D(efg::ClosedPolyline(triangle, 1)).area(), 0.5);
  Eigen::Matrix2Xd spike(2, 5);
  spike << 0, 1, 1, 1, 0, 0, 0, 2, 1, 1;  // up to (1, 2), then back down to (1, 1)
  expect_error([&] { Domain2D(efg::ClosedPolyline(spike, 1)); }, "crosses");
  // Holes outside, crossing the outer boundary, nested in another hole.
  expect_error([&] { Domain2D(efg::ClosedPolyline(square(0, 1), 1), {efg::ClosedPolyline(square(2, 3), 2)}); },
               "hole 0 (first vertex (2, 2)) lies outside the outer boundary");
  expect_error([&] { Domain2D(efg::ClosedPolyline(square(0, 2), 1), {efg::ClosedPolyline(square(1, 3), 2)}); },
               "crosses");
  expect_error(
      [&] {
        Domain2D(efg::ClosedPolyline(square(0, 10), 1),
                 {efg::ClosedPolyline(square(1, 5), 2), efg::ClosedPolyline(square(2, 3), 2)});
      },
      "hole 1 lies inside hole 0");
  expect_error([&] { Domain2D::rectangle({0, 0}, {0, 1}); }, "must exceed lo");
  expect_error([&] { Domain2D::quarter_plate_with_hole(1, 2, 8); }, "0 < radius < side");
  expect_error([&] { Domain2D::annulus({0, 0}, 2, 1, 8, 8); }, "0 < inner < outer");
  expect_error([&] { efg::circle_polyline({0, 0}, 1, 2, 1); }, "segments = 2");
  const Domain2D d = Domain2D::rectangle({0, 0}, {1, 1});
  expect_error([&] { d.contains({std::numeric_limits<double>::quiet_NaN(), 0}); }, "expected finite");
}

}  // namespace
