#pragma once
/// @file
/// Active contours ("snakes", Kass et al. 1988) driven by an external force field such as gradient
/// vector flow: the EFG snake of the seed's §3.1.1 (eqs. 24-28) and the classical finite-difference
/// snake as its baseline.
///
/// Both minimise E = ∫ w1(s)|v_s|^2 + w2(s)|v_ss|^2 ds + ∫ P(v(s)) ds with t = -∇P given as a
/// force field, by the semi-implicit evolution (K + γ M) U^{t+1} = γ M U^t + κ R(U^t), run until
/// no point of the contour moves more than `tolerance` normal to the contour in one step (GVF is
/// not a gradient field: its tangential part can keep particles sliding along a contour whose
/// shape has settled, so the pointwise displacement need not vanish). After each step the nodal
/// values are clamped to the image, which keeps the contour bounded for any γ.
///
/// Parametrisation. s is the arc length (in pixels) of the contour when it was last
/// (re)parametrised, s ∈ [0, L) for a closed contour; the seed's s ∈ [0, 1] is s / L. With this
/// scaling α = w1 and β = w2 are per pixel of arc length, and M (the lumped mass, m_I = ∫ φ_I ds)
/// is the identity for particles one pixel apart, so α, β, γ, κ mean what they mean in the
/// discrete Kass / Xu-Prince snake at 1 px spacing whatever the particle count.
///
/// EFG snake: v(s) = Σ φ_I(s) u_I with 1D MLS shape functions φ_I over particles s_I (periodic
/// for a closed contour, efg/approx/periodic.hpp), a quadratic basis and the C^2 cubic spline
/// weight by default, so φ_I'' exists for the bending term; K = K_α + K_β (eq. 28) and
/// R_I = ∫ φ_I t(v(s)) ds (eq. 27) by Gauss quadrature on the intervals between particles.
/// K + γM is factorised once per particle set (sparse LDLT). Adaptivity: when the arc length
/// between two neighbouring particles leaves [min_spacing, max_spacing], particles are added or
/// removed — the contour is re-parametrised by arc length and re-distributed with
/// round(L / spacing) equally spaced particles (equal spacing keeps the shape functions
/// translation invariant, so one interval's evaluation serves all), its shape functions rebuilt
/// and the new nodal values fitted to the old contour by L2 projection.
///
/// FD snake: points x_i at uniform parameter spacing h, A = D1^T diag(α) D1 / h^2 +
/// D2^T diag(β) D2 / h^4 (periodic: the pentadiagonal circulant of Kass et al.), same evolution
/// with M = I; resampled uniformly by arc length when a spacing leaves the bounds.
///
/// Ends: closed contours, or open ones with fixed ends (v(0) and v(L) stay at the initial
/// polyline's end points, imposed exactly by Lagrange multipliers) or free ends (natural
/// boundary conditions).
///
/// Force concept: any callable `Eigen::Vector2d force(const Eigen::Vector2d& p)` defined on the
/// image domain [0, width-1] x [0, height-1] (pixel centres at integer coordinates, x = column,
/// y = row); it is called at points clamped to the domain. FieldForce adapts a
/// vision::VectorField (e.g. a GVF). Defaults (α = β = 0.1, γ = 0.5, κ = 3) suit the GVF of an
/// edge map normalised to [0, 1] (vision::edge_map); κ/γ much above 6 makes the explicit force
/// step oscillate at the edges.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "efg/approx/basis.hpp"
#include "efg/approx/mls.hpp"
#include "efg/approx/periodic.hpp"
#include "efg/approx/weight.hpp"
#include "efg/error.hpp"
#include "efg/integration/gauss.hpp"
#include "efg/vision/gvf.hpp"
#include "efg/vision/metrics.hpp"

