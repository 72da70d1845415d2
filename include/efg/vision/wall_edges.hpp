#pragma once
/// @file
/// Sub-pixel edges of a wall seen through a known blur: refines both contours of a wall (an
/// annulus-like region between an inner and an outer closed contour) on an image that is the
/// wall's indicator blurred by a Gaussian of known width, such as vision::harmonic_magnitude
/// (the tags' first-harmonic amplitude, blurred by its window of standard deviation
/// window_periods * P). Eigen only.
///
/// Why. An active contour on a blurred indicator stops where the image force balances its
/// internal energy, which on a blur several pixels wide is not the edge: the elastic annulus on
/// the tagged phantom's harmonic magnitude leaves the wall about 2 px too thick (endocardium
/// 1.5 px into the blood, epicardium 0.7 px into the background, 128^2, SNR 10). A half-maximum
/// threshold does not fix it either, because a wall a few blur widths thick never reaches its
/// plateau. Fitting the blurred wall's own profile does.
///
/// Method. At each vertex of a contour, along its normal into the wall, the samples v(s) of the
/// image (bilinear, every sample_step_px, from search_px + 3 sigma outside the wall to as far
/// beyond the opposite contour) are fitted by least squares with the profile of a blurred strip,
/// ~~~
///     f(s) = A (Phi((s - a) / sigma) - Phi((s - b) / sigma)) + B,
/// ~~~
/// Phi the normal distribution function, sigma the blur; the unknowns are the amplitude A, the
/// floor B and both edges, a (this contour's) started at the vertex and b (the far one) where the
/// ray crosses the opposite contour, by damped Gauss-Newton. On noisy images the free strip can
/// trade its width for its amplitude (at SNR 5 strips collapsed to a third of the wall), so a fit
/// whose far edge moves more than search_px / 2 is redone with b held at the opposite contour.
/// The two contours are fitted in `rounds`, each against the other's last position. The vertex
/// moves to its edge a. A fit that fails (A within twice the residual's scatter, no convergence,
/// an edge beyond search_px from where it started, or the edges out of order) leaves the vertex
/// where it was. The offsets are then averaged over 2 smoothing_vertices + 1 neighbours along the
/// contour (noise at SNR 5-10 scatters single rays by tenths of a pixel).
///
/// Measured (annulus on the 128^2 tagged phantom's harmonic magnitude, then this fit; Dice against
/// the exact mask): SNR 20 0.893 -> 0.943, SNR 10 0.898 -> 0.920, SNR 5 0.889 -> 0.877. At SNR 5
/// the rays' noise outweighs the annulus's bias and the fit does not help.
///
/// Limits. The profile is one-dimensional: a curved edge seen through a 2D blur appears shifted
/// toward its centre of curvature by about sigma^2 / (2 R) (R its radius; 0.2 px for the
/// endocardium of the 128^2 phantom), which is not corrected (measured: correcting it helped the
/// endocardium and hurt the epicardium, where other biases of the magnitude dominate). Contours
/// should be smooth on the scale of a few vertices, with the normal of each vertex crossing the
/// wall once.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/vision/metrics.hpp"

namespace efg::vision {

/// Options of fit_blurred_wall.
struct BlurredWallOptions {
  double blur_sigma_px = 0;     ///< the known blur's standard deviation, px (> 0; harmonic_magnitude: window_periods * P)
  double search_px = 3;         ///< farthest a fitted edge may lie from where it started, px (> 0)
  double sample_step_px = 0.5;  ///< spacing of the samples along each normal, px (0 < step <= sigma)
  int smoothing_vertices = 4;   ///< half-width of the moving average of the offsets along a contour (>= 0)
  int max_iterations = 30;      ///< Gauss-Newton iterations per ray (>= 1)
  int rounds = 2;               ///< fits of both contours, each against the other's last position (>= 1)
};

/// What fit_blurred_wall returns.
struct BlurredWallFit {
  WallContours wall;                ///< the refined contours (vertex for vertex the input's)
  std::size_t unfitted_inner = 0;   ///< inner vertices whose ray fit failed (they follow their neighbours)
  std::size_t unfitted_outer = 0;   ///< outer vertices whose ray fit failed
};

namespace detail {

inline double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }
inline double normal_pdf(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2 * efg::pi); }

