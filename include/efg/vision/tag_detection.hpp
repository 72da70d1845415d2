#pragma once
/// @file
/// Tag lines and tag crossings in tagged MRI (SPAMM grid of two orthogonal line sets), located to
/// sub-pixel accuracy and tracked from frame to frame with their identity kept. Eigen only.
///
/// Method: harmonic phase (HARP, Osman et al. 1999), estimated at any sub-pixel point x by a
/// local fit instead of a band-pass filter. For tag set j with wave vector k_j = 2π n_j / P, the
/// pixels p of a Gaussian window (standard deviation window_periods * P) that lie wholly inside
/// the myocardium (from the given contours) are fitted by weighted least squares with
/// ~~~
///     I(p) ≈ c_0 + c_1 cos a + c_2 sin a + c_3 cos b + c_4 sin b + (the four products),
///     a = k_1·(p - x), b = k_2·(p - x),
/// ~~~
/// which holds the SPAMM grid of two sets exactly when the deformation is affine over the window,
/// and φ_j(x) = atan2(c_sin, -c_cos) (tags are dark). φ_j is k_j·u_j of the material point, so the
/// tag lines are its zero level sets (HarmonicPhase evaluates it anywhere); a tag-tag crossing is
/// where φ_1 = φ_2 = 0, found by Newton in 2-D on the wrapped phases; a tag-boundary crossing is
/// where φ_j = 0 on the endo- or epicardial polyline, Newton in 1-D along its arc length. The
/// wave vectors of the fit follow the measured phase gradient (the tags' local period and angle
/// in the deformed wall) on the first Newton steps.
///
/// Why: the phase is linear in position, so crossings are located at any sub-pixel point without
/// interpolation, independently of the tag profile and of the T1 fading of the contrast, and
/// tracking by phase keeps each crossing's identity while the motion per frame is below P/2. A
/// band-pass (Gabor) filter mixes the blood pool, the background and the other tag set into the
/// phase wherever the window is cut by a contour; the fit does not. Measured on the test phantom
/// (64², P = 6.4 px, 16 frames, SNR 10, mean / p95 px): tag-tag 0.19 / 0.41 here, 0.24 / 0.48
/// with a masked Gabor filter, 0.41 / 0.96 with a plain one; tag-endo 0.23 / 0.78, 0.38 / 0.94,
/// 0.52 / 1.96 (docs/tagged_mri.md). Matched templates were not tried: a template must be
/// deformed with the wall to stay unbiased, which the fit's adapted wave vectors already do.
///
/// Requirements. Frame 0 (given to TagTracker::start) is when the tags were laid: the tag pattern
/// is undeformed there, so each set's phase is k_j·x + c_j, c_j is estimated from the wall, and
/// every crossing of the ideal grid inside the wall (boundary_margin_px from its contours) and on
/// its contours is a candidate. Later frames (track) follow each crossing from its previous
/// positions (constant-velocity prediction, then a second search from its neighbours' median
/// motion when it moved unlike them); one whose Newton iteration fails, leaves the wall, lands
/// more than P/4 from where it was searched for or has too low a confidence is absent from that
/// frame and is searched for again in the next one.
///
/// Confidence in [0, 1]: the fraction of the windowed image variance the grid model explains
/// (R^2 of the fit, 1 without noise) times the fraction of the window inside the myocardium,
/// times |sin| of the angle between tag line and contour for tag-boundary crossings. Noise, T1
/// fading and the boundary lower it.

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/vision/metrics.hpp"
#include "efg/vision/phantoms.hpp"

namespace efg::vision {

/// Tag geometry as the scanner set it: period (pixels) and the angle of set 1's normal from +x
/// toward +y; set 2's normal is set 1's turned by +90 degrees.
struct TagGrid {
  double period_px = 0;  ///< tag period, px (> 0)
  double angle_rad = 0;  ///< set 1's normal from +x toward +y
};

/// What meets at a crossing: two tag lines, or a tag line and the endo- or epicardium.
enum class CrossingKind { tag_tag, tag_endo, tag_epi };

/// @param kind the kind to name.
/// @return "tag-tag", "tag-endo" or "tag-epi".
inline const char* to_string(CrossingKind kind) {
  switch (kind) {
    case CrossingKind::tag_tag: return "tag-tag";
    case CrossingKind::tag_endo: return "tag-endo";
    case CrossingKind::tag_epi: return "tag-epi";
  }
  return "?";
}

/// One detected crossing in one frame.
struct TagCrossing {
  int id = -1;  ///< the same crossing (material point) in every frame
  CrossingKind kind = CrossingKind::tag_tag;  ///< what meets there
  int set = -1;                    ///< tag set (0 or 1) whose line meets the contour; -1 for tag-tag
  Eigen::Vector2d position{0, 0};  ///< pixels
  double confidence = 0;           ///< see the header
};

/// Window, thresholds and Newton iteration of HarmonicPhase and TagTracker.
struct TagDetectorOptions {
  double window_periods = 0.5;     ///< Gaussian window standard deviation, in tag periods (see docs/tagged_mri.md)
  double min_confidence = 0.02;    ///< weaker crossings are reported missing
  double min_crossing_sine = 0.3;  ///< tag-boundary crossings where the line grazes the contour are not kept
  double boundary_margin_px = 1;   ///< frame 0: tag-tag crossings at least this far inside the wall
  int max_iterations = 20;         ///< Newton iterations per crossing and frame
  double tolerance_px = 1e-3;      ///< Newton stops when a step is shorter
};

namespace detail {

inline double wrap_phase(double a) { return a - 2 * efg::pi * std::round(a / (2 * efg::pi)); }

inline bool inside_polygon(const Eigen::Vector2d& p, const Contour& poly) {
  bool inside = false;
  for (std::size_t i = 0, n = poly.size(); i < n; ++i) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[(i + 1) % n];
    if ((a.y() <= p.y()) != (b.y() <= p.y()) && p.x() < a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y()))
      inside = !inside;
  }
  return inside;
}

