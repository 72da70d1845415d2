#pragma once
/// @file
/// Synthetic test images with exact ground truth, and additive Gaussian noise at a given SNR.
/// Eigen only.
///
/// Every phantom is a bright object (PhantomStyle::foreground, default 1) on a dark background
/// (default 0). The image is anti-aliased: each pixel holds the fraction of its ss x ss
/// sub-samples inside the object (ss = PhantomStyle::supersampling). The mask marks the pixels
/// whose centre is inside. The contours are the exact boundary curves sampled every
/// <= contour_spacing pixels, closed (last point joins the first, which is not repeated), with
/// vertices on the true curve; the image and mask are rendered from these polygons.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/vision/metrics.hpp"

namespace efg::vision {

/// A synthetic image with its exact segmentation.
struct Phantom {
  Eigen::ArrayXXd image;  ///< noise-free, anti-aliased: foreground over the shape, background outside
  Mask mask;              ///< pixels whose centre lies inside the shape
  std::vector<Contour> contours;  ///< boundary curves; the ring has two (outer first)
};

/// Grey levels, anti-aliasing and contour sampling of the phantoms.
struct PhantomStyle {
  double foreground = 1.0;  ///< grey level inside the shape
  double background = 0.0;  ///< grey level outside
  int supersampling = 4;         ///< sub-samples per pixel and axis for anti-aliasing (1 = binary image)
  double contour_spacing = 0.25; ///< largest distance between consecutive contour points, pixels
  /// A shape whose contour needs more points at contour_spacing is refused (a radius of 1e7 px
  /// would ask for 2.5e8); the default allows a disk of radius ~160000 px.
  double max_contour_points = 4e6;
};

/// The U-shape of Xu & Prince's GVF paper: a box with a slot cut from its top edge (small y)
/// down to slot_depth, every corner (convex and concave) rounded with corner_radius.
struct UShape {
  Eigen::Vector2d centre{0, 0};  ///< centre of the outer box
  double width = 0, height = 0;  ///< outer box
  double slot_width = 0, slot_depth = 0;  ///< the slot, 0 < width < box width, 0 < depth < box height
  double corner_radius = 0;              ///< >= 0, below half the shortest edge

