#pragma once
/// @file
/// Tagged short-axis MRI phantom of the left ventricle with exact ground truth (the seed's §3.2
/// data, which no package provides). Eigen only.
///
/// Geometry. An annulus centred at c: endocardial radius R_endo, epicardial R_epi = R_endo + T at
/// end diastole (frame 0). Material points X are end-diastolic positions in pixels (image
/// convention of efg::vision: pixel (r, c) has its centre at x = c, y = r); R, Θ are their polar
/// coordinates about c (R in mm). Frame k of n is at t_k = k * cycle_ms / n.
///
/// Motion, for a contraction a(t) in [0, 1] (0 at end diastole, 1 at end systole, raised-cosine
/// up to end_systole_phase of the cycle and back down, so a and a' are continuous and periodic):
/// ~~~
///     r_endo(t) = R_endo (1 - (1 - es_endo_fraction) a(t))
///     J(t)      = 1 + es_wall_area_change a(t)          (area ratio of every ring of the wall)
///     r(R, t)   = sqrt(r_endo(t)^2 + J(t) (R^2 - R_endo^2))
///     θ(R, Θ, t) = Θ + ψ(R, t),  ψ = a(t) (φ_endo + (φ_epi - φ_endo) w(R)),
///     w(R)      = clamp((R - R_endo) / T, 0, 1)^transmural_exponent
/// ~~~
/// J = 1 is incompressible in-plane: the area between R_endo and any R is kept, so the epicardium
/// follows from the endocardium. The map is closed-form invertible: R from r, then Θ = θ - ψ(R).
///
/// Regional dysfunction (hypokinesis h > 0, default 0): the endocardium's shortening varies
/// around the wall, r_endo(Θ, t) = R_endo (1 - (1 - es_endo_fraction) s(Θ) a(t)) with
/// s(Θ) = 1 - h (1 + cos(Θ - Θ_h)) / 2, so the sector at Θ_h shortens 1 - h times as much as the
/// opposite one, and r(R, Θ, t)^2 = r_endo(Θ, t)^2 + J (R^2 - R_endo^2) along each ray. A
/// material point is then found from x by a fixed point on R (Θ = θ - ψ(R)), and F gains the
/// column of ∂r/∂Θ = r_endo ∂r_endo/∂Θ / r. The area is then kept to within the product of the
/// twist's and the shortening's gradients (det F = J - r r_Θ ψ_R / R).
///
/// Lagrangian strain with respect to end diastole, in the radial / circumferential basis at X
/// (F maps E_R to r_R e_r + r ψ_R e_θ and E_Θ to (r_Θ / R) e_r + (r / R) e_θ, C = F^T F,
/// E = (C - I) / 2; r_Θ = 0 without hypokinesis):
/// ~~~
///     r_R  = ∂r/∂R = J R / r,   r_Θ = ∂r/∂Θ,   ψ_R = ∂ψ/∂R
///     E_rr = ((r_R)^2 + (r ψ_R)^2 - 1) / 2
///     E_cc = ((r_Θ / R)^2 + (r / R)^2 - 1) / 2
///     E_rc = (r_R r_Θ + r^2 ψ_R) / (2 R)
/// ~~~
/// (ψ_R is one-sided at the boundaries of the wall, where w has a kink.)
///
/// Images. Magnetisation at the material point: proton density ρ times the SPAMM grid
/// ~~~
///     g(X) = s(u1) s(u2),  s(u) = (1 - cos(2π u / P)) / 2,  u_j = (X - c)·n_j - tag_offset_mm,
/// ~~~
/// n_1 = (cos α, sin α), n_2 = (-sin α, cos α), so tag lines (s = 0, dark) lie at u_j = m P.
/// Tags are laid at t = 0 and relax with T1 toward untagged: m(X, t) = 1 - (1 - g(X)) e^(-t / T1).
/// Myocardium: ρ_myo m(X(x, t), t); blood pool (r < r_endo): ρ_blood, untagged (inflow washes the
/// tags out); outside the epicardium: ρ_background. Each pixel is the mean of ss x ss sub-samples
/// (a box point-spread function). Default ss = 4, measured against 16 x 16 on the 64² test
/// phantom: pixels inside the wall within 0.002 (of ρ_myo = 1; the tag sinusoid is smooth), pixels
/// cut by a contour within 0.05 at end diastole and 0.10 at end systole, against a noise σ of
/// 0.05 at SNR 20; ss = 2 is 4x worse inside, ss = 8 costs 4x the time. The magnitude image is
/// ~~~
///     |ρ m + n_re + i n_im|,  n ~ N(0, σ^2),  σ = ρ_myo / snr,
/// ~~~
/// i.e. Rician noise with the MRI convention snr = untagged myocardial signal / noise standard
/// deviation per channel (linear, not the dB of add_gaussian_noise); snr = infinity is noise-free.
/// Frame k's noise comes from a stream seeded by mixing `seed` and k, so an image does not depend
/// on which frames were made before it.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/vision/metrics.hpp"
#include "efg/vision/phantoms.hpp"
#include "efg/vision/tag_detection.hpp"