namespace efg::apps {

/// Closed contour, or open with fixed ends (kept at the initial end points by multipliers) or free
/// ends (natural boundary conditions).
enum class ContourEnds { closed, fixed, free };

/// @param e the ends to name.
/// @return "closed", "fixed" or "free".
inline const char* to_string(ContourEnds e) {
  return e == ContourEnds::closed ? "closed" : (e == ContourEnds::fixed ? "fixed" : "free");
}

/// Points p with 0 <= p.x <= width - 1 and 0 <= p.y <= height - 1 (pixel centres).
struct ImageDomain {
  double width = 0, height = 0;  ///< in pixels: the image's columns and rows
  /// @param p point, x = column, y = row.
  /// @return whether p lies in the domain (its boundary included).
  bool contains(const Eigen::Vector2d& p) const {
    return p.x() >= 0 && p.x() <= width - 1 && p.y() >= 0 && p.y() <= height - 1;
  }
  /// @param p point, x = column, y = row.
  /// @return the nearest point of the domain (p itself when inside).
  Eigen::Vector2d clamp(const Eigen::Vector2d& p) const {
    return {std::clamp(p.x(), 0.0, width - 1), std::clamp(p.y(), 0.0, height - 1)};
  }
};

/// Physics, evolution and particle spacing, shared by the EFG and FD snakes.
struct SnakeOptions {
  double alpha = 0.1;  ///< tension w1 (>= 0), per pixel of arc length
  double beta = 0.1;   ///< rigidity w2 (>= 0)
  double gamma = 0.5;  ///< viscosity, the inverse time step (> 0)
  double kappa = 3.0;  ///< weight of the external force (> 0)
  /// Optional multipliers of alpha and beta along the contour, functions of t = s / L in [0, 1]
  /// (finite, >= 0); empty means 1.
  std::function<double(double)> alpha_profile, beta_profile;
  /// closed, or open with fixed or free ends: the initial polyline is read accordingly
  ContourEnds ends = ContourEnds::closed;
  double spacing = 3.0;      ///< target particle spacing, px of arc length
  /// When the arc length between two neighbouring particles falls below min_spacing or exceeds
  /// max_spacing (>= 2 min_spacing), the contour is re-distributed with particles `spacing` apart.
  double min_spacing = 1.5;
  double max_spacing = 6.0;
  bool adaptive = true;      ///< add/remove particles during evolution
  Index initial_particles = 0;  ///< 0: from spacing and the initial contour's length
  /// Adaptivity never makes more particles than this: a force step too large for the scheme
  /// (kappa / gamma times the force) makes the contour zig-zag and its length grow without bound,
  /// and the run then stops with an efg::Error instead of exhausting memory. 0: the count of a
  /// contour 8 times the image's perimeter at `spacing`, and at least 4 times the initial count.
  Index max_particles = 0;
  /// steps before the run stops with SnakeStop::max_iterations (not an error: the result is returned)
  int max_iterations = 2000;
  double tolerance = 0.01;  ///< converged when no contour point moves more than this (px) in a step
};

/// Discretisation of the EFG snake.
struct EfgSnakeOptions {
  double dmax = 1.5;       ///< support scaling (> 1) of eq. 14
  /// Supports reach the per_side-th neighbour on either side (curve_support_radii, a variant of
  /// eq. 14 robust to the uneven spacing that adaptivity makes); 0 means ceil((m + 1) / 2) for
  /// a basis of m terms.
  Index per_side = 0;
  int gauss_points = 4;    ///< Gauss points per interval between particles
  int output_samples = 8;  ///< result contour points per interval between particles
};

/// Why a run stopped. Only `converged` is a result on the image: the contour settled (no point
/// moved more than `tolerance` normal to it), with a force acting and a simple (not
/// self-intersecting) final contour.
enum class SnakeStop {
  converged,
  max_iterations,
  /// The contour shrank below the length its minimum particle count needs at min_spacing.
  collapsed,
  /// It settled where the external force is exactly zero at every point (a blank image): the
  /// image took no part in the result.
  no_force,
  /// It settled as a self-intersecting curve (e.g. from a self-intersecting start).
  self_intersecting
};

inline const char* to_string(SnakeStop s) {
  switch (s) {
    case SnakeStop::converged: return "converged";
    case SnakeStop::max_iterations: return "max_iterations";
    case SnakeStop::collapsed: return "collapsed";
    case SnakeStop::no_force: return "no_force";
    default: return "self_intersecting";
  }
}

/// What efg_snake and fd_snake return; `stop` says whether the contour is a result on the image.
struct SnakeResult {
  std::string method;           ///< "efg" or "fd"
  ContourEnds ends = ContourEnds::closed;  ///< as in SnakeOptions::ends
  Eigen::Matrix2Xd contour;     ///< final contour, densely sampled (closed: first point not repeated)
  Eigen::Matrix2Xd particles;   ///< the particles' points on the contour, v(s_I) (FD: the points)
  Eigen::Matrix2Xd coefficients;  ///< nodal values u_I (FD: the points)
  Eigen::VectorXd parameters;   ///< s_I, arc length at the last parametrisation
  double parameter_length = 0;  ///< L: the period (closed) or the end of the parameter interval
  int iterations = 0;            ///< steps taken
  bool converged = false;        ///< stop == SnakeStop::converged
  SnakeStop stop = SnakeStop::max_iterations;  ///< why the run stopped
  double movement = 0;          ///< largest displacement normal to the contour in the last step, px
  int adaptations = 0;          ///< how often particles were added/removed
  double time_s = 0;            ///< wall time of the run (setup included)
};

/// The force of a sampled vector field (e.g. GVF), bilinear between pixel centres. Holds a
/// pointer: the field must outlive the force.
class FieldForce {
public:
  /// @param field non-empty, both components the same size; kept by pointer, not copied.
  /// @throws efg::Error for an empty field or components of different sizes.
  explicit FieldForce(const vision::VectorField& field) : field_(&field) {
    EFG_REQUIRE(field.u.size() > 0 && field.u.rows() == field.v.rows() && field.u.cols() == field.v.cols(),
                "FieldForce: field components ", field.u.rows(), " x ", field.u.cols(), " and ", field.v.rows(), " x ",
                field.v.cols(), ", expected two non-empty arrays of the same size");
  }
  /// @param p point in the image domain (x = column, y = row).
  /// @return the field bilinearly interpolated at p.
  Eigen::Vector2d operator()(const Eigen::Vector2d& p) const { return vision::sample(*field_, p); }
  /// @return the field's image domain (its columns and rows).
  ImageDomain domain() const {
    return {static_cast<double>(field_->cols()), static_cast<double>(field_->rows())};
  }

private:
  const vision::VectorField* field_;
};

/// Columns of a 2 x n matrix as a vision::Contour (for the metrics and overlays).
/// @param points one point per column.
/// @return the same points, in order.
inline vision::Contour to_contour(const Eigen::Matrix2Xd& points) {
  vision::Contour c(static_cast<std::size_t>(points.cols()));
  for (Index j = 0; j < points.cols(); ++j) c[static_cast<std::size_t>(j)] = points.col(j);
  return c;
}

/// A vision::Contour as a 2 x n matrix.
/// @param contour the points.
/// @return one point per column, in order.
inline Eigen::Matrix2Xd to_matrix(const vision::Contour& contour) {
  Eigen::Matrix2Xd m(2, static_cast<Index>(contour.size()));
  for (std::size_t j = 0; j < contour.size(); ++j) m.col(static_cast<Index>(j)) = contour[j];
  return m;
}

/// n points on a circle, counter-clockwise in image coordinates' (x, y), starting at angle 0.
/// @param centre finite, px.
/// @param radius > 0, px.
/// @param n at least 3 points.
/// @return the points, one per column (a closed contour: the first is not repeated).
inline Eigen::Matrix2Xd circle_contour(const Eigen::Vector2d& centre, double radius, Index n) {
  EFG_REQUIRE(centre.allFinite(), "circle_contour: centre (", centre.x(), ", ", centre.y(), ") is not finite");
  EFG_REQUIRE(std::isfinite(radius) && radius > 0, "circle_contour: radius = ", radius,
              ", expected a finite positive number");
  EFG_REQUIRE(n >= 3, "circle_contour: ", n, " points, expected at least 3");
  Eigen::Matrix2Xd p(2, n);
  for (Index i = 0; i < n; ++i) {
    const double a = 2 * efg::pi * static_cast<double>(i) / static_cast<double>(n);
    p.col(i) = centre + radius * Eigen::Vector2d(std::cos(a), std::sin(a));
  }
  return p;
}

namespace detail {

/// A polyline with its cumulative chord length; closed ones include the closing segment.
struct Polyline {
  Eigen::Matrix2Xd points;
  std::vector<double> cumulative;  // cumulative[j] = arc length at point j; closed: one more entry
  bool closed = true;
  double length() const { return cumulative.back(); }

  Polyline(Eigen::Matrix2Xd p, bool is_closed) : points(std::move(p)), closed(is_closed) {
    const Index m = points.cols();
    cumulative.assign(1, 0.0);
    for (Index j = 1; j < m; ++j) cumulative.push_back(cumulative.back() + (points.col(j) - points.col(j - 1)).norm());
    if (closed) cumulative.push_back(cumulative.back() + (points.col(0) - points.col(m - 1)).norm());
  }

  /// The point at arc length a (closed: a wrapped; open: clamped to [0, length]).
  Eigen::Vector2d at(double a) const {
    const double L = length();
    if (closed) {
      a -= L * std::floor(a / L);
    } else {
      a = std::clamp(a, 0.0, L);
    }
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), a);
    Index j = static_cast<Index>(it - cumulative.begin()) - 1;
    const Index segments = static_cast<Index>(cumulative.size()) - 1;
    j = std::clamp<Index>(j, 0, segments - 1);
    const double len = cumulative[static_cast<std::size_t>(j + 1)] - cumulative[static_cast<std::size_t>(j)];
    const double f = len > 0 ? (a - cumulative[static_cast<std::size_t>(j)]) / len : 0.0;
    const Eigen::Vector2d p0 = points.col(j);
    const Eigen::Vector2d p1 = points.col((j + 1) % points.cols());
    return p0 + f * (p1 - p0);
  }
};

inline double profile_value(const std::function<double(double)>& f, double t, const char* name) {
  if (!f) return 1.0;
  const double v = f(t);
  EFG_REQUIRE(std::isfinite(v) && v >= 0, "snake: ", name, "(", t, ") = ", v, ", expected a finite value >= 0");
  return v;
}

inline void check_options(const SnakeOptions& o, const char* who) {
  EFG_REQUIRE(std::isfinite(o.alpha) && o.alpha >= 0, who, ": alpha = ", o.alpha, ", expected a finite value >= 0");
  EFG_REQUIRE(std::isfinite(o.beta) && o.beta >= 0, who, ": beta = ", o.beta, ", expected a finite value >= 0");
  EFG_REQUIRE(std::isfinite(o.gamma) && o.gamma > 0, who, ": gamma = ", o.gamma, ", expected a finite value > 0");
  EFG_REQUIRE(std::isfinite(o.kappa) && o.kappa > 0, who, ": kappa = ", o.kappa, ", expected a finite value > 0");
  EFG_REQUIRE(std::isfinite(o.spacing) && o.spacing > 0, who, ": spacing = ", o.spacing,
              " px, expected a finite value > 0");
  EFG_REQUIRE(std::isfinite(o.min_spacing) && o.min_spacing > 0 && o.min_spacing < o.spacing, who,
              ": min_spacing = ", o.min_spacing, " px, expected 0 < min_spacing < spacing = ", o.spacing);
  EFG_REQUIRE(std::isfinite(o.max_spacing) && o.max_spacing > o.spacing && o.max_spacing >= 2 * o.min_spacing, who,
              ": max_spacing = ", o.max_spacing, " px, expected max_spacing > spacing = ", o.spacing,
              " and max_spacing >= 2 * min_spacing = ", 2 * o.min_spacing);
  EFG_REQUIRE(o.initial_particles >= 0, who, ": initial_particles = ", o.initial_particles,
              ", expected >= 0 (0: from the spacing)");
  EFG_REQUIRE(o.max_particles >= 0, who, ": max_particles = ", o.max_particles,
              ", expected >= 0 (0: from the image size and the spacing)");
  EFG_REQUIRE(o.max_iterations > 0, who, ": max_iterations = ", o.max_iterations, ", expected > 0");
  EFG_REQUIRE(std::isfinite(o.tolerance) && o.tolerance > 0, who, ": tolerance = ", o.tolerance,
              " px, expected a finite value > 0");
}

