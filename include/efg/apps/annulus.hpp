#pragma once
/// @file
/// The elastic annulus (Liu & Shi, ICCV 2003, §3.1.2, eq. 29, Fig. 4): a 2D elastic solid filling
/// the region between an inner and an outer closed contour segments both boundaries of a ring
/// (the myocardium of a short-axis slice) at once. Needs the vision component (through snake.hpp).
///
/// Model. The body is the ring between the current outer polygon (tag boundary_tag::outer) and
/// inner polygon (tag boundary_tag::inner), stated as an efg::ElasticityProblem (plane stress, E
/// and nu regularise the motion: E / gamma is the length, in px, over which the wall's motion is
/// smoothed). Eq. 29, K U = eta F, is evolved as an updated-Lagrangian iteration
/// ~~~
///     (K(x^k) + gamma M_G(x^k)) dU = F(x^k),   F_I = int_G phi_I kappa f(x) dG,
/// ~~~
/// K the stiffness of the current cloud, M_G = int_G phi phi^T dG the boundary viscosity (the
/// penalty matrix of a zero displacement, so a free body is regular), f the image force of each
/// boundary (eta is folded into kappa). The boundary particles and the nodes move by the MLS
/// displacement u(x) = sum phi_J(x) dU_J. K + gamma M_G is assembled and factorised again, and
/// the shape functions rebuilt, once a node has moved more than rebuild_after * spacing since
/// the last rebuild (or was refined); between rebuilds a step is a re-sampling of F where the
/// boundary now lies and one back-substitution. K only shapes the path: a converged state has
/// F(x) = gamma M_G dU -> 0 whichever K was used. A boundary alone would move by at most
/// kappa / gamma px per step. Stops when no particle moves more than `tolerance` px normal to its
/// contour.
///
/// Inner and outer boundary told apart by edge polarity. Between the two edges of a ring the GVF
/// of the edge map points both ways, so a shared field would let a boundary settle on the other
/// boundary's edge. annulus_forces splits the edge map by the sign of the smoothed image gradient
/// along the radial direction r = (x - c) / |x - c| (c: a point inside the inner contour, by
/// default its centroid): for a wall brighter than its surroundings the inner edge has
/// grad I . r > 0 and the outer edge grad I . r < 0. Each part weighted by |cos| of that angle
/// gets its own GVF; the inner boundary follows only the inner field and the outer only the outer
/// one (Polarity::darker_wall swaps them). A single field given to segment_annulus drives both
/// boundaries; then each initial contour must lie nearer its own edge. The split assumes the
/// ring is star-shaped about c (true of the left ventricle).
///
/// Node refinement. In the deformed configuration the particle spacing along each contour is
/// compared with the target spacing h, and the distance of every pair of nodes that were
/// neighbours (< 1.5 h) when the cloud was seeded with its distance then; when any gap leaves
/// [refine_below h, refine_above h], any pair is stretched or compressed out of
/// [refine_below, refine_above], or a node has left the body, the particles are re-spaced by arc
/// length and the interior nodes re-seeded at h (grid_nodes of the current ring). The updated-Lagrangian
/// iteration carries no state from step to step except the geometry, so nothing else needs
/// transferring. refine = false keeps the initial nodes and particles (moved by u).
///
/// FEM baseline. segment_annulus_fem runs the same model on a P1 mesh of the initial ring
/// (fem::ring_mesh), nodes moved by u and never remeshed: the seed's Fig. 4 comparison.

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "efg/apps/snake.hpp"
#include "efg/fem/elasticity.hpp"
#include "efg/post/fields.hpp"
#include "efg/problem/elasticity.hpp"
#include "efg/vision/gvf.hpp"
#include "efg/vision/metrics.hpp"