namespace efg::vision {

struct TaggedMriParams {
  Index rows = 128, cols = 128;
  double pixel_mm = 1.25;
  std::optional<Eigen::Vector2d> centre;  ///< pixels; default the image centre
  double endo_radius_mm = 20;             ///< at end diastole
  double wall_thickness_mm = 10;          ///< at end diastole
  int frames = 16;                        ///< over one cycle; frame 0 is end diastole
  double cycle_ms = 800;
  double end_systole_phase = 0.375;       ///< fraction of the cycle at which a(t) = 1
  double es_endo_fraction = 0.7;          ///< r_endo(end systole) / R_endo
  double es_wall_area_change = 0;         ///< J(end systole) - 1; 0 = incompressible in-plane
  double hypokinesis = 0;                 ///< h in [0, 1]: regional dysfunction (see the file comment); 0 = axisymmetric
  double hypokinesis_direction_deg = 0;   ///< Θ_h, the weakest sector, from +x toward +y
  double endo_twist_deg = 10;             ///< rotation at end systole, from +x toward +y
  double epi_twist_deg = 4;
  double transmural_exponent = 1;         ///< twist weight w = ((R - R_endo) / T)^p, p >= 1
  double tag_period_mm = 8;
  double tag_angle_deg = 0;               ///< direction of n_1 from +x toward +y
  double tag_offset_mm = 0;               ///< tag lines at u_j = m P + offset from the centre
  double t1_ms = 850;
  double myocardium_density = 1, blood_density = 0.25, background_density = 0;
  double snr = 20;                        ///< ρ_myo / σ per channel; infinity = noise-free
  std::uint64_t seed = 1;
  int supersampling = 4;                  ///< sub-samples per pixel and axis
};

/// Lagrangian strain w.r.t. end diastole in the radial / circumferential basis at the material point.
struct PolarStrain {
  double radial = 0, circumferential = 0, shear = 0;  ///< E_rr, E_cc, E_rc
};

/// A crossing of the ideal tag grid with the end-diastolic wall: its material point.
struct TrueCrossing {
  Eigen::Vector2d material;  ///< pixels, at end diastole
  CrossingKind kind = CrossingKind::tag_tag;
  int set = -1;  ///< tag set (0 or 1) of a tag-boundary crossing; -1 for tag-tag
};

class TaggedMriPhantom {
public:
  /// Validates every parameter (efg::Error naming the value and the expected range).
  /// @param params geometry, motion, tags and noise; the wall must fit in the image.
  explicit TaggedMriPhantom(const TaggedMriParams& params) : p_(params) {
    validate();
    centre_ = p_.centre ? *p_.centre
                        : Eigen::Vector2d((static_cast<double>(p_.cols) - 1) / 2, (static_cast<double>(p_.rows) - 1) / 2);
    const double alpha = p_.tag_angle_deg * efg::pi / 180;
    normal_[0] = {std::cos(alpha), std::sin(alpha)};
    normal_[1] = {-std::sin(alpha), std::cos(alpha)};
    for (int k = 0; k < p_.frames; ++k) {
      const double s = static_cast<double>(k) / p_.frames, es = p_.end_systole_phase;
      contraction_.push_back(s <= es ? 0.5 * (1 - std::cos(efg::pi * s / es))
                                     : 0.5 * (1 + std::cos(efg::pi * (s - es) / (1 - es))));
    }
    check_fits_image();
  }

