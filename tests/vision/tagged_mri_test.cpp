// Tagged-MRI phantom (efg/vision/tagged_mri.hpp) and tag-crossing detection and tracking
// (efg/vision/tag_detection.hpp).
#include "efg/vision/tagged_mri.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <vector>

#include <Eigen/LU>
#include <Eigen/QR>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "efg/vision/tag_detection.hpp"
#include "support/error_of.hpp"
#include "support/fpe_guard.hpp"
#include "support/polygon_area.hpp"

namespace {

using efg::Index;
using efg::test::error_of;
using efg::vision::Contour;
using efg::vision::CrossingKind;
using efg::vision::TagCrossing;
using efg::vision::TaggedMriParams;
using efg::vision::TaggedMriPhantom;
using efg::vision::TagTracker;
using efg::vision::WallContours;
using efg::test::shoelace_area;
using ::testing::HasSubstr;

// 64 x 64 at 1.25 mm: the default 20 mm / 10 mm ventricle with 7 px to spare.
TaggedMriParams small_params(double snr = std::numeric_limits<double>::infinity()) {
  TaggedMriParams p;
  p.rows = p.cols = 64;
  p.snr = snr;
  p.tag_offset_mm = 1.7;  // tag lines not through the centre: no symmetric special case
  return p;
}

std::vector<Eigen::Vector2d> wall_points(const TaggedMriPhantom& ph, double inset_px) {
  std::vector<Eigen::Vector2d> out;
  const double lo = ph.endo_radius_px(0) + inset_px, hi = ph.epi_radius_px(0) - inset_px;
  for (int i = 0; i < 5; ++i)
    for (int a = 0; a < 7; ++a) {
      const double radius = lo + (hi - lo) * i / 4.0, angle = 0.3 + 0.9 * a;
      out.push_back(ph.centre() + radius * Eigen::Vector2d(std::cos(angle), std::sin(angle)));
    }
  return out;
}

Eigen::Matrix2d deformation_gradient_fd(const TaggedMriPhantom& ph, const Eigen::Vector2d& x, int frame) {
  const double h = 1e-4;
  Eigen::Matrix2d f;
  for (int axis = 0; axis < 2; ++axis) {
    const Eigen::Vector2d e = h * Eigen::Vector2d::Unit(axis);
    f.col(axis) = (ph.position(x + e, frame) - ph.position(x - e, frame)) / (2 * h);
  }
  return f;
}

TEST(TaggedMri, ClosedFormStrainMatchesFiniteDifferences) {
  // E = (F^T F - I) / 2 with F from central differences of the map (h = 1e-4 px, error ~1e-8),
  // projected on the radial and circumferential directions at X, against the header's formulas.
  // A missing (r ψ_R)^2 term alone would be off by ~0.02 at end systole; with hypokinesis, a
  // dropped (r_Θ / R)^2 term of E_cc fails 408 of these checks (tried).
  TaggedMriParams p = small_params();
  struct Case {
    double exponent, area_change, hypokinesis;
  };
  for (const Case& c : {Case{1.0, 0.0, 0.0}, Case{1.7, 0.15, 0.0}, Case{1.0, 0.0, 0.6}, Case{1.7, -0.1, 0.9}}) {
    p.transmural_exponent = c.exponent;
    p.es_wall_area_change = c.area_change;
    p.hypokinesis = c.hypokinesis;
    p.hypokinesis_direction_deg = 40;
    p.endo_twist_deg = 12;
    p.epi_twist_deg = -3;
    const TaggedMriPhantom ph(p);
    for (int frame : {0, 3, 6, 11})
      for (const Eigen::Vector2d& x : wall_points(ph, 0.3)) {
        const Eigen::Matrix2d f = deformation_gradient_fd(ph, x, frame);
        const Eigen::Matrix2d e = 0.5 * (f.transpose() * f - Eigen::Matrix2d::Identity());
        const Eigen::Vector2d n = (x - ph.centre()).normalized(), t(-n.y(), n.x());
        const efg::vision::PolarStrain s = ph.strain(x, frame);
        EXPECT_NEAR(s.radial, n.dot(e * n), 1e-6) << "frame " << frame;
        EXPECT_NEAR(s.circumferential, t.dot(e * t), 1e-6) << "frame " << frame;
        EXPECT_NEAR(s.shear, n.dot(e * t), 1e-6) << "frame " << frame;
        EXPECT_LT((ph.strain_tensor(x, frame) - e).cwiseAbs().maxCoeff(), 1e-6);
      }
    // The model contracts: at end systole the endocardium shortens circumferentially and the
    // wall thickens radially (with hypokinesis, in the sector opposite the weakest).
    const double strongest = (p.hypokinesis_direction_deg + 180) * M_PI / 180;
    const Eigen::Vector2d endo_point =
        ph.centre() + (ph.endo_radius_px(0) + 0.5) * Eigen::Vector2d(std::cos(strongest), std::sin(strongest));
    EXPECT_LT(ph.strain(endo_point, 6).circumferential, -0.1);
    EXPECT_GT(ph.strain(endo_point, 6).radial, 0.1);
  }
}

TEST(TaggedMri, InverseMapRoundTrip) {
  for (const double hypokinesis : {0.0, 0.7}) {
  TaggedMriParams p = small_params();
  p.es_wall_area_change = -0.1;
  p.transmural_exponent = 2;
  p.hypokinesis = hypokinesis;  // the inverse is then a fixed point on R
  p.hypokinesis_direction_deg = -120;
  const TaggedMriPhantom ph(p);
  for (int frame = 0; frame < ph.frames(); ++frame)
    for (const Eigen::Vector2d& big_x : wall_points(ph, 0)) {
      const Eigen::Vector2d x = ph.position(big_x, frame);
      EXPECT_LT((ph.material_point(x, frame) - big_x).norm(), 1e-10) << "frame " << frame;
      EXPECT_LT((ph.displacement(big_x, frame) - (x - big_x)).norm(), 1e-12);
      // Spatial points of the deformed wall go back and forth too.
      const Eigen::Vector2d y = ph.centre() + (x - ph.centre()) * 1.01;
      EXPECT_LT((ph.position(ph.material_point(y, frame), frame) - y).norm(), 1e-10);
    }
  // Frame 0 is the reference configuration.
  for (const Eigen::Vector2d& big_x : wall_points(ph, 0)) EXPECT_LT(ph.displacement(big_x, 0).norm(), 1e-12);
  }
}

TEST(TaggedMri, WallAreaConservedWhenIncompressible) {
  // Both contours are images of the same material circles (same vertex count), so the area of
  // the polygon ring is proportional to r_epi^2 - r_endo^2 exactly: it must stay at its
  // end-diastolic value to rounding, and det F must be 1 pointwise. With the relaxation it must
  // follow J(t) = 1 + es_wall_area_change a(t) instead.
  for (double change : {0.0, 0.2}) {
    TaggedMriParams p = small_params();
    p.es_wall_area_change = change;
    const TaggedMriPhantom ph(p);
    const double area0 = shoelace_area(ph.epicardium(0)) - shoelace_area(ph.endocardium(0));
    for (int frame = 0; frame < ph.frames(); ++frame) {
      const double area = shoelace_area(ph.epicardium(frame)) - shoelace_area(ph.endocardium(frame));
      const double expected = 1 + change * ph.contraction(frame);
      EXPECT_NEAR(area / area0, expected, 1e-9) << "frame " << frame;
      for (const Eigen::Vector2d& x : wall_points(ph, 0.3))
        EXPECT_NEAR(deformation_gradient_fd(ph, x, frame).determinant(), expected, 1e-6);
      EXPECT_NEAR(ph.endo_radius_px(frame) / ph.endo_radius_px(0), 1 - 0.3 * ph.contraction(frame), 1e-12);
    }
    EXPECT_DOUBLE_EQ(ph.contraction(6), 1.0);  // end systole at 0.375 of 16 frames
  }
}

TEST(TaggedMri, HypokineticSectorShortensLess) {
  // h = 0.6 towards +y: at end systole the endocardium at Θ_h has shortened 1 - h = 0.4 times as
  // much as at the opposite side (radius 1 - 0.3 * 0.4 = 0.88 of R_endo against 0.7), the
  // circumferential strain there is correspondingly smaller, and the wall's area is kept to
  // within the twist's and the shortening's gradients (det F = 1 - r r_Θ ψ_R / R, below 0.015
  // here).
  TaggedMriParams p = small_params();
  p.hypokinesis = 0.6;
  p.hypokinesis_direction_deg = 90;
  const TaggedMriPhantom ph(p);
  const double r0 = p.endo_radius_mm / p.pixel_mm;
  const Eigen::Vector2d weak = ph.centre() + Eigen::Vector2d(0, r0), strong = ph.centre() - Eigen::Vector2d(0, r0);
  EXPECT_NEAR((ph.position(weak, 6) - ph.centre()).norm(), 0.88 * r0, 1e-9);
  EXPECT_NEAR((ph.position(strong, 6) - ph.centre()).norm(), 0.70 * r0, 1e-9);
  const Eigen::Vector2d inward(0, -0.5);
  const double weak_cc = ph.strain(weak - inward, 6).circumferential, strong_cc = ph.strain(strong + inward, 6).circumferential;
  EXPECT_LT(strong_cc, -0.2);
  EXPECT_GT(weak_cc, 0.6 * strong_cc);
  for (const Eigen::Vector2d& x : wall_points(ph, 0.3)) {
    const double det = deformation_gradient_fd(ph, x, 6).determinant();
    EXPECT_LT(std::abs(det - 1), 0.015);
  }
  // Every other parameter as the axisymmetric phantom: at h = 0 the images are the same.
  TaggedMriParams none = small_params();
  none.hypokinesis_direction_deg = 90;
  EXPECT_EQ((TaggedMriPhantom(none).clean_image(6) - TaggedMriPhantom(small_params()).clean_image(6)).abs().maxCoeff(), 0);
}

TEST(TaggedMri, MaskAndContoursAgree) {
  TaggedMriParams hypokinetic = small_params();
  hypokinetic.hypokinesis = 0.8;
  for (const TaggedMriParams& p : {small_params(), hypokinetic}) {
    const TaggedMriPhantom ph(p);
    for (int frame : {0, 6, 12}) {
      const efg::vision::Mask m = ph.mask(frame);
      const efg::vision::Mask from_contours =
          efg::vision::rasterize({ph.epicardium(frame, 1024), ph.endocardium(frame, 1024)}, 64, 64);
      EXPECT_GT(efg::vision::dice(m, from_contours), 0.995) << "frame " << frame;
      if (p.hypokinesis == 0) {
        for (const Eigen::Vector2d& q : ph.endocardium(frame))
          EXPECT_NEAR((q - ph.centre()).norm(), ph.endo_radius_px(frame), 1e-9);
      }
    }
  }
  const TaggedMriPhantom ph(small_params());
  // End systole: the cavity has shrunk, so fewer pixels are blood.
  EXPECT_GT(ph.mask(6).count(), 0);
  EXPECT_LT(ph.endo_radius_px(6), 0.71 * ph.endo_radius_px(0));
}

// Least-squares a + b cos(k x) + c sin(k x) over samples: the minimum's position along x.
double sinusoid_minimum(const std::vector<double>& xs, const std::vector<double>& values, double period,
                        double near) {
  const double k = 2 * M_PI / period;
  Eigen::MatrixXd a(static_cast<Index>(xs.size()), 3);
  Eigen::VectorXd b(static_cast<Index>(xs.size()));
  for (std::size_t i = 0; i < xs.size(); ++i) {
    a.row(static_cast<Index>(i)) << 1, std::cos(k * xs[i]), std::sin(k * xs[i]);
    b(static_cast<Index>(i)) = values[i];
  }
  const Eigen::Vector3d coef = a.colPivHouseholderQr().solve(b);
  // b cos + c sin = A cos(k x - φ), minimum at k x = φ + π.
  const double phi = std::atan2(coef(2), coef(1));
  double x = (phi + M_PI) / k;
  x += period * std::round((near - x) / period);
  return x;
}

TEST(TaggedMri, TagMinimaAtPredictedPositionsAtFrameZero) {
  // Along a row (column) the grid factor of the other set is constant and the pixel box blurs a
  // sinusoid without shifting it, so a 7-pixel sinusoid fit finds the dark line exactly, up to
  // the 4 x 4 sub-sampling (measured <= 2e-3 px). Tolerance 0.01 px; a tag line displaced by
  // the offset's sign or by half a pixel would fail.
  const TaggedMriParams p = small_params();
  const TaggedMriPhantom ph(p);
  const Eigen::ArrayXXd img = ph.image(0);
  const efg::vision::Mask m = ph.mask(0);
  const double period = p.tag_period_mm / p.pixel_mm, offset = p.tag_offset_mm / p.pixel_mm;
  int fitted = 0;
  double worst = 0;
  for (int set = 0; set < 2; ++set)
    for (Index line = 0; line < 64; ++line)
      for (int tag = -6; tag <= 6; ++tag) {
        const double predicted = ph.centre()(set) + tag * period + offset;
        const auto c = static_cast<Index>(std::lround(predicted));
        if (c - 4 < 0 || c + 4 >= 64) continue;
        bool inside = true;
        for (Index d = -4; d <= 4; ++d) inside = inside && (set == 0 ? m(line, c + d) : m(c + d, line));
        if (!inside) continue;
        std::vector<double> xs, values;
        for (Index d = -3; d <= 3; ++d) {
          xs.push_back(static_cast<double>(c + d));
          values.push_back(set == 0 ? img(line, c + d) : img(c + d, line));
        }
        const double found = sinusoid_minimum(xs, values, period, predicted);
        worst = std::max(worst, std::abs(found - predicted));
        ++fitted;
      }
  EXPECT_GT(fitted, 20);
  EXPECT_LT(worst, 0.01);
  std::printf("tag minima: %d fits, worst %.2e px\n", fitted, worst);
}

TEST(TaggedMri, RicianNoiseAndSeeds) {
  // Background (density 0) is pure Rician noise: Rayleigh, mean σ sqrt(π/2), never negative (an
  // additive Gaussian would average 0). Frames are reproducible and differ between seeds.
  const TaggedMriParams p = small_params(10);
  const TaggedMriPhantom ph(p);
  const Eigen::ArrayXXd img = ph.image(4);
  EXPECT_GE(img.minCoeff(), 0.0);
  const efg::vision::Mask m = ph.mask(4);
  double sum = 0;
  int n = 0;
  for (Index c = 0; c < 64; ++c)
    for (Index r = 0; r < 64; ++r)
      if ((Eigen::Vector2d(static_cast<double>(c), static_cast<double>(r)) - ph.centre()).norm() >
          ph.epi_radius_px(4) + 2) {
        sum += img(r, c);
        ++n;
      }
  const double sigma = 0.1;
  EXPECT_GT(n, 1000);
  EXPECT_NEAR(sum / n, sigma * std::sqrt(M_PI / 2), 0.05 * sigma * std::sqrt(M_PI / 2));
  EXPECT_TRUE((ph.image(4) == img).all());
  TaggedMriParams other = p;
  other.seed = 2;
  EXPECT_FALSE((TaggedMriPhantom(other).image(4) == img).all());
  EXPECT_FALSE((ph.image(5) - ph.clean_image(5) == img - ph.clean_image(4)).all());
}

// Detection against the ground truth over a whole cycle.
struct CycleErrors {
  std::map<CrossingKind, std::vector<double>> errors;  // px, every detection of every frame
  std::map<CrossingKind, int> expected;                // true crossings x frames
  int wrong_identity = 0;  // detections nearer another true crossing than their own
  double mean_confidence = 0;
  double worst_at_frame0 = 0;  // px
};

void run_cycle(double snr, double tag_angle_deg, CycleErrors& out) {
  TaggedMriParams p = small_params(snr);
  p.tag_angle_deg = tag_angle_deg;
  const TaggedMriPhantom ph(p);
  const std::vector<efg::vision::TrueCrossing> truth = ph.crossings(1.0);
  TagTracker tracker(ph.tag_grid());
  std::map<int, std::size_t> truth_of_id;
  double confidence = 0;
  int detections = 0;
  for (int frame = 0; frame < ph.frames(); ++frame) {
    const WallContours wall{ph.endocardium(frame), ph.epicardium(frame)};
    const Eigen::ArrayXXd img = ph.image(frame);
    const std::vector<TagCrossing> found = frame == 0 ? tracker.start(img, wall) : tracker.track(img, wall);
    std::vector<Eigen::Vector2d> truth_now;
    for (const auto& t : truth) truth_now.push_back(ph.position(t.material, frame));
    for (const TagCrossing& c : found) {
      EXPECT_TRUE(c.position.allFinite());
      EXPECT_GE(c.confidence, 0.0);
      EXPECT_LE(c.confidence, 1.0);
      // The true crossing of the same kind and tag set nearest to the detection.
      std::size_t nearest = truth.size();
      for (std::size_t i = 0; i < truth.size(); ++i)
        if (truth[i].kind == c.kind && truth[i].set == c.set &&
            (nearest == truth.size() || (truth_now[i] - c.position).norm() < (truth_now[nearest] - c.position).norm()))
          nearest = i;
      EXPECT_LT(nearest, truth.size()) << "no true crossing of kind " << to_string(c.kind) << ", set " << c.set;
      if (nearest == truth.size()) continue;
      if (frame == 0) {
        EXPECT_LT((truth_now[nearest] - c.position).norm(), ph.tag_grid().period_px / 4)
            << "frame 0 detection far from the grid";
        truth_of_id[c.id] = nearest;  // identity from frame 0
      }
      ASSERT_TRUE(truth_of_id.count(c.id)) << "id " << c.id << " appeared after frame 0";
      const std::size_t own = truth_of_id[c.id];
      if (nearest != own) ++out.wrong_identity;
      out.errors[c.kind].push_back((truth_now[own] - c.position).norm());
      if (frame == 0) out.worst_at_frame0 = std::max(out.worst_at_frame0, out.errors[c.kind].back());
      confidence += c.confidence;
      ++detections;
    }
  }
  for (const auto& t : truth) out.expected[t.kind] += ph.frames();
  out.mean_confidence = detections > 0 ? confidence / detections : 0;
}

struct Summary {
  double mean = 0, p95 = 0, found_fraction = 0;
};

Summary summarise(const std::vector<double>& errors, int expected) {
  Summary s;
  if (errors.empty()) return s;
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  for (double e : sorted) s.mean += e;
  s.mean /= static_cast<double>(sorted.size());
  s.p95 = sorted[std::min(sorted.size() - 1, static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(sorted.size()))) - 1)];
  s.found_fraction = static_cast<double>(sorted.size()) / expected;
  return s;
}