namespace efg::apps {

/// The image force of each boundary, one vector per pixel (x = column, y = row).
struct AnnulusForces {
  vision::VectorField inner, outer;  ///< the field each boundary follows (equal when one field drives both)
};

/// Whether the wall is brighter or darker than the cavity and the outside: decides which edge is inner.
enum class Polarity { brighter_wall, darker_wall };

/// How annulus_forces turns an image into the two boundaries' forces.
struct AnnulusForceOptions {
  double sigma = 1.5;                    ///< Gaussian smoothing of the edge map, px
  vision::GVFOptions gvf{};              ///< mu etc. of both GVF solves
  Polarity polarity = Polarity::brighter_wall;  ///< brighter_wall: inner edge where grad I . r > 0
  double saturation = 0.2;               ///< f = v / sqrt(|v|^2 + (s max|v|)^2): unit far away, linear at the edge
};

/// The model, its discretisation and the stop rule of segment_annulus (and segment_annulus_fem).
struct AnnulusOptions {
  double E = 2.0, nu = 0.3;  ///< plane-stress regulariser (px units)
  double gamma = 1.0;        ///< boundary viscosity (> 0)
  double kappa = 0.5;        ///< image-force weight (eta of eq. 29), px per step at unit force and gamma = 1
  double spacing = 3.0;      ///< target node and particle spacing, px
  double dmax = 2.0;         ///< support scaling of eq. 14
  int gauss_order = 2;       ///< Gauss points per cell and direction
  bool refine = true;        ///< re-space particles and re-seed nodes when the spacing indicator says so
  double refine_below = 0.6, refine_above = 1.5;  ///< the indicator's band, in units of `spacing`
  /// K + gamma M_G (and the shape functions) are rebuilt on the moved cloud once a node has moved
  /// more than rebuild_after * spacing since the last rebuild, or after a refinement; in between,
  /// a step reuses the factorisation and only re-samples the forces where the boundary now lies.
  /// 0: rebuild every step (the plain updated-Lagrangian iteration).
  double rebuild_after = 0.5;
  /// steps before the run stops with AnnulusStop::max_iterations (its last state is returned)
  int max_iterations = 400;
  double tolerance = 0.02;   ///< converged when no particle moves more than this (px) normal to its contour
  Index image_rows = 0, image_cols = 0;  ///< the image the contours refer to (0: the force field's size)
};

/// Why a run stopped: settled, out of steps, a step would make the boundaries cross, or a step
/// would invert an element.
enum class AnnulusStop { converged, max_iterations, crossing, inverted };  ///< inverted: an element (FEM only)
/// @param s the stop to name.
/// @return its enumerator's name.
inline const char* to_string(AnnulusStop s) {
  switch (s) {
    case AnnulusStop::converged: return "converged";
    case AnnulusStop::max_iterations: return "max_iterations";
    case AnnulusStop::crossing: return "crossing";
    case AnnulusStop::inverted: return "inverted";
  }
  return "unknown";
}

/// Wall time per phase, seconds.
struct AnnulusTimes {
  double forces = 0;    ///< edge map and GVF (the image overload only)
  double setup = 0;     ///< clouds, supports, quadrature
  double assembly = 0;  ///< K, M_G, F
  double solve = 0;     ///< factorisations and back-substitutions
  double update = 0;    ///< moving, checks, refinement
  double total = 0;     ///< the whole call
};

/// What segment_annulus and segment_annulus_fem return.
struct AnnulusResult {
  vision::Contour inner, outer;  ///< final boundary particles (closed polygons, same orientation as the input)
  Eigen::Matrix2Xd nodes;        ///< the final node cloud
  int iterations = 0;            ///< steps taken
  int refinements = 0;           ///< how often the cloud was re-seeded
  int rebuilds = 0;              ///< how often K was assembled and factorised (the first step included)
  AnnulusStop stop = AnnulusStop::max_iterations;  ///< why the run stopped
  double movement = 0;           ///< largest normal particle movement of the last step, px
  AnnulusTimes times;            ///< wall time per phase
  /// @param rows, cols the image size in pixels.
  /// @return the wall: pixels whose centre lies between the contours.
  vision::Mask mask(Index rows, Index cols) const { return vision::rasterize({outer, inner}, rows, cols); }
};

/// Dice of the wall, and mean / Hausdorff distance of each boundary to its truth.
struct AnnulusMetrics {
  double dice = 0, mcd_inner = 0, mcd_outer = 0, hausdorff_inner = 0, hausdorff_outer = 0;  ///< distances in px
  /// @return the larger of the two boundaries' Hausdorff distances, px.
  double hausdorff() const { return std::max(hausdorff_inner, hausdorff_outer); }
};

/// @param r a result.
/// @param inner_truth, outer_truth the true boundaries (closed polygons, px).
/// @param mask_truth the true wall; its size is the image's.
/// @return Dice of r.mask() against mask_truth, and the contour distances.
inline AnnulusMetrics annulus_metrics(const AnnulusResult& r, const vision::Contour& inner_truth,
                                      const vision::Contour& outer_truth, const vision::Mask& mask_truth) {
  AnnulusMetrics m;
  m.dice = vision::dice(r.mask(mask_truth.rows(), mask_truth.cols()), mask_truth);
  m.mcd_inner = vision::mean_contour_distance(r.inner, inner_truth);
  m.mcd_outer = vision::mean_contour_distance(r.outer, outer_truth);
  m.hausdorff_inner = vision::hausdorff_distance(r.inner, inner_truth);
  m.hausdorff_outer = vision::hausdorff_distance(r.outer, outer_truth);
  return m;
}

namespace detail {

inline Eigen::Vector2d centroid(const vision::Contour& c) {
  Eigen::Vector2d s = Eigen::Vector2d::Zero();
  for (const auto& p : c) s += p;
  return s / static_cast<double>(c.size());
}

inline vision::VectorField saturated(const vision::VectorField& v, double saturation) {
  const Eigen::ArrayXXd norm2 = v.u.square() + v.v.square();
  const double c = saturation * std::sqrt(norm2.maxCoeff());
  if (!(c > 0)) return v;
  const Eigen::ArrayXXd scale = (norm2 + c * c).rsqrt();
  return {v.u * scale, v.v * scale};
}

}  // namespace detail

/// The polarity-split forces of `image` (see the file comment), radial directions about `centre`.
/// @param image grey levels, any range (the edge map is normalised to [0, 1]).
/// @param centre a finite point inside the inner contour (px) about which the ring is star-shaped.
/// @param options smoothing, GVF, polarity and 0 < saturation <= 1.
/// @return one GVF per boundary, saturated.
/// @tparam Number double only: a template just to defer instantiation (EFG_DEFERRED_DOUBLE).
template <typename Number = double>
AnnulusForces annulus_forces(const Eigen::ArrayXXd& image, const Eigen::Vector2d& centre,
                             const AnnulusForceOptions& options = {}) {
  EFG_DEFERRED_DOUBLE(Number);
  EFG_REQUIRE(centre.allFinite(), "annulus_forces: centre (", centre.x(), ", ", centre.y(), ") is not finite");
  EFG_REQUIRE(std::isfinite(options.saturation) && options.saturation > 0 && options.saturation <= 1,
              "annulus_forces: saturation = ", options.saturation, ", expected 0 < saturation <= 1");
  const Eigen::ArrayXXd f = vision::edge_map(image, options.sigma);  // validates image and sigma
  const vision::VectorField g = vision::gradient(vision::detail::gaussian_blur(image, options.sigma));
  Eigen::ArrayXXd inner_part(f.rows(), f.cols()), outer_part(f.rows(), f.cols());
  const double sign = options.polarity == Polarity::brighter_wall ? 1.0 : -1.0;
  for (Index c = 0; c < f.cols(); ++c)
    for (Index r = 0; r < f.rows(); ++r) {
      Eigen::Vector2d radial(static_cast<double>(c) - centre.x(), static_cast<double>(r) - centre.y());
      const Eigen::Vector2d grad(g.u(r, c), g.v(r, c));
      const double lengths = radial.norm() * grad.norm();
      const double cosine = lengths > 0 ? sign * radial.dot(grad) / lengths : 0.0;
      inner_part(r, c) = f(r, c) * std::max(cosine, 0.0);
      outer_part(r, c) = f(r, c) * std::max(-cosine, 0.0);
    }
  return {detail::saturated(vision::gradient_vector_flow(inner_part, options.gvf).field, options.saturation),
          detail::saturated(vision::gradient_vector_flow(outer_part, options.gvf).field, options.saturation)};
}

namespace detail {

inline double signed_area(const vision::Contour& c) {
  double a = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector2d& p = c[i];
    const Eigen::Vector2d& q = c[(i + 1) % c.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return a / 2;
}

// First pair of segments (i of a, j of b) that meet; a == b: non-adjacent segments only.
inline bool first_crossing(const vision::Contour& a, const vision::Contour& b, bool same, std::size_t& i_out,
                           std::size_t& j_out) {
  const std::size_t n = a.size(), m = b.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d &p = a[i], &q = a[(i + 1) % n];
    const Eigen::AlignedBox2d box(p.cwiseMin(q), p.cwiseMax(q));
    for (std::size_t j = same ? i + 2 : 0; j < m; ++j) {
      if (same && i == 0 && j == m - 1) continue;  // the closing segment touches the first
      const Eigen::Vector2d &r = b[j], &s = b[(j + 1) % m];
      if (!box.intersects(Eigen::AlignedBox2d(r.cwiseMin(s), r.cwiseMax(s)))) continue;
      if (efg::detail::segments_intersect(p, q, r, s)) {
        i_out = i;
        j_out = j;
        return true;
      }
    }
  }
  return false;
}

inline bool inside_polygon(const Eigen::Vector2d& x, const vision::Contour& c) {
  bool inside = false;
  for (std::size_t i = 0, n = c.size(); i < n; ++i) {
    const Eigen::Vector2d &a = c[i], &b = c[(i + 1) % n];
    if ((a.y() > x.y()) != (b.y() > x.y()) && x.x() < a.x() + (x.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y()))
      inside = !inside;
  }
  return inside;
}

// Whether a step left the ring invalid: the boundaries cross each other or themselves, or the
// inner one has jumped out of the outer one whole.
inline bool any_crossing(const vision::Contour (&c)[2]) {
  std::size_t i = 0, j = 0;
  return first_crossing(c[0], c[1], false, i, j) || first_crossing(c[0], c[0], true, i, j) ||
         first_crossing(c[1], c[1], true, i, j) || !inside_polygon(c[0].front(), c[1]);
}

inline void check_contour(const vision::Contour& c, const char* name, const Eigen::Vector2d& extent) {
  EFG_REQUIRE(c.size() >= 3, "segment_annulus: ", name, " contour has ", c.size(), " points, expected at least 3");
  for (std::size_t i = 0; i < c.size(); ++i) {
    EFG_REQUIRE(c[i].allFinite(), "segment_annulus: ", name, " contour point ", i, " is not finite");
    EFG_REQUIRE(c[i].x() >= 0 && c[i].y() >= 0 && c[i].x() <= extent.x() && c[i].y() <= extent.y(),
                "segment_annulus: ", name, " contour point ", i, " (", c[i].x(), ", ", c[i].y(),
                ") lies outside the force field [0, ", extent.x(), "] x [0, ", extent.y(), "]");
  }
  std::size_t i = 0, j = 0;
  EFG_REQUIRE(!first_crossing(c, c, true, i, j), "segment_annulus: ", name, " contour crosses itself (segments ", i,
              " and ", j, ")");
}

// Particles at equal arc length, as close to `spacing` apart as a whole number allows.
inline vision::Contour respace(const vision::Contour& c, double spacing) {
  const Polyline line(to_matrix(c), true);
  const auto n = std::max<Index>(3, static_cast<Index>(std::lround(line.length() / spacing)));
  vision::Contour out(static_cast<std::size_t>(n));
  for (Index k = 0; k < n; ++k) out[static_cast<std::size_t>(k)] = line.at(line.length() * static_cast<double>(k) / static_cast<double>(n));
  return out;
}

inline bool spacing_out_of_band(const vision::Contour& c, double low, double high) {
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double gap = (c[(i + 1) % c.size()] - c[i]).norm();
    if (gap < low || gap > high) return true;
  }
  return false;
}

inline ClosedPolyline polyline_of(const vision::Contour& c, int tag) { return {to_matrix(c), tag}; }

// Largest movement of particles normal to their (new) contour.
inline double normal_movement(const vision::Contour& before, const vision::Contour& after) {
  double m = 0;
  for (std::size_t i = 0, n = after.size(); i < n; ++i) {
    const Eigen::Vector2d t = after[(i + 1) % n] - after[(i + n - 1) % n];
    const Eigen::Vector2d normal = Eigen::Vector2d(t.y(), -t.x()).normalized();
    m = std::max(m, std::abs(normal.dot(after[i] - before[i])));
  }
  return m;
}

inline void check_options(const AnnulusOptions& o) {
  EFG_REQUIRE(std::isfinite(o.E) && o.E > 0, "segment_annulus: E = ", o.E, ", expected a finite value > 0");
  EFG_REQUIRE(std::isfinite(o.nu) && o.nu >= 0 && o.nu < 0.5, "segment_annulus: nu = ", o.nu, ", expected 0 <= nu < 0.5");
  EFG_REQUIRE(std::isfinite(o.gamma) && o.gamma > 0, "segment_annulus: gamma = ", o.gamma, ", expected a finite value > 0");
  EFG_REQUIRE(std::isfinite(o.kappa) && o.kappa > 0, "segment_annulus: kappa = ", o.kappa, ", expected a finite value > 0");
  EFG_REQUIRE(std::isfinite(o.spacing) && o.spacing > 0, "segment_annulus: spacing = ", o.spacing,
              ", expected a finite value > 0");
  EFG_REQUIRE(o.gauss_order >= 1 && o.gauss_order <= 16, "segment_annulus: gauss_order = ", o.gauss_order, ", expected 1..16");
  EFG_REQUIRE(o.refine_below > 0 && o.refine_below < 1 && o.refine_above > 1 && std::isfinite(o.refine_above),
              "segment_annulus: refinement band [", o.refine_below, ", ", o.refine_above, "], expected 0 < below < 1 < above");
  EFG_REQUIRE(std::isfinite(o.rebuild_after) && o.rebuild_after >= 0, "segment_annulus: rebuild_after = ",
              o.rebuild_after, ", expected a finite value >= 0");
  EFG_REQUIRE(o.max_iterations >= 1, "segment_annulus: max_iterations = ", o.max_iterations, ", expected >= 1");
  EFG_REQUIRE(std::isfinite(o.tolerance) && o.tolerance > 0, "segment_annulus: tolerance = ", o.tolerance,
              ", expected a finite value > 0");
  EFG_REQUIRE(o.image_rows >= 0 && o.image_cols >= 0, "segment_annulus: image size ", o.image_rows, " x ", o.image_cols,
              ", expected >= 0");
}

// The checks both discretisations make; returns the force field's extent (cols - 1, rows - 1).
inline Eigen::Vector2d check_input(const AnnulusForces& forces, const vision::Contour& inner, const vision::Contour& outer,
                                   const AnnulusOptions& options, const char* who) {
  check_options(options);
  for (const vision::VectorField* f : {&forces.inner, &forces.outer})
    EFG_REQUIRE(f->u.size() > 0 && f->u.rows() == f->v.rows() && f->u.cols() == f->v.cols(),
                who, ": force components ", f->u.rows(), " x ", f->u.cols(), " and ", f->v.rows(), " x ",
                f->v.cols(), ", expected two non-empty arrays of the same size");
  EFG_REQUIRE(forces.inner.rows() == forces.outer.rows() && forces.inner.cols() == forces.outer.cols(),
              who, ": inner force field ", forces.inner.rows(), " x ", forces.inner.cols(),
              " and outer one ", forces.outer.rows(), " x ", forces.outer.cols(), " differ in size");
  const Index rows = forces.inner.rows(), cols = forces.inner.cols();
  EFG_REQUIRE(options.image_rows <= rows && options.image_cols <= cols, who, ": force field ", rows, " x ",
              cols, " is smaller than the image ", options.image_rows, " x ", options.image_cols);
  const Eigen::Vector2d extent(static_cast<double>(cols - 1), static_cast<double>(rows - 1));
  check_contour(inner, "inner", extent);
  check_contour(outer, "outer", extent);
  const double area_inner = signed_area(inner), area_outer = signed_area(outer);
  EFG_REQUIRE(area_inner != 0 && area_outer != 0 && (area_inner > 0) == (area_outer > 0),
              who, ": contours of mixed orientation (signed areas inner ", area_inner, ", outer ", area_outer,
              "), expected both counter-clockwise or both clockwise");
  std::size_t si = 0, so = 0;
  EFG_REQUIRE(!first_crossing(inner, outer, false, si, so), who, ": the inner contour (segment ", si,
              ") crosses the outer one (segment ", so, ")");
  EFG_REQUIRE(inside_polygon(inner.front(), outer) && std::abs(area_inner) < std::abs(area_outer),
              who, ": the inner contour lies outside the outer one (inner point 0 at (", inner.front().x(), ", ",
              inner.front().y(), "))");
  return extent;
}

}  // namespace detail