  const TaggedMriParams& params() const { return p_; }
  int frames() const { return p_.frames; }
  const Eigen::Vector2d& centre() const { return centre_; }
  double time_ms(int frame) const { return require_frame(frame, "time_ms") * p_.cycle_ms / p_.frames; }

  /// @param frame 0 .. frames() - 1 (else efg::Error).
  /// @return a(t) in [0, 1]: 0 at end diastole, 1 at end systole.
  double contraction(int frame) const {
    return contraction_[static_cast<std::size_t>(require_frame(frame, "contraction"))];
  }

  /// @return the tag geometry a detector is told (as a scanner would be): period in pixels and
  ///         n_1's angle.
  TagGrid tag_grid() const { return {p_.tag_period_mm / p_.pixel_mm, p_.tag_angle_deg * efg::pi / 180}; }

  /// Radii of the endo- and epicardium at `frame` (with hypokinesis: of the sector halfway
  /// between the weakest and the strongest, whose share of the shortening is 1 - h/2).
  /// @param frame 0 .. frames() - 1 (else efg::Error).
  /// @return the radius, px.
  double endo_radius_px(int frame) const { return endo_radius_mm(require_frame(frame, "endo_radius_px")) / p_.pixel_mm; }
  /// @param frame 0 .. frames() - 1 (else efg::Error).
  /// @return the epicardium's radius (as endo_radius_px), px.
  double epi_radius_px(int frame) const { return epi_radius_mm(require_frame(frame, "epi_radius_px")) / p_.pixel_mm; }

  /// x(X, t): where the material point X (end-diastolic pixel position) is at `frame`. Defined
  /// wherever r^2 > 0: the wall, everything outside it, and the cavity down to the radius that
  /// contraction closes (efg::Error below it).
  /// @param material X, px at end diastole.
  /// @param frame 0 .. frames() - 1 (else efg::Error).
  /// @return x, px.
  Eigen::Vector2d position(const Eigen::Vector2d& material, int frame) const {
    require_frame(frame, "position");
    const auto [big_r, big_theta] = polar_mm(material, "position");
    const double r = radius_mm(big_r, big_theta, frame, material, "position");
    const double theta = big_theta + twist(big_r, frame);
    return centre_ + (r / p_.pixel_mm) * Eigen::Vector2d(std::cos(theta), std::sin(theta));
  }

  /// X(x, t): the material point that is at the spatial point x at `frame` (inverse of position).
  /// @param spatial x, px at `frame`.
  /// @param frame 0 .. frames() - 1 (else efg::Error).
  /// @return X, px at end diastole.
  Eigen::Vector2d material_point(const Eigen::Vector2d& spatial, int frame) const {
    require_frame(frame, "material_point");
    const auto [r, theta] = polar_mm(spatial, "material_point");
    const auto [big_r, big_theta] = material_polar_mm(r, theta, frame);
    EFG_REQUIRE(big_r > 0, "material_point: spatial point (", spatial.x(), ", ", spatial.y(), ") at frame ", frame,
                " is inside the cavity where no material point maps (r = ", r, " mm)");
    return centre_ + (big_r / p_.pixel_mm) * Eigen::Vector2d(std::cos(big_theta), std::sin(big_theta));
  }

  /// @param material X, px at end diastole.
  /// @param frame 0 .. frames() - 1 (else efg::Error).
  /// @return u(X, t) = x(X, t) - X, pixels.
  Eigen::Vector2d displacement(const Eigen::Vector2d& material, int frame) const {
    return position(material, frame) - material;
  }

  PolarStrain strain(const Eigen::Vector2d& material, int frame) const {
    require_frame(frame, "strain");
    const auto [big_r, big_theta] = polar_mm(material, "strain");
    const double r = radius_mm(big_r, big_theta, frame, material, "strain");
    const double r_big_r = area_ratio(frame) * big_r / r;
    const double r_big_theta = endo_radius_mm(frame, big_theta) * endo_radius_derivative_mm(frame, big_theta) / r;
    const double psi_big_r = twist_derivative(big_r, frame);
    const double hoop = r_big_theta / big_r, ring = r / big_r;
    return {0.5 * (r_big_r * r_big_r + r * r * psi_big_r * psi_big_r - 1), 0.5 * (hoop * hoop + ring * ring - 1),
            0.5 * (r_big_r * r_big_theta + r * r * psi_big_r) / big_r};
  }