inline void check_initial(const Eigen::Matrix2Xd& initial, const ImageDomain& domain, ContourEnds ends,
                          const char* who) {
  EFG_REQUIRE(std::isfinite(domain.width) && std::isfinite(domain.height) && domain.width >= 2 && domain.height >= 2,
              who, ": image domain ", domain.width, " x ", domain.height, ", expected at least 2 x 2 pixels");
  const Index needed = ends == ContourEnds::closed ? 3 : 2;
  EFG_REQUIRE(initial.cols() >= needed, who, ": the initial contour has ", initial.cols(), " point(s); a ",
              to_string(ends), " contour needs at least ", needed);
  for (Index j = 0; j < initial.cols(); ++j) {
    const Eigen::Vector2d p = initial.col(j);
    EFG_REQUIRE(p.allFinite(), who, ": initial contour point ", j, " (", p.x(), ", ", p.y(), ") is not finite");
    EFG_REQUIRE(domain.contains(p), who, ": initial contour point ", j, " (", p.x(), ", ", p.y(),
                ") lies outside the image [0, ", domain.width - 1, "] x [0, ", domain.height - 1, "]");
  }
}

/// Particle count for a contour of length L at the target spacing (open: both ends included).
inline Index particle_count(double L, double spacing, bool closed, Index min_count) {
  const Index n = static_cast<Index>(std::lround(L / spacing)) + (closed ? 0 : 1);
  return std::max(min_count, n);
}

/// SnakeOptions::max_particles, its default resolved for this image and initial count.
inline Index particle_limit(const SnakeOptions& o, const ImageDomain& domain, Index initial_count) {
  if (o.max_particles > 0) return std::max(o.max_particles, initial_count);
  const double perimeter = 2 * (domain.width + domain.height);
  const auto from_image = static_cast<Index>(std::ceil(8 * perimeter / o.spacing));
  return std::max(from_image, 4 * initial_count);
}

/// Particle count for the re-distributed contour, or an efg::Error when it exceeds the limit:
/// the contour's length has run away, which an over-large explicit force step causes.
inline Index adapted_particle_count(double L, const SnakeOptions& o, bool closed, Index min_count, Index limit,
                                    double force_step, int iteration, const char* who) {
  const Index count = particle_count(L, o.spacing, closed, min_count);
  EFG_REQUIRE(count <= limit, who, ": at iteration ", iteration, " the contour's length grew to ", L, " px, ",
              count, " particles at spacing ", o.spacing, " px, beyond max_particles = ", limit,
              "; the explicit force step kappa / gamma * |force| reached ", force_step, " px (kappa = ", o.kappa,
              ", gamma = ", o.gamma,
              "): lower kappa or raise gamma (a step of a few px at most), or scale the edge map to [0, 1]");
  return count;
}

/// Largest explicit force step kappa / gamma * |f| over the rows of F (forces at contour points).
inline double largest_force_step(const Eigen::MatrixX2d& F, const SnakeOptions& o) {
  return F.rows() > 0 ? o.kappa / o.gamma * F.rowwise().norm().maxCoeff() : 0.0;
}

/// Below this length a contour cannot hold its minimum particle count at min_spacing.
inline double collapse_length(const SnakeOptions& o, bool closed, Index min_count) {
  return static_cast<double>(closed ? min_count : min_count - 1) * o.min_spacing;
}

/// Whether two segments of a polyline cross or touch (collinear overlap included).
inline bool segments_meet(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                          const Eigen::Vector2d& d) {
  auto orient = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r) {
    const double v = (q.x() - p.x()) * (r.y() - p.y()) - (q.y() - p.y()) * (r.x() - p.x());
    return (v > 0) - (v < 0);
  };
  auto on_segment = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r) {
    return std::min(p.x(), q.x()) <= r.x() && r.x() <= std::max(p.x(), q.x()) && std::min(p.y(), q.y()) <= r.y() &&
           r.y() <= std::max(p.y(), q.y());
  };
  const int o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (o1 != o2 && o3 != o4) return true;
  return (o1 == 0 && on_segment(a, b, c)) || (o2 == 0 && on_segment(a, b, d)) || (o3 == 0 && on_segment(c, d, a)) ||
         (o4 == 0 && on_segment(c, d, b));
}

/// Whether the polyline (columns; closed: last joins first) meets itself between segments more
/// than `min_separation` apart along it (arc length, px): a crossing of distant parts such as a
/// figure eight or a doubled curve, not a fold a few samples long. O(n^2) with a bounding-box
/// test, run once a run.
inline bool self_intersects(const Eigen::Matrix2Xd& p, bool closed, double min_separation = 0) {
  const Index n = p.cols();
  const Index segments = closed ? n : n - 1;
  std::vector<double> arc(static_cast<std::size_t>(n) + 1, 0.0);
  for (Index j = 0; j < n; ++j)
    arc[static_cast<std::size_t>(j) + 1] = arc[static_cast<std::size_t>(j)] + (p.col((j + 1) % n) - p.col(j)).norm();
  const double total = closed ? arc.back() : arc[static_cast<std::size_t>(n - 1)];
  for (Index i = 0; i < segments; ++i) {
    const Eigen::Vector2d a = p.col(i), b = p.col((i + 1) % n);
    const Eigen::Vector2d lo = a.cwiseMin(b), hi = a.cwiseMax(b);
    for (Index j = i + 2; j < segments; ++j) {
      if (closed && i == 0 && j == segments - 1) continue;  // neighbours across the closing point
      // Arc length between the segments, the shorter way round for a closed contour.
      const double along = arc[static_cast<std::size_t>(j)] - arc[static_cast<std::size_t>(i) + 1];
      if (std::min(along, closed ? total - along : along) < min_separation) continue;
      const Eigen::Vector2d c = p.col(j), d = p.col((j + 1) % n);
      if ((c.cwiseMax(d).array() < lo.array()).any() || (c.cwiseMin(d).array() > hi.array()).any()) continue;
      if (segments_meet(a, b, c, d)) return true;
    }
  }
  return false;
}

/// After a step (result.movement set): stop as collapsed when the contour's `length` is below
/// `collapsed_below`, or as settled when it moved less than `tolerance`, noting whether the
/// `forces` of that step were all zero. True when the run stops.
inline bool step_stops(double length, double collapsed_below, const Eigen::MatrixX2d& forces, double tolerance,
                       SnakeResult& result, bool& force_was_zero) {
  if (length < collapsed_below) {
    result.stop = SnakeStop::collapsed;
    return true;
  }
  if (!(result.movement < tolerance)) return false;
  result.stop = SnakeStop::converged;
  force_was_zero = forces.cwiseAbs().maxCoeff() == 0;
  return true;
}