// Bilinear sample of `image` at p (x = column, y = row), clamped to the image.
inline double bilinear(const Eigen::ArrayXXd& image, const Eigen::Vector2d& p) {
  const double x = std::clamp(p.x(), 0.0, static_cast<double>(image.cols() - 1));
  const double y = std::clamp(p.y(), 0.0, static_cast<double>(image.rows() - 1));
  const Index c = std::min<Index>(static_cast<Index>(x), image.cols() - 2), r = std::min<Index>(static_cast<Index>(y), image.rows() - 2);
  const double fx = x - static_cast<double>(c), fy = y - static_cast<double>(r);
  return (1 - fy) * ((1 - fx) * image(r, c) + fx * image(r, c + 1)) + fy * ((1 - fx) * image(r + 1, c) + fx * image(r + 1, c + 1));
}

inline double signed_area(const Contour& c) {
  double twice = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector2d& a = c[i];
    const Eigen::Vector2d& b = c[(i + 1) % c.size()];
    twice += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * twice;
}

// Unit outward normals of a closed contour at its vertices (central differences of neighbours).
inline std::vector<Eigen::Vector2d> outward_normals(const Contour& c) {
  const std::size_t n = c.size();
  const double orientation = signed_area(c) < 0 ? -1.0 : 1.0;
  std::vector<Eigen::Vector2d> normals(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d t = c[(i + 1) % n] - c[(i + n - 1) % n];
    const double length = t.norm();
    normals[i] = length > 0 ? Eigen::Vector2d(orientation * t.y() / length, -orientation * t.x() / length)
                            : Eigen::Vector2d(0, 0);
  }
  return normals;
}

// Distance along the ray p + s d (s > 0) to its first crossing of the closed contour `c`;
// the nearest distance to `c` when the ray misses it.
inline double ray_to_contour(const Eigen::Vector2d& p, const Eigen::Vector2d& d, const Contour& c) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector2d a = c[i], e = c[(i + 1) % c.size()] - a;
    const double det = d.x() * (-e.y()) + e.x() * d.y();  // [d, -e] [s, t]^T = a - p
    if (std::abs(det) < 1e-12) continue;
    const Eigen::Vector2d q = a - p;
    const double s = (q.x() * (-e.y()) + e.x() * q.y()) / det, t = (d.x() * q.y() - d.y() * q.x()) / det;
    if (s > 0 && t >= 0 && t <= 1) best = std::min(best, s);
  }
  return std::isfinite(best) ? best : distance_to_contour(p, c);
}