  /// The same strain as a Cartesian 2 x 2 tensor (x, y components).
  /// @param material X, px at end diastole.
  /// @param frame 0 .. frames() - 1 (else efg::Error).
  /// @return E in x, y components.
  Eigen::Matrix2d strain_tensor(const Eigen::Vector2d& material, int frame) const {
    const PolarStrain e = strain(material, frame);
    const Eigen::Vector2d n = (material - centre_).normalized(), t(-n.y(), n.x());
    return e.radial * n * n.transpose() + e.circumferential * t * t.transpose() +
           e.shear * (n * t.transpose() + t * n.transpose());
  }

  /// @param frame 0 .. frames() - 1 (else efg::Error).
  /// @return the pixels whose centre lies in the myocardium at `frame`.
  Mask mask(int frame) const {
    require_frame(frame, "mask");
    const double lo = endo_radius_mm(frame), hi = epi_radius_mm(frame);
    Mask m(p_.rows, p_.cols);
    for (Index c = 0; c < p_.cols; ++c)
      for (Index r = 0; r < p_.rows; ++r) {
        const Eigen::Vector2d x(static_cast<double>(c), static_cast<double>(r));
        if (axisymmetric()) {
          const double d = radius_of(x);
          m(r, c) = d > lo && d < hi;
        } else {
          m(r, c) = in_wall(x, frame);
        }
      }
    return m;
  }

  /// Endocardial contour at `frame`: the images of `points` material points equally spaced in Θ
  /// on the end-diastolic endocardium (vertex i is the same material point in every frame).
  /// @param frame 0 .. frames() - 1 (else efg::Error).
  /// @param points vertices, 8..100000.
  /// @return the closed contour, px.
  Contour endocardium(int frame, std::size_t points = 256) const { return boundary(endo_mm(), frame, points); }
  Contour epicardium(int frame, std::size_t points = 256) const { return boundary(epi_mm(), frame, points); }

  /// @param frame 0 .. frames() - 1 (else efg::Error).
  /// @return the noise-free image of `frame` (supersampled, see the file comment).
  Eigen::ArrayXXd clean_image(int frame) const {
    require_frame(frame, "clean_image");
    const double r_endo = endo_radius_mm(frame), r_epi = epi_radius_mm(frame);
    const double fade = std::exp(-time_ms(frame) / p_.t1_ms);
    const double wave = 2 * efg::pi / p_.tag_period_mm;
    const int ss = p_.supersampling;
    const double inv = 1.0 / ss;
    Eigen::ArrayXXd img(p_.rows, p_.cols);
    for (Index c = 0; c < p_.cols; ++c)
      for (Index r = 0; r < p_.rows; ++r) {
        double sum = 0;
        for (int k = 0; k < ss; ++k)
          for (int m = 0; m < ss; ++m) {
            const Eigen::Vector2d x(static_cast<double>(c) - 0.5 + (m + 0.5) * inv,
                                    static_cast<double>(r) - 0.5 + (k + 0.5) * inv);
            const double d = radius_of(x);
            Eigen::Vector2d big_x;  // with hypokinesis, found with the region (one inversion)
            const int region = axisymmetric() ? (d <= r_endo ? -1 : d >= r_epi ? 1 : 0) : wall_region(x, frame, &big_x);
            if (region < 0) {
              sum += p_.blood_density;
            } else if (region > 0) {
              sum += p_.background_density;
            } else {
              if (axisymmetric()) big_x = material_point(x, frame);
              const Eigen::Vector2d offset = (big_x - centre_) * p_.pixel_mm;
              double grid = 1;
              for (const Eigen::Vector2d& n : normal_)
                grid *= 0.5 * (1 - std::cos(wave * (offset.dot(n) - p_.tag_offset_mm)));
              sum += p_.myocardium_density * (1 - (1 - grid) * fade);
            }
          }
        img(r, c) = sum * inv * inv;
      }
    return img;
  }