TEST(TagDetection, ErrorAgainstGroundTruthPerSnr) {
  // All 16 frames, 64 x 64, tag period 6.4 px; errors in pixels against x(X, t) of the true
  // crossing matched at frame 0. Levels asserted: measured values (docs/tagged_mri.md) with a
  // margin of 1.5x on the errors and 0.9x on the fraction found. Frame 0 without noise is the
  // undeformed grid the local fit holds exactly: measured <= 0.002 px, asserted < 0.01 px.
  struct Level {
    double snr, mean_tag_tag, p95_tag_tag, mean_boundary, p95_boundary, found;
  };
  // Measured (tag-tag mean, p95; the worse of tag-endo and tag-epi mean, p95; the lowest
  // fraction found of the three kinds).
  const std::vector<Level> levels{{std::numeric_limits<double>::infinity(), 0.086, 0.225, 0.150, 0.585, 1.0},
                                  {20, 0.119, 0.259, 0.181, 0.624, 1.0},
                                  {10, 0.185, 0.406, 0.234, 0.783, 0.978},
                                  {5, 0.366, 0.797, 0.391, 1.043, 0.919}};
  std::vector<double> confidence;
  for (const Level& level : levels) {
    CycleErrors run;
    run_cycle(level.snr, 0, run);
    EXPECT_EQ(run.wrong_identity, 0) << "snr " << level.snr;
    for (CrossingKind kind : {CrossingKind::tag_tag, CrossingKind::tag_endo, CrossingKind::tag_epi}) {
      const Summary s = summarise(run.errors[kind], run.expected[kind]);
      std::printf("snr %5.0f  %-8s  mean %.3f px  p95 %.3f px  found %5zu / %5d (%.3f)\n", level.snr,
                  efg::vision::to_string(kind), s.mean, s.p95, run.errors[kind].size(), run.expected[kind],
                  s.found_fraction);
      const bool boundary = kind != CrossingKind::tag_tag;
      EXPECT_LT(s.mean, 1.5 * (boundary ? level.mean_boundary : level.mean_tag_tag)) << to_string(kind);
      EXPECT_LT(s.p95, 1.5 * (boundary ? level.p95_boundary : level.p95_tag_tag)) << to_string(kind);
      EXPECT_GT(s.found_fraction, 0.9 * level.found) << to_string(kind);
    }
    std::printf("snr %5.0f  mean confidence %.3f, worst error at frame 0 %.4f px\n", level.snr, run.mean_confidence,
                run.worst_at_frame0);
    if (std::isinf(level.snr)) {
      EXPECT_LT(run.worst_at_frame0, 0.01);
    }
    confidence.push_back(run.mean_confidence);
  }
  // The confidence falls with the noise.
  EXPECT_GT(confidence[0], confidence[1]);
  EXPECT_GT(confidence[1], confidence[2]);
  EXPECT_GT(confidence[2], confidence[3]);
}