// A closed polyline parameterised by arc length s in [0, length).
class ArcPolyline {
public:
  explicit ArcPolyline(const Contour& points) : points_(points), start_(points.size() + 1, 0.0) {
    for (std::size_t i = 0; i < points_.size(); ++i)
      start_[i + 1] = start_[i] + (points_[(i + 1) % points_.size()] - points_[i]).norm();
  }
  double length() const { return start_.back(); }
  std::size_t segments() const { return points_.size(); }
  const Eigen::Vector2d& vertex(std::size_t i) const { return points_[i % points_.size()]; }

  Eigen::Vector2d at(double s) const {
    s -= length() * std::floor(s / length());
    const std::size_t i = segment_of(s);
    const double len = start_[i + 1] - start_[i];
    const double t = len > 0 ? (s - start_[i]) / len : 0.0;
    return vertex(i) + t * (vertex(i + 1) - vertex(i));
  }
  Eigen::Vector2d tangent(double s) const {
    s -= length() * std::floor(s / length());
    const std::size_t i = segment_of(s);
    const Eigen::Vector2d d = vertex(i + 1) - vertex(i);
    return d.norm() > 0 ? Eigen::Vector2d(d.normalized()) : Eigen::Vector2d(1, 0);
  }
  // Arc length of the point of the polyline nearest to p.
  double project(const Eigen::Vector2d& p) const {
    double best = std::numeric_limits<double>::infinity(), best_s = 0;
    for (std::size_t i = 0; i < points_.size(); ++i) {
      const Eigen::Vector2d a = vertex(i), ab = vertex(i + 1) - a;
      const double len2 = ab.squaredNorm();
      const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
      const double d = (a + t * ab - p).squaredNorm();
      if (d < best) {
        best = d;
        best_s = start_[i] + t * (start_[i + 1] - start_[i]);
      }
    }
    return best_s;
  }

private:
  std::size_t segment_of(double s) const {
    const auto it = std::upper_bound(start_.begin(), start_.end(), s);
    const auto i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, (it - start_.begin()) - 1));
    return std::min(i, points_.size() - 1);
  }

  Contour points_;
  std::vector<double> start_;
};

inline void require_grid(const TagGrid& grid, const char* who) {
  EFG_REQUIRE(std::isfinite(grid.period_px) && grid.period_px >= 3 && grid.period_px <= 1000, who,
              ": tag period_px = ", grid.period_px, ", expected 3..1000 pixels (HARP needs >= 3 pixels per period)");
  EFG_REQUIRE(std::isfinite(grid.angle_rad), who, ": tag angle_rad = ", grid.angle_rad, " is not finite");
}

inline void require_options(const TagDetectorOptions& o, const char* who) {
  EFG_REQUIRE(std::isfinite(o.window_periods) && o.window_periods >= 0.2 && o.window_periods <= 2, who,
              ": window_periods = ", o.window_periods, ", expected 0.2..2");
  EFG_REQUIRE(std::isfinite(o.min_confidence) && o.min_confidence >= 0 && o.min_confidence < 1, who,
              ": min_confidence = ", o.min_confidence, ", expected 0 <= value < 1");
  EFG_REQUIRE(std::isfinite(o.min_crossing_sine) && o.min_crossing_sine >= 0 && o.min_crossing_sine < 1, who,
              ": min_crossing_sine = ", o.min_crossing_sine, ", expected 0 <= value < 1");
  EFG_REQUIRE(std::isfinite(o.boundary_margin_px) && o.boundary_margin_px >= 0, who, ": boundary_margin_px = ",
              o.boundary_margin_px, ", expected a finite value >= 0");
  EFG_REQUIRE(o.max_iterations >= 1 && o.max_iterations <= 1000, who, ": max_iterations = ", o.max_iterations,
              ", expected 1..1000");
  EFG_REQUIRE(std::isfinite(o.tolerance_px) && o.tolerance_px > 0 && o.tolerance_px < 1, who, ": tolerance_px = ",
              o.tolerance_px, ", expected 0 < value < 1");
}

inline void require_wall(const WallContours& wall, const char* who) {
  require_contour(wall.endocardium, 3, who, "endocardium");
  require_contour(wall.epicardium, 3, who, "epicardium");
  for (const auto& [contour, name] : {std::pair{&wall.endocardium, "endocardium"}, std::pair{&wall.epicardium, "epicardium"}})
    EFG_REQUIRE(ArcPolyline(*contour).length() > 0, who, ": ", name, " has zero length (all its points coincide)");
}

}  // namespace detail

