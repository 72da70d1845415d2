#pragma once
/// @file
/// The end-diastolic myocardium of a tagged short-axis frame, segmented: what track_lv
/// (efg/apps/lv_tracking.hpp) is given as the ED wall when the true contours are not known.
/// Eigen only.
///
/// Method. Fresh tags average the wall down to the blood's level, so the mean intensity of the
/// ED frame has no endocardial edge; the tags' own contrast, vision::harmonic_magnitude, is
/// bright in the tagged wall and near zero in the untagged blood and the background. The elastic
/// annulus (apps::segment_annulus) runs on it from the given initial contours. It stops where its
/// image force balances, short of edges that the magnitude's window blurs (the wall about 2 px
/// too thick on the 128^2 phantom), so both contours are then refined on the blurred wall's own
/// profile (vision::fit_blurred_wall, with the window's sigma).
///
/// Measured (128^2 phantom, initial circles a quarter of the wall outside the true wall; Dice
/// against the exact mask, annulus -> refined): SNR 20 0.893 -> 0.943, SNR 10 0.898 -> 0.920,
/// SNR 5 0.889 -> 0.877 (docs/lv_tracking.md). At 64^2 the wall comes within 6 px of the border,
/// inside the window, and at SNR 5 the annulus does not converge.

#include <cstddef>

#include <Eigen/Core>

#include "efg/apps/annulus.hpp"
#include "efg/vision/metrics.hpp"
#include "efg/vision/tag_detection.hpp"
#include "efg/vision/wall_edges.hpp"

namespace efg::apps {

/// How segment_tagged_wall runs.
struct TaggedWallOptions {
  double magnitude_window_periods = 0.4;  ///< harmonic_magnitude's window, tag periods (0.2..2)
  AnnulusOptions annulus;                 ///< the elastic annulus on the magnitude
  /// The refinement; blur_sigma_px 0 (the default) takes the magnitude window's sigma,
  /// magnitude_window_periods * P.
  vision::BlurredWallOptions refine;
};

/// What segment_tagged_wall returns.
struct TaggedWallSegmentation {
  vision::WallContours wall;        ///< the refined ED contours (vertex for vertex the annulus's)
  AnnulusResult annulus;            ///< the annulus's run: its contours before the refinement, stop, iterations
  std::size_t unfitted_inner = 0;   ///< inner vertices whose profile fit failed (they follow their neighbours)
  std::size_t unfitted_outer = 0;   ///< outer vertices whose profile fit failed
};

/// Segments the myocardium of a tagged ED frame (see the file comment).
/// @param frame the ED frame, finite, at least 8 x 8.
/// @param grid the tag geometry (vision::TagGrid).
/// @param inner, outer closed initial contours, the inner inside the outer: in the blood pool and
///        in the background, a fraction of the wall beyond its edges.
/// @param options the window, the annulus and the refinement.
/// @return the refined wall, the annulus's run and the vertices the refinement left unfitted.
/// @throws efg::Error for an invalid frame, grid, window or contours, naming the value.
/// The refinement runs whatever the annulus's stop; callers that need a converged annulus check
/// result.annulus.stop. Basis and Weight are the annulus's (segment_annulus).
template <class Basis = LinearBasis<2>, class Weight = CubicSpline>
TaggedWallSegmentation segment_tagged_wall(const Eigen::ArrayXXd& frame, const vision::TagGrid& grid,
                                           const vision::Contour& inner, const vision::Contour& outer,
                                           const TaggedWallOptions& options = {}) {
  const Eigen::ArrayXXd magnitude = vision::harmonic_magnitude(frame, grid, options.magnitude_window_periods);
  TaggedWallSegmentation s;
  s.annulus = segment_annulus<Basis, Weight>(magnitude, inner, outer, options.annulus);
  vision::BlurredWallOptions refine = options.refine;
  if (refine.blur_sigma_px == 0) refine.blur_sigma_px = options.magnitude_window_periods * grid.period_px;
  const vision::BlurredWallFit fit = vision::fit_blurred_wall(magnitude, {s.annulus.inner, s.annulus.outer}, refine);
  s.wall = fit.wall;
  s.unfitted_inner = fit.unfitted_inner;
  s.unfitted_outer = fit.unfitted_outer;
  return s;
}

}  // namespace efg::apps