  /// @param frame 0 .. frames() - 1 (else efg::Error).
  /// @return the magnitude image of `frame` with Rician noise at params().snr (reproducible
  ///         per frame from params().seed).
  Eigen::ArrayXXd image(int frame) const {
    Eigen::ArrayXXd img = clean_image(frame);
    if (std::isinf(p_.snr)) return img;
    const double sigma = p_.myocardium_density / p_.snr;
    detail::NormalPairs normal(frame_seed(frame));
    for (Index i = 0; i < img.size(); ++i) {
      const std::array<double, 2> n = normal(sigma);
      img(i) = std::hypot(img(i) + n[0], n[1]);
    }
    return img;
  }

  /// Every crossing of the ideal tag lines with each other strictly inside the end-diastolic wall
  /// (at least `margin_px` from both boundaries) and with the two boundaries.
  /// @param margin_px >= 0, px.
  /// @return the crossings' material points (end diastole).
  std::vector<TrueCrossing> crossings(double margin_px = 0) const {
    EFG_REQUIRE(std::isfinite(margin_px) && margin_px >= 0, "crossings: margin_px = ", margin_px,
                ", expected a finite value >= 0");
    std::vector<TrueCrossing> out;
    const double period = p_.tag_period_mm, reach = epi_mm() + period;
    const int lines = static_cast<int>(std::ceil(reach / period)) + 1;
    auto line_offset = [&](int m) { return m * period + p_.tag_offset_mm; };
    for (int m1 = -lines; m1 <= lines; ++m1)
      for (int m2 = -lines; m2 <= lines; ++m2) {
        const Eigen::Vector2d d = line_offset(m1) * normal_[0] + line_offset(m2) * normal_[1];
        const double big_r = d.norm();
        if (big_r > endo_mm() + margin_px * p_.pixel_mm && big_r < epi_mm() - margin_px * p_.pixel_mm)
          out.push_back({centre_ + d / p_.pixel_mm, CrossingKind::tag_tag, -1});
      }
    for (int set = 0; set < 2; ++set)
      for (int m = -lines; m <= lines; ++m)
        for (const auto& [radius, kind] : {std::pair{endo_mm(), CrossingKind::tag_endo}, std::pair{epi_mm(), CrossingKind::tag_epi}}) {
          const double u = line_offset(m);
          if (std::abs(u) >= radius) continue;
          const double along = std::sqrt(radius * radius - u * u);
          for (double sign : {-1.0, 1.0})
            out.push_back({centre_ + (u * normal_[static_cast<std::size_t>(set)] + sign * along * normal_[static_cast<std::size_t>(1 - set)]) / p_.pixel_mm, kind, set});
        }
    return out;
  }

private:
  double endo_mm() const { return p_.endo_radius_mm; }
  double epi_mm() const { return p_.endo_radius_mm + p_.wall_thickness_mm; }
  bool axisymmetric() const { return p_.hypokinesis == 0; }
  // s(Θ) of the file comment and its derivative: the share of the full shortening at Θ.
  double shortening_share(double big_theta) const {
    return 1 - 0.5 * p_.hypokinesis * (1 + std::cos(big_theta - hypokinesis_direction_rad()));
  }
  double hypokinesis_direction_rad() const { return p_.hypokinesis_direction_deg * efg::pi / 180; }
  // r_endo where the share of the shortening is `share`; at the mean share 1 - h/2 (the radius
  // of the sector halfway between the weakest and the strongest; exact for h = 0); and at Θ.
  double endo_radius_at_share_mm(int frame, double share) const {
    return endo_mm() * (1 - (1 - p_.es_endo_fraction) * share * contraction(frame));
  }
  double endo_radius_mm(int frame) const { return endo_radius_at_share_mm(frame, 1 - 0.5 * p_.hypokinesis); }
  double endo_radius_mm(int frame, double big_theta) const {
    return axisymmetric() ? endo_radius_mm(frame) : endo_radius_at_share_mm(frame, shortening_share(big_theta));
  }
  double endo_radius_derivative_mm(int frame, double big_theta) const {  // ∂r_endo/∂Θ
    if (axisymmetric()) return 0;
    const double share_derivative = 0.5 * p_.hypokinesis * std::sin(big_theta - hypokinesis_direction_rad());
    return -endo_mm() * (1 - p_.es_endo_fraction) * share_derivative * contraction(frame);
  }
  double area_ratio(int frame) const { return 1 + p_.es_wall_area_change * contraction(frame); }