// The blurred-strip fit along one ray: samples (s_k, v_k), the near edge started at 0 and the far
// edge held at b0 (the opposite contour); the fitted near edge a, or NaN when the fit fails.
inline double fit_blurred_strip(const std::vector<double>& s, const std::vector<double>& v, double b0, double sigma,
                                double search, int max_iterations, bool free_far_edge) {
  const std::size_t n = s.size();
  const auto residual_norm = [&](const Eigen::Vector4d& p) {
    double sum = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const double f = p[0] * (normal_cdf((s[k] - p[2]) / sigma) - normal_cdf((s[k] - p[3]) / sigma)) + p[1];
      sum += (f - v[k]) * (f - v[k]);
    }
    return sum;
  };
  // A and B by linear least squares with the starting edges.
  double sff = 0, sf = 0, sfv = 0, sv = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double f = normal_cdf(s[k] / sigma) - normal_cdf((s[k] - b0) / sigma);
    sff += f * f, sf += f, sfv += f * v[k], sv += v[k];
  }
  const double count = static_cast<double>(n), det = sff * count - sf * sf;
  if (!(det > 0)) return std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector4d p((sfv * count - sf * sv) / det, (sff * sv - sf * sfv) / det, 0.0, b0);
  double cost = residual_norm(p), damping = 1e-3;
  bool converged = false;
  for (int it = 0; it < max_iterations && !converged; ++it) {
    Eigen::Matrix4d JtJ = Eigen::Matrix4d::Zero();
    Eigen::Vector4d Jtr = Eigen::Vector4d::Zero();
    for (std::size_t k = 0; k < n; ++k) {
      const double za = (s[k] - p[2]) / sigma, zb = (s[k] - p[3]) / sigma;
      const double strip = normal_cdf(za) - normal_cdf(zb);
      const Eigen::Vector4d J(strip, 1.0, -p[0] * normal_pdf(za) / sigma, free_far_edge ? p[0] * normal_pdf(zb) / sigma : 0.0);
      const double r = p[0] * strip + p[1] - v[k];
      JtJ.selfadjointView<Eigen::Lower>().rankUpdate(J);
      Jtr += r * J;
    }
    JtJ.triangularView<Eigen::StrictlyUpper>() = JtJ.transpose();
    for (int attempt = 0; attempt < 12; ++attempt) {
      Eigen::Matrix4d A = JtJ;  // Marquardt's scaling, kept regular where A = 0 zeroes the edges' columns
      A.diagonal().array() += damping * (JtJ.diagonal().array() + 1e-12 * JtJ.trace());
      const Eigen::Vector4d step = A.ldlt().solve(-Jtr);
      const Eigen::Vector4d trial = p + step;
      const double trial_cost = step.allFinite() ? residual_norm(trial) : std::numeric_limits<double>::infinity();
      if (trial_cost <= cost) {
        converged = std::abs(step[2]) + std::abs(step[3]) < 1e-4 * sigma;
        p = trial, cost = trial_cost, damping = std::max(1e-9, damping / 4);
        break;
      }
      damping *= 8;
    }
    if (damping > 1e8) break;
  }
  // A strip that explains nothing (A within the residual's scatter, e.g. a flat image) has no
  // edges to report.
  const double scatter = std::sqrt(cost / count);
  if (!converged || !(p[0] > 2 * scatter) || !(p[0] > 1e-9 * (std::abs(p[1]) + std::abs(sv) / count)) ||
      std::abs(p[2]) > search || !(p[2] < p[3]) || std::abs(p[3] - b0) > 0.5 * search)
    return std::numeric_limits<double>::quiet_NaN();
  return p[2];
}

inline Contour fit_blurred_contour(const Eigen::ArrayXXd& image, const Contour& contour, const Contour& opposite,
                                   bool inner, const BlurredWallOptions& o, std::size_t& unfitted) {
  const std::size_t n = contour.size();
  const std::vector<Eigen::Vector2d> outward = outward_normals(contour);
  const double sigma = o.blur_sigma_px, reach = o.search_px + 3 * sigma;
  std::vector<double> offset(n, std::numeric_limits<double>::quiet_NaN());
  std::vector<double> s, v;
  for (std::size_t i = 0; i < n; ++i) {
    if (outward[i].squaredNorm() == 0) continue;
    const Eigen::Vector2d into = inner ? outward[i] : Eigen::Vector2d(-outward[i]);
    const double width = ray_to_contour(contour[i], into, opposite);
    s.clear(), v.clear();
    for (double t = -reach; t <= width + reach; t += o.sample_step_px) {
      s.push_back(t);
      v.push_back(bilinear(image, contour[i] + t * into));
    }
    offset[i] = fit_blurred_strip(s, v, width, sigma, o.search_px, o.max_iterations, true);
    if (!std::isfinite(offset[i])) offset[i] = fit_blurred_strip(s, v, width, sigma, o.search_px, o.max_iterations, false);
  }
  Contour out(n);
  const auto h = static_cast<std::ptrdiff_t>(std::min<std::size_t>(static_cast<std::size_t>(o.smoothing_vertices), (n - 1) / 2));
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(offset[i])) ++unfitted;
    double sum = 0, count = 0;
    for (std::ptrdiff_t d = -h; d <= h; ++d) {
      const auto j = static_cast<std::size_t>((static_cast<std::ptrdiff_t>(i) + d + static_cast<std::ptrdiff_t>(n)) %
                                              static_cast<std::ptrdiff_t>(n));
      if (std::isfinite(offset[j])) sum += offset[j], count += 1;
    }
    const Eigen::Vector2d into = inner ? outward[i] : Eigen::Vector2d(-outward[i]);
    out[i] = contour[i] + (count > 0 ? sum / count : 0.0) * into;
  }
  return out;
}

}  // namespace detail