/// Evolves the ring between `inner` and `outer` (closed polylines, same orientation, inner
/// inside outer, not crossing) under `forces` (see the file comment). Throws efg::Error for bad
/// input; a step that would make the boundaries cross ends the run (stop = crossing, the last
/// valid state returned).
/// @tparam Basis, Weight of the EFG model, as for ElasticityModel.
/// @param forces one field per boundary, of the image's size.
/// @param inner, outer closed polygons in px, at least 3 points each.
/// @param options model, discretisation and stop rule.
/// @return the final boundaries, nodes, why the run stopped, and timings.
template <class Basis = LinearBasis<2>, class Weight = CubicSpline>
AnnulusResult segment_annulus(const AnnulusForces& forces, const vision::Contour& inner, const vision::Contour& outer,
                              const AnnulusOptions& options = {}) {
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  auto since = [](clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); };
  const Eigen::Vector2d extent = detail::check_input(forces, inner, outer, options, "segment_annulus");
  const vision::VectorField* fields[2] = {&forces.inner, &forces.outer};

  AnnulusResult result;
  vision::Contour particles[2] = {detail::respace(inner, options.spacing), detail::respace(outer, options.spacing)};
  const Index minimum = 2 * Basis::size;
  for (int b = 0; b < 2; ++b)
    EFG_REQUIRE(static_cast<Index>(particles[b].size()) >= minimum, "segment_annulus: the ", b == 0 ? "inner" : "outer",
                " contour gives ", particles[b].size(), " particles at spacing ", options.spacing,
                " px; the basis needs at least ", minimum, " per boundary (reduce the spacing)");
  const Elasticity2D material{PlaneStress{options.E, options.nu}};
  auto ring = [&] {
    return Domain2D(detail::polyline_of(particles[1], boundary_tag::outer), {detail::polyline_of(particles[0], boundary_tag::inner)});
  };
  // Nodes: the particles of both boundaries, then the interior points of the grid at `spacing`.
  auto seed_nodes = [&](const Domain2D& body) {
    const Eigen::Matrix2Xd grid = grid_nodes(body, options.spacing);
    std::vector<Eigen::Vector2d> all(particles[0].begin(), particles[0].end());
    all.insert(all.end(), particles[1].begin(), particles[1].end());
    for (Index I = 0; I < grid.cols(); ++I)
      if (body.locate(grid.col(I)) == PointLocation::inside) all.emplace_back(grid.col(I));
    Eigen::Matrix2Xd out(2, static_cast<Index>(all.size()));
    for (std::size_t k = 0; k < all.size(); ++k) out.col(static_cast<Index>(k)) = all[k];
    return out;
  };
  Eigen::Matrix2Xd nodes = seed_nodes(ring());
  // The interior indicator: pairs of nodes that were neighbours (closer than 1.5 spacing) when
  // the cloud was seeded, with their distance then; a pair stretched or compressed out of the
  // band means the local spacing has left it.
  std::vector<std::pair<Index, Index>> pairs;
  std::vector<double> seeded_distance;
  auto record_neighbours = [&] {
    pairs.clear();
    seeded_distance.clear();
    const double reach = 1.5 * options.spacing;
    for (Index I = 0; I < nodes.cols(); ++I)
      for (Index J = I + 1; J < nodes.cols(); ++J) {
        const double d = (nodes.col(I) - nodes.col(J)).norm();
        if (d < reach && d > 0) {
          pairs.emplace_back(I, J);
          seeded_distance.push_back(d);
        }
      }
  };
  if (options.refine) record_neighbours();
  auto clamp = [&](Eigen::Vector2d p) { return Eigen::Vector2d(p.cwiseMax(0.0).cwiseMin(extent)); };

  // The reference state of the last rebuild: its model and factorisation, the shape functions
  // at its nodes and boundary Gauss points, and the nodal displacement U accumulated since.
  using Model = ElasticityModel<Basis, Weight>;
  using Table = typename Model::MLS::Table;
  const int tags[2] = {boundary_tag::inner, boundary_tag::outer};
  std::unique_ptr<Model> model;
  SparseSPDSolver solver;
  Eigen::Matrix2Xd reference_nodes;
  Table at_nodes, at_boundary[2];
  WeightedPoints2D boundary[2];
  Eigen::VectorXd U;
  auto displaced = [&](const Table& t, Index p) {
    Eigen::Vector2d u = Eigen::Vector2d::Zero();
    for (Index e = t.begin(p); e < t.end(p); ++e) u += t.value(e) * U.template segment<2>(2 * t.node(e));
    return u;
  };
  bool rebuild = true;

  for (result.iterations = 0; result.iterations < options.max_iterations;) {
    auto t0 = clock::now();
    Eigen::VectorXd dU;
    if (rebuild) {
      ElasticityProblem problem(ring(), material);
      problem.spacing = options.spacing;
      problem.nodes = nodes;
      problem.support.dmax = options.dmax;
      problem.cells.gauss_order = options.gauss_order;
      problem.boundary_gauss = 2;
      problem.essential = EssentialMethod::penalty;
      problem.penalty = Penalty::absolute(options.gamma);
      for (int b = 0; b < 2; ++b) {
        const vision::VectorField* field = fields[b];
        problem.tractions.push_back({tags[b], [field, &options](const Eigen::Vector2d& x, const Eigen::Vector2d&) {
                                       return Eigen::Vector2d(options.kappa * vision::sample(*field, x));
                                     }});
        problem.displacements.push_back({tags[b], zero_displacement()});
      }
      model = std::make_unique<Model>(std::move(problem));
      const ElasticitySolution step = model->solve_with(solver);
      EFG_REQUIRE(step.solved, "segment_annulus: iteration ", result.iterations, ": the step's system is singular (",
                  step.factor.message, ")");
      result.times.setup += model->times().setup;
      result.times.assembly += model->times().assembly;
      result.times.solve += model->times().solve;
      t0 = clock::now();
      reference_nodes = nodes;
      at_nodes = model->approximant().evaluate_batch(nodes, 0);
      for (int b = 0; b < 2; ++b) {
        boundary[b] = model->boundary_points(tags[b]);
        at_boundary[b] = model->approximant().evaluate_batch(boundary[b].points, 0);
      }
      U = step.U;
      ++result.rebuilds;
      rebuild = false;
      result.times.setup += since(t0);
    } else {
      // F(x^k) at the boundary Gauss points carried to their current place; the same
      // factorised K + gamma M_G of the reference cloud.
      Eigen::VectorXd F = Eigen::VectorXd::Zero(U.size());
      for (int b = 0; b < 2; ++b)
        for (Index q = 0; q < boundary[b].points.cols(); ++q) {
          const Eigen::Vector2d x = clamp(boundary[b].points.col(q) + displaced(at_boundary[b], q));
          const Eigen::Vector2d f = boundary[b].weights[q] * options.kappa * vision::sample(*fields[b], x);
          for (Index e = at_boundary[b].begin(q); e < at_boundary[b].end(q); ++e)
            F.template segment<2>(2 * at_boundary[b].node(e)) += at_boundary[b].value(e) * f;
        }
      const auto t1 = clock::now();
      result.times.assembly += std::chrono::duration<double>(t1 - t0).count();
      U += solver.solve(F);
      t0 = clock::now();
      result.times.solve += std::chrono::duration<double>(t0 - t1).count();
    }

    vision::Contour moved[2];
    Eigen::Matrix2Xd moved_nodes(2, reference_nodes.cols());
    double largest = 0;  // displacement since the rebuild
    for (Index I = 0; I < reference_nodes.cols(); ++I) {
      const Eigen::Vector2d u = displaced(at_nodes, I);
      largest = std::max(largest, u.norm());
      moved_nodes.col(I) = clamp(reference_nodes.col(I) + u);
    }
    {  // the boundary nodes are the particles
      Index I = 0;
      for (int b = 0; b < 2; ++b) {
        moved[b] = particles[b];
        for (auto& p : moved[b]) p = moved_nodes.col(I++);
      }
    }
    ++result.iterations;
    if (detail::any_crossing(moved)) {
      result.stop = AnnulusStop::crossing;
      result.times.update += since(t0);
      break;
    }
    result.movement = std::max(detail::normal_movement(particles[0], moved[0]), detail::normal_movement(particles[1], moved[1]));
    const Index boundary_count = static_cast<Index>(particles[0].size() + particles[1].size());
    particles[0] = std::move(moved[0]);
    particles[1] = std::move(moved[1]);
    nodes = moved_nodes;
    rebuild = largest > options.rebuild_after * options.spacing;
    if (options.refine) {
      const double low = options.refine_below * options.spacing, high = options.refine_above * options.spacing;
      bool reseed = false;
      vision::Contour respaced[2] = {particles[0], particles[1]};
      for (auto& c : respaced)
        if (detail::spacing_out_of_band(c, low, high)) {
          c = detail::respace(c, options.spacing);
          reseed = true;
        }
      // Re-spacing a folded stretch can make it cross itself (measured: the tagged phantom at
      // SNR 5, noise seed 2): that ends the run like a crossing step, with the last valid contours.
      if (reseed && detail::any_crossing(respaced)) {
        result.stop = AnnulusStop::crossing;
        result.times.update += since(t0);
        break;
      }
      particles[0] = std::move(respaced[0]);
      particles[1] = std::move(respaced[1]);
      const Domain2D body = ring();
      for (Index I = boundary_count; I < nodes.cols() && !reseed; ++I)
        reseed = body.locate(nodes.col(I)) != PointLocation::inside;
      for (std::size_t k = 0; k < pairs.size() && !reseed; ++k) {
        const double stretch = (nodes.col(pairs[k].first) - nodes.col(pairs[k].second)).norm() / seeded_distance[k];
        reseed = stretch < options.refine_below || stretch > options.refine_above;
      }
      if (reseed) {
        nodes = seed_nodes(body);
        record_neighbours();
        ++result.refinements;
        rebuild = true;
      }
    }  // without refinement: the first cloud, moved (interior nodes that left the body still cover it)
    result.times.update += since(t0);
    if (result.movement <= options.tolerance) {
      result.stop = AnnulusStop::converged;
      break;
    }
  }
  result.inner = particles[0];
  result.outer = particles[1];
  result.nodes = nodes;
  result.times.total = since(t_start);
  return result;
}