TEST(TagDetection, TrackingKeepsIdentitiesOverTheCycleAtSnr10) {
  // Rotated grid (30 degrees) so the test does not rest on axis-aligned tags. Every detection
  // of every frame lies nearer its own true crossing than any other one, within P / 4.
  CycleErrors run;
  run_cycle(10, 30, run);
  EXPECT_EQ(run.wrong_identity, 0);
  int total = 0;
  for (const auto& [kind, errors] : run.errors) {
    total += static_cast<int>(errors.size());
    for (double e : errors) EXPECT_LT(e, 8.0 / 1.25 / 4) << to_string(kind);
  }
  EXPECT_GT(total, 0);
}

TEST(TagDetection, CrossingsLostInAFrameAreAbsentAndComeBack) {
  // Frame 3 carries no tags (a flat image): nothing is reported for it, no NaN. Frame 4 finds
  // the crossings again from their last positions, with their ids (within P/4 of the truth).
  const TaggedMriPhantom ph(small_params(20));
  const std::vector<efg::vision::TrueCrossing> truth = ph.crossings(1.0);
  TagTracker tracker(ph.tag_grid());
  std::map<int, Eigen::Vector2d> material;  // id -> material point, matched at frame 0
  const WallContours wall0{ph.endocardium(0), ph.epicardium(0)};
  for (const TagCrossing& c : tracker.start(ph.image(0), wall0)) {
    std::size_t nearest = 0;
    for (std::size_t i = 1; i < truth.size(); ++i)
      if ((truth[i].material - c.position).norm() < (truth[nearest].material - c.position).norm()) nearest = i;
    material[c.id] = truth[nearest].material;
  }
  ASSERT_GT(material.size(), 60u);
  for (int frame = 1; frame <= 4; ++frame) {
    const WallContours wall{ph.endocardium(frame), ph.epicardium(frame)};
    const Eigen::ArrayXXd img = frame == 3 ? Eigen::ArrayXXd::Constant(64, 64, 0.5) : ph.image(frame);
    const std::vector<TagCrossing> found = tracker.track(img, wall);
    if (frame == 3) {
      EXPECT_TRUE(found.empty());
      continue;
    }
    EXPECT_GE(found.size(), material.size() - 2) << "frame " << frame;
    for (const TagCrossing& c : found)
      EXPECT_LT((c.position - ph.position(material.at(c.id), frame)).norm(), ph.tag_grid().period_px / 4)
          << "frame " << frame << " id " << c.id;
  }
}