/// The harmonic (HARP) magnitude of a frame: at every pixel, the amplitude of each tag set's
/// first harmonic, a complex Gaussian band-pass at the wave vector k_j (standard deviation
/// window_periods * P, separable, truncated at 3 sigma and renormalised at the image border),
/// summed over both sets, after the local mean (the same Gaussian) is removed. It is the tags'
/// own contrast: high where the tissue is tagged (the myocardium at frame 0), near zero in
/// untagged blood and in the background. A tag-suppressed image for segmenting the wall at end
/// diastole, where the mean intensity has no inner edge (fresh tags average the wall down to
/// the blood's level).
/// @param image the frame, at least 8 x 8, finite.
/// @param grid the tag geometry.
/// @param window_periods the Gaussian's standard deviation in tag periods, 0.2..2.
/// @return the magnitude per pixel, the image's size.
/// @throws efg::Error for an invalid image, grid or window.
/// (A template over Number = double only, so that including this header instantiates none of
/// its kernels: see EFG_DEFERRED_DOUBLE.)
template <typename Number = double>
Eigen::ArrayXXd harmonic_magnitude(const Eigen::ArrayXXd& image, const TagGrid& grid, double window_periods = 0.4) {
  EFG_DEFERRED_DOUBLE(Number);
  detail::require_grid(grid, "harmonic_magnitude");
  EFG_REQUIRE(std::isfinite(window_periods) && window_periods >= 0.2 && window_periods <= 2,
              "harmonic_magnitude: window_periods = ", window_periods, ", expected 0.2..2");
  EFG_REQUIRE(image.rows() >= 8 && image.cols() >= 8, "harmonic_magnitude: image is ", image.rows(), " x ",
              image.cols(), ", expected at least 8 x 8");
  EFG_REQUIRE(image.allFinite(), "harmonic_magnitude: image has non-finite pixels");
  const Index rows = image.rows(), cols = image.cols();
  const double sigma = window_periods * grid.period_px, k = 2 * efg::pi / grid.period_px;
  const auto radius = static_cast<Index>(std::ceil(3 * sigma));
  const auto tap = [&](Index d) { return static_cast<std::size_t>(d + radius); };
  std::vector<double> gauss(static_cast<std::size_t>(2 * radius + 1)), zero(gauss.size(), 0.0);
  for (Index d = -radius; d <= radius; ++d) gauss[tap(d)] = std::exp(-0.5 * static_cast<double>(d * d) / (sigma * sigma));
  struct Complex {
    Eigen::ArrayXXd re, im;
  };
  // One separable pass of the complex kernel (k_re + i k_im)(d) along x (the columns, axis 0)
  // or y (the rows, axis 1), renormalised by the Gaussian weight inside the image.
  const auto pass = [&](const Complex& in, int axis, const std::vector<double>& k_re, const std::vector<double>& k_im) {
    Complex out{Eigen::ArrayXXd(rows, cols), Eigen::ArrayXXd(rows, cols)};
    const Index length = axis == 0 ? cols : rows;
    for (Index c = 0; c < cols; ++c)
      for (Index r = 0; r < rows; ++r) {
        const Index at = axis == 0 ? c : r;
        double re = 0, im = 0, weight = 0;
        for (Index d = std::max(-radius, -at); d <= std::min(radius, length - 1 - at); ++d) {
          const Index rr = axis == 0 ? r : r + d, cc = axis == 0 ? c + d : c;
          re += k_re[tap(d)] * in.re(rr, cc) - k_im[tap(d)] * in.im(rr, cc);
          im += k_re[tap(d)] * in.im(rr, cc) + k_im[tap(d)] * in.re(rr, cc);
          weight += gauss[tap(d)];
        }
        out.re(r, c) = re / weight;
        out.im(r, c) = im / weight;
      }
    return out;
  };
  // The local mean removed first: a constant would leak through the band-pass as
  // exp(-(k sigma)^2 / 2) of itself per set (4 % at 0.4 P), as bright as faint tags.
  const Complex plain{image, Eigen::ArrayXXd::Zero(rows, cols)};
  const Complex mean = pass(pass(plain, 0, gauss, zero), 1, gauss, zero);
  const Complex detail{image - mean.re, Eigen::ArrayXXd::Zero(rows, cols)};
  Eigen::ArrayXXd magnitude = Eigen::ArrayXXd::Zero(rows, cols);
  for (int j = 0; j < 2; ++j) {
    const double angle = grid.angle_rad + j * efg::pi / 2;
    const std::array<double, 2> wave{k * std::cos(angle), k * std::sin(angle)};
    std::array<std::vector<double>, 2> k_re, k_im;  // g(d) e^{-i k_x d}, g(d) e^{-i k_y d}
    for (std::size_t axis = 0; axis < 2; ++axis)
      for (Index d = -radius; d <= radius; ++d) {
        const double phase = wave[axis] * static_cast<double>(d);
        k_re[axis].push_back(gauss[tap(d)] * std::cos(phase));
        k_im[axis].push_back(-gauss[tap(d)] * std::sin(phase));
      }
    const Complex band = pass(pass(detail, 0, k_re[0], k_im[0]), 1, k_re[1], k_im[1]);
    magnitude += (band.re.square() + band.im.square()).sqrt();
  }
  return magnitude;
}

/// Per-pixel carrier phases psi_j (as cosine and sine) of both tag sets, for
/// HarmonicPhase::at with carriers: what a motion estimate predicts at each pixel of a frame.
struct CarrierPhases {
  std::array<Eigen::ArrayXXd, 2> cosine, sine;  ///< cos psi_j, sin psi_j, the frame's size
  Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic> known;  ///< pixels that have carriers

  /// @param rows the frame's rows.
  /// @param cols the frame's columns.
  /// @return carriers of that size, none known.
  static CarrierPhases unknown(Index rows, Index cols) {
    CarrierPhases c;
    for (std::size_t j = 0; j < 2; ++j) {
      c.cosine[j] = Eigen::ArrayXXd::Zero(rows, cols);
      c.sine[j] = Eigen::ArrayXXd::Zero(rows, cols);
    }
    c.known = Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic>::Constant(rows, cols, false);
    return c;
  }
  /// Sets pixel (row, col)'s carriers to the phases psi.
  /// @param row the pixel's row.
  /// @param col the pixel's column.
  /// @param psi psi_1, psi_2 there.
  void set(Index row, Index col, const std::array<double, 2>& psi) {
    for (std::size_t j = 0; j < 2; ++j) {
      cosine[j](row, col) = std::cos(psi[j]);
      sine[j](row, col) = std::sin(psi[j]);
    }
    known(row, col) = true;
  }
  /// @return the rows.
  Index rows() const { return known.rows(); }
  /// @return the columns.
  Index cols() const { return known.cols(); }
};

/// Harmonic phase of both tag sets of one frame, evaluable at any sub-pixel point (see the header).
class HarmonicPhase {
public:
  using Waves = std::array<Eigen::Vector2d, 2>;

  /// The phases at one point.
  struct Sample {
    std::array<double, 2> phase{0, 0};  ///< φ_1, φ_2 in [-π, π]; 0 on a tag line
    double confidence = 0;              ///< fraction of the windowed variance the grid explains, times coverage
    bool valid = false;                 ///< false where the window holds too little myocardium to fit
  };