/// Both boundaries driven by one field (e.g. a GVF the caller computed); see the file comment.
/// @param force drives both boundaries: each initial contour must lie nearer its own edge.
/// @param inner, outer, options as for segment_annulus(forces, ...).
/// @return as for segment_annulus(forces, ...).
template <class Basis = LinearBasis<2>, class Weight = CubicSpline>
AnnulusResult segment_annulus(const vision::VectorField& force, const vision::Contour& inner, const vision::Contour& outer,
                              const AnnulusOptions& options = {}) {
  return segment_annulus<Basis, Weight>(AnnulusForces{force, force}, inner, outer, options);
}

namespace detail {

// The image overloads: forces from `image`, the image size as default, `run` on the forces.
template <class Run>
AnnulusResult from_image(const Eigen::ArrayXXd& image, const vision::Contour& inner, const AnnulusOptions& options,
                         const AnnulusForceOptions& force_options, const char* who, Run run) {
  EFG_REQUIRE(!inner.empty(), who, ": inner contour has 0 points, expected at least 3");
  const auto t0 = std::chrono::steady_clock::now();
  const AnnulusForces forces = annulus_forces(image, centroid(inner), force_options);
  const double forces_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  AnnulusOptions o = options;
  if (o.image_rows == 0 && o.image_cols == 0) {
    o.image_rows = image.rows();
    o.image_cols = image.cols();
  }
  AnnulusResult r = run(forces, o);
  r.times.forces = forces_s;
  r.times.total += forces_s;
  return r;
}

}  // namespace detail

