// Sub-pixel wall edges through a known blur (efg/vision/wall_edges.hpp).
#include "efg/vision/wall_edges.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "efg/vision/tag_detection.hpp"
#include "efg/vision/tagged_mri.hpp"
#include "support/circle.hpp"
#include "support/error_of.hpp"
#include "support/fpe_guard.hpp"

namespace {

using efg::Index;
using efg::test::circle_contour;
using efg::test::error_of;
using efg::vision::BlurredWallOptions;
using efg::vision::Contour;
using efg::vision::WallContours;
using ::testing::HasSubstr;

double strip_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

// The fit's own model along every radius: A (Phi((R - a) / s) - Phi((R - b) / s)) + B, so the
// radial rays of circle contours see it exactly (up to bilinear sampling).
Eigen::ArrayXXd blurred_strip_annulus(Index size, const Eigen::Vector2d& c, double a, double b, double sigma) {
  Eigen::ArrayXXd image(size, size);
  for (Index r = 0; r < size; ++r)
    for (Index col = 0; col < size; ++col) {
      const double R = (Eigen::Vector2d(static_cast<double>(col), static_cast<double>(r)) - c).norm();
      image(r, col) = 0.2 * (strip_cdf((R - a) / sigma) - strip_cdf((R - b) / sigma)) + 0.01;
    }
  return image;
}

struct StripRadiusError {
  double mean = 0, rms = 0;
};

StripRadiusError strip_radius_error(const Contour& contour, const Eigen::Vector2d& c, double radius) {
  StripRadiusError e;
  for (const auto& p : contour) {
    const double d = (p - c).norm() - radius;
    e.mean += d, e.rms += d * d;
  }
  e.mean /= static_cast<double>(contour.size());
  e.rms = std::sqrt(e.rms / static_cast<double>(contour.size()));
  return e;
}

const Eigen::Vector2d kStripCentre(48.3, 47.6);

// Started 1.5 px outside the wall on both sides (as an active contour on the blurred image
// leaves it), the fit finds both edges of its own model to a few thousandths of a pixel.
TEST(BlurredWall, FindsTheEdgesOfABlurredStrip) {
  const Eigen::ArrayXXd image = blurred_strip_annulus(96, kStripCentre, 20, 30, 2.5);
  const WallContours start{circle_contour(kStripCentre, 18.5, 96), circle_contour(kStripCentre, 31.5, 128)};
  BlurredWallOptions o;
  o.blur_sigma_px = 2.5;
  const auto fit = efg::vision::fit_blurred_wall(image, start, o);
  EXPECT_EQ(fit.unfitted_inner, 0u);
  EXPECT_EQ(fit.unfitted_outer, 0u);
  ASSERT_EQ(fit.wall.endocardium.size(), 96u);
  ASSERT_EQ(fit.wall.epicardium.size(), 128u);
  const StripRadiusError inner = strip_radius_error(fit.wall.endocardium, kStripCentre, 20);
  const StripRadiusError outer = strip_radius_error(fit.wall.epicardium, kStripCentre, 30);
  std::printf("  blurred strip: inner %.4f (rms %.4f) px, outer %.4f (rms %.4f) px\n", inner.mean, inner.rms,
              outer.mean, outer.rms);
  // What is left is the bilinear sampling's bias: its value error h^2/8 |f''| (about 1e-3 of
  // the amplitude at sigma 2.5) over the edge's slope A phi / sigma, about 0.03 px, of one sign
  // along the whole contour (measured -0.025 px inner, +0.018 px outer).
  EXPECT_LT(inner.rms, 0.04);
  EXPECT_LT(outer.rms, 0.04);
}

// With noise (sigma 0.02 against an amplitude of 0.2) single rays scatter; the edges stay
// unbiased, and the moving average along the contour cuts the scatter.
TEST(BlurredWall, AveragingAlongTheContourCutsTheNoise) {
  Eigen::ArrayXXd image = blurred_strip_annulus(96, kStripCentre, 20, 30, 2.5);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 0.02);
  for (Index i = 0; i < image.size(); ++i) image(i) += noise(rng);
  const WallContours start{circle_contour(kStripCentre, 18.5, 96), circle_contour(kStripCentre, 31.5, 128)};
  BlurredWallOptions o;
  o.blur_sigma_px = 2.5;
  o.smoothing_vertices = 0;
  const auto single = efg::vision::fit_blurred_wall(image, start, o);
  o.smoothing_vertices = 4;
  const auto averaged = efg::vision::fit_blurred_wall(image, start, o);
  const StripRadiusError single_inner = strip_radius_error(single.wall.endocardium, kStripCentre, 20);
  const StripRadiusError averaged_inner = strip_radius_error(averaged.wall.endocardium, kStripCentre, 20);
  const StripRadiusError averaged_outer = strip_radius_error(averaged.wall.epicardium, kStripCentre, 30);
  std::printf("  noisy strip: single rays rms %.3f px, averaged %.3f px (inner mean %.3f, outer mean %.3f)\n",
              single_inner.rms, averaged_inner.rms, averaged_inner.mean, averaged_outer.mean);
  EXPECT_LT(averaged_inner.rms, 0.6 * single_inner.rms);
  EXPECT_LT(std::abs(averaged_inner.mean), 0.1);
  EXPECT_LT(std::abs(averaged_outer.mean), 0.1);
}

