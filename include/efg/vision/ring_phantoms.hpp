#pragma once
/// @file
/// Ring-shaped phantoms (a bright wall between two closed curves, the myocardium of a short-axis
/// slice) with exact masks and contours, for the elastic annulus. Eigen only; the conventions of
/// efg/vision/phantoms.hpp (anti-aliased image, mask of pixel centres, contours sampled every
/// <= contour_spacing px on the true curves, closed, increasing polar angle).
///
/// The inner boundary is the ellipse of semi-axes inner_x, inner_y about `centre`, rotated by
/// `angle`; the outer boundary is r_outer(t) = r_inner(t) + wall(t) along the same polar
/// parameter t, with wall(t) = wall * (1 + wall_variation * cos(t - wall_phase)), and its centre
/// moved by `outer_offset` (an off-centre ring: wall thickest on the side the offset points to).
/// Every shape of issue 9 is one RingShape: circular (inner_x = inner_y), elliptic (axis ratio),
/// off-centre (outer_offset), thin (wall = 3), varying thickness (wall_variation).

#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "efg/vision/phantoms.hpp"

namespace efg::vision {

/// A ring between an inner ellipse and an outer curve at a varying wall thickness (an LV-like
/// wall); see the file comment for the curves.
struct RingShape {
  Eigen::Vector2d centre{64, 64};      ///< centre of the inner ellipse, px
  double inner_x = 24, inner_y = 24;   ///< inner semi-axes, px
  double angle = 0;                    ///< rotation of the inner ellipse, radians
  double wall = 12;                    ///< mean wall thickness, px
  double wall_variation = 0;           ///< relative amplitude of the thickness's cos variation, in [0, 1)
  double wall_phase = 0;               ///< where the wall is thickest, radians
  Eigen::Vector2d outer_offset{0, 0};  ///< centre of the outer curve minus `centre`, px
};

namespace detail {

inline void require_ring_shape(const RingShape& s, const char* who) {
  EFG_REQUIRE(s.centre.allFinite() && s.outer_offset.allFinite() && std::isfinite(s.angle) && std::isfinite(s.wall_phase),
              who, ": centre, outer_offset, angle and wall_phase must be finite");
  EFG_REQUIRE(std::isfinite(s.inner_x) && std::isfinite(s.inner_y) && s.inner_x > 0 && s.inner_y > 0, who,
              ": inner semi-axes ", s.inner_x, " x ", s.inner_y, ", expected finite values > 0");
  EFG_REQUIRE(std::isfinite(s.wall) && s.wall > 0, who, ": wall = ", s.wall, ", expected a finite value > 0");
  EFG_REQUIRE(std::isfinite(s.wall_variation) && s.wall_variation >= 0 && s.wall_variation < 1, who,
              ": wall_variation = ", s.wall_variation, ", expected 0 <= wall_variation < 1");
  const double thinnest = s.wall * (1 - s.wall_variation) - s.outer_offset.norm();
  EFG_REQUIRE(thinnest > 0, who, ": the wall's thinnest part (wall * (1 - wall_variation) - |outer_offset|) is ",
              thinnest, " px, expected > 0 so that the curves do not cross");
}

// The point of polar parameter t on the inner (wall_factor = 0) or outer (1) curve.
inline Eigen::Vector2d ring_point(const RingShape& s, double t, double wall_factor) {
  const double ca = std::cos(s.angle), sa = std::sin(s.angle);
  const Eigen::Vector2d e(s.inner_x * std::cos(t), s.inner_y * std::sin(t));
  const Eigen::Vector2d inner = Eigen::Vector2d(ca * e.x() - sa * e.y(), sa * e.x() + ca * e.y());
  if (wall_factor == 0) return s.centre + inner;
  const double wall = s.wall * (1 + s.wall_variation * std::cos(t - s.wall_phase));
  return s.centre + s.outer_offset + inner + wall * inner.normalized();
}

inline Contour ring_curve(const RingShape& s, double wall_factor, double spacing) {
  const double reach = std::max(s.inner_x, s.inner_y) + wall_factor * (s.wall * (1 + s.wall_variation));
  const std::size_t n = 4 * samples_for(2 * efg::pi * reach, spacing);  // 4x: the parameter is not arc length
  Contour c(n);
  for (std::size_t k = 0; k < n; ++k) c[k] = ring_point(s, 2 * efg::pi * static_cast<double>(k) / static_cast<double>(n), wall_factor);
  return c;
}

}  // namespace detail

/// The exact inner and outer curves of `shape` (inner first), sampled every <= spacing px.
/// @param shape a valid shape (else efg::Error).
/// @param spacing > 0, px.
/// @return {inner, outer}.
inline std::vector<Contour> ring_contours(const RingShape& shape, double spacing = 0.25) {
  detail::require_ring_shape(shape, "ring_contours");
  EFG_REQUIRE(std::isfinite(spacing) && spacing > 0, "ring_contours: spacing = ", spacing, ", expected a finite value > 0");
  return {detail::ring_curve(shape, 0, spacing), detail::ring_curve(shape, 1, spacing)};
}

/// The ring phantom of `shape`: image, mask of the wall and contours (outer first, as
/// ring_phantom), noise-free; add_gaussian_noise gives the SNR levels.
/// @param rows, cols the image size, > 0.
/// @param shape a valid shape.
/// @param style grey levels and sampling.
/// @return image, mask of the wall and {outer, inner}.
inline Phantom ring_shape_phantom(Index rows, Index cols, const RingShape& shape, const PhantomStyle& style = {}) {
  detail::require_phantom_size(rows, cols, "ring_shape_phantom");
  detail::require_style(style, "ring_shape_phantom");
  detail::require_ring_shape(shape, "ring_shape_phantom");
  std::vector<Contour> c = ring_contours(shape, style.contour_spacing);
  return detail::render_phantom({std::move(c[1]), std::move(c[0])}, rows, cols, style);
}

}  // namespace efg::vision