/// Refines both contours of a wall on an image that is the wall's indicator blurred by a
/// Gaussian of known width (see the file comment for the model and its limits).
/// @param image the blurred indicator (e.g. harmonic_magnitude), at least 2 x 2, finite; bright
///        in the wall.
/// @param initial the contours to start from (each closed, at least 3 points, within search_px of
///        its edge), the inner one inside the outer one.
/// @param options the blur (required) and the fit's settings.
/// @return the refined contours and how many vertices' fits failed.
/// @throws efg::Error for an invalid image, contour or option.
inline BlurredWallFit fit_blurred_wall(const Eigen::ArrayXXd& image, const WallContours& initial,
                                       const BlurredWallOptions& options) {
  const BlurredWallOptions& o = options;
  EFG_REQUIRE(image.rows() >= 2 && image.cols() >= 2, "fit_blurred_wall: image is ", image.rows(), " x ",
              image.cols(), ", expected at least 2 x 2");
  EFG_REQUIRE(image.allFinite(), "fit_blurred_wall: image has non-finite pixels");
  EFG_REQUIRE(std::isfinite(o.blur_sigma_px) && o.blur_sigma_px > 0, "fit_blurred_wall: blur_sigma_px = ",
              o.blur_sigma_px, ", expected a finite blur > 0 px");
  EFG_REQUIRE(std::isfinite(o.search_px) && o.search_px > 0, "fit_blurred_wall: search_px = ", o.search_px,
              ", expected a finite distance > 0 px");
  EFG_REQUIRE(std::isfinite(o.sample_step_px) && o.sample_step_px > 0 && o.sample_step_px <= o.blur_sigma_px,
              "fit_blurred_wall: sample_step_px = ", o.sample_step_px, ", expected 0 < step <= blur_sigma_px (",
              o.blur_sigma_px, ")");
  EFG_REQUIRE(o.smoothing_vertices >= 0, "fit_blurred_wall: smoothing_vertices = ", o.smoothing_vertices,
              ", expected >= 0");
  EFG_REQUIRE(o.max_iterations >= 1, "fit_blurred_wall: max_iterations = ", o.max_iterations, ", expected >= 1");
  EFG_REQUIRE(o.rounds >= 1, "fit_blurred_wall: rounds = ", o.rounds, ", expected >= 1");
  for (const auto* c : {&initial.endocardium, &initial.epicardium}) {
    const char* name = c == &initial.endocardium ? "inner contour" : "outer contour";
    detail::require_contour(*c, 3, "fit_blurred_wall", name);
    EFG_REQUIRE(std::abs(detail::signed_area(*c)) > 0, "fit_blurred_wall: ", name, " encloses no area");
  }
  BlurredWallFit fit;
  fit.wall = initial;
  for (int round = 0; round < o.rounds; ++round) {
    const WallContours last = fit.wall;
    fit.unfitted_inner = fit.unfitted_outer = 0;
    fit.wall.endocardium = detail::fit_blurred_contour(image, last.endocardium, last.epicardium, true, o, fit.unfitted_inner);
    fit.wall.epicardium = detail::fit_blurred_contour(image, last.epicardium, last.endocardium, false, o, fit.unfitted_outer);
  }
  return fit;
}

}  // namespace efg::vision