  /// Proportions like the paper's figure, centred in a rows x cols image: the box spans 60% of
  /// the smaller side, the slot is a third of the width and two thirds of the height deep,
  /// corners rounded by an eighth of the slot width.
  /// @param rows, cols the image size.
  /// @return the shape.
  static UShape centred(Index rows, Index cols) {
    const double side = 0.6 * static_cast<double>(std::min(rows, cols));
    UShape u;
    u.centre = {(static_cast<double>(cols) - 1) / 2, (static_cast<double>(rows) - 1) / 2};
    u.width = u.height = side;
    u.slot_width = side / 3;
    u.slot_depth = 2 * side / 3;
    u.corner_radius = u.slot_width / 8;
    return u;
  }
};

namespace detail {

inline void require_phantom_size(Index rows, Index cols, const char* who) {
  EFG_REQUIRE(rows > 0 && cols > 0, who, ": image size ", rows, " x ", cols, ", expected positive");
}

inline void require_style(const PhantomStyle& style, const char* who) {
  EFG_REQUIRE(std::isfinite(style.foreground) && std::isfinite(style.background), who, ": foreground ",
              style.foreground, " and background ", style.background, " must be finite");
  EFG_REQUIRE(style.supersampling >= 1 && style.supersampling <= 64, who, ": supersampling = ", style.supersampling,
              ", expected 1..64");
  EFG_REQUIRE(std::isfinite(style.contour_spacing) && style.contour_spacing > 0, who, ": contour_spacing = ",
              style.contour_spacing, ", expected a finite value > 0");
  EFG_REQUIRE(style.max_contour_points >= 16, who, ": max_contour_points = ", style.max_contour_points,
              ", expected >= 16");
}

/// Refuses a shape whose contour, `length` px long, needs more than max_contour_points samples,
/// before any is made.
inline void require_contour_length(double length, const PhantomStyle& style, const char* who) {
  const double points = std::ceil(length / style.contour_spacing);
  EFG_REQUIRE(points <= style.max_contour_points, who, ": the contour is ", length, " px long, ", points,
              " points at contour_spacing = ", style.contour_spacing, " px, beyond PhantomStyle::max_contour_points = ",
              style.max_contour_points, "; expected a smaller shape or a larger spacing");
}

/// Refuses a centre beyond kMaxContourCoordinate (its contour could not be resolved).
inline void require_centre(const Eigen::Vector2d& centre, const char* who) {
  EFG_REQUIRE(centre.allFinite(), who, ": centre (", centre.x(), ", ", centre.y(), ") is not finite");
  EFG_REQUIRE(centre.cwiseAbs().maxCoeff() <= kMaxContourCoordinate, who, ": centre (", centre.x(), ", ", centre.y(),
              ") is beyond |x|, |y| <= ", kMaxContourCoordinate, " px");
}

inline Phantom render_phantom(std::vector<Contour> contours, Index rows, Index cols, const PhantomStyle& style) {
  Phantom p;
  const Eigen::ArrayXXd cover = polygon_coverage(contours, rows, cols, style.supersampling);
  p.image = style.background + (style.foreground - style.background) * cover;
  p.mask = polygon_coverage(contours, rows, cols, 1) > 0.5;
  p.contours = std::move(contours);
  return p;
}

inline std::size_t samples_for(double length, double spacing) {
  return std::max<std::size_t>(16, static_cast<std::size_t>(std::ceil(length / spacing)));
}

// Ellipse centred at c, semi-axes a (along the rotated x axis) and b, rotated by angle.
inline Contour ellipse_contour(const Eigen::Vector2d& c, double a, double b, double angle, double spacing) {
  // Uniform in the angle parameter: the largest step between samples is max(a, b) * dtheta.
  const std::size_t n = samples_for(2 * efg::pi * std::max(a, b), spacing);
  Contour out(n);
  const double ca = std::cos(angle), sa = std::sin(angle);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = 2 * efg::pi * static_cast<double>(k) / static_cast<double>(n);
    const double x = a * std::cos(t), y = b * std::sin(t);
    out[k] = c + Eigen::Vector2d(ca * x - sa * y, sa * x + ca * y);
  }
  return out;
}

// Polygon with every corner replaced by a circular arc of radius rho tangent to both edges.
// Assumes each edge is longer than 2 rho (checked by the caller).
inline Contour rounded_polygon(const std::vector<Eigen::Vector2d>& vertices, double rho, double spacing) {
  Contour out;
  const std::size_t n = vertices.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& prev = vertices[(i + n - 1) % n];
    const Eigen::Vector2d& v = vertices[i];
    const Eigen::Vector2d& next = vertices[(i + 1) % n];
    const Eigen::Vector2d d_in = (v - prev).normalized(), d_out = (next - v).normalized();
    const Eigen::Vector2d t1 = v - rho * d_in, t2 = v + rho * d_out;
    if (rho > 0) {
      // Centre: from t1 perpendicular to d_in, toward the side the path turns to.
      const double turn = d_in.x() * d_out.y() - d_in.y() * d_out.x();
      const Eigen::Vector2d normal = turn > 0 ? Eigen::Vector2d(-d_in.y(), d_in.x()) : Eigen::Vector2d(d_in.y(), -d_in.x());
      const Eigen::Vector2d centre = t1 + rho * normal;
      const double a1 = std::atan2(t1.y() - centre.y(), t1.x() - centre.x());
      double sweep = std::atan2(t2.y() - centre.y(), t2.x() - centre.x()) - a1;
      while (sweep > efg::pi) sweep -= 2 * efg::pi;
      while (sweep < -efg::pi) sweep += 2 * efg::pi;
      const std::size_t steps = std::max<std::size_t>(2, static_cast<std::size_t>(std::ceil(std::abs(sweep) * rho / spacing)));
      for (std::size_t k = 0; k < steps; ++k) {
        const double a = a1 + sweep * static_cast<double>(k) / static_cast<double>(steps);
        out.push_back(centre + rho * Eigen::Vector2d(std::cos(a), std::sin(a)));
      }
    }
    // Straight edge from t2 up to (not including) the next corner's first tangent point.
    const Eigen::Vector2d end = next - rho * d_out;
    const std::size_t steps = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil((end - t2).norm() / spacing)));
    for (std::size_t k = 0; k < steps; ++k) out.push_back(t2 + (end - t2) * (static_cast<double>(k) / static_cast<double>(steps)));
  }
  return out;
}

/// Pairs of independent N(0, sigma^2) deviates: std::mt19937_64 seeded with `seed` and the
/// Box-Muller transform written out, so a seed gives the same numbers with any standard library.
class NormalPairs {
public:
  explicit NormalPairs(std::uint64_t seed) : engine_(seed) {}

