// Left-ventricle motion from tagged MRI (efg/apps/lv_tracking.hpp) on the tagged-MRI phantom,
// whose displacement and strain are known in closed form: error levels per estimator, the
// extreme cases (no crossings in a frame, one-sided crossings, very stiff model, 0 dB) and bad
// input. The levels asserted are the measured ones (64 x 64, 16 frames, docs/lv_tracking.md)
// with a stated margin.
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "efg/apps/lv_tracking.hpp"
#include "efg/apps/tagged_wall.hpp"
#ifdef EFG_TEST_HAVE_SPECTRA
#include "efg/dynamics/sparse_modes.hpp"
#endif
#include "efg/vision/tagged_mri.hpp"
#include "support/circle.hpp"
#include "support/error_of.hpp"

namespace {

using efg::Index;
using efg::apps::LVEstimator;
using efg::apps::LVFemModel;
using efg::apps::LVModel;
using efg::apps::LVTrackingOptions;
using efg::apps::LVTrackingResult;
using efg::test::error_of;
using testing::HasSubstr;
namespace vision = efg::vision;

vision::TaggedMriParams phantom_params(double snr) {
  vision::TaggedMriParams p;
  p.rows = p.cols = 64;
  p.snr = snr;
  p.tag_offset_mm = 1.7;  // no tag line through the centre
  return p;
}

struct Scene {
  explicit Scene(double snr) : Scene(phantom_params(snr)) {}
  explicit Scene(const vision::TaggedMriParams& params) : phantom(params) {
    for (int k = 0; k < phantom.frames(); ++k) frames.push_back(phantom.image(k));
    ed = {phantom.endocardium(0), phantom.epicardium(0)};
    const vision::Mask mask = phantom.mask(0);
    for (Index r = 0; r < mask.rows(); ++r)
      for (Index c = 0; c < mask.cols(); ++c)
        if (mask(r, c)) wall.emplace_back(static_cast<double>(c), static_cast<double>(r));
  }
  vision::TaggedMriPhantom phantom;
  std::vector<Eigen::ArrayXXd> frames;
  vision::WallContours ed;
  std::vector<Eigen::Vector2d> wall;  // ED pixel centres of the myocardium
};

// Mean end-point error (px) and mean |E_rr| / |E_cc| errors (percentage points) over all wall
// pixels and frames 1..15, and the same end-point error of the model-free crossing interpolation.
struct Errors {
  double epe = 0, radial_pp = 0, circumferential_pp = 0, raw_epe = 0;
};

template <class Model>
Errors errors_of(const Scene& s, const Model& model, const LVTrackingResult& r, const std::vector<Eigen::Vector2d>& wall) {
  const efg::apps::LVErrors m = efg::apps::lv_errors(s.phantom, model, r, wall).mean;
  return {m.epe_px, m.radial_pp, m.circumferential_pp, m.raw_epe_px};
}

template <class Model>
Errors errors_of(const Scene& s, const Model& model, const LVTrackingResult& r) {
  return errors_of(s, model, r, s.wall);
}

bool all_finite(const LVTrackingResult& r) {
  for (const auto& U : r.displacement)
    if (!U.allFinite()) return false;
  return true;
}

const Scene& snr10() {
  static const Scene scene(10);
  return scene;
}

// SNR 10 at the defaults (crossings and dense phases, 12 modes + 2 wall fields; measured:
// smoother 0.126 px, E_rr 1.50 pp, E_cc 0.35 pp; Kalman 0.133 px). The targets are
// 0.2 px and 2 pp; the E_rr bound is the target itself (measured 1.50 here; 1.7-2.5 over six
// noise seeds of the 128^2 scene on these true contours, mean 2.01, and 1.55-2.47, mean 1.85,
// on the segmented wall: docs/lv_tracking.md).
TEST(LVTracking, SmootherMeetsTheMeasuredLevelsAtSnr10) {
  const Scene& s = snr10();
  LVModel<> model(s.ed, {});
  LVTrackingOptions options;
  const LVTrackingResult smoothed = efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options);
  ASSERT_EQ(smoothed.displacement.size(), 16u);
  ASSERT_TRUE(all_finite(smoothed));
  EXPECT_EQ(smoothed.frames_without_crossings, 0);
  EXPECT_EQ(smoothed.modes, 14) << "12 modes and the two wall fields";
  EXPECT_GT(smoothed.reference.size(), 50u);
  EXPECT_GT(smoothed.phase_points, 500);
  ASSERT_EQ(smoothed.phase_rows.size(), 16u);
  EXPECT_EQ(smoothed.phase_rows[0], 0) << "frame 0 is the reference: no phase rows";
  for (int k = 1; k < 16; ++k) EXPECT_GT(smoothed.phase_rows[static_cast<std::size_t>(k)], smoothed.phase_points) << k;
  EXPECT_TRUE(smoothed.displacement[0].isZero(1e-2)) << "end diastole is the reference";
  const Errors e = errors_of(s, model, smoothed);
  std::printf("  smoother: epe %.4f px, E_rr %.3f pp, E_cc %.3f pp\n", e.epe, e.radial_pp, e.circumferential_pp);
  EXPECT_LT(e.epe, 0.15);
  EXPECT_LT(e.circumferential_pp, 0.5);
  EXPECT_LT(e.radial_pp, 2.0);