// At end systole without noise, a fit whose carriers follow the true motion (HarmonicPhase::at
// with CarrierPhases) recovers each material point's reference phase; the affine fit with the
// exact local waves F^-T k_j averages the motion's curvature over its window into a bias. Errors
// along the tag normals in px, over the wall points at least 2 px inside both contours.
TEST(TagDetection, CarriersThatFollowTheMotionRemoveTheWindowBias) {
  const TaggedMriPhantom ph(small_params());
  constexpr int frame = 6;
  TagTracker tracker(ph.tag_grid());
  ASSERT_FALSE(tracker.start(ph.image(0), WallContours{ph.endocardium(0), ph.epicardium(0)}).empty());
  const WallContours wall{ph.endocardium(frame), ph.epicardium(frame)};
  const efg::vision::HarmonicPhase field(ph.image(frame), wall, ph.tag_grid());
  efg::vision::CarrierPhases carriers = efg::vision::CarrierPhases::unknown(field.rows(), field.cols());
  for (Index c = 0; c < field.cols(); ++c)
    for (Index r = 0; r < field.rows(); ++r) {
      const Eigen::Vector2d pixel(static_cast<double>(c), static_cast<double>(r));
      if ((pixel - ph.centre()).norm() > 1) carriers.set(r, c, tracker.reference_phase(ph.material_point(pixel, frame)));
    }
  double followed = 0, affine = 0;
  int count = 0;
  const efg::vision::Mask mask = ph.mask(0);
  for (Index r = 0; r < mask.rows(); ++r)
    for (Index c = 0; c < mask.cols(); ++c) {
      const Eigen::Vector2d X(static_cast<double>(c), static_cast<double>(r));
      if (!mask(r, c) || efg::vision::distance_to_contour(X, ph.endocardium(0)) < 2 ||
          efg::vision::distance_to_contour(X, ph.epicardium(0)) < 2)
        continue;
      const Eigen::Vector2d x = ph.position(X, frame);
      Eigen::Matrix2d F;  // dx/dX by central differences
      for (int axis = 0; axis < 2; ++axis) {
        const Eigen::Vector2d h = 1e-4 * Eigen::Vector2d::Unit(axis);
        F.col(axis) = (ph.position(X + h, frame) - ph.position(X - h, frame)) / 2e-4;
      }
      const Eigen::Matrix2d F_inv_T = F.inverse().transpose();
      const auto& k0 = tracker.reference_waves();
      const std::array<double, 2> target = tracker.reference_phase(X);
      const auto with_carriers = field.at(x, carriers, target);
      const auto with_waves = field.at(x, {F_inv_T * k0[0], F_inv_T * k0[1]});
      ASSERT_TRUE(with_carriers.valid && with_waves.valid);
      for (std::size_t j = 0; j < 2; ++j) {
        const double g = (F_inv_T * k0[j]).norm();
        followed += std::abs(efg::vision::detail::wrap_phase(with_carriers.phase[j] - target[j])) / g;
        affine += std::abs(efg::vision::detail::wrap_phase(with_waves.phase[j] - target[j])) / g;
        ++count;
      }
    }
  ASSERT_GT(count, 100);
  followed /= count;
  affine /= count;
  std::printf("  mean phase error along the tag normals at end systole: carriers %.4f px, affine %.4f px (%d)\n",
              followed, affine, count);
  EXPECT_LT(followed, 0.005);  // measured 0.0010 px
  EXPECT_GT(affine, 0.05);     // measured 0.098 px
}