  std::array<double, 2> operator()(double sigma) {
    const double radius = sigma * std::sqrt(-2.0 * std::log(uniform()));
    const double angle = 2 * efg::pi * uniform();
    return {radius * std::cos(angle), radius * std::sin(angle)};
  }

private:
  // Uniform on (0, 1]: 53 random bits, never 0 so the logarithm is finite.
  double uniform() { return (static_cast<double>(engine_() >> 11) + 1.0) * 0x1.0p-53; }

  std::mt19937_64 engine_;
};

}  // namespace detail

/// Bright disk of the given radius (pixels) centred at (x, y) = centre.
/// @param rows, cols the image size, > 0.
/// @param centre x = column, y = row.
/// @param radius > 0, px.
/// @param style grey levels and sampling.
/// @return image, mask and the one contour.
inline Phantom disk_phantom(Index rows, Index cols, const Eigen::Vector2d& centre, double radius,
                            const PhantomStyle& style = {}) {
  detail::require_phantom_size(rows, cols, "disk_phantom");
  detail::require_style(style, "disk_phantom");
  detail::require_centre(centre, "disk_phantom");
  EFG_REQUIRE(std::isfinite(radius) && radius > 0, "disk_phantom: radius = ", radius, ", expected > 0");
  detail::require_contour_length(2 * efg::pi * radius, style, "disk_phantom");
  return detail::render_phantom({detail::ellipse_contour(centre, radius, radius, 0, style.contour_spacing)}, rows,
                                cols, style);
}

/// Bright ellipse with semi-axes semi_x, semi_y, rotated by angle (radians, from +x toward +y).
/// @param rows, cols the image size, > 0.
/// @param centre x = column, y = row.
/// @param semi_x, semi_y > 0, px.
/// @param angle finite, radians.
/// @param style grey levels and sampling.
/// @return image, mask and the one contour.
inline Phantom ellipse_phantom(Index rows, Index cols, const Eigen::Vector2d& centre, double semi_x, double semi_y,
                               double angle = 0, const PhantomStyle& style = {}) {
  detail::require_phantom_size(rows, cols, "ellipse_phantom");
  detail::require_style(style, "ellipse_phantom");
  detail::require_centre(centre, "ellipse_phantom");
  EFG_REQUIRE(std::isfinite(semi_x) && semi_x > 0 && std::isfinite(semi_y) && semi_y > 0,
              "ellipse_phantom: semi-axes ", semi_x, " and ", semi_y, ", expected both > 0");
  // ellipse_contour samples uniformly in angle on the circle of the larger semi-axis.
  detail::require_contour_length(2 * efg::pi * std::max(semi_x, semi_y), style, "ellipse_phantom");
  EFG_REQUIRE(std::isfinite(angle), "ellipse_phantom: angle = ", angle, " is not finite");
  return detail::render_phantom({detail::ellipse_contour(centre, semi_x, semi_y, angle, style.contour_spacing)}, rows,
                                cols, style);
}

/// Bright U-shape (see UShape); its slot opens toward y = 0 (the top of the image).
/// @param rows, cols the image size, > 0.
/// @param u the shape (UShape::centred for the paper's proportions).
/// @param style grey levels and sampling.
/// @return image, mask and the one contour.
inline Phantom u_shape_phantom(Index rows, Index cols, const UShape& u, const PhantomStyle& style = {}) {
  detail::require_phantom_size(rows, cols, "u_shape_phantom");
  detail::require_style(style, "u_shape_phantom");
  detail::require_centre(u.centre, "u_shape_phantom");
  EFG_REQUIRE(std::isfinite(u.width) && std::isfinite(u.height) && u.width > 0 && u.height > 0,
              "u_shape_phantom: box ", u.width, " x ", u.height, ", expected positive");
  EFG_REQUIRE(std::isfinite(u.slot_width) && u.slot_width > 0 && u.slot_width < u.width,
              "u_shape_phantom: slot_width = ", u.slot_width, ", expected 0 < slot_width < width = ", u.width);
  EFG_REQUIRE(std::isfinite(u.slot_depth) && u.slot_depth > 0 && u.slot_depth < u.height,
              "u_shape_phantom: slot_depth = ", u.slot_depth, ", expected 0 < slot_depth < height = ", u.height);
  // Every edge must hold two corner arcs.
  const double shortest = std::min({(u.width - u.slot_width) / 2, u.slot_width, u.slot_depth, u.height - u.slot_depth});
  EFG_REQUIRE(std::isfinite(u.corner_radius) && u.corner_radius >= 0 && 2 * u.corner_radius < shortest,
              "u_shape_phantom: corner_radius = ", u.corner_radius, ", expected 0 <= corner_radius < ", shortest / 2,
              " (half the shortest edge)");
  // The polygon's perimeter bounds the rounded one; rounding up per edge and at least two
  // points per arc add at most 3 points for each of the 8 corners.
  detail::require_contour_length(2 * (u.width + u.height) + 2 * u.slot_depth + 24 * style.contour_spacing, style,
                                 "u_shape_phantom");
  const double left = u.centre.x() - u.width / 2, right = u.centre.x() + u.width / 2;
  const double top = u.centre.y() - u.height / 2, bottom = u.centre.y() + u.height / 2;
  const double slot_left = u.centre.x() - u.slot_width / 2, slot_right = u.centre.x() + u.slot_width / 2;
  const double slot_bottom = top + u.slot_depth;
  const std::vector<Eigen::Vector2d> vertices{{left, top},        {left, bottom},           {right, bottom},
                                              {right, top},       {slot_right, top},        {slot_right, slot_bottom},
                                              {slot_left, slot_bottom}, {slot_left, top}};
  return detail::render_phantom({detail::rounded_polygon(vertices, u.corner_radius, style.contour_spacing)}, rows,
                                cols, style);
}