  options.estimator = LVEstimator::kalman;
  const Errors kalman = errors_of(s, model, efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options));
  EXPECT_LT(kalman.epe, 0.17);
  EXPECT_LE(e.epe, kalman.epe + 0.005) << "the smoother uses every frame's measurements";

  options.estimator = LVEstimator::static_penalty;
  const Errors penalty = errors_of(s, model, efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options));
  EXPECT_LT(penalty.epe, 0.42);
  EXPECT_GT(penalty.epe, 1.5 * e.epe) << "the modal prior is what makes the estimate";
}

// Each lever of the defaults, removed alone on the SNR 10 scene, costs what was measured
// (smoother; defaults 0.126 px, E_rr 1.50 pp): the crossings without the dense phases 0.213 px,
// 5.89 pp; the lowest modes without the wall fields 0.259 px, 4.97 pp; the affine phase fit
// instead of carriers that follow the motion 0.129 px, 2.17 pp; the wall loads' static
// responses instead of the wall fields 0.120 px, 3.14 pp.
TEST(LVTracking, EachLeverOfTheDefaultsIsNeeded) {
  const Scene& s = snr10();
  LVModel<> model(s.ed, {});
  const auto run = [&](auto change) {
    LVTrackingOptions options;
    change(options);
    const LVTrackingResult r = efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options);
    EXPECT_TRUE(all_finite(r));
    return errors_of(s, model, r);
  };
  const Errors full = run([](LVTrackingOptions&) {});
  const Errors crossings = run([](LVTrackingOptions& o) { o.phase.enabled = false; });
  const Errors lowest = run([](LVTrackingOptions& o) { o.ritz = efg::apps::LVRitzVectors::none; });
  const Errors affine = run([](LVTrackingOptions& o) { o.phase.follow_motion = false; });
  const Errors loads = run([](LVTrackingOptions& o) { o.ritz = efg::apps::LVRitzVectors::wall_loads; });
  std::printf("  epe px / E_rr pp: defaults %.4f / %.2f, crossings only %.4f / %.2f, lowest modes only %.4f / %.2f, "
              "affine fit %.4f / %.2f, wall loads %.4f / %.2f\n",
              full.epe, full.radial_pp, crossings.epe, crossings.radial_pp, lowest.epe, lowest.radial_pp, affine.epe,
              affine.radial_pp, loads.epe, loads.radial_pp);
  EXPECT_GT(crossings.epe, 1.4 * full.epe);
  EXPECT_GT(crossings.radial_pp, 2 * full.radial_pp);
  EXPECT_GT(lowest.epe, 1.5 * full.epe);
  EXPECT_GT(lowest.radial_pp, 2 * full.radial_pp);
  EXPECT_GT(affine.radial_pp, full.radial_pp + 0.5);
  EXPECT_GT(loads.radial_pp, full.radial_pp + 0.8);
  EXPECT_LT(std::abs(loads.epe - full.epe), 0.03);
}