  double squared_radius_mm(double big_r, double endo_radius, int frame) const {
    return endo_radius * endo_radius + area_ratio(frame) * (big_r * big_r - endo_mm() * endo_mm());
  }
  double epi_radius_mm(int frame) const { return std::sqrt(squared_radius_mm(epi_mm(), endo_radius_mm(frame), frame)); }
  // r(R, Θ, t) of the material point X (for the message): the map folds where r^2 <= 0, deep in
  // the cavity, so such points have no position.
  double radius_mm(double big_r, double big_theta, int frame, const Eigen::Vector2d& material, const char* who) const {
    const double re = endo_radius_mm(frame, big_theta);
    const double r2 = squared_radius_mm(big_r, re, frame);
    EFG_REQUIRE(r2 > 0, who, ": material point (", material.x(), ", ", material.y(), ") at R = ", big_r,
                " mm lies in the cavity that closes by frame ", frame, "; the motion is defined for R > ",
                std::sqrt(std::max(0.0, endo_mm() * endo_mm() - re * re / area_ratio(frame))), " mm there");
    return std::sqrt(r2);
  }
  // R(r, Θ, t), 0 where no material point maps (r below the image of the centre).
  double material_radius_mm(double r, double big_theta, int frame) const {
    const double re = endo_radius_mm(frame, big_theta);
    return std::sqrt(std::max(0.0, endo_mm() * endo_mm() + (r * r - re * re) / area_ratio(frame)));
  }
  // (R, Θ) of the material point at spatial (r, θ). Without hypokinesis R does not depend on Θ
  // (one pass); with it, the fixed point R = R(r, θ - ψ(R)) contracts by |∂R/∂Θ ψ_R| << 1
  // (twist and shortening gradients of a few degrees and percent per mm).
  std::pair<double, double> material_polar_mm(double r, double theta, int frame) const {
    double big_r = material_radius_mm(r, theta - twist(endo_mm(), frame), frame);
    for (int pass = 0; pass < 60 && !axisymmetric(); ++pass) {
      const double next = material_radius_mm(r, theta - twist(big_r, frame), frame);
      const bool settled = std::abs(next - big_r) <= 1e-14 * endo_mm();
      big_r = next;
      if (settled) break;
    }
    return {big_r, theta - twist(big_r, frame)};
  }
  // -1 blood pool, 0 wall, +1 outside the epicardium, for a spatial point x at `frame`; in the
  // wall, `material` (if given) gets x's material point, as material_point computes it.
  int wall_region(const Eigen::Vector2d& x, int frame, Eigen::Vector2d* material = nullptr) const {
    const Eigen::Vector2d d = x - centre_;
    const double r = d.norm() * p_.pixel_mm;
    if (!(r > 0)) return -1;
    const auto [big_r, big_theta] = material_polar_mm(r, std::atan2(d.y(), d.x()), frame);
    const int region = big_r <= endo_mm() ? -1 : big_r >= epi_mm() ? 1 : 0;
    if (region == 0 && material)
      *material = centre_ + (big_r / p_.pixel_mm) * Eigen::Vector2d(std::cos(big_theta), std::sin(big_theta));
    return region;
  }
  bool in_wall(const Eigen::Vector2d& x, int frame) const { return wall_region(x, frame) == 0; }

  double twist_weight(double u) const {
    const double v = std::clamp(u, 0.0, 1.0);
    return p_.transmural_exponent == 1 ? v : std::pow(v, p_.transmural_exponent);
  }
  double twist(double big_r, int frame) const {
    const double deg = efg::pi / 180, u = (big_r - endo_mm()) / p_.wall_thickness_mm;
    return contraction(frame) * deg *
           (p_.endo_twist_deg + (p_.epi_twist_deg - p_.endo_twist_deg) * twist_weight(u));
  }
  double twist_derivative(double big_r, int frame) const {
    const double deg = efg::pi / 180, u = (big_r - endo_mm()) / p_.wall_thickness_mm;
    if (u < 0 || u > 1) return 0;
    const double dw = p_.transmural_exponent * std::pow(u, p_.transmural_exponent - 1) / p_.wall_thickness_mm;
    return contraction(frame) * deg * (p_.epi_twist_deg - p_.endo_twist_deg) * dw;
  }