  /// @param image the frame, at least 8 x 8, finite.
  /// @param wall the frame's wall: only pixels wholly inside it enter the fits.
  /// @param grid the tag geometry.
  /// @param options the window width (window_periods) among others.
  HarmonicPhase(const Eigen::ArrayXXd& image, const WallContours& wall, const TagGrid& grid,
                const TagDetectorOptions& options = {})
      : rows_(image.rows()), cols_(image.cols()), image_(image) {
    detail::require_grid(grid, "HarmonicPhase");
    detail::require_options(options, "HarmonicPhase");
    detail::require_wall(wall, "HarmonicPhase");
    EFG_REQUIRE(image.rows() >= 8 && image.cols() >= 8, "HarmonicPhase: image is ", image.rows(), " x ",
                image.cols(), ", expected at least 8 x 8");
    EFG_REQUIRE(image.allFinite(), "HarmonicPhase: image has non-finite pixels");
    sigma_ = options.window_periods * grid.period_px;
    radius_ = static_cast<Index>(std::ceil(2.5 * sigma_));  // the Gaussian is below 5% of its peak beyond
    const double k = 2 * efg::pi / grid.period_px;
    wave_[0] = k * Eigen::Vector2d(std::cos(grid.angle_rad), std::sin(grid.angle_rad));
    wave_[1] = k * Eigen::Vector2d(-std::sin(grid.angle_rad), std::cos(grid.angle_rad));
    // Only pixels wholly inside the wall: a pixel cut by a contour mixes in blood or background,
    // which the grid model does not hold (measured with them, window 0.4 P: a mean error of
    // 0.05 px for tag-tag crossings at frame 0 without noise, against < 0.001 px without them).
    cover_ = (detail::polygon_coverage({wall.epicardium, wall.endocardium}, rows_, cols_, 4) > 0.999).cast<double>();
  }

  Index rows() const { return rows_; }
  Index cols() const { return cols_; }
  /// @return the nominal (undeformed) wave vectors k_j, radians per pixel.
  const Waves& waves() const { return wave_; }

  /// @param x point, px (x = column, y = row).
  /// @return the phases at x with the nominal wave vectors.
  Sample operator()(const Eigen::Vector2d& x) const { return at(x, wave_); }

  /// The phases at x, fitting the grid with local wave vectors `waves` (the phase gradients where
  /// the tags are deformed): weighted least squares over the masked Gaussian window of
  ///     I(p) ≈ Σ c_i b_i(p),  b = (1, cos a, sin a, cos b, sin b, and the four products),
  ///     a = waves[0]·(p - x), b = waves[1]·(p - x),
  /// which holds the SPAMM grid exactly when the deformation is affine over the window; then
  /// φ_1 = atan2(c_sin a, -c_cos a) and likewise φ_2 (tags are dark: the fundamental is negative).
  /// @param x point, px.
  /// @param waves local wave vectors, radians per pixel.
  /// @return the phases, confidence, and valid = false where the window holds too little wall.
  Sample at(const Eigen::Vector2d& x, const Waves& waves) const {
    if (!x.allFinite() || !waves[0].allFinite() || !waves[1].allFinite()) return {};
    Window w;
    if (!window(x, w)) return {};
    // Separable carriers: exp(i k·(p - x)) = exp(i k_x (c - x)) exp(i k_y (r - y)).
    const auto nc = static_cast<std::size_t>(w.c1 - w.c0 + 1), nr = static_cast<std::size_t>(w.r1 - w.r0 + 1);
    std::array<std::vector<std::complex<double>>, 2> ex, ey;
    for (std::size_t j = 0; j < 2; ++j) {
      ex[j].resize(nc);
      ey[j].resize(nr);
      for (std::size_t i = 0; i < nc; ++i)
        ex[j][i] = std::polar(1.0, waves[j].x() * (static_cast<double>(w.c0) + static_cast<double>(i) - x.x()));
      for (std::size_t i = 0; i < nr; ++i)
        ey[j][i] = std::polar(1.0, waves[j].y() * (static_cast<double>(w.r0) + static_cast<double>(i) - x.y()));
    }
    return fit(w, [&](std::size_t ic, std::size_t ir, Index) {
      // cos and sin of a and b by the angle-sum formulas (std::complex products would go
      // through the NaN-checking __muldc3).
      const std::complex<double>&ax = ex[0][ic], &ay = ey[0][ir], &bx = ex[1][ic], &by = ey[1][ir];
      return std::array<double, 4>{ax.real() * ay.real() - ax.imag() * ay.imag(),
                                   ax.real() * ay.imag() + ax.imag() * ay.real(),
                                   bx.real() * by.real() - bx.imag() * by.imag(),
                                   bx.real() * by.imag() + bx.imag() * by.real()};
    });
  }

  /// The phases at x, fitting the grid with carriers that follow a given motion instead of an
  /// affine one: a = psi_1(p) - psi_1(x), b = psi_2(p) - psi_2(x), where psi_j(p) is the phase
  /// the motion predicts at pixel p (e.g. the reference phase of p's estimated material point).
  /// The fit then removes the motion's own curvature of the phase over the window, which an
  /// affine fit averages into a bias (about 5 percentage points of radial strain on the LV
  /// phantom); what it measures is the phase the motion misses.
  /// @tparam Carriers CarrierPhases (a template only so that including this header does not
  ///         instantiate a second fit: include cost, see EFG_DEFERRED_DOUBLE).
  /// @param x point, px.
  /// @param carriers cos psi_j, sin psi_j per pixel and which pixels have them, the image's size.
  /// @param phase_at_x psi_1(x), psi_2(x).
  /// @return the phases, confidence, and valid = false where the window holds too little wall.
  /// @throws efg::Error for carriers of another size than the image.
  template <class Carriers = CarrierPhases>
  Sample at(const Eigen::Vector2d& x, const Carriers& carriers, const std::array<double, 2>& phase_at_x) const {
    EFG_REQUIRE(carriers.rows() == rows_ && carriers.cols() == cols_, "HarmonicPhase::at: carriers are ",
                carriers.rows(), " x ", carriers.cols(), ", expected the image's ", rows_, " x ", cols_);
    if (!x.allFinite() || !std::isfinite(phase_at_x[0]) || !std::isfinite(phase_at_x[1])) return {};
    Window w;
    if (!window(x, w)) return {};
    const std::array<double, 2> cx{std::cos(phase_at_x[0]), std::cos(phase_at_x[1])},
        sx{std::sin(phase_at_x[0]), std::sin(phase_at_x[1])};
    return fit(
        w,
        [&](std::size_t, std::size_t, Index at) {
          const double c1 = carriers.cosine[0](at), s1 = carriers.sine[0](at);
          const double c2 = carriers.cosine[1](at), s2 = carriers.sine[1](at);
          return std::array<double, 4>{c1 * cx[0] + s1 * sx[0], s1 * cx[0] - c1 * sx[0], c2 * cx[1] + s2 * sx[1],
                                       s2 * cx[1] - c2 * sx[1]};
        },
        carriers.known.data());
  }

private:
  // The pixels of the Gaussian window about x (clipped to the image).
  struct Window {
    Eigen::Vector2d x;
    Index c0 = 0, c1 = -1, r0 = 0, r1 = -1;
  };