// The harmonic magnitude at end diastole without noise is the tags' contrast: high in the wall,
// near zero in the untagged blood pool and in the background (pixels at least 8 px, about
// 3 sigma of the window, from both contours, so the window sees one region).
TEST(TagDetection, HarmonicMagnitudeIsBrightInTheTaggedWallOnly) {
  const TaggedMriPhantom ph(small_params());
  const Eigen::ArrayXXd m = efg::vision::harmonic_magnitude(ph.image(0), ph.tag_grid());
  ASSERT_EQ(m.rows(), 64);
  ASSERT_EQ(m.cols(), 64);
  double wall = 0, blood = 0, background = 0;
  int n_wall = 0, n_blood = 0, n_background = 0;
  const double r_endo = ph.endo_radius_px(0), r_epi = ph.epi_radius_px(0);
  for (Index r = 0; r < m.rows(); ++r)
    for (Index c = 0; c < m.cols(); ++c) {
      const double radius = (Eigen::Vector2d(static_cast<double>(c), static_cast<double>(r)) - ph.centre()).norm();
      if (radius > r_endo + 3 && radius < r_epi - 3) wall += m(r, c), ++n_wall;
      if (radius < r_endo - 8) blood += m(r, c), ++n_blood;
      if (radius > r_epi + 8 && c >= 4 && r >= 4 && c < 60 && r < 60) background += m(r, c), ++n_background;
    }
  ASSERT_GT(n_wall, 20);
  ASSERT_GT(n_blood, 20);
  ASSERT_GT(n_background, 20);
  wall /= n_wall;
  blood /= n_blood;
  background /= n_background;
  std::printf("  harmonic magnitude: wall %.4f, blood %.4f, background %.4f\n", wall, blood, background);
  EXPECT_GT(wall, 100 * blood);  // measured 0.197 against 0.0002 and 0.0002; a constant's leak
  EXPECT_GT(wall, 100 * background);  // through the band-pass (without the mean removed) was 0.022
  EXPECT_THAT(error_of([&] { efg::vision::harmonic_magnitude(ph.image(0), ph.tag_grid(), 5); }),
              HasSubstr("harmonic_magnitude: window_periods = 5"));
  EXPECT_THAT(error_of([&] { efg::vision::harmonic_magnitude(Eigen::ArrayXXd::Zero(4, 4), ph.tag_grid()); }),
              HasSubstr("4 x 4"));
  Eigen::ArrayXXd bad = ph.image(0);
  bad(3, 3) = std::nan("");
  EXPECT_THAT(error_of([&] { efg::vision::harmonic_magnitude(bad, ph.tag_grid()); }), HasSubstr("non-finite"));
  EXPECT_THAT(error_of([&] { efg::vision::harmonic_magnitude(ph.image(0), {2.0, 0}); }), HasSubstr("period_px = 2"));
}