/// From the image: polarity-split GVF forces about the inner contour's centroid, then the model.
/// @param image grey levels; its size is the default options.image_rows / image_cols.
/// @param inner, outer, options as for segment_annulus(forces, ...).
/// @param force_options how the forces are made (annulus_forces).
/// @return as for segment_annulus(forces, ...), with times.forces filled in.
template <class Basis = LinearBasis<2>, class Weight = CubicSpline>
AnnulusResult segment_annulus(const Eigen::ArrayXXd& image, const vision::Contour& inner, const vision::Contour& outer,
                              const AnnulusOptions& options = {}, const AnnulusForceOptions& force_options = {}) {
  return detail::from_image(image, inner, options, force_options, "segment_annulus",
                            [&](const AnnulusForces& forces, const AnnulusOptions& o) {
                              return segment_annulus<Basis, Weight>(forces, inner, outer, o);
                            });
}

/// The FEM baseline (the seed's Fig. 4 comparison): the same forces, material, viscosity, step
/// and stop rule on a P1 mesh of the initial ring, whose nodes move by u and which is never
/// remeshed (options.refine and dmax do not apply). The mesh is fem::ring_mesh about the inner
/// contour's centroid (both contours must be star-shaped about it) with n_angular = outer
/// perimeter / spacing and n_radial = mean wall thickness / spacing; K + gamma M_G is
/// re-assembled on the moved mesh under the same rebuild rule. A step that would invert an
/// element ends the run (stop = inverted, the last valid state returned). result.nodes are the
/// mesh nodes; result.inner / outer its boundary nodes.
/// @param forces, inner, outer, options as for segment_annulus(forces, ...).
/// @return as for segment_annulus; refinements stays 0.
/// @tparam Number double only: a template just to defer instantiation (EFG_DEFERRED_DOUBLE).
template <typename Number = double>
AnnulusResult segment_annulus_fem(const AnnulusForces& forces, const vision::Contour& inner,
                                  const vision::Contour& outer, const AnnulusOptions& options = {}) {
  EFG_DEFERRED_DOUBLE(Number);
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  auto since = [](clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); };
  const Eigen::Vector2d extent = detail::check_input(forces, inner, outer, options, "segment_annulus_fem");
  const vision::VectorField* fields[2] = {&forces.inner, &forces.outer};
  auto clamp = [&](Eigen::Vector2d p) { return Eigen::Vector2d(p.cwiseMax(0.0).cwiseMin(extent)); };
  AnnulusResult result;

  auto t0 = clock::now();
  const auto [n_radial, n_angular] = fem::ring_cells(to_matrix(inner), to_matrix(outer), options.spacing);
  fem::Mesh<fem::P1> mesh =
      fem::ring_mesh<fem::P1>(to_matrix(inner), to_matrix(outer), detail::centroid(inner), n_radial, n_angular);
  const int tags[2] = {boundary_tag::inner, boundary_tag::outer};
  // Boundary chains in the input's orientation (the mesh's inner sides run clockwise, the outer
  // ones counter-clockwise: body on the left).
  std::vector<Index> chain[2];
  const bool counter_clockwise = detail::signed_area(inner) > 0;
  for (int b = 0; b < 2; ++b) {
    const auto& sides = mesh.boundary(tags[b]);
    for (Index k = 0; k < sides.cols(); ++k) chain[b].push_back(sides(0, k));
    if ((b == 1) != counter_clockwise) std::reverse(chain[b].begin(), chain[b].end());
  }
  auto contour_of = [&](const Eigen::Matrix2Xd& x, int b) {
    vision::Contour c;
    for (Index I : chain[b]) c.emplace_back(x.col(I));
    return c;
  };
  const Elasticity2D material{PlaneStress{options.E, options.nu}};
  const fem::QuadratureRule line = fem::line_rule(2);
  result.times.setup += since(t0);

  SparseSPDSolver solver;
  Eigen::Matrix2Xd reference;  // the mesh nodes at the last rebuild
  Eigen::VectorXd U;           // displacement since then, 2 per node
  bool rebuild = true;
  for (result.iterations = 0; result.iterations < options.max_iterations;) {
    t0 = clock::now();
    if (rebuild) {
      fem::ElasticityProblem problem;
      problem.boundary_points = 2;
      for (int b = 0; b < 2; ++b) {
        const vision::VectorField* field = fields[b];
        problem.tractions.push_back({tags[b], [field, &options](const Eigen::Vector2d& x, const Eigen::Vector2d&) {
                                       return Eigen::Vector2d(options.kappa * vision::sample(*field, x));
                                     }});
        problem.supports.push_back({tags[b], options.gamma});
      }
      const fem::FemSystem system = fem::assemble(mesh, material, problem);  // no DOF prescribed: rows = DOFs
      const auto t1 = clock::now();
      result.times.assembly += std::chrono::duration<double>(t1 - t0).count();
      solver.compute(system.K);
      EFG_REQUIRE(solver.info() == Eigen::Success, "segment_annulus_fem: iteration ", result.iterations,
                  ": the step's system is not SPD (", solver.report().message, ")");
      U = solver.solve(system.f);
      reference = mesh.nodes;
      ++result.rebuilds;
      rebuild = false;
      t0 = clock::now();
      result.times.solve += std::chrono::duration<double>(t0 - t1).count();
    } else {  // F where the boundary now lies, on the reference sides; the same factorisation
      Eigen::VectorXd F = Eigen::VectorXd::Zero(U.size());
      for (int b = 0; b < 2; ++b) {
        const auto& sides = mesh.boundary(tags[b]);
        for (Index k = 0; k < sides.cols(); ++k) {
          const Index A = sides(0, k), B = sides(1, k);
          const double length = (reference.col(B) - reference.col(A)).norm() / 2;  // ds / dxi
          for (Index q = 0; q < line.size(); ++q) {
            const double na = (1 - line.points(0, q)) / 2, nb = 1 - na;
            const Eigen::Vector2d x = clamp(na * mesh.nodes.col(A) + nb * mesh.nodes.col(B));
            const Eigen::Vector2d f = line.weights[q] * length * options.kappa * vision::sample(*fields[b], x);
            F.segment<2>(2 * A) += na * f;
            F.segment<2>(2 * B) += nb * f;
          }
        }
      }
      const auto t1 = clock::now();
      result.times.assembly += std::chrono::duration<double>(t1 - t0).count();
      U += solver.solve(F);
      t0 = clock::now();
      result.times.solve += std::chrono::duration<double>(t0 - t1).count();
    }

    Eigen::Matrix2Xd moved(2, reference.cols());
    double largest = 0;
    for (Index I = 0; I < moved.cols(); ++I) {
      largest = std::max(largest, U.segment<2>(2 * I).norm());
      moved.col(I) = clamp(reference.col(I) + U.segment<2>(2 * I));
    }
    ++result.iterations;
    bool inverted = false;
    for (Index e = 0; e < mesh.num_elements() && !inverted; ++e) {
      const Eigen::Vector2d a = moved.col(mesh.elements(0, e)), b = moved.col(mesh.elements(1, e)),
                            c = moved.col(mesh.elements(2, e));
      inverted = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x() <= 0;
    }
    const vision::Contour before[2] = {contour_of(mesh.nodes, 0), contour_of(mesh.nodes, 1)};
    const vision::Contour after[2] = {contour_of(moved, 0), contour_of(moved, 1)};
    if (inverted || detail::any_crossing(after)) {
      result.stop = inverted ? AnnulusStop::inverted : AnnulusStop::crossing;
      result.times.update += since(t0);
      break;
    }
    result.movement = std::max(detail::normal_movement(before[0], after[0]), detail::normal_movement(before[1], after[1]));
    mesh.nodes = moved;
    rebuild = largest > options.rebuild_after * options.spacing;
    result.times.update += since(t0);
    if (result.movement <= options.tolerance) {
      result.stop = AnnulusStop::converged;
      break;
    }
  }
  result.inner = contour_of(mesh.nodes, 0);
  result.outer = contour_of(mesh.nodes, 1);
  result.nodes = mesh.nodes;
  result.times.total = since(t_start);
  return result;
}