/// A settled run is converged only when a force acted and no two parts of the contour more
/// than 4 particle spacings apart along it cross (sub-pixel folds between neighbouring
/// particles are left alone).
inline SnakeStop settled_stop(bool force_was_zero, const Eigen::Matrix2Xd& contour, bool closed,
                              const SnakeOptions& o) {
  if (force_was_zero) return SnakeStop::no_force;
  return self_intersects(contour, closed, 4 * o.spacing) ? SnakeStop::self_intersecting : SnakeStop::converged;
}

}  // namespace detail

/// Closed or open contour v(s) = Σ φ_I(s) u_I over 1D MLS particles, with its Gauss
/// quadrature and the matrices of the snake energy.
template <class Basis = QuadraticBasis<1>, class Weight = CubicSpline>
class EfgContour {
  static_assert(Basis::dim == 1, "EfgContour: the basis must be one-dimensional (e.g. QuadraticBasis<1>)");
  static_assert(Basis::order >= 2, "EfgContour: the bending term needs a quadratic or higher basis");
  static_assert(Weight::continuity >= 2, "EfgContour: the bending term needs a C^2 weight (e.g. CubicSpline)");

public:
  using Sparse = Eigen::SparseMatrix<double>;
  using Shape = ShapeFunctions<1>;
  static constexpr Index min_particles = Basis::size + 1;
  /// Scratch space for shape() (one per thread).
  struct Workspace {
    typename PeriodicMLS<Basis, Weight>::Workspace periodic;
    typename MLSApproximant<Basis, Weight>::Workspace open;
  };

  /// Shape functions at the Gauss points, in compressed rows.
  struct Quadrature {
    int order = 0;
    std::vector<double> points, weights;
    std::vector<Index> cell, offsets{0}, nodes;
    std::vector<double> values, d1, d2;
    Index size() const { return static_cast<Index>(points.size()); }
  };

  /// Particles at `params` (ascending; closed: in [0, length), open: params[0] = 0 and
  /// params[n-1] = length); `order` = 2 keeps second derivatives at the Gauss points.
  /// @param params particle parameters (arc length), at least min_particles of them.
  /// @param length L > 0: the period (closed) or the end of the parameter interval (open).
  /// @param closed whether the contour is closed.
  /// @param order highest derivative kept at the Gauss points, 0..2 (the bending term needs 2).
  /// @param options supports, Gauss points per interval (1..20) and output sampling.
  /// @param weight a C^2 WeightFunction.
  EfgContour(Eigen::VectorXd params, double length, bool closed, int order, const EfgSnakeOptions& options,
             Weight weight = Weight{})
      : closed_(closed), length_(length), params_(std::move(params)), options_(options) {
    const Index n = params_.size();
    EFG_REQUIRE(n >= min_particles, "EfgContour: ", n, " particle(s); the ", Basis::size,
                "-term basis needs at least ", min_particles, " particles");
    EFG_REQUIRE(std::isfinite(length) && length > 0, "EfgContour: contour parameter length ", length,
                ", expected a finite positive number");
    EFG_REQUIRE(options.gauss_points >= 1 && options.gauss_points <= 20, "EfgContour: gauss_points = ",
                options.gauss_points, ", expected 1..20");
    EFG_REQUIRE(options.output_samples >= 1, "EfgContour: output_samples = ", options.output_samples,
                ", expected >= 1");
    for (Index i = 1; i < n; ++i)
      EFG_REQUIRE(params_[i] > params_[i - 1], "EfgContour: particle parameters must increase; s_", i, " = ",
                  params_[i], " after ", params_[i - 1]);
    const Index per_side = options.per_side > 0 ? options.per_side : (Basis::size + 2) / 2;
    const Eigen::VectorXd radii = curve_support_radii(params_, closed_ ? length : 0.0, per_side, options.dmax);
    if (closed_) {
      EFG_REQUIRE(params_[0] >= 0 && params_[n - 1] < length, "EfgContour: closed-contour parameters span [",
                  params_[0], ", ", params_[n - 1], "], expected them within [0, ", length, ")");
      periodic_.emplace(params_, length, radii, weight);
    } else {
      EFG_REQUIRE(params_[0] == 0 && params_[n - 1] == length, "EfgContour: open-contour parameters span [",
                  params_[0], ", ", params_[n - 1], "], expected exactly [0, ", length, "]");
      open_.emplace(NodeCloud<1>(params_.transpose(), radii), weight);
    }
    build_quadrature(order);
  }

  bool closed() const { return closed_; }
  Index size() const { return params_.size(); }
  double length() const { return length_; }
  const Eigen::VectorXd& parameters() const { return params_; }
  const Quadrature& quadrature() const { return quad_; }
  Index cells() const { return closed_ ? size() : size() - 1; }
  double cell_start(Index c) const { return params_[c]; }
  double cell_end(Index c) const { return c + 1 < size() ? params_[c + 1] : params_[0] + length_; }

  /// Shape functions of the particles covering s, derivatives up to `order`.
  /// @param s parameter (closed: any, wrapped; open: clamped to [0, L]).
  /// @param order 0, 1 or 2.
  /// @return the shape functions, by particle index.
  Shape shape(double s, int order) const {
    Shape out;
    shape(s, order, out);
    return out;
  }
  void shape(double s, int order, Shape& out) const {
    Workspace ws;
    shape(s, order, out, ws);
  }
  void shape(double s, int order, Shape& out, Workspace& ws) const {
    if (closed_) {
      periodic_->evaluate(s, order, out, ws.periodic);
    } else {
      Eigen::Matrix<double, 1, 1> x;
      x[0] = std::clamp(s, 0.0, length_);
      open_->evaluate(x, order, out, ws.open);
    }
  }

  /// v(s) (derivative = 0), v'(s) or v''(s) for nodal values U (n x 2).
  /// @param U nodal values, one row (x, y) per particle.
  /// @param s parameter, as for shape().
  /// @param derivative 0, 1 or 2.
  /// @return the point or its derivative with respect to s, px.
  Eigen::Vector2d point(const Eigen::MatrixX2d& U, double s, int derivative = 0) const {
    const Shape sh = shape(s, derivative);
    Eigen::Vector2d v = Eigen::Vector2d::Zero();
    for (Index k = 0; k < sh.size(); ++k) {
      const double f = derivative == 0 ? sh.value(k) : (derivative == 1 ? sh.gradient(k, 0) : sh.hessian(k, 0, 0));
      v += f * U.row(sh.node(k)).transpose();
    }
    return v;
  }

  /// K = K_α + K_β of eq. 28 with w1 = alpha * alpha_profile(s / L), w2 likewise.
  /// @param o alpha, beta and their profiles (the rest is unused here).
  /// @return the n x n stiffness, one copy shared by x and y.
  Sparse stiffness(const SnakeOptions& o) const {
    const bool bending = o.beta > 0;
    EFG_REQUIRE(!bending || quad_.order >= 2, "EfgContour::stiffness: beta > 0 needs the contour built with order 2");
    std::vector<double> a(static_cast<std::size_t>(quad_.size())), b;
    for (Index g = 0; g < quad_.size(); ++g) {
      const auto k = static_cast<std::size_t>(g);
      a[k] = quad_.weights[k] * o.alpha * detail::profile_value(o.alpha_profile, quad_.points[k] / length_, "alpha_profile");
    }
    Sparse K = gram(quad_.d1, a, !o.alpha_profile);
    if (bending) {
      b.resize(a.size());
      for (Index g = 0; g < quad_.size(); ++g) {
        const auto k = static_cast<std::size_t>(g);
        b[k] = quad_.weights[k] * o.beta * detail::profile_value(o.beta_profile, quad_.points[k] / length_, "beta_profile");
      }
      K += gram(quad_.d2, b, !o.beta_profile);
    }
    return K;
  }