/// Bright annulus inner_radius < |p - centre| < outer_radius. Contours: outer circle, then
/// inner circle, both in the direction of increasing angle atan2(y - cy, x - cx).
/// @param rows, cols the image size, > 0.
/// @param centre x = column, y = row.
/// @param inner_radius, outer_radius 0 < inner < outer, px.
/// @param style grey levels and sampling.
/// @return image, mask of the wall and the two contours.
inline Phantom ring_phantom(Index rows, Index cols, const Eigen::Vector2d& centre, double inner_radius,
                            double outer_radius, const PhantomStyle& style = {}) {
  detail::require_phantom_size(rows, cols, "ring_phantom");
  detail::require_style(style, "ring_phantom");
  detail::require_centre(centre, "ring_phantom");
  EFG_REQUIRE(std::isfinite(inner_radius) && std::isfinite(outer_radius) && inner_radius > 0 &&
                  inner_radius < outer_radius,
              "ring_phantom: radii inner = ", inner_radius, ", outer = ", outer_radius,
              ", expected 0 < inner < outer");
  detail::require_contour_length(2 * efg::pi * (inner_radius + outer_radius), style, "ring_phantom");
  return detail::render_phantom({detail::ellipse_contour(centre, outer_radius, outer_radius, 0, style.contour_spacing),
                                 detail::ellipse_contour(centre, inner_radius, inner_radius, 0, style.contour_spacing)},
                                rows, cols, style);
}

/// img + n with n ~ N(0, s^2) i.i.d. per pixel, s chosen so that
///     SNR_dB = 10 log10(var(img) / s^2),
/// var(img) being the population variance of the clean image's pixels. The realised SNR differs
/// from the requested one only by sampling (about 4.3 sqrt(2 / pixels) dB, one standard
/// deviation). The result is not clamped. Normal deviates come from std::mt19937_64 seeded with
/// `seed` via the Box-Muller transform (written out, so a seed gives the same image with any
/// standard library). Throws for a constant image (SNR undefined) or a non-finite snr_db.
/// @param img the clean image, not constant.
/// @param snr_db finite; lower is noisier (0 dB: noise variance equals the image's).
/// @param seed the same seed gives the same noise.
/// @return the noisy image.
inline Eigen::ArrayXXd add_gaussian_noise(const Eigen::ArrayXXd& img, double snr_db, std::uint64_t seed) {
  EFG_REQUIRE(img.size() > 0, "add_gaussian_noise: image is empty, expected at least one pixel");
  EFG_REQUIRE(img.allFinite(), "add_gaussian_noise: image has non-finite pixels");
  EFG_REQUIRE(std::isfinite(snr_db), "add_gaussian_noise: snr_db = ", snr_db, ", expected a finite value");
  const double variance = (img - img.mean()).square().mean();
  EFG_REQUIRE(variance > 0, "add_gaussian_noise: image is constant (variance 0), so an SNR is undefined");
  const double sigma = std::sqrt(variance / std::pow(10.0, snr_db / 10.0));
  detail::NormalPairs normal(seed);
  Eigen::ArrayXXd out = img;
  const Index n = out.size();
  for (Index i = 0; i < n; i += 2) {
    const std::array<double, 2> z = normal(sigma);
    out(i) += z[0];
    if (i + 1 < n) out(i + 1) += z[1];
  }
  return out;
}

}  // namespace efg::vision