// The phantom with regional dysfunction (hypokinesis 0.8 toward +y: that sector shortens a fifth
// as much as the opposite one) at SNR 10. The wall fields are axisymmetric, so the defaults must
// get the rest from the lowest modes: measured 0.143 px, E_rr 1.78 pp, E_cc 0.52 pp (bounds
// 0.17 px, the 2 pp, 0.7 pp). The rigid motions and the two fields alone, a basis that
// on the axisymmetric phantom is even better (E_cc 0.15 against 0.36 pp at 128^2), cannot
// follow the regional motion: measured 0.405 px, E_rr 3.40 pp, E_cc 2.30 pp. The radial field's
// small-contraction shape (radial_field_endo_fraction 1, the default before the segmented wall
// needed the large-contraction one) keeps the targets too: 0.143 px, E_rr 1.62 pp, E_cc 0.52 pp.
TEST(LVTracking, RegionalHypokinesisIsTrackedAndAnAxisymmetricBasisIsNot) {
  vision::TaggedMriParams params = phantom_params(10);
  params.hypokinesis = 0.8;
  params.hypokinesis_direction_deg = 90;
  const Scene s(params);
  LVModel<> model(s.ed, {});
  LVTrackingOptions options;
  const LVTrackingResult regional = efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options);
  ASSERT_TRUE(all_finite(regional));
  const Errors e = errors_of(s, model, regional);
  options.model.modes = 3;  // the free ring's rigid motions
  const LVTrackingResult axisymmetric = efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options);
  ASSERT_TRUE(all_finite(axisymmetric));
  const Errors a = errors_of(s, model, axisymmetric);
  options.model.modes = 12;
  options.radial_field_endo_fraction = 1;  // the radial field's small-contraction shape R_endo / R
  const LVTrackingResult shaped = efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options);
  ASSERT_TRUE(all_finite(shaped));
  const Errors f = errors_of(s, model, shaped);
  std::printf("  hypokinesis 0.8: defaults epe %.4f px, E_rr %.3f pp, E_cc %.3f pp; rigid + fields epe %.4f px, "
              "E_rr %.3f pp, E_cc %.3f pp; radial field of f = 1 epe %.4f px, E_rr %.3f pp, E_cc %.3f pp\n",
              e.epe, e.radial_pp, e.circumferential_pp, a.epe, a.radial_pp, a.circumferential_pp, f.epe, f.radial_pp,
              f.circumferential_pp);
  EXPECT_LT(e.epe, 0.17);
  EXPECT_LT(e.radial_pp, 2.0);
  EXPECT_LT(e.circumferential_pp, 0.7);
  EXPECT_GT(a.epe, 2 * e.epe);
  EXPECT_GT(a.circumferential_pp, 3 * e.circumferential_pp);
  EXPECT_LT(f.epe, 0.17);
  EXPECT_LT(f.radial_pp, 2.0);
  EXPECT_GT(std::abs(f.radial_pp - e.radial_pp), 0.01) << "the option changes the basis";
}