  bool window(const Eigen::Vector2d& x, Window& w) const {
    const double fx = std::floor(x.x()), fy = std::floor(x.y());
    if (fx < -static_cast<double>(radius_) || fy < -static_cast<double>(radius_) ||
        fx > static_cast<double>(cols_ + radius_) || fy > static_cast<double>(rows_ + radius_))
      return false;
    w.x = x;
    w.c0 = std::max<Index>(0, static_cast<Index>(fx) - radius_);
    w.c1 = std::min<Index>(cols_ - 1, static_cast<Index>(fx) + 1 + radius_);
    w.r0 = std::max<Index>(0, static_cast<Index>(fy) - radius_);
    w.r1 = std::min<Index>(rows_ - 1, static_cast<Index>(fy) + 1 + radius_);
    return w.c0 <= w.c1 && w.r0 <= w.r1;
  }

  // The weighted least-squares fit of the grid over the window; carrier(ic, ir, pixel) gives
  // cos a, sin a, cos b, sin b at window column ic, row ir (pixel: its column-major index);
  // `known` (optional, per pixel) masks pixels without carriers.
  template <class Carrier>
  Sample fit(const Window& win, Carrier&& carrier, const bool* known = nullptr) const {
    Sample out;
    const double inv2 = 1 / (2 * sigma_ * sigma_);
    const auto nc = static_cast<std::size_t>(win.c1 - win.c0 + 1), nr = static_cast<std::size_t>(win.r1 - win.r0 + 1);
    std::vector<double> wx(nc), wy(nr);
    for (std::size_t i = 0; i < nc; ++i) {
      const double d = static_cast<double>(win.c0) + static_cast<double>(i) - win.x.x();
      wx[i] = std::exp(-d * d * inv2);
    }
    for (std::size_t i = 0; i < nr; ++i) {
      const double d = static_cast<double>(win.r0) + static_cast<double>(i) - win.x.y();
      wy[i] = std::exp(-d * d * inv2);
    }
    using Vector9 = Eigen::Matrix<double, 9, 1>;
    using Matrix9 = Eigen::Matrix<double, 9, 9>;
    constexpr int kBasis = 9;
    std::array<double, kBasis * (kBasis + 1) / 2> lower{};  // normal matrix, packed by rows
    std::array<double, kBasis> moment{};
    double total = 0, mass = 0, first = 0, second = 0;
    for (std::size_t ic = 0; ic < nc; ++ic) {
      // Column c of the window, by pointer: this loop is the detector's cost.
      const Index column = (win.c0 + static_cast<Index>(ic)) * rows_ + win.r0;
      const double* cover = cover_.data() + column;
      const double* image = image_.data() + column;
      for (std::size_t ir = 0; ir < nr; ++ir) {
        const double window = wx[ic] * wy[ir];
        total += window;
        const Index pixel = column + static_cast<Index>(ir);
        const double w = (known == nullptr || known[pixel]) ? window * cover[ir] : 0.0;
        if (w <= 0) continue;
        const double v = image[ir];
        mass += w;
        first += w * v;
        second += w * v * v;
        const auto [cos_a, sin_a, cos_b, sin_b] = carrier(ic, ir, pixel);
        const std::array<double, kBasis> basis{
            1, cos_a, sin_a, cos_b, sin_b, cos_a * cos_b, cos_a * sin_b, sin_a * cos_b, sin_a * sin_b};
        std::size_t at = 0;
        for (std::size_t a = 0; a < basis.size(); ++a) {
          const double wa = w * basis[a];
          moment[a] += wa * v;
          for (std::size_t b = 0; b <= a; ++b) lower[at++] += wa * basis[b];
        }
      }
    }
    if (!(total > 0) || mass < 0.05 * total) return out;
    Matrix9 full;
    Vector9 rhs;
    for (int a = 0, at = 0; a < kBasis; ++a) {
      rhs(a) = moment[static_cast<std::size_t>(a)];
      for (int b = 0; b <= a; ++b, ++at) full(a, b) = full(b, a) = lower[static_cast<std::size_t>(at)];
    }
    const Eigen::LDLT<Matrix9> solver(full);
    if (solver.info() != Eigen::Success) return out;
    const Vector9 coef = solver.solve(rhs);
    if (!coef.allFinite()) return out;
    const double mean = first / mass, variance = second / mass - mean * mean;
    const double residual = (second - 2 * coef.dot(rhs) + coef.dot(full * coef)) / mass;
    for (std::size_t j = 0; j < 2; ++j) {
      const double cosine = coef(static_cast<Index>(1 + 2 * j)), sine = coef(static_cast<Index>(2 + 2 * j));
      if (cosine == 0 && sine == 0) return out;
      out.phase[j] = std::atan2(sine, -cosine);
    }
    if (!(variance > 0)) return out;
    out.confidence = std::clamp(1 - residual / variance, 0.0, 1.0) * (mass / total);
    out.valid = true;
    return out;
  }

  Index rows_, cols_;
  Eigen::ArrayXXd image_;
  double sigma_ = 0;
  Index radius_ = 0;
  Waves wave_;
  Eigen::ArrayXXd cover_;
};