  /// @return the consistent mass ∫ φ_I φ_J ds, n x n.
  Sparse mass() const { return gram(quad_.values, quad_.weights, true); }

  /// @return the lumped mass m_I = ∫ φ_I ds (the row sums of the consistent mass, since Σ φ_I = 1).
  Eigen::VectorXd lumped_mass() const {
    Eigen::VectorXd m = Eigen::VectorXd::Zero(size());
    for (Index g = 0; g < quad_.size(); ++g)
      for (Index k = quad_.offsets[static_cast<std::size_t>(g)]; k < quad_.offsets[static_cast<std::size_t>(g + 1)]; ++k)
        m[quad_.nodes[static_cast<std::size_t>(k)]] +=
            quad_.weights[static_cast<std::size_t>(g)] * quad_.values[static_cast<std::size_t>(k)];
    return m;
  }

  /// Values (derivative 0) or first derivatives (1) of v at every Gauss point, G x 2.
  /// @param U nodal values, one row per particle.
  /// @param derivative 0 or 1.
  /// @return one row per Gauss point.
  Eigen::MatrixX2d at_gauss(const Eigen::MatrixX2d& U, int derivative = 0) const {
    const std::vector<double>& f = derivative == 0 ? quad_.values : quad_.d1;
    Eigen::MatrixX2d X(quad_.size(), 2);
    for (Index g = 0; g < quad_.size(); ++g) {
      double x = 0, y = 0;
      for (Index k = quad_.offsets[static_cast<std::size_t>(g)]; k < quad_.offsets[static_cast<std::size_t>(g + 1)]; ++k) {
        const double v = f[static_cast<std::size_t>(k)];
        const Index I = quad_.nodes[static_cast<std::size_t>(k)];
        x += v * U(I, 0);
        y += v * U(I, 1);
      }
      X(g, 0) = x;
      X(g, 1) = y;
    }
    return X;
  }

  /// Values X and first derivatives D of v at every Gauss point in one pass (G x 2 each).
  /// @param U nodal values, one row per particle.
  /// @param[out] X values, one row per Gauss point.
  /// @param[out] D first derivatives, one row per Gauss point.
  void at_gauss(const Eigen::MatrixX2d& U, Eigen::MatrixX2d& X, Eigen::MatrixX2d& D) const {
    X.resize(quad_.size(), 2);
    D.resize(quad_.size(), 2);
    for (Index g = 0; g < quad_.size(); ++g) {
      double x = 0, y = 0, dx = 0, dy = 0;
      for (Index k = quad_.offsets[static_cast<std::size_t>(g)]; k < quad_.offsets[static_cast<std::size_t>(g + 1)]; ++k) {
        const auto e = static_cast<std::size_t>(k);
        const Index I = quad_.nodes[e];
        x += quad_.values[e] * U(I, 0);
        y += quad_.values[e] * U(I, 1);
        dx += quad_.d1[e] * U(I, 0);
        dy += quad_.d1[e] * U(I, 1);
      }
      X(g, 0) = x;
      X(g, 1) = y;
      D(g, 0) = dx;
      D(g, 1) = dy;
    }
  }

  /// Σ_g w_g φ_I(s_g) T_g: the load of values T given at the Gauss points (G x 2).
  /// @param T one row per Gauss point (e.g. the image force there).
  /// @return one row per particle.
  Eigen::MatrixX2d load(const Eigen::MatrixX2d& T) const {
    Eigen::MatrixX2d R;
    load(T, R);
    return R;
  }
  void load(const Eigen::MatrixX2d& T, Eigen::MatrixX2d& R) const {
    R.setZero(size(), 2);
    for (Index g = 0; g < quad_.size(); ++g) {
      const double w = quad_.weights[static_cast<std::size_t>(g)];
      for (Index k = quad_.offsets[static_cast<std::size_t>(g)]; k < quad_.offsets[static_cast<std::size_t>(g + 1)]; ++k) {
        const double c = w * quad_.values[static_cast<std::size_t>(k)];
        const Index I = quad_.nodes[static_cast<std::size_t>(k)];
        R(I, 0) += c * T(g, 0);
        R(I, 1) += c * T(g, 1);
      }
    }
  }

  /// Nodal values whose contour is the L2 projection of target(s) (a callable s -> Vector2d).
  /// @param target called at every Gauss point's parameter.
  /// @return one row per particle.
  /// @throws efg::Error when the mass matrix is singular or the result is not finite.
  template <class Target>
  Eigen::MatrixX2d fit(const Target& target) const {
    Eigen::MatrixX2d T(quad_.size(), 2);
    for (Index g = 0; g < quad_.size(); ++g) T.row(g) = target(quad_.points[static_cast<std::size_t>(g)]).transpose();
    Eigen::SimplicialLDLT<Sparse, Eigen::Lower, Eigen::NaturalOrdering<int>> solver(mass());
    EFG_REQUIRE(solver.info() == Eigen::Success, "EfgContour::fit: the mass matrix of ", size(),
                " particles is singular; the particle supports are degenerate");
    Eigen::MatrixX2d U = solver.solve(load(T));
    EFG_REQUIRE(U.allFinite(), "EfgContour::fit: the fitted nodal values are not finite");
    return U;
  }

  /// The contour sampled at `per_cell` points per interval between particles (open: plus the end).
  /// @param U nodal values, one row per particle.
  /// @param per_cell >= 1.
  /// @return one point per column.
  Eigen::Matrix2Xd sample(const Eigen::MatrixX2d& U, int per_cell) const {
    EFG_REQUIRE(per_cell >= 1, "EfgContour::sample: per_cell = ", per_cell, ", expected >= 1");
    const Index count = cells() * per_cell + (closed_ ? 0 : 1);
    Eigen::Matrix2Xd P(2, count);
    Workspace ws;
    Shape sh;
    auto at = [&](double s) {
      shape(s, 0, sh, ws);
      Eigen::Vector2d v = Eigen::Vector2d::Zero();
      for (Index k = 0; k < sh.size(); ++k) v += sh.value(k) * U.row(sh.node(k)).transpose();
      return v;
    };
    Index j = 0;
    for (Index c = 0; c < cells(); ++c)
      for (int q = 0; q < per_cell; ++q) {
        const double a = cell_start(c), b = cell_end(c);
        P.col(j++) = at(a + (b - a) * q / per_cell);
      }
    if (!closed_) P.col(j) = at(length_);
    return P;
  }

