// The elastic annulus (efg/apps/annulus.hpp) on the ring phantoms of issue 9 (efg/vision/
// ring_phantoms.hpp): accuracy at 5 dB, thin and elliptic walls, large initialisation with
// refinement, 0 dB, the lazy rebuild against rebuilding every step, the FEM baseline, and bad
// input.
#include <cmath>
#include <cstdio>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "efg/apps/annulus.hpp"
#include "efg/apps/tagged_wall.hpp"
#include "efg/vision/ring_phantoms.hpp"
#include "efg/vision/tag_detection.hpp"
#include "efg/vision/tagged_mri.hpp"
#include "support/circle.hpp"
#include "support/error_of.hpp"

namespace {

using efg::Index;
using efg::apps::AnnulusOptions;
using efg::apps::AnnulusResult;
using efg::apps::AnnulusStop;
using testing::HasSubstr;
namespace vision = efg::vision;
namespace apps = efg::apps;

struct Segmentation {
  AnnulusResult result;
  apps::AnnulusMetrics metrics;
};

// Phantom of `shape` at `snr_db`, initial contours the true ones scaled about the centre by
// `scale` and shifted by `offset`, segmented from the image.
enum class Method { efg, fem };

Segmentation segment(const vision::RingShape& shape, double snr_db, double inner_scale, double outer_scale,
                     const Eigen::Vector2d& offset = {0, 0}, const AnnulusOptions& options = {}, Index size = 128,
                     Method method = Method::efg) {
  const vision::Phantom ph = vision::ring_shape_phantom(size, size, shape);
  const Eigen::ArrayXXd image = std::isfinite(snr_db) ? vision::add_gaussian_noise(ph.image, snr_db, 11) : ph.image;
  const std::vector<vision::Contour> truth = vision::ring_contours(shape);
  auto initial = [&](const vision::Contour& c, double s) {
    vision::Contour out;
    for (std::size_t k = 0; k < c.size(); k += 8) out.push_back(shape.centre + offset + s * (c[k] - shape.centre));
    return out;
  };
  Segmentation r;
  const vision::Contour inner = initial(truth[0], inner_scale), outer = initial(truth[1], outer_scale);
  r.result = method == Method::fem ? apps::segment_annulus_fem(image, inner, outer, options)
                                   : apps::segment_annulus(image, inner, outer, options);
  r.metrics = apps::annulus_metrics(r.result, truth[0], truth[1], ph.mask);
  std::printf("  %s stop=%s iterations=%d rebuilds=%d refinements=%d nodes=%td dice=%.4f mcd_in=%.3f mcd_out=%.3f haus_in=%.3f "
              "haus_out=%.3f time_s=%.3f\n",
              method == Method::fem ? "fem" : "efg", apps::to_string(r.result.stop), r.result.iterations,
              r.result.rebuilds, r.result.refinements, r.result.nodes.cols(),
              r.metrics.dice, r.metrics.mcd_inner, r.metrics.mcd_outer, r.metrics.hausdorff_inner,
              r.metrics.hausdorff_outer, r.result.times.total);
  return r;
}

// No point of one boundary inside the other's region on the wrong side: the inner polygon lies
// strictly inside the outer one and they share no segment crossing.
void expect_no_crossing(const AnnulusResult& r) {
  std::size_t i = 0, j = 0;
  EXPECT_FALSE(apps::detail::first_crossing(r.inner, r.outer, false, i, j)) << "segments " << i << ", " << j;
  for (const auto& p : r.inner) EXPECT_TRUE(apps::detail::inside_polygon(p, r.outer));
}

vision::RingShape circular(double wall = 12) {
  vision::RingShape s;
  s.centre = {64, 64};
  s.inner_x = s.inner_y = 26;
  s.wall = wall;
  return s;
}

// The issue's targets for the circular ring at 5 dB.
void expect_issue_targets(const Segmentation& r) {
  EXPECT_EQ(r.result.stop, AnnulusStop::converged);
  EXPECT_GE(r.metrics.dice, 0.95);
  EXPECT_LE(r.metrics.mcd_inner, 0.5);
  EXPECT_LE(r.metrics.mcd_outer, 0.5);
  EXPECT_LE(r.metrics.hausdorff(), 2.0);
  expect_no_crossing(r.result);
}

TEST(Annulus, CircularRingAt5dBMeetsTheIssueTargets) { expect_issue_targets(segment(circular(), 5, 0.85, 1.15)); }

// The end-diastolic wall of the tagged-MRI phantom (issue 11): fresh tags average the wall down
// to the blood's level, so the annulus runs on frame 0's harmonic magnitude (bright where the
// tissue is tagged), from circles a quarter of the wall outside the true wall. Measured Dice at
// 128 x 128 (the demo's scene): 0.898 at SNR 10, 0.889 at SNR 5 (the grey closing of the frame
// used before reached 0.63-0.68, its inner boundary collapsing). At 64 x 64 the wall comes
// within 6 px of the border, inside the band-pass window, and SNR 5 did not converge.
TEST(Annulus, TaggedEndDiastolicWallOnItsHarmonicMagnitude) {
  for (const double snr : {10.0, 5.0}) {
    vision::TaggedMriParams p;
    p.rows = p.cols = 128;
    p.snr = snr;
    p.tag_offset_mm = 1.7;
    const vision::TaggedMriPhantom ph(p);
    const double r_in = ph.endo_radius_px(0), r_out = ph.epi_radius_px(0), wall = r_out - r_in;
    const auto circle = [&](double radius, int points) {
      vision::Contour c;
      for (int i = 0; i < points; ++i) {
        const double t = 2 * efg::pi * i / points;
        c.push_back(ph.centre() + radius * Eigen::Vector2d(std::cos(t), std::sin(t)));
      }
      return c;
    };
    // The annulus stops where its image force balances, about 1.5 px into the blood and 0.7 px
    // into the background on the blurred magnitude; fitting the blurred wall's profile along
    // each normal (vision::fit_blurred_wall, the window's sigma) brings the edges back.
    const apps::TaggedWallSegmentation seg =
        apps::segment_tagged_wall(ph.image(0), ph.tag_grid(), circle(r_in - 0.25 * wall, 48), circle(r_out + 0.25 * wall, 64));
    const AnnulusResult& r = seg.annulus;
    const double dice = vision::dice(r.mask(128, 128), ph.mask(0));
    std::printf("  tagged ED wall, SNR %g: %s after %d iterations, dice %.4f\n", snr, apps::to_string(r.stop),
                r.iterations, dice);
    EXPECT_EQ(r.stop, AnnulusStop::converged) << snr;
    EXPECT_GT(dice, 0.86) << snr;
    const double refined = vision::dice(vision::rasterize({seg.wall.epicardium, seg.wall.endocardium}, 128, 128), ph.mask(0));
    std::printf("  refined on the blurred wall's profile: dice %.4f (%zu + %zu vertices unfitted)\n", refined,
                seg.unfitted_inner, seg.unfitted_outer);
    // Measured: SNR 10 0.898 -> 0.920, SNR 5 0.889 -> 0.877: at SNR 5 the rays' noise outweighs
    // the annulus's bias, and the refinement does not help.
    if (snr >= 10) {
      EXPECT_GT(refined, dice + 0.015) << snr;
      EXPECT_GT(refined, 0.91) << snr;
    } else {
      EXPECT_GT(refined, dice - 0.03) << snr;
    }
  }
}

// Noise seed 2 at SNR 5: a stretch of the inner contour folds, and re-spacing its particles
// made it cross itself, which threw from the domain builder. The run now ends as a crossing
// step does (stop = crossing), with the last contours that did not cross.
TEST(Annulus, ReSpacingThatWouldCrossEndsTheRun) {
  vision::TaggedMriParams p;
  p.rows = p.cols = 128;
  p.snr = 5;
  p.seed = 2;
  p.tag_offset_mm = 1.7;
  const vision::TaggedMriPhantom ph(p);
  const Eigen::ArrayXXd magnitude = vision::harmonic_magnitude(ph.image(0), ph.tag_grid());
  const double r_in = ph.endo_radius_px(0), r_out = ph.epi_radius_px(0), wall = r_out - r_in;
  AnnulusResult r;
  ASSERT_NO_THROW(r = apps::segment_annulus(magnitude, efg::test::circle_contour(ph.centre(), r_in - 0.25 * wall, 48),
                                            efg::test::circle_contour(ph.centre(), r_out + 0.25 * wall, 64)));
  const double dice = vision::dice(r.mask(128, 128), ph.mask(0));
  std::printf("  SNR 5, seed 2: %s after %d iterations, dice %.4f\n", apps::to_string(r.stop), r.iterations, dice);
  EXPECT_EQ(r.stop, AnnulusStop::crossing);
  expect_no_crossing(r);
  EXPECT_GT(dice, 0.75);  // measured 0.823: the wall is found, short of converged
}

TEST(Annulus, ThinWallEachBoundaryOnItsOwnEdge) {
  // 3 px wall: both initial contours start outside the wall's own side by 4 px.
  vision::RingShape s = circular(3);
  s.inner_x = s.inner_y = 30;
  const Segmentation r = segment(s, 20, 26.0 / 30, 37.0 / 33);
  EXPECT_EQ(r.result.stop, AnnulusStop::converged);
  EXPECT_LE(r.metrics.mcd_inner, 1.0);
  EXPECT_LE(r.metrics.mcd_outer, 1.0);
  expect_no_crossing(r.result);
}

TEST(Annulus, EllipticRingAxisRatioTwo) {
  vision::RingShape s;
  s.centre = {64, 64};
  s.inner_x = 36;
  s.inner_y = 18;
  s.wall = 10;
  const Segmentation r = segment(s, 10, 0.85, 1.12);
  EXPECT_EQ(r.result.stop, AnnulusStop::converged);
  EXPECT_LE(r.metrics.mcd_inner, 1.0);
  EXPECT_LE(r.metrics.mcd_outer, 1.0);
  expect_no_crossing(r.result);
}

TEST(Annulus, LargeInitialisationWithRefinement) {
  // The issue's 1.6x radii: inner 26 -> 41.6, outer 38 -> 60.8 (the inner start lies beyond
  // the true outer edge, which only the polarity split makes passable).
  const Segmentation r = segment(circular(), 5, 1.6, 1.6);
  EXPECT_EQ(r.result.stop, AnnulusStop::converged);
  EXPECT_GT(r.result.refinements, 0);
  EXPECT_GE(r.metrics.dice, 0.93);
  expect_no_crossing(r.result);
}

TEST(Annulus, OffsetByHalfTheWall) {
  const Segmentation r = segment(circular(), 5, 1.0, 1.0, {6, 0});
  EXPECT_EQ(r.result.stop, AnnulusStop::converged);
  EXPECT_GE(r.metrics.dice, 0.93);
  expect_no_crossing(r.result);
}

TEST(Annulus, ZeroDecibelsStaysBounded) {
  const Segmentation r = segment(circular(), 0, 0.85, 1.15);
  EXPECT_NE(r.result.stop, AnnulusStop::crossing);
  // Measured: Dice 0.980, mean distances 0.20 / 0.28 px, Hausdorff 1.08 px (bounded: within
  // the 5 dB targets' order, not required to meet them).
  EXPECT_GE(r.metrics.dice, 0.95);
  EXPECT_LE(r.metrics.hausdorff(), 2.5);
  expect_no_crossing(r.result);
}

TEST(Annulus, ResultMaskIsTheWallBetweenTheContours) {
  const Segmentation r = segment(circular(), 20, 0.9, 1.1);
  const vision::Mask m = r.result.mask(128, 128);
  EXPECT_FALSE(m(64, 64));              // the cavity
  EXPECT_TRUE(m(64, 64 + 26 + 6));      // mid-wall
  EXPECT_FALSE(m(64, 64 + 26 + 12 + 6));  // outside
}

TEST(Annulus, RefinementRemovesNodesWhereTheWallIsCompressed) {
  // Initial wall 27 px (inner x0.85, outer x1.3) closing to the true 12 px: the radial pairs
  // compress to ~0.45 of their seeded distance, which the interior indicator sees (the boundary
  // gaps stay in the band). Measured: 5 refinements, 336 nodes at the end against 769 for the
  // first cloud moved without refinement; both meet the targets.
  const Segmentation refined = segment(circular(), 5, 0.85, 1.3);
  AnnulusOptions fixed_cloud;
  fixed_cloud.refine = false;
  const Segmentation moved = segment(circular(), 5, 0.85, 1.3, {0, 0}, fixed_cloud);
  EXPECT_GT(refined.result.refinements, 0);
  EXPECT_EQ(moved.result.refinements, 0);
  EXPECT_LT(refined.result.nodes.cols(), moved.result.nodes.cols() * 2 / 3);
  expect_issue_targets(refined);
  expect_issue_targets(moved);
}

TEST(Annulus, LazyRebuildAgreesWithRebuildingEveryStep) {
  // rebuild_after = 0 is the plain updated-Lagrangian iteration (a new K every step); the
  // default re-factorises only after a node moved half a spacing. Measured: 25 rebuilds against
  // 7, the boundaries within 0.01 px of each other on average.
  AnnulusOptions every;
  every.rebuild_after = 0;
  const Segmentation plain = segment(circular(), 5, 0.85, 1.15, {0, 0}, every);
  const Segmentation lazy = segment(circular(), 5, 0.85, 1.15);
  EXPECT_EQ(plain.result.rebuilds, plain.result.iterations);
  EXPECT_LT(2 * lazy.result.rebuilds, lazy.result.iterations);
  EXPECT_EQ(lazy.result.stop, AnnulusStop::converged);
  EXPECT_LE(vision::mean_contour_distance(lazy.result.inner, plain.result.inner), 0.1);
  EXPECT_LE(vision::mean_contour_distance(lazy.result.outer, plain.result.outer), 0.1);
  EXPECT_GE(lazy.metrics.dice, 0.95);
}

TEST(Annulus, OverlargeStepEndsTheRunInsteadOfThrowing) {
  // kappa = 20: a boundary may jump 20 px per step, so the inner one leaves the outer one whole
  // within a few steps; the run stops (crossing) with the last valid ring, no efg::Error.
  AnnulusOptions o;
  o.kappa = 20;
  o.max_iterations = 60;
  const Segmentation r = segment(circular(), 5, 0.85, 1.15, {0, 0}, o);
  EXPECT_EQ(r.result.stop, AnnulusStop::crossing);
  expect_no_crossing(r.result);
}

TEST(AnnulusFem, CircularRingAt5dBMeetsTheSameTargets) {
  // The P1 baseline on the initial mesh (measured: Dice 0.992, 0.11 / 0.16 px, 22 iterations).
  expect_issue_targets(segment(circular(), 5, 0.85, 1.15, {0, 0}, {}, 128, Method::fem));
}

TEST(AnnulusFem, LargeInitialisationWithoutRemeshing) {
  // The issue's 1.6x start: radial compression of the mesh to 1 / 1.6 keeps its triangles
  // valid, and FEM is not worse here (measured Dice 0.991 against EFG's 0.991).
  const Segmentation r = segment(circular(), 5, 1.6, 1.6, {0, 0}, {}, 128, Method::fem);
  EXPECT_EQ(r.result.stop, AnnulusStop::converged);
  EXPECT_GE(r.metrics.dice, 0.93);
  expect_no_crossing(r.result);
}

TEST(AnnulusFem, InvertingStepEndsTheRun) {
  // kappa = 5: the first steps fold the inner triangles (measured: inverted at step 4); the
  // last valid mesh is returned, every triangle positive.
  AnnulusOptions o;
  o.kappa = 5;
  const Segmentation r = segment(circular(), 5, 0.85, 1.15, {0, 0}, o, 128, Method::fem);
  EXPECT_EQ(r.result.stop, AnnulusStop::inverted);
  EXPECT_LT(r.result.iterations, 20);
  expect_no_crossing(r.result);
}

TEST(RingPhantoms, ShapesHaveTheirExactWalls) {
  vision::RingShape s = circular();
  s.wall_variation = 0.5;
  s.outer_offset = {2, 1};
  const std::vector<vision::Contour> c = vision::ring_contours(s);
  const vision::Phantom ph = vision::ring_shape_phantom(128, 128, s);
  EXPECT_EQ(ph.contours.size(), 2u);
  // Along +x (t = 0): inner at 26, outer at 26 + 12 * 1.5 + 2 (offset along x).
  EXPECT_NEAR(c[0][0].x() - 64, 26, 1e-12);
  EXPECT_NEAR(c[1][0].x() - 64, 26 + 18 + 2, 1e-12);
  EXPECT_TRUE(ph.mask(64, 64 + 26 + 9));
  EXPECT_FALSE(ph.mask(64, 64 + 26 + 21));
  EXPECT_FALSE(ph.mask(64, 64));
  EXPECT_THAT(efg::test::error_of([&] {
                vision::RingShape bad = circular();
                bad.wall_variation = 1.2;
                vision::ring_contours(bad);
              }),
              HasSubstr("wall_variation = 1.2"));
  EXPECT_THAT(efg::test::error_of([&] {
                vision::RingShape bad = circular(3);
                bad.outer_offset = {4, 0};
                vision::ring_contours(bad);
              }),
              HasSubstr("thinnest part"));
}

class AnnulusBadInput : public testing::Test {
protected:
  vision::VectorField field{Eigen::ArrayXXd::Zero(128, 128), Eigen::ArrayXXd::Zero(128, 128)};
  vision::Contour circle(double r, Index n = 64, bool clockwise = false, Eigen::Vector2d c = {64, 64}) {
    return apps::to_contour(clockwise ? Eigen::Matrix2Xd(apps::circle_contour(c, r, n).rowwise().reverse())
                                      : apps::circle_contour(c, r, n));
  }
  std::string error(const vision::Contour& inner, const vision::Contour& outer, const AnnulusOptions& o = {}) {
    return efg::test::error_of([&] { apps::segment_annulus(field, inner, outer, o); });
  }
};

TEST_F(AnnulusBadInput, CrossingContours) {
  EXPECT_THAT(error(circle(20), circle(20, 64, false, {80, 64})), HasSubstr("crosses the outer one"));
}

TEST_F(AnnulusBadInput, InnerOutsideOuter) {
  EXPECT_THAT(error(circle(30), circle(20)), HasSubstr("inner contour lies outside the outer one"));
  EXPECT_THAT(error(circle(10, 64, false, {20, 20}), circle(10, 64, false, {90, 90})),
              HasSubstr("inner contour lies outside the outer one"));
}

TEST_F(AnnulusBadInput, MixedOrientation) {
  EXPECT_THAT(error(circle(20, 64, true), circle(30)), HasSubstr("mixed orientation"));
}

TEST_F(AnnulusBadInput, SelfCrossingContour) {
  vision::Contour bow{{40, 40}, {80, 80}, {80, 40}, {40, 80}};
  EXPECT_THAT(error(circle(5), bow), HasSubstr("outer contour crosses itself"));
}

TEST_F(AnnulusBadInput, TooFewNodesForTheBasis) {
  AnnulusOptions o;
  o.spacing = 20;
  EXPECT_THAT(error(circle(10), circle(30), o), HasSubstr("inner contour gives 3 particles at spacing 20"));
}

TEST_F(AnnulusBadInput, ForceFieldSmallerThanTheImage) {
  AnnulusOptions o;
  o.image_rows = 256;
  o.image_cols = 256;
  EXPECT_THAT(error(circle(10), circle(30), o), HasSubstr("force field 128 x 128 is smaller than the image 256 x 256"));
  EXPECT_THAT(error(circle(10), circle(70)), HasSubstr("lies outside the force field"));
}

TEST_F(AnnulusBadInput, FemBaselineChecksTheSameAndNeedsStarShapes) {
  auto fem_error = [&](const vision::Contour& inner, const vision::Contour& outer) {
    return efg::test::error_of([&] { apps::segment_annulus_fem(field, inner, outer); });
  };
  EXPECT_THAT(fem_error(circle(20, 64, true), circle(30)), HasSubstr("segment_annulus_fem: contours of mixed orientation"));
  EXPECT_THAT(fem_error(circle(30), circle(20)), HasSubstr("inner contour lies outside the outer one"));
  // An overhang: vertex 1 of a 64-gon pulled back to -20 degrees at half the radius, so rays
  // between -20 and 0 degrees from the centre meet the outer polygon three times.
  vision::Contour notched = circle(40);
  notched[1] = Eigen::Vector2d(64 + 20 * std::cos(-0.349), 64 + 20 * std::sin(-0.349));
  EXPECT_THAT(fem_error(circle(5), notched), HasSubstr("meets the outer polygon 3 times"));
}

TEST_F(AnnulusBadInput, Options) {
  AnnulusOptions o;
  o.E = -1;
  EXPECT_THAT(error(circle(10), circle(30), o), HasSubstr("E = -1"));
  o = {};
  o.nu = 0.5;
  EXPECT_THAT(error(circle(10), circle(30), o), HasSubstr("nu = 0.5"));
  o = {};
  o.gamma = 0;
  EXPECT_THAT(error(circle(10), circle(30), o), HasSubstr("gamma = 0"));
  o = {};
  o.tolerance = std::nan("");
  EXPECT_THAT(error(circle(10), circle(30), o), HasSubstr("tolerance = nan"));
  o = {};
  o.rebuild_after = -1;
  EXPECT_THAT(error(circle(10), circle(30), o), HasSubstr("rebuild_after = -1"));
  vision::Contour two{{10, 10}, {20, 20}};
  EXPECT_THAT(error(two, circle(30)), HasSubstr("inner contour has 2 points"));
}

}  // namespace