// The pipeline end to end: the ED wall segmented by apps::segment_tagged_wall (the
// annulus on frame 0's harmonic magnitude, refined on the blurred wall; the demo's default)
// instead of taken from the phantom, and the model built on it. On the segmented shape the
// lowest modes no longer supply the large contraction's second radial shape, which the radial
// field at radial_field_endo_fraction 0.75 (the default) carries (docs/lv_tracking.md): measured
// Dice 0.932, 0.141 px, E_rr 1.42 pp, E_cc 0.47 pp, against 0.148 px, E_rr 2.60 pp, E_cc 0.53 pp
// with the small-contraction field (f = 1). Errors over the true wall's pixels that the segmented
// wall covers (938 of 992).
TEST(LVTracking, SegmentedWallMeetsTheTargetsWithTheLargeContractionField) {
  const Scene& s = snr10();
  const double r_in = s.phantom.endo_radius_px(0), r_out = s.phantom.epi_radius_px(0), wall = r_out - r_in;
  const efg::apps::TaggedWallSegmentation seg = efg::apps::segment_tagged_wall(
      s.frames[0], s.phantom.tag_grid(), efg::test::circle_contour(s.phantom.centre(), r_in - 0.25 * wall, 48),
      efg::test::circle_contour(s.phantom.centre(), r_out + 0.25 * wall, 64));
  ASSERT_EQ(seg.annulus.stop, efg::apps::AnnulusStop::converged);
  const Index side = s.frames[0].rows();
  const vision::Mask covered = vision::rasterize({seg.wall.epicardium, seg.wall.endocardium}, side, side);
  const double dice = vision::dice(covered, s.phantom.mask(0));
  std::vector<Eigen::Vector2d> covered_wall;
  for (const Eigen::Vector2d& X : s.wall)
    if (covered(static_cast<Index>(X.y()), static_cast<Index>(X.x()))) covered_wall.push_back(X);
  LVModel<> model(seg.wall, {});
  LVTrackingOptions options;
  const LVTrackingResult r = efg::apps::track_lv(model, s.frames, seg.wall, s.phantom.tag_grid(), options);
  ASSERT_TRUE(all_finite(r));
  const Errors e = errors_of(s, model, r, covered_wall);
  options.radial_field_endo_fraction = 1;
  const LVTrackingResult small = efg::apps::track_lv(model, s.frames, seg.wall, s.phantom.tag_grid(), options);
  ASSERT_TRUE(all_finite(small));
  const Errors f1 = errors_of(s, model, small, covered_wall);
  std::printf("  segmented wall (dice %.4f, %zu of %zu wall pixels): defaults epe %.4f px, E_rr %.3f pp, E_cc %.3f pp; "
              "radial field of f = 1 epe %.4f px, E_rr %.3f pp, E_cc %.3f pp\n",
              dice, covered_wall.size(), s.wall.size(), e.epe, e.radial_pp, e.circumferential_pp, f1.epe,
              f1.radial_pp, f1.circumferential_pp);
  EXPECT_GT(dice, 0.85);
  EXPECT_LT(e.epe, 0.2);
  EXPECT_LT(e.radial_pp, 2.0);
  EXPECT_LT(e.circumferential_pp, 1.0);
  EXPECT_GT(f1.radial_pp, e.radial_pp + 0.5) << "the small-contraction field misses the segmented wall's thickening";
}

#ifdef EFG_TEST_HAVE_SPECTRA
// The lowest modes by Spectra's shift-invert Lanczos (LVTrackingOptions::modes_of) instead of
// the dense decomposition: the same 12 modes up to the eigensolvers' accuracy, so the same
// estimate (the free body's three rigid modes are among them: Lanczos must find them too).
TEST(LVTracking, LanczosModesGiveTheDenseEstimate) {
  const Scene& s = snr10();
  LVModel<> model(s.ed, {});
  LVTrackingOptions options;
  const LVTrackingResult dense = efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options);
  int calls = 0;
  options.modes_of = [&calls](const efg::SecondOrderSystem& system, Index count) {
    ++calls;
    return efg::lowest_modes(system, count);
  };
  const LVTrackingResult lanczos = efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options);
  EXPECT_EQ(calls, 1);
  ASSERT_EQ(lanczos.modes, dense.modes);
  double largest = 0, difference = 0;
  for (std::size_t k = 0; k < dense.displacement.size(); ++k) {
    largest = std::max(largest, dense.displacement[k].cwiseAbs().maxCoeff());
    difference = std::max(difference, (lanczos.displacement[k] - dense.displacement[k]).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(largest, 1.0);
  EXPECT_LT(difference, 1e-7 * largest);  // measured: 2e-11 of the largest (4.9 px)
  // A modes_of that returns the wrong count is named, not used.
  options.modes_of = [](const efg::SecondOrderSystem& system, Index count) { return efg::lowest_modes(system, count - 1); };
  EXPECT_THAT(error_of([&] { efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options); }),
              HasSubstr("modes_of gave 11 modes"));
}
#endif

// Frame 7 without tags (an empty image): no crossing and no phase there, the estimate comes from
// the dynamics alone and stays finite; the tracker finds the crossings again in frame 8. The
// cycle's error barely moves (measured 0.1264 px against 0.1262 with every frame).
TEST(LVTracking, AFrameWithoutCrossingsIsBridgedByTheDynamics) {
  Scene s = snr10();
  s.frames[7].setZero();
  LVModel<> model(s.ed, {});
  const LVTrackingResult r = efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid());
  EXPECT_EQ(r.frames_without_crossings, 1);
  EXPECT_TRUE(r.crossings[7].empty());
  EXPECT_GT(r.crossings[8].size(), r.reference.size() / 2);
  ASSERT_TRUE(all_finite(r));
  const Errors e = errors_of(s, model, r);
  std::printf("  frame 7 blank: epe %.4f px\n", e.epe);
  EXPECT_LT(e.epe, 0.16);
}