TEST(TaggedMri, RejectsInvalidParameters) {
  efg::test::FpeTrapsOff traps_off;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto message = [](auto change) {
    TaggedMriParams p = small_params();
    change(p);
    return error_of([&] { TaggedMriPhantom ph(p); });
  };
  EXPECT_THAT(message([](TaggedMriParams& p) { p.rows = 8; }), HasSubstr("image size 8 x 64"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.pixel_mm = 0; }), HasSubstr("pixel_mm = 0"));
  EXPECT_THAT(message([&](TaggedMriParams& p) { p.centre = Eigen::Vector2d(nan, 3); }), HasSubstr("not finite"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.endo_radius_mm = -1; }), HasSubstr("endo_radius_mm = -1"));
  EXPECT_THAT(message([&](TaggedMriParams& p) { p.wall_thickness_mm = nan; }), HasSubstr("wall_thickness_mm = nan"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.frames = 1; }), HasSubstr("frames = 1"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.cycle_ms = 0; }), HasSubstr("cycle_ms = 0"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.end_systole_phase = 1; }), HasSubstr("end_systole_phase = 1"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.es_endo_fraction = 0; }), HasSubstr("es_endo_fraction = 0"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.es_wall_area_change = 0.9; }), HasSubstr("es_wall_area_change = 0.9"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.hypokinesis = 1.5; }), HasSubstr("hypokinesis = 1.5"));
  EXPECT_THAT(message([&](TaggedMriParams& p) { p.hypokinesis_direction_deg = nan; }),
              HasSubstr("hypokinesis_direction_deg = nan"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.epi_twist_deg = 90; }), HasSubstr("epi = 90"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.endo_twist_deg = -50; }), HasSubstr("twist endo = -50"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.transmural_exponent = 0.5; }), HasSubstr("transmural_exponent = 0.5"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.tag_period_mm = 2; }), HasSubstr("tag_period_mm = 2"));
  EXPECT_THAT(message([&](TaggedMriParams& p) { p.tag_angle_deg = nan; }), HasSubstr("tag_angle_deg = nan"));
  EXPECT_THAT(message([&](TaggedMriParams& p) { p.tag_offset_mm = nan; }), HasSubstr("tag_offset_mm = nan"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.t1_ms = -850; }), HasSubstr("t1_ms = -850"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.blood_density = -1; }), HasSubstr("blood = -1"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.myocardium_density = 0; }), HasSubstr("myocardium = 0"));
  EXPECT_THAT(message([&](TaggedMriParams& p) { p.background_density = nan; }), HasSubstr("background = nan"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.snr = 0; }), HasSubstr("snr = 0"));
  EXPECT_THAT(message([&](TaggedMriParams& p) { p.snr = nan; }), HasSubstr("snr = nan"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.supersampling = 0; }), HasSubstr("supersampling = 0"));
  EXPECT_THAT(message([](TaggedMriParams& p) { p.endo_radius_mm = 30; }), HasSubstr("epicardium reaches"));
  // Fits at end diastole, not at end systole (dilating): every frame is checked.
  EXPECT_THAT(message([](TaggedMriParams& p) {
                p.es_endo_fraction = 1.5;
                p.wall_thickness_mm = 12;
              }),
              HasSubstr("epicardium reaches"));
  EXPECT_EQ(message([](TaggedMriParams&) {}), "");

  const TaggedMriPhantom ph(small_params());
  EXPECT_THAT(error_of([&] { ph.image(16); }), HasSubstr("frame = 16, expected 0..15"));
  EXPECT_THAT(error_of([&] { ph.position(ph.centre(), 2); }), HasSubstr("centre of the ventricle"));
  EXPECT_THAT(error_of([&] { ph.position(Eigen::Vector2d(nan, 1), 2); }), HasSubstr("not finite"));
  TaggedMriParams dilating = small_params();
  dilating.es_endo_fraction = 1.2;  // at end systole no material point is within 10.6 px of the centre
  EXPECT_THAT(error_of([&] { TaggedMriPhantom(dilating).material_point(ph.centre() + Eigen::Vector2d(1, 0), 6); }),
              HasSubstr("cavity"));
  EXPECT_THAT(error_of([&] { ph.endocardium(0, 3); }), HasSubstr("points = 3"));
  // Default contraction closes the cavity to R = 14.3 mm at end systole (frame 6): a material
  // point at R = 10 mm (8 px) has no position there, though it has one at frame 0.
  const Eigen::Vector2d deep = ph.centre() + Eigen::Vector2d(8, 0);
  EXPECT_THAT(error_of([&] { ph.position(deep, 6); }), HasSubstr("cavity that closes by frame 6"));
  EXPECT_THAT(error_of([&] { ph.strain(deep, 6); }), HasSubstr("cavity that closes by frame 6"));
  EXPECT_EQ(error_of([&] { ph.position(deep, 0); }), "");
}