/// Detects the tag crossings of frame 0 and follows them through later frames (see the header).
class TagTracker {
public:
  /// @param grid the tag geometry of frame 0.
  /// @param options window, thresholds and iteration (checked: efg::Error when invalid).
  explicit TagTracker(const TagGrid& grid, const TagDetectorOptions& options = {}) : grid_(grid), options_(options) {
    detail::require_grid(grid, "TagTracker");
    detail::require_options(options, "TagTracker");
  }

  /// Frame 0: every crossing of the (undeformed) grid with itself inside the wall and with both
  /// contours, ids 0, 1, ... in the order found.
  /// @param image frame 0.
  /// @param wall frame 0's wall.
  /// @return the crossings found.
  std::vector<TagCrossing> start(const Eigen::ArrayXXd& image, const WallContours& wall) {
    const HarmonicPhase field(image, wall, grid_, options_);
    rows_ = image.rows();
    cols_ = image.cols();
    tracks_.clear();
    frame_ = 0;
    offset_ = estimate_phase_offsets(field, wall);
    waves_ = field.waves();
    const std::array<double, 2>& offset = offset_;
    const double k = wave_number();
    std::array<int, 2> lo{}, hi{};
    for (std::size_t j = 0; j < 2; ++j) {
      double a = std::numeric_limits<double>::infinity(), b = -a;
      for (double x : {0.0, static_cast<double>(cols_ - 1)})
        for (double y : {0.0, static_cast<double>(rows_ - 1)}) {
          const double phase = field.waves()[j].dot(Eigen::Vector2d(x, y)) + offset[j];
          a = std::min(a, phase);
          b = std::max(b, phase);
        }
      lo[j] = static_cast<int>(std::floor(a / (2 * efg::pi)));
      hi[j] = static_cast<int>(std::ceil(b / (2 * efg::pi)));
    }
    const std::array<Eigen::Vector2d, 2> normal{field.waves()[0] / k, field.waves()[1] / k};
    auto line_distance = [&](std::size_t j, int m) { return (2 * efg::pi * m - offset[j]) / k; };

    std::vector<TagCrossing> found;
    for (int m1 = lo[0]; m1 <= hi[0]; ++m1)
      for (int m2 = lo[1]; m2 <= hi[1]; ++m2) {
        const Eigen::Vector2d guess = line_distance(0, m1) * normal[0] + line_distance(1, m2) * normal[1];
        if (!inside_wall(guess, wall) || distance_to_contour(guess, wall.endocardium) < options_.boundary_margin_px ||
            distance_to_contour(guess, wall.epicardium) < options_.boundary_margin_px)
          continue;
        Track track{CrossingKind::tag_tag, -1, guess, guess, -1, -1, field.waves()};
        add_if_found(track, locate_tag_tag(field, wall, guess, track.waves), found);
      }
    for (const auto& [contour, kind] :
         {std::pair{&wall.endocardium, CrossingKind::tag_endo}, std::pair{&wall.epicardium, CrossingKind::tag_epi}}) {
      const detail::ArcPolyline arc(*contour);
      for (std::size_t j = 0; j < 2; ++j)
        for (int m = lo[j]; m <= hi[j]; ++m) {
          const double d = line_distance(j, m);
          for (std::size_t i = 0; i < arc.segments(); ++i) {
            const double fa = normal[j].dot(arc.vertex(i)) - d, fb = normal[j].dot(arc.vertex(i + 1)) - d;
            if ((fa < 0) == (fb < 0)) continue;
            const double t = fa / (fa - fb);
            const Eigen::Vector2d guess = arc.vertex(i) + t * (arc.vertex(i + 1) - arc.vertex(i));
            Track track{kind, static_cast<int>(j), guess, guess, -1, -1, field.waves()};
            add_if_found(track, locate_on_contour(field, arc, static_cast<int>(j), guess, track.waves), found);
          }
        }
    }
    return found;
  }

  /// The next frame: each crossing followed from its previous positions; lost ones are absent.
  /// @param image the next frame, the size of frame 0.
  /// @param wall that frame's wall (predicted by the caller: its window).
  /// @return the crossings followed, with frame 0's ids.
  /// @throws efg::Error before start(), or for an image of another size.
  std::vector<TagCrossing> track(const Eigen::ArrayXXd& image, const WallContours& wall) {
    EFG_REQUIRE(frame_ >= 0, "TagTracker::track: call start with frame 0 first");
    EFG_REQUIRE(image.rows() == rows_ && image.cols() == cols_, "TagTracker::track: image is ", image.rows(), " x ",
                image.cols(), ", expected ", rows_, " x ", cols_, " as in frame 0");
    const HarmonicPhase field(image, wall, grid_, options_);
    ++frame_;
    const detail::ArcPolyline endo(wall.endocardium), epi(wall.epicardium);
    const std::size_t n = tracks_.size();
    std::vector<std::optional<TagCrossing>> hits(n);
    std::vector<HarmonicPhase::Waves> waves(n);
    auto locate = [&](std::size_t id, const Eigen::Vector2d& guess) {
      const Track& track = tracks_[id];
      waves[id] = track.waves;
      std::optional<TagCrossing> hit =
          track.kind == CrossingKind::tag_tag
              ? locate_tag_tag(field, wall, guess, waves[id])
              : locate_on_contour(field, track.kind == CrossingKind::tag_endo ? endo : epi, track.set, guess, waves[id]);
      if (hit && (hit->position - guess).norm() > grid_.period_px / 4) hit.reset();
      return hit;
    };
    for (std::size_t id = 0; id < n; ++id) hits[id] = locate(id, predict(tracks_[id]));
    // A crossing that moved unlike its neighbours slipped to another tag (noise, a weak tag):
    // search again from where the neighbours' median motion puts it; lost ones likewise.
    const std::vector<std::optional<Eigen::Vector2d>> shared = neighbour_motion(hits);
    for (std::size_t id = 0; id < n; ++id) {
      if (!shared[id]) continue;
      const Eigen::Vector2d guess = tracks_[id].last + *shared[id];
      if (hits[id] && (hits[id]->position - guess).norm() <= grid_.period_px / 4) continue;
      hits[id] = locate(id, guess);
    }
    std::vector<TagCrossing> found;
    for (std::size_t id = 0; id < n; ++id) {
      if (!hits[id]) continue;
      Track& track = tracks_[id];
      TagCrossing hit = *hits[id];
      hit.id = static_cast<int>(id);
      hit.kind = track.kind;
      hit.set = track.set;
      track.before = track.last;
      track.before_frame = track.last_frame;
      track.last = hit.position;
      track.last_frame = frame_;
      track.waves = waves[id];
      found.push_back(hit);
    }
    return found;
  }