// Measurements on one side only (the left half of every frame blanked): the observed half is
// estimated nearly as well as with the whole wall (measured 0.190 px; the whole wall 0.126); the
// other half is extrapolated by the modes and poorly determined (a plane-stress model of the
// same scene reached 17 px against a true 5 px there), but finite.
TEST(LVTracking, OneSidedCrossingsEstimateTheObservedSide) {
  Scene s = snr10();
  for (auto& f : s.frames) f.leftCols(f.cols() / 2).setZero();
  LVModel<> model(s.ed, {});
  const LVTrackingResult r = efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid());
  ASSERT_TRUE(all_finite(r));
  const double period = s.phantom.tag_grid().period_px, half = s.frames[0].cols() / 2.0;
  for (const auto& c : r.crossings[0]) EXPECT_GE(c.position.x(), half - period);
  double observed = 0;
  long count = 0;
  for (int k = 1; k < 16; ++k)
    for (const Eigen::Vector2d& X : s.wall)
      if (X.x() >= half + period) {
        observed += (model.displacement(r.displacement[k], X) - s.phantom.displacement(X, k)).norm();
        ++count;
      }
  std::printf("  one-sided: epe on the observed side %.4f px\n", observed / count);
  EXPECT_LT(observed / count, 0.25);
}

// E x 1e6 with the same force noise: the elastic modes barely move, so the estimate is close to
// the rigid motion (measured 2.07 px mean end-point error, asserted between 1 and 3 px); bounded,
// not NaN.
TEST(LVTracking, AVeryStiffModelGivesABoundedRigidEstimate) {
  const Scene& s = snr10();
  efg::apps::LVModelOptions stiff;
  stiff.E = 1e6;
  LVModel<> model(s.ed, stiff);
  LVTrackingOptions options;
  options.model = stiff;
  const LVTrackingResult r = efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options);
  ASSERT_TRUE(all_finite(r));
  const Errors e = errors_of(s, model, r);
  std::printf("  E x 1e6: epe %.4f px\n", e.epe);
  EXPECT_GT(e.epe, 1.0);
  EXPECT_LT(e.epe, 3.0);
}

// 0 dB (SNR 1): most crossings are lost or wrong and the phases mostly left out (residuals over
// the bound); the run finishes with a finite estimate (measured 4.60 px, asserted below 8).
TEST(LVTracking, ZeroDecibelsFinishesWithAFiniteEstimate) {
  const Scene s(1.0);
  LVModel<> model(s.ed, {});
  const LVTrackingResult r = efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid());
  ASSERT_TRUE(all_finite(r));
  const Errors e = errors_of(s, model, r);
  std::printf("  SNR 1: epe %.4f px\n", e.epe);
  EXPECT_LT(e.epe, 8.0);
}

// The H-infinity filter on the modal displacements: as gamma -> inf it is the Kalman filter (same
// errors up to round-off of the information form); at the default bound it stays within a
// stated margin of the Kalman filter; a bound below what the data allow is an efg::Error
// naming gamma and the frame, never a NaN estimate. (Measured at SNR 10: Kalman, gamma = inf
// and gamma = 10 all 0.1335 px.)
TEST(LVTracking, HInfinityFilterTendsToKalmanAndRefusesAnInfeasibleBound) {
  const Scene& s = snr10();
  LVModel<> model(s.ed, {});
  LVTrackingOptions options;
  options.estimator = LVEstimator::kalman;
  const Errors kalman = errors_of(s, model, efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options));
  options.estimator = LVEstimator::h_infinity;
  options.h_infinity_gamma = std::numeric_limits<double>::infinity();
  const Errors unbounded = errors_of(s, model, efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options));
  options.h_infinity_gamma = 10;
  const LVTrackingResult bounded_run = efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options);
  ASSERT_TRUE(all_finite(bounded_run));
  const Errors bounded = errors_of(s, model, bounded_run);
  std::printf("  epe px: kalman %.4f, h_infinity gamma=inf %.4f, gamma=10 %.4f\n", kalman.epe, unbounded.epe,
              bounded.epe);
  EXPECT_NEAR(unbounded.epe, kalman.epe, 1e-4);
  EXPECT_LT(bounded.epe, kalman.epe + 0.02);  // measured 0.1335 against 0.1335
  options.h_infinity_gamma = 1e-3;
  EXPECT_THAT(error_of([&] { efg::apps::track_lv(model, s.frames, s.ed, s.phantom.tag_grid(), options); }),
              testing::AllOf(HasSubstr("gamma = 0.001"), HasSubstr("raise gamma"), HasSubstr("frame")));
}