// On the tagged phantom's harmonic magnitude at end diastole (128^2, SNR 10), from circles 1.5 px
// outside the wall on both sides: the wall's thickness comes back within a few tenths of a pixel
// (the remaining bias is the 2D blur's curvature and the magnitude's own, see the header).
TEST(BlurredWall, FindsTheTaggedWallOnItsHarmonicMagnitude) {
  efg::vision::TaggedMriParams p;
  p.rows = p.cols = 128;
  p.snr = 10;
  const efg::vision::TaggedMriPhantom ph(p);
  const double window = 0.4;
  const Eigen::ArrayXXd magnitude = efg::vision::harmonic_magnitude(ph.image(0), ph.tag_grid(), window);
  const double r_endo = ph.endo_radius_px(0), r_epi = ph.epi_radius_px(0);
  const WallContours start{circle_contour(ph.centre(), r_endo - 1.5, 96), circle_contour(ph.centre(), r_epi + 1.5, 128)};
  BlurredWallOptions o;
  o.blur_sigma_px = window * ph.tag_grid().period_px;
  const auto fit = efg::vision::fit_blurred_wall(magnitude, start, o);
  const StripRadiusError inner = strip_radius_error(fit.wall.endocardium, ph.centre(), r_endo);
  const StripRadiusError outer = strip_radius_error(fit.wall.epicardium, ph.centre(), r_epi);
  const double dice_start = efg::vision::dice(efg::vision::rasterize({start.epicardium, start.endocardium}, 128, 128), ph.mask(0));
  const double dice = efg::vision::dice(efg::vision::rasterize({fit.wall.epicardium, fit.wall.endocardium}, 128, 128), ph.mask(0));
  std::printf("  harmonic magnitude: endocardium %.3f px, epicardium %.3f px, Dice %.3f (start %.3f), unfitted %zu + %zu\n",
              inner.mean, outer.mean, dice, dice_start, fit.unfitted_inner, fit.unfitted_outer);
  EXPECT_LT(std::abs(inner.mean), 0.5);
  EXPECT_LT(std::abs(outer.mean), 0.5);
  EXPECT_GT(dice, 0.92);  // measured 0.928
  EXPECT_GT(dice, dice_start + 0.05);
}

// Where nothing fits (a flat image), every vertex stays where it was and says so.
TEST(BlurredWall, LeavesTheContoursWhereNothingFits) {
  const Eigen::ArrayXXd flat = Eigen::ArrayXXd::Constant(96, 96, 0.3);
  const WallContours start{circle_contour(kStripCentre, 18.5, 48), circle_contour(kStripCentre, 31.5, 64)};
  BlurredWallOptions o;
  o.blur_sigma_px = 2.5;
  const auto fit = efg::vision::fit_blurred_wall(flat, start, o);
  EXPECT_EQ(fit.unfitted_inner, 48u);
  EXPECT_EQ(fit.unfitted_outer, 64u);
  for (std::size_t i = 0; i < start.endocardium.size(); ++i)
    EXPECT_EQ(fit.wall.endocardium[i], start.endocardium[i]);
  for (std::size_t i = 0; i < start.epicardium.size(); ++i)
    EXPECT_EQ(fit.wall.epicardium[i], start.epicardium[i]);
}

TEST(BlurredWall, RejectsInvalidInput) {
  efg::test::FpeTrapsOff traps_off;
  const Eigen::ArrayXXd image = blurred_strip_annulus(96, kStripCentre, 20, 30, 2.5);
  const WallContours wall{circle_contour(kStripCentre, 18.5, 48), circle_contour(kStripCentre, 31.5, 64)};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto message = [&](auto change, const Eigen::ArrayXXd& img, const WallContours& w) {
    BlurredWallOptions o;
    o.blur_sigma_px = 2.5;
    change(o);
    return error_of([&] { efg::vision::fit_blurred_wall(img, w, o); });
  };
  const auto keep = [](BlurredWallOptions&) {};
  EXPECT_THAT(message([](BlurredWallOptions& o) { o.blur_sigma_px = 0; }, image, wall), HasSubstr("blur_sigma_px = 0"));
  EXPECT_THAT(message([&](BlurredWallOptions& o) { o.blur_sigma_px = nan; }, image, wall), HasSubstr("blur_sigma_px = nan"));
  EXPECT_THAT(message([](BlurredWallOptions& o) { o.search_px = -1; }, image, wall), HasSubstr("search_px = -1"));
  EXPECT_THAT(message([](BlurredWallOptions& o) { o.sample_step_px = 3; }, image, wall), HasSubstr("sample_step_px = 3"));
  EXPECT_THAT(message([](BlurredWallOptions& o) { o.smoothing_vertices = -1; }, image, wall),
              HasSubstr("smoothing_vertices = -1"));
  EXPECT_THAT(message([](BlurredWallOptions& o) { o.max_iterations = 0; }, image, wall), HasSubstr("max_iterations = 0"));
  Eigen::ArrayXXd bad = image;
  bad(5, 7) = nan;
  EXPECT_THAT(message(keep, bad, wall), HasSubstr("non-finite"));
  EXPECT_THAT(message(keep, Eigen::ArrayXXd::Zero(1, 5), wall), HasSubstr("1 x 5"));
  WallContours short_inner = wall;
  short_inner.endocardium.resize(2);
  EXPECT_THAT(message(keep, image, short_inner), HasSubstr("inner contour has 2 points"));
  WallContours nan_outer = wall;
  nan_outer.epicardium[3].x() = nan;
  EXPECT_THAT(message(keep, image, nan_outer), HasSubstr("outer contour point 3"));
}

}  // namespace