TEST(TagDetection, RejectsBadInput) {
  efg::test::FpeTrapsOff traps_off;
  const TaggedMriPhantom ph(small_params());
  const WallContours wall{ph.endocardium(0), ph.epicardium(0)};
  const Eigen::ArrayXXd img = ph.image(0);

  EXPECT_THAT(error_of([&] { TagTracker t({2.0, 0}); }), HasSubstr("period_px = 2"));
  EXPECT_THAT(error_of([&] { TagTracker t({6.4, std::nan("")}); }), HasSubstr("angle_rad = nan"));
  efg::vision::TagDetectorOptions options;
  options.window_periods = 5;
  EXPECT_THAT(error_of([&] { TagTracker t(ph.tag_grid(), options); }), HasSubstr("window_periods = 5"));
  options = {};
  options.max_iterations = 0;
  EXPECT_THAT(error_of([&] { TagTracker t(ph.tag_grid(), options); }), HasSubstr("max_iterations = 0"));
  options = {};
  options.min_confidence = 1;
  EXPECT_THAT(error_of([&] { TagTracker t(ph.tag_grid(), options); }), HasSubstr("min_confidence = 1"));
  options = {};
  options.min_crossing_sine = -0.1;
  EXPECT_THAT(error_of([&] { TagTracker t(ph.tag_grid(), options); }), HasSubstr("min_crossing_sine = -0.1"));
  options = {};
  options.boundary_margin_px = std::nan("");
  EXPECT_THAT(error_of([&] { TagTracker t(ph.tag_grid(), options); }), HasSubstr("boundary_margin_px = nan"));
  options = {};
  options.tolerance_px = 0;
  EXPECT_THAT(error_of([&] { TagTracker t(ph.tag_grid(), options); }), HasSubstr("tolerance_px = 0"));

  TagTracker tracker(ph.tag_grid());
  EXPECT_THAT(error_of([&] { tracker.track(img, wall); }), HasSubstr("call start"));
  EXPECT_THAT(error_of([&] { tracker.reference_phase({30, 30}); }), HasSubstr("reference_phase: call start"));
  const efg::vision::HarmonicPhase field(img, wall, ph.tag_grid());
  EXPECT_THAT(error_of([&] { field.at({30, 30}, efg::vision::CarrierPhases::unknown(10, 64), {0, 0}); }),
              HasSubstr("carriers are 10 x 64, expected the image's 64 x 64"));
  EXPECT_THAT(error_of([&] { tracker.start(Eigen::ArrayXXd(4, 4), wall); }), HasSubstr("4 x 4"));
  Eigen::ArrayXXd bad = img;
  bad(10, 10) = std::nan("");
  EXPECT_THAT(error_of([&] { tracker.start(bad, wall); }), HasSubstr("non-finite"));
  EXPECT_THAT(error_of([&] { tracker.start(img, WallContours{{}, wall.epicardium}); }), HasSubstr("endocardium has 0 points"));
  EXPECT_THAT(error_of([&] { tracker.start(Eigen::ArrayXXd::Constant(64, 64, 0.5), wall); }), HasSubstr("no tag phase"));
  const Contour collapsed(5, Eigen::Vector2d(30, 30));
  EXPECT_THAT(error_of([&] { tracker.start(img, WallContours{collapsed, wall.epicardium}); }),
              HasSubstr("endocardium has zero length"));
  ASSERT_FALSE(tracker.start(img, wall).empty());
  EXPECT_THAT(error_of([&] { tracker.track(Eigen::ArrayXXd::Zero(72, 64), wall); }),
              HasSubstr("image is 72 x 64, expected 64 x 64"));
}

}  // namespace