// The FEM baseline (P1 ring mesh, same material, modes, measurements and smoother) on the SNR 10
// scene: its node count is comparable to the EFG model's at the same spacing (measured 375
// against 322 at 2 px), and its errors are at the measured level with the margins of the EFG
// test (smoother 0.126 px, E_rr 1.62 pp, E_cc 0.65 pp; static penalty 0.329 px).
TEST(LVTracking, FemBaselineTracksThePhantomAtSnr10) {
  const Scene& s = snr10();
  LVFemModel fem(s.ed, {});
  const LVModel<> efg_model(s.ed, {});
  const double ratio = static_cast<double>(fem.nodes().cols()) / static_cast<double>(efg_model.nodes().cols());
  EXPECT_GT(ratio, 0.5);
  EXPECT_LT(ratio, 2.0);
  LVTrackingOptions options;
  const LVTrackingResult r = efg::apps::track_lv(fem, s.frames, s.ed, s.phantom.tag_grid(), options);
  ASSERT_EQ(r.displacement.size(), 16u);
  ASSERT_TRUE(all_finite(r));
  EXPECT_EQ(r.modes, 14);
  const Errors e = errors_of(s, fem, r);
  options.estimator = LVEstimator::static_penalty;
  const LVTrackingResult penalty_run = efg::apps::track_lv(fem, s.frames, s.ed, s.phantom.tag_grid(), options);
  ASSERT_TRUE(all_finite(penalty_run));
  const Errors penalty = errors_of(s, fem, penalty_run);
  std::printf("  fem: %td nodes (efg %td); smoother epe %.4f px, E_rr %.2f pp, E_cc %.2f pp, raw %.4f; static %.4f\n",
              fem.nodes().cols(), efg_model.nodes().cols(), e.epe, e.radial_pp, e.circumferential_pp, e.raw_epe,
              penalty.epe);
  EXPECT_LT(e.epe, 0.15);  // measured 0.126 (EFG 0.126)
  EXPECT_LT(e.circumferential_pp, 0.8);  // 0.65 (EFG 0.35)
  EXPECT_LT(e.radial_pp, 2.0);  // 1.62 (EFG 1.50)
  EXPECT_LT(penalty.epe, 0.40);  // 0.329 (EFG: see SmootherMeetsTheMeasuredLevelsAtSnr10)
}

TEST(LVTracking, FemBaselineBadInput) {
  const Scene& s = snr10();
  efg::apps::LVModelOptions o;
  o.spacing = 0.1;
  EXPECT_THAT(error_of([&] { LVFemModel m(s.ed, o); }), HasSubstr("LVFemModel: spacing = 0.1"));
  EXPECT_THAT(error_of([&] { LVFemModel m(vision::WallContours{{}, s.ed.epicardium}, {}); }), HasSubstr("endocardium"));
  const LVFemModel model(s.ed, {});
  const Eigen::VectorXd U = Eigen::VectorXd::Zero(model.unknowns());
  EXPECT_THAT(error_of([&] { model.displacement(U, {1000, 1000}); }),
              testing::AllOf(HasSubstr("LVFemModel::displacement: X = (1000, 1000) is not in the model's mesh"),
                             HasSubstr("none within 1"), HasSubstr("expected a point of the end-diastolic wall")));
  EXPECT_THAT(error_of([&] { model.displacement_rows({model.nodes().col(0), model.centre()}); }),
              HasSubstr("displacement_rows: X = (" + std::to_string(static_cast<int>(model.centre().x()))));
  EXPECT_THAT(error_of([&] { model.strain(Eigen::VectorXd::Zero(5), model.nodes().col(0)); }),
              HasSubstr("5 nodal parameters; expected " + std::to_string(model.unknowns())));
  EXPECT_THAT(error_of([&] { model.polar_strain(U, model.centre()); }), HasSubstr("is the centre"));
}