  /// The harmonic phases that material point X carries through the cycle: those of the
  /// undeformed grid laid at frame 0, phi_j^0(X) = k_j . X + c_j, with the offsets c_j that
  /// start() measured over frame 0's wall (so the detector's own phase convention holds).
  /// @param X material point (its frame-0 position), px.
  /// @return phi_1^0, phi_2^0, wrapped to [-pi, pi].
  /// @throws efg::Error before start().
  std::array<double, 2> reference_phase(const Eigen::Vector2d& X) const {
    EFG_REQUIRE(frame_ >= 0, "TagTracker::reference_phase: call start with frame 0 first");
    return {detail::wrap_phase(waves_[0].dot(X) + offset_[0]), detail::wrap_phase(waves_[1].dot(X) + offset_[1])};
  }
  /// @return the nominal wave vectors k_j of the grid, radians per pixel (the phase gradients
  ///         with respect to the material point).
  const HarmonicPhase::Waves& reference_waves() const { return waves_; }

private:
  // Newton adapts the fit's wave vectors on its first iterations only; after that the phase
  // function is fixed, so the iteration converges instead of chasing a moving target.
  static constexpr int kAdaptIterations = 2;

  struct Track {
    CrossingKind kind;
    int set;  // tag set of a tag-boundary crossing, -1 for tag-tag
    Eigen::Vector2d last, before;
    int last_frame, before_frame;
    HarmonicPhase::Waves waves;  // local wave vectors where it was last found
  };

  // Phase and its gradient (forward differences, h = 1/4 px: 3 fits, and the O(h) error only
  // slows Newton's convergence, it does not move the root) at x, fitted with `waves`.
  struct Local {
    HarmonicPhase::Sample sample;
    Eigen::Matrix2d gradient;  // row j = ∇φ_j
  };

  double wave_number() const { return 2 * efg::pi / grid_.period_px; }

  std::optional<Local> local(const HarmonicPhase& field, const Eigen::Vector2d& x,
                             const HarmonicPhase::Waves& waves) const {
    constexpr double h = 0.25;
    Local out{field.at(x, waves), Eigen::Matrix2d::Zero()};
    if (!out.sample.valid) return std::nullopt;
    for (int axis = 0; axis < 2; ++axis) {
      const Eigen::Vector2d e = h * Eigen::Vector2d::Unit(axis);
      const HarmonicPhase::Sample plus = field.at(x + e, waves);
      if (!plus.valid) return std::nullopt;
      for (std::size_t j = 0; j < 2; ++j)
        out.gradient(static_cast<Index>(j), axis) = detail::wrap_phase(plus.phase[j] - out.sample.phase[j]) / h;
    }
    return out;
  }

  // Iteration `it` of a Newton search: phase and gradient while the waves adapt, then the phase
  // alone with the last gradient kept (a chord method: 1 fit per step instead of 5).
  std::optional<Local> measure(const HarmonicPhase& field, const Eigen::Vector2d& x, const HarmonicPhase::Waves& waves,
                               int it, Eigen::Matrix2d& gradient) const {
    if (it < kAdaptIterations) {
      std::optional<Local> l = local(field, x, waves);
      if (l) gradient = l->gradient;
      return l;
    }
    const HarmonicPhase::Sample sample = field.at(x, waves);
    if (!sample.valid) return std::nullopt;
    return Local{sample, gradient};
  }

  // The measured phase gradients become the wave vectors of the next fit, unless they are far
  // from the nominal ones (noise): the deformation changes a tag period by well under 2x.
  void adapt(HarmonicPhase::Waves& waves, const Eigen::Matrix2d& gradient) const {
    const double k = wave_number();
    for (std::size_t j = 0; j < 2; ++j) {
      const Eigen::Vector2d g = gradient.row(static_cast<Index>(j)).transpose();
      if (g.norm() > 0.5 * k && g.norm() < 2 * k) waves[j] = g;
    }
  }

  // Constant velocity from the last two positions, the step capped at P/4.
  Eigen::Vector2d predict(const Track& t) const {
    if (t.before_frame < 0 || t.last_frame <= t.before_frame) return t.last;
    const Eigen::Vector2d velocity = (t.last - t.before) / static_cast<double>(t.last_frame - t.before_frame);
    Eigen::Vector2d step = velocity * static_cast<double>(frame_ - t.last_frame);
    const double limit = grid_.period_px / 4;
    if (step.norm() > limit) step *= limit / step.norm();
    return t.last + step;
  }

  // For each track: the component-wise median motion (since its last position) of the found
  // crossings last seen within 2.5 periods of it, other than itself; none with fewer than 3.
  std::vector<std::optional<Eigen::Vector2d>> neighbour_motion(const std::vector<std::optional<TagCrossing>>& hits) const {
    std::vector<std::optional<Eigen::Vector2d>> out(tracks_.size());
    const double reach = 2.5 * grid_.period_px;
    std::vector<double> dx, dy;
    for (std::size_t i = 0; i < tracks_.size(); ++i) {
      dx.clear();
      dy.clear();
      for (std::size_t j = 0; j < tracks_.size(); ++j) {
        if (j == i || !hits[j] || (tracks_[j].last - tracks_[i].last).norm() > reach) continue;
        const Eigen::Vector2d d = hits[j]->position - tracks_[j].last;
        dx.push_back(d.x());
        dy.push_back(d.y());
      }
      if (dx.size() < 3) continue;
      auto median = [](std::vector<double>& v) {
        const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
        std::nth_element(v.begin(), mid, v.end());
        return *mid;
      };
      out[i] = Eigen::Vector2d(median(dx), median(dy));
    }
    return out;
  }