  double radius_of(const Eigen::Vector2d& x) const { return (x - centre_).norm() * p_.pixel_mm; }
  std::pair<double, double> polar_mm(const Eigen::Vector2d& x, const char* who) const {
    EFG_REQUIRE(x.allFinite(), who, ": point (", x.x(), ", ", x.y(), ") is not finite");
    const Eigen::Vector2d d = x - centre_;
    const double radius = d.norm() * p_.pixel_mm;
    EFG_REQUIRE(radius > 1e-9 * endo_mm(), who, ": point (", x.x(), ", ", x.y(),
                ") is the centre of the ventricle, where the motion has no direction");
    return {radius, std::atan2(d.y(), d.x())};
  }

  Contour boundary(double big_r, int frame, std::size_t points) const {
    require_frame(frame, "contour");
    EFG_REQUIRE(points >= 8 && points <= 100000, "contour: points = ", points, ", expected 8..100000");
    Contour out(points);
    for (std::size_t i = 0; i < points; ++i) {
      const double a = 2 * efg::pi * static_cast<double>(i) / static_cast<double>(points);
      out[i] = position(centre_ + (big_r / p_.pixel_mm) * Eigen::Vector2d(std::cos(a), std::sin(a)), frame);
    }
    return out;
  }

  int require_frame(int frame, const char* who) const {
    EFG_REQUIRE(frame >= 0 && frame < p_.frames, who, ": frame = ", frame, ", expected 0..", p_.frames - 1);
    return frame;
  }

