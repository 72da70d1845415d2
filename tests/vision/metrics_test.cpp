// Dice, rasterisation and contour distances (efg/vision/metrics.hpp).
#include "efg/vision/metrics.hpp"

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/circle.hpp"
#include "support/fpe_guard.hpp"

namespace {

using efg::Index;
using efg::vision::Closure;
using efg::vision::Contour;
using efg::vision::Mask;
using ::testing::HasSubstr;
using efg::test::circle_contour;

TEST(Dice, KnownOverlaps) {
  // Identical masks 1, disjoint 0, half-overlapping strips 2*1/(2+2) = 0.5, both empty 1.
  Mask a = Mask::Constant(4, 6, false), b = Mask::Constant(4, 6, false);
  EXPECT_EQ(efg::vision::dice(a, b), 1.0);
  a.block(0, 0, 4, 2).setConstant(true);
  EXPECT_EQ(efg::vision::dice(a, a), 1.0);
  b.block(0, 4, 4, 2).setConstant(true);
  EXPECT_EQ(efg::vision::dice(a, b), 0.0);
  b.setConstant(false);
  b.block(0, 1, 4, 2).setConstant(true);
  EXPECT_DOUBLE_EQ(efg::vision::dice(a, b), 0.5);
}

TEST(Dice, TwoOffsetDisksMatchTheLensArea) {
  // Two disks of radius R = 40 with centres d = 30 apart: Dice = lens area / (pi R^2), lens area
  // 2 R^2 acos(d / 2R) - (d / 2) sqrt(4 R^2 - d^2). Rasterised at pixel centres the areas are off
  // by the lattice-point error (a few pixels out of ~5000; Dice off by 4e-5 here); tolerance 1e-3.
  const double R = 40, d = 30;
  const Mask a = efg::vision::rasterize(circle_contour({60.3, 70.1}, R, 4000), 140, 160);
  const Mask b = efg::vision::rasterize(circle_contour({90.3, 70.1}, R, 4000), 140, 160);
  const double lens = 2 * R * R * std::acos(d / (2 * R)) - d / 2 * std::sqrt(4 * R * R - d * d);
  EXPECT_NEAR(efg::vision::dice(a, b), lens / (M_PI * R * R), 1e-3);
}

TEST(Dice, BadInputIsRejected) {
  EXPECT_THAT([] { efg::vision::dice(Mask(0, 0), Mask(0, 0)); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("mask is empty")));
  EXPECT_THAT([] { efg::vision::dice(Mask::Constant(3, 4, true), Mask::Constant(4, 3, true)); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("mask sizes differ (3 x 4 vs 4 x 3)")));
}

TEST(Rasterize, PixelCentresInsideThePolygon) {
  // The square (1.5, 1.5)-(4.5, 4.5) contains exactly the centres with x, y in {2, 3, 4}; the
  // orientation of the polygon does not matter.
  const Contour square{{1.5, 1.5}, {4.5, 1.5}, {4.5, 4.5}, {1.5, 4.5}};
  const Contour reversed(square.rbegin(), square.rend());
  for (const Contour* poly : {&square, &reversed}) {
    const Mask m = efg::vision::rasterize(*poly, 7, 8);
    EXPECT_EQ(m.count(), 9);
    EXPECT_TRUE(m.block(2, 2, 3, 3).all());
  }
  // Right triangle with legs on x = -0.5 and y = 9.5 and hypotenuse x = y: pixel (r, c) is
  // inside iff c < r (centres on the hypotenuse, c == r, are on the edge and not checked).
  const Mask tri = efg::vision::rasterize(Contour{{-0.5, -0.5}, {-0.5, 9.5}, {9.5, 9.5}}, 10, 10);
  for (Index c = 0; c < 10; ++c)
    for (Index r = 0; r < 10; ++r)
      if (c != r) {
        EXPECT_EQ(tri(r, c), c < r) << "pixel (" << r << ", " << c << ")";
      }
}

TEST(Rasterize, NestedPolygonsMakeAHole) {
  // Even-odd rule: a square inside a square leaves its interior outside the mask.
  const Contour outer{{0.5, 0.5}, {8.5, 0.5}, {8.5, 8.5}, {0.5, 8.5}};
  const Contour inner{{2.5, 2.5}, {6.5, 2.5}, {6.5, 6.5}, {2.5, 6.5}};
  const Mask m = efg::vision::rasterize(std::vector<Contour>{outer, inner}, 10, 10);
  EXPECT_EQ(m.count(), 8 * 8 - 4 * 4);
  EXPECT_FALSE(m(4, 4));
  EXPECT_TRUE(m(1, 1));
}

TEST(Rasterize, PolygonPartlyOutsideTheImage) {
  // Only the part inside the image is marked; no out-of-range writes (ASan run).
  const Mask m = efg::vision::rasterize(Contour{{-50.5, -50.5}, {2.5, -50.5}, {2.5, 1e3}, {-50.5, 1e3}}, 6, 6);
  EXPECT_EQ(m.count(), 3 * 6);
  EXPECT_TRUE(m.leftCols(3).all());
}

TEST(Rasterize, BadInputIsRejected) {
  efg::test::FpeTrapsOff guard;
  const Contour square{{1.5, 1.5}, {4.5, 1.5}, {4.5, 4.5}, {1.5, 4.5}};
  EXPECT_THAT([&] { efg::vision::rasterize(square, 0, 5); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("image size 0 x 5, expected positive")));
  EXPECT_THAT([] { efg::vision::rasterize(Contour{{0, 0}, {1, 1}}, 5, 5); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("polygon has 2 points, expected at least 3")));
  EXPECT_THAT([] { efg::vision::rasterize(std::vector<Contour>{}, 5, 5); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("no polygons")));
  EXPECT_THAT([] { efg::vision::rasterize(Contour{{0, 0}, {1, std::nan("")}, {2, 0}}, 5, 5); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("point 1 = (1, nan) is not finite")));
}

// Coordinates near the double range (+-1e308) made the crossing x = p.x + (y - p.y) dx / dy
// NaN and its cast to a pixel index undefined; they are refused, while a polygon 1e14 px
// across is rasterised exactly.
TEST(Rasterize, HugeCoordinatesAreRefusedOrExact) {
  const Contour huge{{-1e308, -1e308}, {1e308, -1e308}, {0, 1e308}};
  EXPECT_THAT([&] { efg::vision::rasterize(huge, 5, 5); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("polygon point 0 = (-1e+308, -1e+308) is beyond |x|, |y| <=")));
  EXPECT_THAT([&] { efg::vision::hausdorff_distance(huge, Contour{{0, 0}}); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("contour a point 0 = (-1e+308, -1e+308) is beyond")));
  const Contour wide{{-1e14, -1e14}, {1e14, -1e14}, {0, 1e14}};
  EXPECT_TRUE(efg::vision::rasterize(wide, 5, 5).all());
  const Contour sliver{{-1e14, 2.2}, {1e14, 2.2}, {1e14, 2.8}, {-1e14, 2.8}};  // between two rows of centres
  const efg::vision::Mask row = efg::vision::rasterize(sliver, 5, 5);
  EXPECT_EQ(row.count(), 0);
  const Contour band{{-1e14, 1.5}, {1e14, 1.5}, {1e14, 2.5}, {-1e14, 2.5}};
  const efg::vision::Mask rows = efg::vision::rasterize(band, 5, 5);
  EXPECT_EQ(rows.count(), 5);
  EXPECT_TRUE(rows.row(2).all());
}

TEST(ContourDistance, ConcentricCirclesAreTheRadiusDifferenceApart) {
  // Every point of one circle is |R1 - R2| from the other; the polylines deviate from the
  // circles by the sagitta (spacing^2 / 8R < 1e-4 px with 2000 points), hence 1e-3.
  const Contour a = circle_contour({50, 40}, 20, 2000), b = circle_contour({50, 40}, 25, 2000);
  EXPECT_NEAR(efg::vision::hausdorff_distance(a, b), 5.0, 1e-3);
  EXPECT_NEAR(efg::vision::hausdorff_distance(b, a), 5.0, 1e-3);
  EXPECT_NEAR(efg::vision::mean_contour_distance(a, b), 5.0, 1e-3);
  EXPECT_NEAR(efg::vision::hausdorff_distance(a, a), 0.0, 1e-12);
  EXPECT_NEAR(efg::vision::mean_contour_distance(a, a), 0.0, 1e-12);
}

TEST(ContourDistance, ShiftedCircle) {
  // Circle of radius 50 shifted by delta = 0.5 along x: the point at angle t is
  // |delta cos t| + O(delta^2 / R) from the other circle, so Hausdorff = delta (at t = 0, pi)
  // and the mean is 2 delta / pi; the O(delta^2 / 2R) = 0.0025 term bounds the tolerance.
  const double delta = 0.5;
  const Contour a = circle_contour({60, 60}, 50, 4000), b = circle_contour({60 + delta, 60}, 50, 4000);
  EXPECT_NEAR(efg::vision::hausdorff_distance(a, b), delta, 1e-3);
  EXPECT_NEAR(efg::vision::mean_contour_distance(a, b), 2 * delta / M_PI, 3e-3);
}

TEST(ContourDistance, MeanIsWeightedByArcLength) {
  // The segment [0, 10] x {0} sampled evenly and very unevenly, against the segment
  // (-5, 0) -> (15, 4) on the line y = 1 + 0.2 x. Every point (x, 0) projects inside that segment,
  // at distance (1 + 0.2 x) / sqrt(1.04), linear along the contour, so the arc-length weighted
  // (trapezoid) mean is exactly 2 / sqrt(1.04) for both samplings; a plain per-point mean of the
  // uneven sampling would be about 1.1. The other direction uses the two vertices of the second
  // segment, 5 and sqrt(41) from the first: mean (5 + sqrt(41)) / 2.
  const Contour even{{0, 0}, {5, 0}, {10, 0}};
  Contour uneven{{0, 0}};
  for (int k = 1; k <= 50; ++k) uneven.push_back({0.02 * k, 0});  // crowded near x = 0
  uneven.push_back({10, 0});
  const Contour other{{-5, 0}, {15, 4}};
  const double expected = 0.5 * (2 / std::sqrt(1.04) + (5 + std::sqrt(41.0)) / 2);
  EXPECT_NEAR(efg::vision::mean_contour_distance(even, other, Closure::open), expected, 1e-12);
  EXPECT_NEAR(efg::vision::mean_contour_distance(uneven, other, Closure::open), expected, 1e-12);
}

TEST(ContourDistance, ClosureDecidesTheClosingSegment) {
  // For the polyline (0,0) -> (10,0) -> (10,10) the point (1, 9) is 9 away when open, but only
  // |1 - 9| / sqrt(2) from the closing segment (10,10) -> (0,0) when closed.
  const Contour l{{0, 0}, {10, 0}, {10, 10}};
  EXPECT_NEAR(efg::vision::distance_to_contour({1, 9}, l, Closure::open), 9.0, 1e-12);
  EXPECT_NEAR(efg::vision::distance_to_contour({1, 9}, l, Closure::closed), 8 / std::sqrt(2.0), 1e-12);
  // Open parallel segments 2 apart.
  const Contour s1{{0, 0}, {10, 0}}, s2{{0, 2}, {10, 2}};
  EXPECT_NEAR(efg::vision::hausdorff_distance(s1, s2, Closure::open), 2.0, 1e-12);
  EXPECT_NEAR(efg::vision::mean_contour_distance(s1, s2, Closure::open), 2.0, 1e-12);
  // A single point is a degenerate contour: distances are point distances.
  EXPECT_NEAR(efg::vision::hausdorff_distance(Contour{{0, 0}}, Contour{{3, 4}}), 5.0, 1e-12);
}

TEST(ContourDistance, BadInputIsRejected) {
  efg::test::FpeTrapsOff guard;
  const Contour ok{{0, 0}, {1, 0}, {1, 1}};
  EXPECT_THAT([&] { efg::vision::hausdorff_distance(Contour{}, ok); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("contour a has 0 points, expected at least 1")));
  EXPECT_THAT([&] { efg::vision::mean_contour_distance(ok, Contour{}); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("contour b has 0 points")));
  EXPECT_THAT([&] { efg::vision::hausdorff_distance(ok, Contour{{0, std::numeric_limits<double>::infinity()}}); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("contour b point 0 = (0, inf) is not finite")));
  EXPECT_THAT([&] { efg::vision::distance_to_contour({0, 0}, Contour{}); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("contour has 0 points")));
}

}  // namespace