  /// A polyline through v(s_0), the Gauss points in order and (open) v(L), from the Gauss
  /// values X: the cheap dense sample used to re-parametrise.
  /// @param U nodal values, one row per particle.
  /// @param X at_gauss(U), one row per Gauss point.
  /// @return one point per column.
  Eigen::Matrix2Xd gauss_polyline(const Eigen::MatrixX2d& U, const Eigen::MatrixX2d& X) const {
    Eigen::Matrix2Xd P(2, X.rows() + (closed_ ? 1 : 2));
    P.col(0) = point(U, params_[0]);
    P.middleCols(1, X.rows()) = X.transpose();
    if (!closed_) P.col(P.cols() - 1) = point(U, length_);
    return P;
  }

private:
  // Σ_g c_g f_k(s_g) f_l(s_g) for the entries k, l of each Gauss point. When the shape functions
  // are translation invariant and c is the same on every interval (`uniform`), the matrix is
  // circulant: its offsets J - I are summed from interval 0 alone.
  Sparse gram(const std::vector<double>& f, const std::vector<double>& c, bool uniform) const {
    const Index n = size();
    std::vector<Eigen::Triplet<double>> t;
    if (shifted_ && uniform) {
      std::vector<double> offset(static_cast<std::size_t>(n), 0.0);
      for (Index g = 0; g < options_.gauss_points; ++g) {
        const Index e0 = quad_.offsets[static_cast<std::size_t>(g)], e1 = quad_.offsets[static_cast<std::size_t>(g + 1)];
        for (Index k = e0; k < e1; ++k)
          for (Index l = e0; l < e1; ++l) {
            const Index d = ((quad_.nodes[static_cast<std::size_t>(l)] - quad_.nodes[static_cast<std::size_t>(k)]) % n + n) % n;
            offset[static_cast<std::size_t>(d)] +=
                c[static_cast<std::size_t>(g)] * f[static_cast<std::size_t>(k)] * f[static_cast<std::size_t>(l)];
          }
      }
      for (Index d = 0; d < n; ++d) {
        if (offset[static_cast<std::size_t>(d)] == 0.0) continue;
        for (Index I = 0; I < n; ++I) t.emplace_back(I, (I + d) % n, offset[static_cast<std::size_t>(d)]);
      }
    } else {
      for (Index g = 0; g < quad_.size(); ++g) {
        const double cg = c[static_cast<std::size_t>(g)];
        const Index e0 = quad_.offsets[static_cast<std::size_t>(g)], e1 = quad_.offsets[static_cast<std::size_t>(g + 1)];
        for (Index k = e0; k < e1; ++k)
          for (Index l = e0; l < e1; ++l)
            t.emplace_back(quad_.nodes[static_cast<std::size_t>(k)], quad_.nodes[static_cast<std::size_t>(l)],
                           cg * f[static_cast<std::size_t>(k)] * f[static_cast<std::size_t>(l)]);
      }
    }
    Sparse A(n, n);
    A.setFromTriplets(t.begin(), t.end());
    return A;
  }

  // Equally spaced particles of a closed contour with equal supports: the shape functions are
  // translation invariant, φ_I(s + h) = φ_{I-1}(s), so one interval's Gauss points give all.
  bool translation_invariant() const {
    if (!closed_) return false;
    const Index n = size();
    const double h = length_ / static_cast<double>(n), tol = 1e-12 * length_;
    for (Index i = 0; i < n; ++i) {
      if (std::abs(params_[i] - params_[0] - h * static_cast<double>(i)) > tol) return false;
      if (std::abs(periodic_->support_radius(i) - periodic_->support_radius(0)) > tol) return false;
    }
    return true;
  }

  void build_quadrature(int order) {
    const GaussRule1D rule = gauss_legendre(options_.gauss_points);
    quad_ = Quadrature{};
    quad_.order = order;
    Shape sh;
    Workspace ws;
    shifted_ = translation_invariant();
    const bool shifted = shifted_;
    const Index n = size();
    for (Index c = 0; c < cells(); ++c) {
      const double a = cell_start(c), b = cell_end(c), half = 0.5 * (b - a), mid = 0.5 * (a + b);
      for (Index q = 0; q < rule.order(); ++q) {
        const double s = mid + half * rule.points[q];
        quad_.points.push_back(s);
        quad_.weights.push_back(half * rule.weights[q]);
        quad_.cell.push_back(c);
        if (shifted && c > 0) {  // copy the entries of the same Gauss point in interval 0
          const Index g0 = q;
          for (Index e = quad_.offsets[static_cast<std::size_t>(g0)]; e < quad_.offsets[static_cast<std::size_t>(g0 + 1)];
               ++e) {
            const auto k = static_cast<std::size_t>(e);
            quad_.nodes.push_back((quad_.nodes[k] + c) % n);
            quad_.values.push_back(quad_.values[k]);
            if (order >= 1) quad_.d1.push_back(quad_.d1[k]);
            if (order >= 2) quad_.d2.push_back(quad_.d2[k]);
          }
        } else {
          shape(s, order, sh, ws);
          for (Index k = 0; k < sh.size(); ++k) {
            quad_.nodes.push_back(sh.node(k));
            quad_.values.push_back(sh.value(k));
            if (order >= 1) quad_.d1.push_back(sh.gradient(k, 0));
            if (order >= 2) quad_.d2.push_back(sh.hessian(k, 0, 0));
          }
        }
        quad_.offsets.push_back(static_cast<Index>(quad_.nodes.size()));
      }
    }
  }

  bool closed_;
  double length_;
  Eigen::VectorXd params_;
  EfgSnakeOptions options_;
  std::optional<PeriodicMLS<Basis, Weight>> periodic_;
  std::optional<MLSApproximant<Basis, Weight>> open_;
  Quadrature quad_;
  bool shifted_ = false;  // translation-invariant shape functions (see build_quadrature)
};

namespace detail {

/// (K + γ M) U = rhs, optionally with v(0) = a, v(L) = b imposed exactly (Lagrange multipliers
/// eliminated through the Schur complement C A^-1 C^T). `Factorisation` is a sparse Eigen
/// factorisation of A (a template also so that including this header instantiates none).
// Banded (open) or banded plus a corner (closed): natural ordering has little fill and saves
// the AMD analysis on every rebuild.
template <class Factorisation = Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::NaturalOrdering<int>>>
class SnakeSystem {
public:
  using Sparse = Eigen::SparseMatrix<double>;
  void factorise(const Sparse& A, const char* who) {
    solver_.compute(A);
    EFG_REQUIRE(solver_.info() == Eigen::Success, who, ": the ", A.rows(),
                "-unknown snake system K + gamma M is not positive definite (factorisation failed)");
    constrained_ = false;
  }
  /// Rows of C (2 x n) and the targets E (2 x 2: rows are the constraints, columns x and y).
  void constrain(const Eigen::Matrix<double, 2, Eigen::Dynamic>& C, const Eigen::Matrix2d& E, const char* who) {
    C_ = C;
    E_ = E;
    Y_ = solver_.solve(Eigen::MatrixXd(C.transpose()));
    const Eigen::Matrix2d S = C * Y_;
    S_ = S.ldlt();
    const Eigen::Vector2d d = S_.vectorD();
    EFG_REQUIRE(S_.info() == Eigen::Success && d.minCoeff() > 1e-12 * d.maxCoeff(), who,
                ": the end-point constraints are degenerate (both ends coincide in parameter)");
    constrained_ = true;
  }
  /// The nearest values (in the A-norm) that satisfy the constraints; U itself if none.
  void project(Eigen::MatrixX2d& U) const {
    if (constrained_) U -= Y_ * S_.solve(C_ * U - E_);
  }
  Eigen::MatrixX2d solve(const Eigen::MatrixX2d& rhs) const {
    Eigen::MatrixX2d X = solver_.solve(rhs);
    if (constrained_) {
      const Eigen::Matrix2d lambda = S_.solve(C_ * X - E_);
      X -= Y_ * lambda;
    }
    return X;
  }

private:
  Factorisation solver_;
  bool constrained_ = false;
  Eigen::Matrix<double, 2, Eigen::Dynamic> C_;
  Eigen::Matrix2d E_;
  Eigen::MatrixXd Y_;
  Eigen::LDLT<Eigen::Matrix2d> S_;
};

template <class Force>
Eigen::Vector2d force_at(const Force& force, const ImageDomain& domain, const Eigen::Vector2d& p, const char* who) {
  const Eigen::Vector2d q = domain.clamp(p);
  const Eigen::Vector2d f = force(q);
  EFG_REQUIRE(f.allFinite(), who, ": the force at (", q.x(), ", ", q.y(), ") is (", f.x(), ", ", f.y(),
              "), expected finite values");
  return f;
}

/// Largest displacement of contour points normal to the new contour (tangents D): the shape's
/// movement. Sliding along the contour is left out: GVF is not a gradient field, so its tangential
/// part can keep particles circulating along a contour whose shape no longer changes.
inline double normal_movement(const Eigen::MatrixX2d& before, const Eigen::MatrixX2d& after, const Eigen::MatrixX2d& D) {
  double worst = 0;
  for (Index g = 0; g < before.rows(); ++g) {
    const Eigen::Vector2d d = (after.row(g) - before.row(g)).transpose();
    const Eigen::Vector2d t = D.row(g).transpose();
    const double len = t.norm();
    const double normal = len > 0 ? std::abs(t.x() * d.y() - t.y() * d.x()) / len : d.norm();
    worst = std::max(worst, normal);
  }
  return worst;
}

/// Keeps the contour in the image: rows of U (nodal values or points) clamped to the domain.
inline void clamp_rows(Eigen::MatrixX2d& U, const ImageDomain& domain) {
  for (Index i = 0; i < U.rows(); ++i) {
    U(i, 0) = std::clamp(U(i, 0), 0.0, domain.width - 1);
    U(i, 1) = std::clamp(U(i, 1), 0.0, domain.height - 1);
  }
}

inline void check_finite_state(const Eigen::MatrixX2d& U, int iteration, const char* who) {
  EFG_REQUIRE(U.allFinite(), who, ": the contour became non-finite at iteration ", iteration,
              " (numerical breakdown; try a larger gamma)");
}

}  // namespace detail