  void add_if_found(Track track, const std::optional<TagCrossing>& hit, std::vector<TagCrossing>& found) {
    if (!hit || (hit->position - track.last).norm() > grid_.period_px / 4) return;
    for (const Track& other : tracks_)  // the same crossing reached from two guesses
      if (other.kind == track.kind && other.set == track.set && (other.last - hit->position).norm() < 0.5) return;
    TagCrossing c = *hit;
    c.id = static_cast<int>(tracks_.size());
    c.kind = track.kind;
    c.set = track.set;
    track.last = track.before = c.position;
    track.last_frame = 0;
    tracks_.push_back(track);
    found.push_back(c);
  }

  static bool inside_wall(const Eigen::Vector2d& x, const WallContours& wall) {
    return detail::inside_polygon(x, wall.epicardium) && !detail::inside_polygon(x, wall.endocardium);
  }

  // Phase offsets c_j of frame 0: circular mean of φ_j(p) - k_j·p over the wall's pixels.
  std::array<double, 2> estimate_phase_offsets(const HarmonicPhase& field, const WallContours& wall) const {
    std::array<std::complex<double>, 2> sum{};
    for (Index c = 0; c < cols_; ++c)
      for (Index r = 0; r < rows_; ++r) {
        const Eigen::Vector2d x(static_cast<double>(c), static_cast<double>(r));
        if (!inside_wall(x, wall)) continue;
        const HarmonicPhase::Sample s = field(x);
        if (!s.valid) continue;
        for (std::size_t j = 0; j < 2; ++j) sum[j] += s.confidence * std::polar(1.0, s.phase[j] - field.waves()[j].dot(x));
      }
    EFG_REQUIRE(std::abs(sum[0]) > 0 && std::abs(sum[1]) > 0,
                "TagTracker::start: no tag phase found inside the wall (no myocardium pixels or no tag contrast)");
    return {std::arg(sum[0]), std::arg(sum[1])};
  }

  // Newton on (φ_1, φ_2) = 0 from x; waves are adapted along the way and returned.
  std::optional<TagCrossing> locate_tag_tag(const HarmonicPhase& field, const WallContours& wall, Eigen::Vector2d x,
                                            HarmonicPhase::Waves& waves) const {
    const Eigen::Vector2d start = x;
    const double k = wave_number();
    Eigen::Matrix2d g = Eigen::Matrix2d::Zero();
    for (int it = 0; it < options_.max_iterations; ++it) {
      const std::optional<Local> l = measure(field, x, waves, it, g);
      if (!l) return std::nullopt;
      const double det = g(0, 0) * g(1, 1) - g(0, 1) * g(1, 0);
      if (std::abs(det) < 0.05 * k * k) return std::nullopt;
      const double p1 = l->sample.phase[0], p2 = l->sample.phase[1];
      // Newton step -G^-1 φ, the 2 x 2 inverse written out.
      Eigen::Vector2d step(-(g(1, 1) * p1 - g(0, 1) * p2) / det, -(-g(1, 0) * p1 + g(0, 0) * p2) / det);
      const double limit = grid_.period_px / 4;
      if (step.norm() > limit) step *= limit / step.norm();
      x += step;
      if ((x - start).norm() > grid_.period_px / 2) return std::nullopt;
      if (it < kAdaptIterations) adapt(waves, g);
      if (step.norm() < options_.tolerance_px) {
        const double confidence = l->sample.confidence;
        if (confidence < options_.min_confidence || !inside_wall(x, wall)) return std::nullopt;
        return TagCrossing{-1, CrossingKind::tag_tag, -1, x, confidence};
      }
    }
    return std::nullopt;
  }

  // Newton on φ_set = 0 along the contour's arc length from the point nearest to guess.
  std::optional<TagCrossing> locate_on_contour(const HarmonicPhase& field, const detail::ArcPolyline& arc, int set,
                                               const Eigen::Vector2d& guess, HarmonicPhase::Waves& waves) const {
    const auto j = static_cast<std::size_t>(set);
    const double k = wave_number();
    const double s0 = arc.project(guess);
    double s = s0;
    Eigen::Matrix2d g = Eigen::Matrix2d::Zero();
    for (int it = 0; it < options_.max_iterations; ++it) {
      const std::optional<Local> l = measure(field, arc.at(s), waves, it, g);
      if (!l) return std::nullopt;
      const Eigen::Vector2d tangent = arc.tangent(s);
      const double slope = g.row(static_cast<Index>(j)).dot(tangent);
      if (std::abs(slope) < options_.min_crossing_sine * k) return std::nullopt;
      const double step = std::clamp(-l->sample.phase[j] / slope, -grid_.period_px / 4, grid_.period_px / 4);
      s += step;
      if (std::abs(s - s0) > grid_.period_px / 2) return std::nullopt;
      if (it < kAdaptIterations) adapt(waves, g);
      if (std::abs(step) < options_.tolerance_px) {
        const Eigen::Vector2d x = arc.at(s);
        // |sin| of the angle between the tag line (normal ∇φ_set) and the contour tangent.
        const Eigen::Vector2d line_normal = waves[j].normalized();
        const double sine = std::abs(arc.tangent(s).dot(line_normal));
        const double confidence = l->sample.confidence * sine;
        if (sine < options_.min_crossing_sine || confidence < options_.min_confidence) return std::nullopt;
        return TagCrossing{-1, CrossingKind::tag_tag, set, x, confidence};
      }
    }
    return std::nullopt;
  }

  TagGrid grid_;
  TagDetectorOptions options_;
  Index rows_ = 0, cols_ = 0;
  int frame_ = -1;
  std::vector<Track> tracks_;
  std::array<double, 2> offset_{0, 0};  // frame 0's phase offsets c_j
  HarmonicPhase::Waves waves_{};       // the grid's wave vectors k_j
};

}  // namespace efg::vision