TEST(LVTracking, BadInput) {
  const Scene& s = snr10();
  efg::apps::LVModelOptions o;
  o.spacing = 0.1;
  EXPECT_THAT(error_of([&] { LVModel<> m(s.ed, o); }), HasSubstr("spacing = 0.1"));
  o = {};
  o.nu = 0.5;
  EXPECT_THAT(error_of([&] { LVModel<> m(s.ed, o); }), HasSubstr("nu = 0.5"));
  o = {};
  o.modes = 0;
  EXPECT_THAT(error_of([&] { LVModel<> m(s.ed, o); }), HasSubstr("modes = 0"));
  EXPECT_THAT(error_of([&] { LVModel<> m(vision::WallContours{s.ed.endocardium, {}}, {}); }), HasSubstr("epicardium"));

  LVModel<> model(s.ed, {});
  const auto grid = s.phantom.tag_grid();
  auto run = [&](auto change, std::vector<Eigen::ArrayXXd> frames) {
    LVTrackingOptions options;
    change(options);
    return error_of([&] { efg::apps::track_lv(model, frames, s.ed, grid, options); });
  };
  auto none = [](LVTrackingOptions&) {};
  EXPECT_THAT(run(none, {s.frames[0]}), HasSubstr("1 frames; expected at least 2"));
  EXPECT_THAT(run([](LVTrackingOptions& o) { o.measurement_sigma_px = 0; }, s.frames), HasSubstr("measurement_sigma_px = 0"));
  EXPECT_THAT(run([](LVTrackingOptions& o) { o.min_confidence = 2; }, s.frames), HasSubstr("min_confidence = 2"));
  EXPECT_THAT(run([](LVTrackingOptions& o) { o.force_noise = -1; }, s.frames), HasSubstr("force_noise = -1"));
  EXPECT_THAT(run([](LVTrackingOptions& o) { o.passes = 0; }, s.frames), HasSubstr("passes = 0"));
  EXPECT_THAT(run([](LVTrackingOptions& o) { o.radial_field_endo_fraction = 0.2; }, s.frames),
              HasSubstr("radial_field_endo_fraction = 0.2"));
  EXPECT_THAT(run([](LVTrackingOptions& o) { o.radial_field_endo_fraction = std::nan(""); }, s.frames),
              HasSubstr("radial_field_endo_fraction = nan"));
  EXPECT_THAT(run([](LVTrackingOptions& o) { o.h_infinity_gamma = -2; }, s.frames), HasSubstr("h_infinity_gamma = -2"));
  EXPECT_THAT(run([](LVTrackingOptions& o) { o.initial_velocity_sigma = std::nan(""); }, s.frames),
              HasSubstr("initial_velocity_sigma = nan"));
  EXPECT_THAT(run([](LVTrackingOptions& o) { o.phase.stride_px = 0; }, s.frames), HasSubstr("phase.stride_px = 0"));
  EXPECT_THAT(run([](LVTrackingOptions& o) { o.phase.inset_px = -1; }, s.frames), HasSubstr("phase.inset_px = -1"));
  EXPECT_THAT(run([](LVTrackingOptions& o) { o.phase.sigma_px = std::nan(""); }, s.frames), HasSubstr("phase.sigma_px = nan"));
  EXPECT_THAT(run([](LVTrackingOptions& o) { o.phase.max_residual_rad = 4; }, s.frames),
              HasSubstr("phase.max_residual_rad = 4"));
  EXPECT_THAT(run([](LVTrackingOptions& o) { o.phase.window_periods = 3; }, s.frames), HasSubstr("phase.window_periods = 3"));
  std::vector<Eigen::ArrayXXd> mixed = {s.frames[0], Eigen::ArrayXXd::Zero(32, 32)};
  EXPECT_THAT(run(none, mixed), HasSubstr("32 x 32"));

  const Eigen::VectorXd U = Eigen::VectorXd::Zero(model.unknowns());
  EXPECT_THAT(error_of([&] { model.displacement(Eigen::VectorXd::Zero(3), {32, 10}); }), HasSubstr("3 nodal parameters"));
  EXPECT_THAT(error_of([&] { model.displacement(U, {1000, 1000}); }), HasSubstr("not covered"));
  EXPECT_THAT(error_of([&] { model.polar_strain(U, model.centre()); }), HasSubstr("is the centre"));
  EXPECT_THAT(error_of([&] { efg::apps::interpolate_crossings({}, {}, {0, 0}, 0); }), HasSubstr("h = 0"));
}

}  // namespace