/// The EFG snake: evolves `initial` (a polyline, one point per column, closed or open as
/// options.ends says) under `force` on `domain`.
/// @tparam Basis a 1D basis (QuadraticBasis<1> by default: C^1 tangents along the contour).
/// @tparam Weight a WeightFunction.
/// @tparam Force see the Force concept in the file comment (FieldForce for a GVF).
/// @param initial the starting polyline in px, inside the domain; at least 3 points (closed) or
///                2 (open), not self-intersecting for a meaningful result.
/// @param force the image force, called at points clamped to the domain.
/// @param domain the image extent (FieldForce::domain()), at least 2 x 2 px.
/// @param options physics, evolution, spacing and stopping (checked: efg::Error when invalid).
/// @param efg_options supports, Gauss points and output sampling.
/// @return the final contour, particles and why the run stopped; a run that stops for any other
///         reason than SnakeStop::converged still returns its last contour.
/// @throws efg::Error for invalid options or input, or when adaptivity would exceed
///         max_particles (a force step too large for gamma).
template <class Basis = QuadraticBasis<1>, class Weight = CubicSpline, class Force>
SnakeResult efg_snake(const Eigen::Matrix2Xd& initial, const Force& force, const ImageDomain& domain,
                      const SnakeOptions& options, const EfgSnakeOptions& efg_options = {}) {
  using Contour = EfgContour<Basis, Weight>;
  static constexpr const char* who = "efg_snake";
  const auto start = std::chrono::steady_clock::now();
  detail::check_options(options, who);
  detail::check_initial(initial, domain, options.ends, who);
  EFG_REQUIRE(std::isfinite(efg_options.dmax) && efg_options.dmax > 1, who, ": dmax = ", efg_options.dmax,
              ", expected a finite value > 1 (supports must overlap)");
  EFG_REQUIRE(efg_options.per_side >= 0, who, ": per_side = ", efg_options.per_side, ", expected >= 0");
  const bool closed = options.ends == ContourEnds::closed;
  const int order = options.beta > 0 ? 2 : 1;  // first-order energies compute no second derivatives
  const Index min_count = Contour::min_particles;

  detail::Polyline poly(initial, closed);
  EFG_REQUIRE(poly.length() > 0, who, ": the initial contour has zero length");
  const Index n = options.initial_particles > 0 ? options.initial_particles
                                                : detail::particle_count(poly.length(), options.spacing, closed, min_count);
  EFG_REQUIRE(n >= min_count, who, ": ", n, " particle(s); the ", Basis::size, "-term basis needs at least ",
              min_count, " particles");
  const Index max_particles = detail::particle_limit(options, domain, n);
  const Eigen::Vector2d end_a = initial.col(0), end_b = initial.col(initial.cols() - 1);

  auto uniform = [&](double L, Index count) {
    Eigen::VectorXd s(count);
    for (Index i = 0; i < count; ++i)
      s[i] = L * static_cast<double>(i) / static_cast<double>(closed ? count : count - 1);
    if (!closed) s[count - 1] = L;
    return s;
  };

  std::optional<Contour> contour;
  Eigen::MatrixX2d U;
  Eigen::VectorXd m;
  detail::SnakeSystem<> system;
  auto rebuild = [&](Eigen::VectorXd params, const detail::Polyline& shape) {
    contour.emplace(std::move(params), shape.length(), closed, order, efg_options);
    U = contour->fit([&](double s) { return shape.at(s); });
    m = contour->lumped_mass();
    EFG_REQUIRE((m.array() > 0).all(), who, ": a particle has a non-positive lumped mass; the supports are too narrow");
    Eigen::SparseMatrix<double> A = contour->stiffness(options);
    for (Index i = 0; i < A.rows(); ++i) A.coeffRef(i, i) += options.gamma * m[i];
    system.factorise(A, who);
    if (options.ends == ContourEnds::fixed) {
      Eigen::Matrix<double, 2, Eigen::Dynamic> C = Eigen::Matrix<double, 2, Eigen::Dynamic>::Zero(2, contour->size());
      for (int e = 0; e < 2; ++e) {
        const auto sh = contour->shape(e == 0 ? 0.0 : contour->length(), 0);
        for (Index k = 0; k < sh.size(); ++k) C(e, sh.node(k)) += sh.value(k);
      }
      Eigen::Matrix2d E;
      E.row(0) = end_a.transpose();
      E.row(1) = end_b.transpose();
      system.constrain(C, E, who);
      system.project(U);  // the fit need not hit the end points exactly
    }
  };
  rebuild(uniform(poly.length(), n), poly);
  const double collapsed_below = detail::collapse_length(options, closed, min_count);
  bool force_was_zero = false;

  SnakeResult result;
  result.method = "efg";
  result.ends = options.ends;
  Eigen::MatrixX2d X = contour->at_gauss(U), X_next, D, T, R;
  for (int it = 1; it <= options.max_iterations; ++it) {
    T.resize(X.rows(), 2);
    for (Index g = 0; g < X.rows(); ++g)
      T.row(g) = detail::force_at(force, domain, X.row(g).transpose(), who).transpose();
    contour->load(T, R);
    R *= options.kappa;
    R.noalias() += options.gamma * (m.asDiagonal() * U);
    U = system.solve(R);
    detail::check_finite_state(U, it, who);
    detail::clamp_rows(U, domain);
    contour->at_gauss(U, X_next, D);
    result.iterations = it;
    result.movement = detail::normal_movement(X, X_next, D);
    X.swap(X_next);
    // Arc length of every interval between particles, by the same Gauss rule.
    Eigen::VectorXd cell_length = Eigen::VectorXd::Zero(contour->cells());
    const auto& quad = contour->quadrature();
    for (Index g = 0; g < D.rows(); ++g)
      cell_length[quad.cell[static_cast<std::size_t>(g)]] += quad.weights[static_cast<std::size_t>(g)] * D.row(g).norm();
    if (detail::step_stops(cell_length.sum(), collapsed_below, T, options.tolerance, result, force_was_zero)) break;
    if (!options.adaptive) continue;
    const bool too_close = cell_length.minCoeff() < options.min_spacing && contour->size() > min_count;
    if (!too_close && cell_length.maxCoeff() <= options.max_spacing) continue;
    // Re-parametrise by arc length along the polyline through the Gauss points (about four
    // points per particle interval, error O(spacing^2 * curvature / 100)), with a fresh count.
    detail::Polyline current(contour->gauss_polyline(U, X), closed);
    if (!(current.length() > 1e-6)) {
      result.stop = SnakeStop::collapsed;
      break;
    }
    const Index fresh = detail::adapted_particle_count(current.length(), options, closed, min_count, max_particles,
                                                       detail::largest_force_step(T, options), it, who);
    Eigen::VectorXd params = uniform(current.length(), fresh);
    rebuild(std::move(params), current);
    X = contour->at_gauss(U);
    ++result.adaptations;
  }
  result.contour = contour->sample(U, efg_options.output_samples);
  if (result.stop == SnakeStop::converged) result.stop = detail::settled_stop(force_was_zero, result.contour, closed, options);
  result.converged = result.stop == SnakeStop::converged;
  result.coefficients = U.transpose();
  result.parameters = contour->parameters();
  result.parameter_length = contour->length();
  result.particles.resize(2, contour->size());
  for (Index i = 0; i < contour->size(); ++i) result.particles.col(i) = contour->point(U, contour->parameters()[i]);
  result.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

/// The classical finite-difference snake (Kass et al.; Xu & Prince's semi-implicit scheme) on
/// the same force, as the baseline.
/// @param initial, force, domain, options as for efg_snake (the FD points are the particles).
/// @return as for efg_snake; coefficients and particles are the FD points.
template <class Force>
SnakeResult fd_snake(const Eigen::Matrix2Xd& initial, const Force& force, const ImageDomain& domain,
                     const SnakeOptions& options) {
  static constexpr const char* who = "fd_snake";
  using Sparse = Eigen::SparseMatrix<double>;
  const auto start = std::chrono::steady_clock::now();
  detail::check_options(options, who);
  detail::check_initial(initial, domain, options.ends, who);
  const bool closed = options.ends == ContourEnds::closed;
  const Index min_count = closed ? 5 : 3;  // the pentadiagonal stencil of a closed contour needs 5 points

  detail::Polyline poly(initial, closed);
  EFG_REQUIRE(poly.length() > 0, who, ": the initial contour has zero length");
  const Index n = options.initial_particles > 0 ? options.initial_particles
                                                : detail::particle_count(poly.length(), options.spacing, closed, min_count);
  EFG_REQUIRE(n >= min_count, who, ": ", n, " point(s); a ", to_string(options.ends), " FD snake needs at least ",
              min_count);
  const Index max_particles = detail::particle_limit(options, domain, n);

  Eigen::MatrixX2d x;  // n x 2
  detail::SnakeSystem<> system;
  double h = 1;
  auto rebuild = [&](const detail::Polyline& shape, Index count) {
    const double L = shape.length();
    h = L / static_cast<double>(closed ? count : count - 1);
    x.resize(count, 2);
    for (Index i = 0; i < count; ++i) x.row(i) = shape.at(h * static_cast<double>(i)).transpose();
    if (!closed) x.row(count - 1) = shape.points.col(shape.points.cols() - 1).transpose();
    // D1: first differences (x_{i+1} - x_i) / h at midpoints, D2: second differences at points.
    std::vector<Eigen::Triplet<double>> t1, t2;
    Eigen::VectorXd a, b;
    const Index rows1 = closed ? count : count - 1, rows2 = closed ? count : count - 2;
    a.resize(rows1);
    b.resize(rows2);
    for (Index r = 0; r < rows1; ++r) {
      t1.emplace_back(r, r, -1.0 / h);
      t1.emplace_back(r, (r + 1) % count, 1.0 / h);
      a[r] = options.alpha * detail::profile_value(options.alpha_profile, (r + 0.5) * h / L, "alpha_profile");
    }
    for (Index r = 0; r < rows2; ++r) {
      const Index c = closed ? r : r + 1;  // centre point
      t2.emplace_back(r, (c - 1 + count) % count, 1.0 / (h * h));
      t2.emplace_back(r, c, -2.0 / (h * h));
      t2.emplace_back(r, (c + 1) % count, 1.0 / (h * h));
      b[r] = options.beta > 0 ? options.beta * detail::profile_value(options.beta_profile, c * h / L, "beta_profile") : 0;
    }
    Sparse D1(rows1, count), D2(rows2, count);
    D1.setFromTriplets(t1.begin(), t1.end());
    D2.setFromTriplets(t2.begin(), t2.end());
    Sparse A = Sparse(D1.transpose() * a.asDiagonal() * D1);
    if (rows2 > 0) A += Sparse(D2.transpose() * b.asDiagonal() * D2);
    for (Index i = 0; i < count; ++i) A.coeffRef(i, i) += options.gamma;
    system.factorise(A, who);
    if (options.ends == ContourEnds::fixed) {
      Eigen::Matrix<double, 2, Eigen::Dynamic> C = Eigen::Matrix<double, 2, Eigen::Dynamic>::Zero(2, count);
      C(0, 0) = 1;
      C(1, count - 1) = 1;
      Eigen::Matrix2d E;
      E.row(0) = initial.col(0).transpose();
      E.row(1) = initial.col(initial.cols() - 1).transpose();
      system.constrain(C, E, who);
    }
  };
  rebuild(poly, n);
  const double collapsed_below = detail::collapse_length(options, closed, min_count);
  bool force_was_zero = false;

  SnakeResult result;
  result.method = "fd";
  result.ends = options.ends;
  for (int it = 1; it <= options.max_iterations; ++it) {
    Eigen::MatrixX2d F(x.rows(), 2);
    for (Index i = 0; i < x.rows(); ++i) F.row(i) = detail::force_at(force, domain, x.row(i).transpose(), who).transpose();
    Eigen::MatrixX2d next = system.solve(options.gamma * x + options.kappa * F);
    detail::check_finite_state(next, it, who);
    detail::clamp_rows(next, domain);
    result.iterations = it;
    Eigen::MatrixX2d tangent(next.rows(), 2);
    const Index count = next.rows();
    for (Index i = 0; i < count; ++i) {
      const Index a = closed ? (i + count - 1) % count : std::max<Index>(i - 1, 0);
      const Index b = closed ? (i + 1) % count : std::min<Index>(i + 1, count - 1);
      tangent.row(i) = next.row(b) - next.row(a);
    }
    result.movement = detail::normal_movement(x, next, tangent);
    x = next;
    double lo = std::numeric_limits<double>::infinity(), hi = 0, length = 0;
    for (Index i = 0; i < (closed ? count : count - 1); ++i) {
      const double d = (x.row((i + 1) % count) - x.row(i)).norm();
      lo = std::min(lo, d);
      hi = std::max(hi, d);
      length += d;
    }
    if (detail::step_stops(length, collapsed_below, F, options.tolerance, result, force_was_zero)) break;
    if (!options.adaptive) continue;
    const bool too_close = lo < options.min_spacing && count > min_count;
    if (!too_close && hi <= options.max_spacing) continue;
    detail::Polyline current(Eigen::Matrix2Xd(x.transpose()), closed);
    if (!(current.length() > 1e-6)) {
      result.stop = SnakeStop::collapsed;
      break;
    }
    const Index fresh = detail::adapted_particle_count(current.length(), options, closed, min_count, max_particles,
                                                       detail::largest_force_step(F, options), it, who);
    rebuild(current, fresh);
    ++result.adaptations;
  }
  result.contour = x.transpose();
  if (result.stop == SnakeStop::converged) result.stop = detail::settled_stop(force_was_zero, result.contour, closed, options);
  result.converged = result.stop == SnakeStop::converged;
  result.particles = result.contour;
  result.coefficients = result.contour;
  const Index count = x.rows();
  result.parameters.resize(count);
  for (Index i = 0; i < count; ++i) result.parameters[i] = h * static_cast<double>(i);
  result.parameter_length = closed ? h * static_cast<double>(count) : h * static_cast<double>(count - 1);
  result.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace efg::apps