/// The FEM baseline with one field driving both boundaries.
/// @param force, inner, outer, options as for segment_annulus(force, ...).
/// @return as for segment_annulus_fem(forces, ...).
/// @tparam Number double only (EFG_DEFERRED_DOUBLE).
template <typename Number = double>
AnnulusResult segment_annulus_fem(const vision::VectorField& force, const vision::Contour& inner,
                                  const vision::Contour& outer, const AnnulusOptions& options = {}) {
  return segment_annulus_fem<Number>(AnnulusForces{force, force}, inner, outer, options);
}

/// The FEM baseline from the image: the same polarity-split forces as segment_annulus(image, ...).
/// @param image, inner, outer, options, force_options as for segment_annulus(image, ...).
/// @return as for segment_annulus_fem(forces, ...).
/// @tparam Number double only (EFG_DEFERRED_DOUBLE).
template <typename Number = double>
AnnulusResult segment_annulus_fem(const Eigen::ArrayXXd& image, const vision::Contour& inner,
                                  const vision::Contour& outer, const AnnulusOptions& options = {},
                                  const AnnulusForceOptions& force_options = {}) {
  return detail::from_image(image, inner, options, force_options, "segment_annulus_fem",
                            [&](const AnnulusForces& forces, const AnnulusOptions& o) {
                              return segment_annulus_fem<Number>(forces, inner, outer, o);
                            });
}

}  // namespace efg::apps