  std::uint64_t frame_seed(int frame) const {
    // splitmix64 finaliser of seed + frame: nearby seeds and frames give unrelated streams.
    std::uint64_t z = p_.seed + 0x9E3779B97F4A7C15ull * (static_cast<std::uint64_t>(frame) + 1);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  void validate() const {
    auto in = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
    EFG_REQUIRE(p_.rows >= 16 && p_.rows <= 4096 && p_.cols >= 16 && p_.cols <= 4096, "TaggedMriPhantom: image size ",
                p_.rows, " x ", p_.cols, ", expected 16..4096 on each side");
    EFG_REQUIRE(in(p_.pixel_mm, 1e-3, 100) && p_.pixel_mm > 0, "TaggedMriPhantom: pixel_mm = ", p_.pixel_mm,
                ", expected a finite value in (0, 100]");
    EFG_REQUIRE(!p_.centre || p_.centre->allFinite(), "TaggedMriPhantom: centre (", p_.centre ? p_.centre->x() : 0.0,
                ", ", p_.centre ? p_.centre->y() : 0.0, ") is not finite");
    EFG_REQUIRE(std::isfinite(p_.endo_radius_mm) && p_.endo_radius_mm > 0, "TaggedMriPhantom: endo_radius_mm = ",
                p_.endo_radius_mm, ", expected a finite value > 0");
    EFG_REQUIRE(std::isfinite(p_.wall_thickness_mm) && p_.wall_thickness_mm > 0,
                "TaggedMriPhantom: wall_thickness_mm = ", p_.wall_thickness_mm, ", expected a finite value > 0");
    EFG_REQUIRE(p_.frames >= 2 && p_.frames <= 1024, "TaggedMriPhantom: frames = ", p_.frames, ", expected 2..1024");
    EFG_REQUIRE(std::isfinite(p_.cycle_ms) && p_.cycle_ms > 0, "TaggedMriPhantom: cycle_ms = ", p_.cycle_ms,
                ", expected a finite value > 0");
    EFG_REQUIRE(in(p_.end_systole_phase, 0.05, 0.95), "TaggedMriPhantom: end_systole_phase = ", p_.end_systole_phase,
                ", expected 0.05..0.95 of the cycle");
    EFG_REQUIRE(in(p_.es_endo_fraction, 0.1, 1.5), "TaggedMriPhantom: es_endo_fraction = ", p_.es_endo_fraction,
                ", expected 0.1..1.5");
    EFG_REQUIRE(in(p_.hypokinesis, 0, 1), "TaggedMriPhantom: hypokinesis = ", p_.hypokinesis,
                ", expected 0..1 (0 = every sector shortens alike)");
    EFG_REQUIRE(in(p_.hypokinesis_direction_deg, -360, 360), "TaggedMriPhantom: hypokinesis_direction_deg = ",
                p_.hypokinesis_direction_deg, ", expected -360..360");
    EFG_REQUIRE(in(p_.es_wall_area_change, -0.5, 0.5), "TaggedMriPhantom: es_wall_area_change = ",
                p_.es_wall_area_change, ", expected -0.5..0.5 (0 = incompressible)");
    EFG_REQUIRE(in(p_.endo_twist_deg, -45, 45) && in(p_.epi_twist_deg, -45, 45), "TaggedMriPhantom: twist endo = ",
                p_.endo_twist_deg, " deg, epi = ", p_.epi_twist_deg, " deg, expected both in -45..45");
    EFG_REQUIRE(in(p_.transmural_exponent, 1, 8), "TaggedMriPhantom: transmural_exponent = ", p_.transmural_exponent,
                ", expected 1..8");
    EFG_REQUIRE(std::isfinite(p_.tag_period_mm) && p_.tag_period_mm >= 3 * p_.pixel_mm &&
                    p_.tag_period_mm <= 2 * p_.endo_radius_mm,
                "TaggedMriPhantom: tag_period_mm = ", p_.tag_period_mm, ", expected 3 pixels (", 3 * p_.pixel_mm,
                " mm) .. the endocardial diameter (", 2 * p_.endo_radius_mm, " mm)");
    EFG_REQUIRE(in(p_.tag_angle_deg, -360, 360), "TaggedMriPhantom: tag_angle_deg = ", p_.tag_angle_deg,
                ", expected -360..360");
    EFG_REQUIRE(std::isfinite(p_.tag_offset_mm), "TaggedMriPhantom: tag_offset_mm = ", p_.tag_offset_mm,
                ", expected a finite value");
    EFG_REQUIRE(std::isfinite(p_.t1_ms) && p_.t1_ms > 0, "TaggedMriPhantom: t1_ms = ", p_.t1_ms,
                ", expected a finite value > 0");
    EFG_REQUIRE(in(p_.myocardium_density, 1e-6, 1e6) && in(p_.blood_density, 0, 1e6) &&
                    in(p_.background_density, 0, 1e6),
                "TaggedMriPhantom: densities myocardium = ", p_.myocardium_density, ", blood = ", p_.blood_density,
                ", background = ", p_.background_density, ", expected finite, >= 0 and myocardium > 0");
    EFG_REQUIRE(!std::isnan(p_.snr) && p_.snr > 0, "TaggedMriPhantom: snr = ", p_.snr,
                ", expected > 0 (infinity for no noise)");
    EFG_REQUIRE(p_.supersampling >= 1 && p_.supersampling <= 16, "TaggedMriPhantom: supersampling = ",
                p_.supersampling, ", expected 1..16");
  }

  void check_fits_image() const {
    double widest = 0;
    for (int k = 0; k < p_.frames; ++k)
      for (const double share : {1.0, 1 - p_.hypokinesis})  // r_epi is monotone in the share
        widest = std::max(widest,
                          std::sqrt(squared_radius_mm(epi_mm(), endo_radius_at_share_mm(k, share), k)) / p_.pixel_mm);
    const double room = std::min({centre_.x(), centre_.y(), static_cast<double>(p_.cols) - 1 - centre_.x(),
                                  static_cast<double>(p_.rows) - 1 - centre_.y()});
    EFG_REQUIRE(widest + 1 <= room, "TaggedMriPhantom: the epicardium reaches ", widest, " px from the centre (",
                centre_.x(), ", ", centre_.y(), "), expected it to stay 1 px inside the ", p_.rows, " x ", p_.cols,
                " image (room ", room, " px)");
  }

  TaggedMriParams p_;
  Eigen::Vector2d centre_;
  std::array<Eigen::Vector2d, 2> normal_;
  std::vector<double> contraction_;  // a(t) per frame
};

}  // namespace efg::vision
