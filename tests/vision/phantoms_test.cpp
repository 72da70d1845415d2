// Synthetic phantoms and the noise generator (efg/vision/phantoms.hpp).
#include "efg/vision/phantoms.hpp"

#include <cmath>
#include <limits>

#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/fpe_guard.hpp"
#include "support/polygon_area.hpp"

namespace {

using efg::Index;
using efg::vision::Contour;
using efg::vision::Phantom;
using efg::vision::PhantomStyle;
using efg::test::shoelace_area;
using ::testing::HasSubstr;

double largest_step(const Contour& c) {
  double step = 0;
  for (std::size_t i = 0; i < c.size(); ++i) step = std::max(step, (c[(i + 1) % c.size()] - c[i]).norm());
  return step;
}

// Consistency of image, mask and contour: a pixel entirely inside the object (coverage 1) has
// its centre inside; a pixel with no coverage has it outside.
void expect_mask_matches_image(const Phantom& p) {
  ASSERT_EQ(p.mask.rows(), p.image.rows());
  ASSERT_EQ(p.mask.cols(), p.image.cols());
  for (Index c = 0; c < p.image.cols(); ++c)
    for (Index r = 0; r < p.image.rows(); ++r) {
      if (p.image(r, c) == 1.0) {
        EXPECT_TRUE(p.mask(r, c)) << "pixel (" << r << ", " << c << ")";
      } else if (p.image(r, c) == 0.0) {
        EXPECT_FALSE(p.mask(r, c)) << "pixel (" << r << ", " << c << ")";
      }
    }
}

TEST(Phantoms, DiskGeometry) {
  // Contour points lie on the circle (to rounding), no more than contour_spacing apart; the
  // anti-aliased image integrates to the disk area within the sub-sampling error (8 x 8
  // sub-samples per pixel, a lattice-point count at spacing 1/8: measured <= 2e-4 relative here,
  // tolerance 0.1%), values in [0, 1] with 1 inside.
  PhantomStyle style;
  style.supersampling = 8;
  const Eigen::Vector2d centre(40.3, 35.7);
  const Phantom p = efg::vision::disk_phantom(80, 90, centre, 25, style);
  ASSERT_EQ(p.contours.size(), 1u);
  for (const Eigen::Vector2d& q : p.contours[0]) EXPECT_NEAR((q - centre).norm(), 25.0, 1e-12);
  EXPECT_LE(largest_step(p.contours[0]), style.contour_spacing);
  EXPECT_NEAR(p.image.sum(), M_PI * 25 * 25, 1e-3 * M_PI * 25 * 25);
  EXPECT_GE(p.image.minCoeff(), 0.0);
  EXPECT_LE(p.image.maxCoeff(), 1.0);
  EXPECT_EQ(p.image(36, 40), 1.0);
  EXPECT_EQ(p.image(0, 0), 0.0);
  expect_mask_matches_image(p);
}

TEST(Phantoms, EllipseGeometry) {
  // Rotated ellipse: every contour point satisfies (x'/a)^2 + (y'/b)^2 = 1 in the rotated frame;
  // area pi a b within 0.1% (as for the disk).
  PhantomStyle style;
  style.supersampling = 8;
  const Eigen::Vector2d centre(50, 40);
  const double a = 35, b = 18, angle = 0.4;
  const Phantom p = efg::vision::ellipse_phantom(80, 100, centre, a, b, angle, style);
  for (const Eigen::Vector2d& q : p.contours[0]) {
    const Eigen::Vector2d d = q - centre;
    const double xr = std::cos(angle) * d.x() + std::sin(angle) * d.y();
    const double yr = -std::sin(angle) * d.x() + std::cos(angle) * d.y();
    EXPECT_NEAR(xr * xr / (a * a) + yr * yr / (b * b), 1.0, 1e-12);
  }
  EXPECT_LE(largest_step(p.contours[0]), style.contour_spacing);
  EXPECT_NEAR(p.image.sum(), M_PI * a * b, 1e-3 * M_PI * a * b);
  expect_mask_matches_image(p);
}

TEST(Phantoms, UShapeGeometryAndConcavity) {
  // Area: box minus slot, each of the 6 convex corners loses and each of the 2 concave corners
  // gains (1 - pi/4) rho^2, net -4 (1 - pi/4) rho^2. The polygon (shoelace) area matches up to
  // the chords of the corner arcs: each quarter arc sampled at angle steps dt <= spacing / rho
  // is off by at most (rho^2 / 2)(pi / 2) dt^2 / 6; the anti-aliased image within 0.1%.
  // The slot must be background down to its depth and the arms foreground.
  PhantomStyle style;
  style.supersampling = 8;
  const efg::vision::UShape u = efg::vision::UShape::centred(128, 128);
  const Phantom p = efg::vision::u_shape_phantom(128, 128, u, style);
  const double rho = u.corner_radius;
  const double area = u.width * u.height - u.slot_width * u.slot_depth - 4 * (1 - M_PI / 4) * rho * rho;
  ASSERT_EQ(p.contours.size(), 1u);
  const double dt = style.contour_spacing / rho;
  EXPECT_NEAR(shoelace_area(p.contours[0]), area, 8 * (rho * rho / 2) * (M_PI / 2) * dt * dt / 6);
  EXPECT_NEAR(p.image.sum(), area, 1e-3 * area);
  EXPECT_LE(largest_step(p.contours[0]), style.contour_spacing + 1e-12);
  const double top = u.centre.y() - u.height / 2;
  const auto px = [](double x) { return static_cast<Index>(std::lround(x)); };
  // Inside the slot, just above its bottom: background.
  EXPECT_FALSE(p.mask(px(top + u.slot_depth - 3), px(u.centre.x())));
  EXPECT_EQ(p.image(px(top + u.slot_depth - 3), px(u.centre.x())), 0.0);
  // Below the slot and in both arms: foreground.
  EXPECT_TRUE(p.mask(px(top + u.slot_depth + 3), px(u.centre.x())));
  EXPECT_TRUE(p.mask(px(top + 5), px(u.centre.x() - u.width / 2 + 5)));
  EXPECT_TRUE(p.mask(px(top + 5), px(u.centre.x() + u.width / 2 - 5)));
  expect_mask_matches_image(p);
}

TEST(Phantoms, SharpCornersWithZeroRadius) {
  // corner_radius 0 gives the plain 8-vertex polygon: area exactly box - slot.
  efg::vision::UShape u;
  u.centre = {32, 32};
  u.width = 40;
  u.height = 36;
  u.slot_width = 12;
  u.slot_depth = 20;
  const Phantom p = efg::vision::u_shape_phantom(64, 64, u);
  EXPECT_NEAR(shoelace_area(p.contours[0]), 40 * 36 - 12 * 20, 1e-9);
}

TEST(Phantoms, RingHasTwoContoursAndAHole) {
  // Annulus: outer contour first, inner second; area pi (R^2 - r^2) within 0.1%; the centre is
  // background.
  PhantomStyle style;
  style.supersampling = 8;
  const Phantom p = efg::vision::ring_phantom(100, 100, {49.5, 49.5}, 15, 35, style);
  ASSERT_EQ(p.contours.size(), 2u);
  EXPECT_NEAR((p.contours[0][0] - Eigen::Vector2d(49.5, 49.5)).norm(), 35.0, 1e-12);
  EXPECT_NEAR((p.contours[1][0] - Eigen::Vector2d(49.5, 49.5)).norm(), 15.0, 1e-12);
  EXPECT_NEAR(p.image.sum(), M_PI * (35 * 35 - 15 * 15), 1e-3 * M_PI * (35 * 35 - 15 * 15));
  EXPECT_FALSE(p.mask(50, 50));
  EXPECT_EQ(p.image(50, 50), 0.0);
  EXPECT_TRUE(p.mask(50, 50 + 25));
  expect_mask_matches_image(p);
}

TEST(Phantoms, StyleSetsIntensities) {
  // Foreground/background levels are used as given (here a dark object on a bright ground), and
  // supersampling 1 gives a binary image equal to the mask.
  PhantomStyle style;
  style.foreground = 0.2;
  style.background = 0.9;
  style.supersampling = 1;
  const Phantom p = efg::vision::disk_phantom(40, 40, {20, 20}, 10, style);
  for (Index i = 0; i < p.image.size(); ++i) EXPECT_DOUBLE_EQ(p.image(i), p.mask(i) ? 0.2 : 0.9);
}

TEST(Phantoms, BadInputIsRejected) {
  efg::test::FpeTrapsOff guard;
  EXPECT_THAT([] { efg::vision::disk_phantom(0, 10, {5, 5}, 3); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("image size 0 x 10, expected positive")));
  EXPECT_THAT([] { efg::vision::disk_phantom(10, 10, {5, 5}, -3); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("radius = -3")));
  EXPECT_THAT([] { efg::vision::disk_phantom(10, 10, {std::nan(""), 5}, 3); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("centre (nan, 5) is not finite")));
  EXPECT_THAT([] { efg::vision::ellipse_phantom(10, 10, {5, 5}, 3, 0); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("semi-axes 3 and 0")));
  EXPECT_THAT([] { efg::vision::ring_phantom(10, 10, {5, 5}, 4, 3); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("inner = 4, outer = 3")));
  PhantomStyle no_samples;
  no_samples.supersampling = 0;
  EXPECT_THAT([&] { efg::vision::disk_phantom(10, 10, {5, 5}, 3, no_samples); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("supersampling = 0")));
  PhantomStyle no_spacing;
  no_spacing.contour_spacing = 0;
  EXPECT_THAT([&] { efg::vision::disk_phantom(10, 10, {5, 5}, 3, no_spacing); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("contour_spacing = 0")));
  efg::vision::UShape u = efg::vision::UShape::centred(64, 64);
  u.slot_width = u.width;
  EXPECT_THAT([&] { efg::vision::u_shape_phantom(64, 64, u); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("expected 0 < slot_width < width")));
  u = efg::vision::UShape::centred(64, 64);
  u.slot_depth = -1;
  EXPECT_THAT([&] { efg::vision::u_shape_phantom(64, 64, u); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("slot_depth = -1")));
  u = efg::vision::UShape::centred(64, 64);
  u.corner_radius = u.slot_width;
  EXPECT_THAT([&] { efg::vision::u_shape_phantom(64, 64, u); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("half the shortest edge")));
}

// Huge finite sizes used to hang or throw std::bad_alloc (a radius of 1e7 px asks for 2.5e8
// contour points; 1e300 overflowed the cast of the count to size_t). The count is checked
// before any point is made; a large shape within the limit still renders.
TEST(Phantoms, HugeShapesAreRefusedBeforeSampling) {
  const std::string beyond = "beyond PhantomStyle::max_contour_points = 4000000";
  for (double r : {1e7, 1e300}) {
    EXPECT_THAT([&] { efg::vision::disk_phantom(10, 10, {5, 5}, r); },
                testing::ThrowsMessage<efg::Error>(HasSubstr(beyond)));
    EXPECT_THAT([&] { efg::vision::ellipse_phantom(10, 10, {5, 5}, 3, r); },
                testing::ThrowsMessage<efg::Error>(HasSubstr(beyond)));
    EXPECT_THAT([&] { efg::vision::ring_phantom(10, 10, {5, 5}, 3, r); },
                testing::ThrowsMessage<efg::Error>(HasSubstr(beyond)));
    efg::vision::UShape u;
    u.width = u.height = r;
    u.slot_width = u.slot_depth = r / 2;
    EXPECT_THAT([&] { efg::vision::u_shape_phantom(10, 10, u); }, testing::ThrowsMessage<efg::Error>(HasSubstr(beyond)));
  }
  EXPECT_THAT([] { efg::vision::disk_phantom(10, 10, {1e300, 5}, 3); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("centre (1.0000000000000001e+300, 5) is beyond |x|, |y| <=")));
  PhantomStyle few;
  few.max_contour_points = 100;
  EXPECT_THAT([&] { efg::vision::disk_phantom(10, 10, {5, 5}, 4, few); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("101 points at contour_spacing = 0.25 px")));
  few.max_contour_points = 1;
  EXPECT_THAT([&] { efg::vision::disk_phantom(10, 10, {5, 5}, 4, few); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("max_contour_points = 1, expected >= 16")));
  // A disk of radius 2000 px (50,266 contour points) covers a 10 x 10 image at its centre.
  const efg::vision::Phantom big = efg::vision::disk_phantom(10, 10, {5, 5}, 2000);
  EXPECT_TRUE(big.mask.all());
  EXPECT_EQ(big.image.minCoeff(), 1.0);
}

TEST(GaussianNoise, HitsTheRequestedSnr) {
  // SNR = 10 log10(var(clean) / var(noise)). With 128 * 160 = 20480 pixels the sample variance
  // of the noise has a relative standard deviation sqrt(2 / N) = 1%, i.e. 0.043 dB; tolerance
  // 0.2 dB (4.6 sd). The noise mean must be 0 within 4 standard errors, and about 68.3% of the
  // deviates fall within one sigma (binomial sd 0.33%, tolerance 1.5%).
  const Phantom p = efg::vision::u_shape_phantom(128, 160, efg::vision::UShape::centred(128, 160));
  const double signal_variance = (p.image - p.image.mean()).square().mean();
  for (double snr : {20.0, 10.0, 5.0, 0.0, -3.0}) {
    SCOPED_TRACE("snr = " + std::to_string(snr));
    const Eigen::ArrayXXd noisy = efg::vision::add_gaussian_noise(p.image, snr, 12345);
    const Eigen::ArrayXXd noise = noisy - p.image;
    const double noise_variance = (noise - noise.mean()).square().mean();
    const double sigma = std::sqrt(signal_variance / std::pow(10.0, snr / 10));
    EXPECT_NEAR(10 * std::log10(signal_variance / noise_variance), snr, 0.2);
    EXPECT_NEAR(noise.mean(), 0.0, 4 * sigma / std::sqrt(static_cast<double>(noise.size())));
    const double within = static_cast<double>((noise.abs() <= sigma).count()) / static_cast<double>(noise.size());
    EXPECT_NEAR(within, 0.6827, 0.015);
  }
}

TEST(GaussianNoise, ReproducibleFromItsSeed) {
  // The same seed gives the identical image; another seed a different one (all pixels differ
  // with probability 1); odd pixel counts are handled (last Box-Muller pair half used).
  const Phantom p = efg::vision::disk_phantom(33, 31, {15, 16}, 9);
  const Eigen::ArrayXXd a = efg::vision::add_gaussian_noise(p.image, 5, 7);
  const Eigen::ArrayXXd b = efg::vision::add_gaussian_noise(p.image, 5, 7);
  const Eigen::ArrayXXd c = efg::vision::add_gaussian_noise(p.image, 5, 8);
  EXPECT_TRUE((a == b).all());
  EXPECT_GT((a != c).count(), 33 * 31 - 5);
  EXPECT_TRUE(a.allFinite());
}

TEST(GaussianNoise, BadInputIsRejected) {
  efg::test::FpeTrapsOff guard;
  EXPECT_THAT([] { efg::vision::add_gaussian_noise(Eigen::ArrayXXd::Constant(5, 5, 0.5), 5, 1); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("image is constant")));
  EXPECT_THAT([] { efg::vision::add_gaussian_noise(Eigen::ArrayXXd(), 5, 1); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("image is empty")));
  Eigen::ArrayXXd img = Eigen::ArrayXXd::Random(4, 4);
  EXPECT_THAT([&] { efg::vision::add_gaussian_noise(img, std::nan(""), 1); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("snr_db = nan")));
  img(1, 1) = std::nan("");
  EXPECT_THAT([&] { efg::vision::add_gaussian_noise(img, 5, 1); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("non-finite")));
}

}  // namespace
