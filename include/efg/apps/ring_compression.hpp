#pragma once
/// @file
/// The Fig. 1 experiment of Liu & Shi (ICCV 2003) in a form with an exact answer: a thick ring
/// a_0 <= |x - c| <= b_0 whose inner radius is driven down by `compression` a_0 in `increments`
/// equal steps, the outer surface free. Each increment is a small-strain linear problem on the
/// current body, inner radial displacement delta = -compression a_0 / increments; its exact
/// solution is LameRing of the current radii. The body is then moved by the computed
/// displacement, and the next increment is solved on the moved body.
///
/// Methods:
/// ~~~
///   efg_refined  EFG (problem layer, Nitsche) on the current ring, the nodes re-seeded at the
///                target spacing every increment (grid_nodes of the current domain): the cloud
///                keeps its spacing as the ring shrinks.
///   efg_moved    EFG on the first cloud, its nodes moved by u^h every increment (no refinement).
///   fem_initial  P1 FEM on the ring_mesh of the initial ring, its nodes moved by u_h every
///                increment (no remeshing).
///   fem_remeshed P1 FEM remeshed every increment: a new ring_mesh at the spacing between the
///                moved boundaries of the previous mesh (r(theta) interpolated linearly in theta
///                between its boundary nodes); the FEM counterpart of efg_refined, to tell
///                refinement from the method.
/// ~~~
/// The boundaries of the EFG bodies are polygons (`boundary_vertices` per circle at the start)
/// whose vertices are moved by u^h; the FEM body is its mesh.
///
/// Error of an increment: the radial strain eps_rr = n^T eps n (n = (x - c) / |x - c|) against
/// LameRing(a, b, delta) where a and b are the mean radii of the body's current inner and outer
/// boundary points (so each method is compared with the Lamé solution of the body as it is). It
/// is sampled on the same kind of polar Gauss rule for every method: in r, 3-point Gauss on
/// intervals about one spacing long between a and b; in theta, equally spaced points about half
/// a spacing apart at the outer radius; weights r dr dtheta. Reported: the relative L2 error
/// sqrt(int (e_h - e)^2 / int e^2) and the largest |e_h - e| over the points. FEM is evaluated by
/// locating the triangle holding each point (the nearest one for a point just outside the
/// polygonal body).
///
/// The harder case (squeeze > 0): the exact field of an increment is the Lamé field of the exact
/// sequence of radii (lame_radii) plus a uniform pure strain s (x - c_x, -(y - c_y)),
/// s = -squeeze / increments; both solve Navier's equations without body force on any body, so
/// imposing this field on the inner boundary and its traction on the outer one makes it the
/// exact solution on the current (no longer circular) body. The body becomes an oval, the initial mesh and the moved cloud are
/// sheared with it. Its error is sampled on each method's own rule (EFG: the model's domain
/// quadrature; FEM: 3 interior points per triangle), the polar rule no longer fitting the body; no map.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

#include "efg/fem/elasticity.hpp"
#include "efg/fem/mesh.hpp"
#include "efg/fem/p1.hpp"
#include "efg/fem/problems.hpp"
#include "efg/integration/gauss.hpp"
#include "efg/post/exact_solutions.hpp"
#include "efg/post/fields.hpp"
#include "efg/problem/elasticity.hpp"

namespace efg::apps {

enum class RingMethod { efg_refined, efg_moved, fem_initial, fem_remeshed };
inline const char* to_string(RingMethod m) {
  switch (m) {
    case RingMethod::efg_refined: return "efg_refined";
    case RingMethod::efg_moved: return "efg_moved";
    case RingMethod::fem_initial: return "fem_initial";
    case RingMethod::fem_remeshed: return "fem_remeshed";
  }
  return "?";
}

struct RingCompressionOptions {
  double a = 30, b = 60;              ///< initial inner and outer radii
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double E = 1e3, nu = 0.3;
  bool plane_strain = true;
  double compression = 0.5;           ///< the inner radius ends at (1 - compression) a
  int increments = 10;
  double spacing = 3;                 ///< EFG node spacing; FEM element size at the start
  CutCellRule cut_cells = CutCellRule::clip;        ///< EFG background cells the boundary cuts
  /// EFG inner displacement. Nitsche by default: with the problem layer's default penalty the
  /// eps_rr error at increment 1 (spacing 3) is 7.3 % against 1.3 % by Nitsche, the difference
  /// lying along the inner boundary.
  EssentialMethod essential = EssentialMethod::nitsche;
  double penalty_factor = default_penalty_factor;  ///< Penalty::relative factor (essential = penalty)
  int boundary_vertices = 0;          ///< per circle of the EFG polygons (0: 2 pi a_0 / (spacing / 2), at least 32)
  int map_radial = 16, map_angular = 120;  ///< the strain-map grid of the last increment (0: none; none with squeeze)
  /// The harder case: > 0 adds to every increment the uniform pure strain s (x - c_x, -(y - c_y)),
  /// s = -squeeze / increments, so the ring is squeezed into an oval (see the file comment).
  double squeeze = 0;
};

/// One increment of one method: the body it was solved on and the error there.
struct RingIncrement {
  int increment = 0;     ///< 1 .. increments
  double a = 0, b = 0;   ///< mean inner and outer radii of the body solved on
  Index nodes = 0;
  double rel_l2_err_rr = 0, max_err_rr = 0;
  double max_abs_rr = 0; ///< max |eps_rr| of the Lamé solution over the points (the scale of max_err_rr)
  double seconds = 0;    ///< set-up, assembly and solve of the increment (not the error measurement)
};

/// eps_rr on the map grid of the last increment: point (i_r, i_t) of the body solved on.
struct RingMapSample {
  int ir = 0, it = 0;
  Eigen::Vector2d x;
  double exact = 0, computed = 0;
};

struct RingCompressionResult {
  RingMethod method = RingMethod::efg_refined;
  std::vector<RingIncrement> increments;
  std::vector<RingMapSample> map;
};

/// The radii a_k, b_k (k = 0 .. increments) of the exact sequence: each increment moves the
/// inner radius by delta and the outer by the Lamé u_r(b) of the current ring.
/// @param o the experiment (a, b, compression, increments, material).
/// @return increments + 1 pairs (a_k, b_k), px, starting with (a, b).
inline std::vector<Eigen::Vector2d> lame_radii(const RingCompressionOptions& o) {
  std::vector<Eigen::Vector2d> radii{{o.a, o.b}};
  const double delta = -o.compression * o.a / o.increments;
  for (int k = 0; k < o.increments; ++k) {
    LameRing ring{radii.back().x(), radii.back().y(), o.centre, o.E, o.nu, delta, o.plane_strain};
    radii.emplace_back(radii.back().x() + delta, radii.back().y() + ring.radial_displacement(ring.b));
  }
  return radii;
}

namespace detail {

inline void check_ring_options(const RingCompressionOptions& o) {
  EFG_REQUIRE(std::isfinite(o.a) && std::isfinite(o.b) && o.a > 0 && o.b > o.a, "compress_ring: radii a = ", o.a,
              ", b = ", o.b, ", expected finite values with 0 < a < b");
  EFG_REQUIRE(std::isfinite(o.compression) && o.compression > 0 && o.compression < 0.9,
              "compress_ring: compression = ", o.compression, ", expected 0 < compression < 0.9");
  EFG_REQUIRE(o.increments >= 1 && o.increments <= 1000, "compress_ring: increments = ", o.increments,
              ", expected 1 .. 1000");
  EFG_REQUIRE(std::isfinite(o.spacing) && o.spacing > 0 && o.spacing < o.b - o.a, "compress_ring: spacing = ",
              o.spacing, ", expected 0 < spacing < b - a = ", o.b - o.a);
  EFG_REQUIRE(o.boundary_vertices == 0 || o.boundary_vertices >= 8, "compress_ring: boundary_vertices = ",
              o.boundary_vertices, ", expected 0 (automatic) or >= 8");
  EFG_REQUIRE(std::isfinite(o.squeeze) && o.squeeze >= 0 && o.squeeze < 0.5, "compress_ring: squeeze = ", o.squeeze,
              ", expected 0 <= squeeze < 0.5");
  EFG_REQUIRE(o.map_radial >= 0 && o.map_angular >= 0 && (o.map_radial == 0) == (o.map_angular == 0),
              "compress_ring: map grid ", o.map_radial, " x ", o.map_angular, ", expected both 0 or both > 0");
}

inline Eigen::Matrix2Xd circle_points(const Eigen::Vector2d& c, double r, Index n) {
  Eigen::Matrix2Xd p(2, n);
  for (Index k = 0; k < n; ++k) {
    const double t = 2 * pi * static_cast<double>(k) / static_cast<double>(n);
    p.col(k) = c + r * Eigen::Vector2d(std::cos(t), std::sin(t));
  }
  return p;
}

inline double mean_radius(const Eigen::Matrix2Xd& p, const Eigen::Vector2d& c) {
  return (p.colwise() - c).colwise().norm().mean();
}

inline double radial_component(const Eigen::Vector3d& eps, const Eigen::Vector2d& x, const Eigen::Vector2d& c) {
  const Eigen::Vector2d n = (x - c).normalized();
  return eps(0) * n.x() * n.x() + eps(1) * n.y() * n.y() + eps(2) * n.x() * n.y();
}

/// The exact solution of one increment (file comment): LameRing plus the pure strain s.
struct IncrementExact {
  LameRing ring;
  double s = 0;
  Eigen::Matrix3d D;

  Eigen::Vector2d displacement(const Eigen::Vector2d& x) const {
    return ring.displacement(x) + s * Eigen::Vector2d(x.x() - ring.c.x(), ring.c.y() - x.y());
  }
  Eigen::Vector3d strain(const Eigen::Vector2d& x) const { return ring.strain(x) + Eigen::Vector3d(s, -s, 0); }
  double radial_strain(const Eigen::Vector2d& x) const { return radial_component(strain(x), x, ring.c); }
  Eigen::Vector2d traction(const Eigen::Vector2d& x, const Eigen::Vector2d& n) const {
    return efg::detail::voigt_traction(D * strain(x), n);
  }
  /// The inner boundary's displacement: delta n (the stated problem) without squeeze, else the field.
  Eigen::Vector2d inner_value(const Eigen::Vector2d& x) const {
    return s == 0 ? Eigen::Vector2d(ring.delta * (x - ring.c).normalized()) : displacement(x);
  }
};

// Of increment k on a body of mean radii a, b; with squeeze, the Lamé part is that of the exact
// sequence of radii (lame_radii), the same for every method: any constants give an exact field,
// and mean radii of points depend on how the points are spread round an oval.
inline IncrementExact increment_exact(const RingCompressionOptions& o, int k, double a, double b) {
  if (o.squeeze > 0) {
    const Eigen::Vector2d r = lame_radii(o)[static_cast<std::size_t>(k - 1)];
    a = r.x();
    b = r.y();
  }
  const LameRing ring{a, b, o.centre, o.E, o.nu, -o.compression * o.a / o.increments, o.plane_strain};
  return {ring, -o.squeeze / o.increments, fem::material_of(ring).D()};
}

/// Weighted sample points of the error.
struct SampleRule {
  Eigen::Matrix2Xd points;
  Eigen::VectorXd weights;
};
/// The polar Gauss rule of the file comment on a <= r <= b.
inline SampleRule polar_rule(const Eigen::Vector2d& c, double a, double b, double spacing) {
  const int nr = std::max(4, static_cast<int>(std::lround((b - a) / spacing)));
  const int nt = std::max(16, static_cast<int>(std::lround(2 * pi * b / (spacing / 2))));
  const GaussRule1D g = gauss_legendre(3);
  SampleRule rule;
  rule.points.resize(2, 3 * nr * nt);
  rule.weights.resize(3 * nr * nt);
  Index q = 0;
  const double dr = (b - a) / nr, dt = 2 * pi / nt;
  for (int i = 0; i < nr; ++i)
    for (Index g_i = 0; g_i < g.points.size(); ++g_i) {
      const double r = a + dr * (i + 0.5 * (g.points[g_i] + 1));
      for (int j = 0; j < nt; ++j) {
        const double t = dt * (j + 0.5);
        rule.points.col(q) = c + r * Eigen::Vector2d(std::cos(t), std::sin(t));
        rule.weights(q++) = 0.5 * g.weights[g_i] * dr * dt * r;
      }
    }
  return rule;
}

/// The map grid: map_radial x map_angular points, radii at cell centres between a and b.
inline Eigen::Matrix2Xd map_points(const RingCompressionOptions& o, double a, double b) {
  Eigen::Matrix2Xd p(2, o.map_radial * o.map_angular);
  for (int i = 0; i < o.map_radial; ++i)
    for (int j = 0; j < o.map_angular; ++j) {
      const double r = a + (b - a) * (i + 0.5) / o.map_radial, t = 2 * pi * j / o.map_angular;
      p.col(i * o.map_angular + j) = o.centre + r * Eigen::Vector2d(std::cos(t), std::sin(t));
    }
  return p;
}

/// 3 interior points per triangle (barycentric (2/3, 1/6, 1/6) and its permutations, exact for
/// quadratics), weights area / 3; point q lies in element q / 3.
inline SampleRule triangle_rule(const fem::Mesh<fem::P1>& mesh) {
  SampleRule rule;
  rule.points.resize(2, 3 * mesh.num_elements());
  rule.weights.resize(3 * mesh.num_elements());
  for (Index e = 0; e < mesh.num_elements(); ++e) {
    const auto X = mesh.element_nodes(e);
    const double area = 0.5 * std::abs((X(0, 1) - X(0, 0)) * (X(1, 2) - X(1, 0)) - (X(0, 2) - X(0, 0)) * (X(1, 1) - X(1, 0)));
    for (int k = 0; k < 3; ++k) {
      rule.points.col(3 * e + k) = (4 * X.col(k) + X.col((k + 1) % 3) + X.col((k + 2) % 3)) / 6;
      rule.weights(3 * e + k) = area / 3;
    }
  }
  return rule;
}

/// eps (Voigt) of the P1 solution at each point: the triangle holding it, or the one nearest
/// to holding it (largest smallest barycentric coordinate) for a point just outside.
inline std::vector<Eigen::Vector3d> fem_strains_at(const fem::Mesh<fem::P1>& mesh, const Eigen::VectorXd& u,
                                                   const Eigen::Matrix2Xd& points) {
  const Index ne = mesh.num_elements();
  std::vector<Eigen::Matrix2d> inverse(static_cast<std::size_t>(ne));
  std::vector<Eigen::Vector3d> strain(static_cast<std::size_t>(ne));
  for (Index e = 0; e < ne; ++e) {
    const auto X = mesh.element_nodes(e);
    Eigen::Matrix2d J;
    J << X.col(1) - X.col(0), X.col(2) - X.col(0);
    inverse[static_cast<std::size_t>(e)] = J.inverse();
    strain[static_cast<std::size_t>(e)] = fem::strain_at(mesh, u, e, Eigen::Vector2d(1.0 / 3, 1.0 / 3));
  }
  std::vector<Eigen::Vector3d> out(static_cast<std::size_t>(points.cols()));
  for (Index p = 0; p < points.cols(); ++p) {
    double best = -std::numeric_limits<double>::infinity();
    Index at = 0;
    for (Index e = 0; e < ne && best < 0; ++e) {
      const Eigen::Vector2d xi = inverse[static_cast<std::size_t>(e)] * (points.col(p) - mesh.nodes.col(mesh.elements(0, e)));
      const double smallest = std::min({xi.x(), xi.y(), 1 - xi.x() - xi.y()});
      if (smallest > best) {
        best = smallest;
        at = e;
      }
    }
    out[static_cast<std::size_t>(p)] = strain[static_cast<std::size_t>(at)];
  }
  return out;
}

// Errors of eps_rr at the polar rule of the body (a, b) against LameRing(a, b, delta).
inline void measure_increment(RingIncrement& row, const IncrementExact& ring, const SampleRule& rule,
                              const std::function<Eigen::Vector3d(Index)>& strain_of) {
  double err2 = 0, ref2 = 0;
  for (Index q = 0; q < rule.points.cols(); ++q) {
    const Eigen::Vector2d x = rule.points.col(q);
    const double exact = ring.radial_strain(x);
    const double e = radial_component(strain_of(q), x, ring.ring.c) - exact;
    err2 += rule.weights(q) * e * e;
    ref2 += rule.weights(q) * exact * exact;
    row.max_err_rr = std::max(row.max_err_rr, std::abs(e));
    row.max_abs_rr = std::max(row.max_abs_rr, std::abs(exact));
  }
  row.rel_l2_err_rr = std::sqrt(err2 / ref2);
}

inline void record_map(RingCompressionResult& out, const RingCompressionOptions& o, const IncrementExact& ring,
                       const Eigen::Matrix2Xd& points, const std::function<Eigen::Vector3d(Index)>& strain_of) {
  for (Index p = 0; p < points.cols(); ++p) {
    const Eigen::Vector2d x = points.col(p);
    out.map.push_back({static_cast<int>(p / o.map_angular), static_cast<int>(p % o.map_angular), x,
                       ring.radial_strain(x), radial_component(strain_of(p), x, ring.ring.c)});
  }
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The nodes of the sides tagged `tag`, in order around the loop (a closed polygon).
inline Eigen::Matrix2Xd boundary_loop(const fem::Mesh<fem::P1>& mesh, int tag) {
  const auto& sides = mesh.boundary(tag);
  std::vector<Index> next(static_cast<std::size_t>(mesh.num_nodes()), -1);
  for (Index s = 0; s < sides.cols(); ++s) next[static_cast<std::size_t>(sides(0, s))] = sides(1, s);
  Eigen::Matrix2Xd loop(2, sides.cols());
  Index node = sides(0, 0);
  for (Index k = 0; k < sides.cols(); ++k, node = next[static_cast<std::size_t>(node)]) {
    EFG_ASSERT(node >= 0);
    loop.col(k) = mesh.nodes.col(node);
  }
  return loop;
}

// r(theta) through the points of a loop star-shaped about c, linear in theta between them: on a
// near-circle it keeps the arcs, where the chords of the polygon (ring_mesh's polygon overload)
// would cut into the body at every remeshing.
inline std::function<double(double)> polar_interpolant(const Eigen::Matrix2Xd& loop, const Eigen::Vector2d& c) {
  std::vector<std::pair<double, double>> polar;
  for (Index k = 0; k < loop.cols(); ++k) {
    const Eigen::Vector2d d = loop.col(k) - c;
    const double t = std::atan2(d.y(), d.x());
    polar.emplace_back(t < 0 ? t + 2 * pi : t, d.norm());
  }
  std::sort(polar.begin(), polar.end());
  return [polar](double t) {
    t = std::fmod(t, 2 * pi);
    if (t < 0) t += 2 * pi;
    const auto after = std::lower_bound(polar.begin(), polar.end(), std::make_pair(t, -1.0));
    const auto& hi = after == polar.end() ? polar.front() : *after;
    const auto& lo = after == polar.begin() ? polar.back() : *(after - 1);
    double t_lo = lo.first, t_hi = hi.first;
    if (t_lo > t) t_lo -= 2 * pi;  // wrapped around 0
    if (t_hi < t) t_hi += 2 * pi;
    const double s = t_hi > t_lo ? (t - t_lo) / (t_hi - t_lo) : 0.0;
    return (1 - s) * lo.second + s * hi.second;
  };
}

// A ring mesh of about the spacing on mean radii a < b: n_radial x n_angular cells.
inline Eigen::Matrix<Index, 2, 1> ring_cells(const RingCompressionOptions& o, double a, double b) {
  return {std::max<Index>(1, std::lround((b - a) / o.spacing)), std::max<Index>(8, std::lround(pi * (a + b) / o.spacing))};
}

// The two runs are templates over Number = double only, to defer instantiation (EFG_DEFERRED_DOUBLE).
template <typename Number = double>
RingCompressionResult compress_ring_fem(const RingCompressionOptions& o, bool remesh) {
  EFG_DEFERRED_DOUBLE(Number);
  RingCompressionResult out;
  out.method = remesh ? RingMethod::fem_remeshed : RingMethod::fem_initial;
  const Eigen::Matrix<Index, 2, 1> cells = ring_cells(o, o.a, o.b);
  fem::Mesh<fem::P1> mesh = fem::ring_mesh<fem::P1>([&](double) { return o.a; }, [&](double) { return o.b; }, o.centre,
                                                    cells(0), cells(1));
  for (int k = 1; k <= o.increments; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    if (remesh && k > 1) {
      const Eigen::Matrix2Xd inner = boundary_loop(mesh, boundary_tag::inner), outer = boundary_loop(mesh, boundary_tag::outer);
      const Eigen::Matrix<Index, 2, 1> now = ring_cells(o, mean_radius(inner, o.centre), mean_radius(outer, o.centre));
      mesh = fem::ring_mesh<fem::P1>(polar_interpolant(inner, o.centre), polar_interpolant(outer, o.centre), o.centre,
                                     now(0), now(1));
    }
    RingIncrement row;
    row.increment = k;
    row.a = mean_radius(boundary_loop(mesh, boundary_tag::inner), o.centre);
    row.b = mean_radius(boundary_loop(mesh, boundary_tag::outer), o.centre);
    row.nodes = mesh.num_nodes();
    const IncrementExact exact = increment_exact(o, k, row.a, row.b);
    fem::ElasticityProblem problem;
    problem.displacements.push_back({boundary_tag::inner, [exact](const Eigen::Vector2d& x) { return exact.inner_value(x); }});
    if (o.squeeze > 0) problem.tractions.push_back({boundary_tag::outer, [exact](const Eigen::Vector2d& x, const Eigen::Vector2d& n) {
                                                      return exact.traction(x, n);
                                                    }});
    const fem::FemSolution s = fem::solve(mesh, fem::material_of(exact.ring), problem);
    row.seconds = seconds_since(t0);
    const SampleRule rule = o.squeeze > 0 ? triangle_rule(mesh) : polar_rule(o.centre, row.a, row.b, o.spacing);
    std::vector<Eigen::Vector3d> strains;  // at the points: of their own element, or located
    if (o.squeeze > 0)
      for (Index q = 0; q < rule.points.cols(); ++q) strains.push_back(fem::strain_at(mesh, s.u, q / 3, Eigen::Vector2d(1.0 / 3, 1.0 / 3)));
    else
      strains = fem_strains_at(mesh, s.u, rule.points);
    measure_increment(row, exact, rule, [&](Index q) { return strains[static_cast<std::size_t>(q)]; });
    if (k == o.increments && o.map_radial > 0 && o.squeeze == 0) {
      const Eigen::Matrix2Xd points = map_points(o, row.a, row.b);
      const std::vector<Eigen::Vector3d> at = fem_strains_at(mesh, s.u, points);
      record_map(out, o, exact, points, [&](Index p) { return at[static_cast<std::size_t>(p)]; });
    }
    out.increments.push_back(row);
    mesh.nodes += Eigen::Map<const Eigen::Matrix2Xd>(s.u.data(), 2, mesh.num_nodes());
  }
  return out;
}

template <typename Number = double>
RingCompressionResult compress_ring_efg(const RingCompressionOptions& o, bool refine) {
  EFG_DEFERRED_DOUBLE(Number);
  RingCompressionResult out;
  out.method = refine ? RingMethod::efg_refined : RingMethod::efg_moved;
  const Index vertices =
      o.boundary_vertices > 0 ? o.boundary_vertices : std::max<Index>(32, std::lround(2 * pi * o.a / (o.spacing / 2)));
  Eigen::Matrix2Xd inner = circle_points(o.centre, o.a, vertices), outer = circle_points(o.centre, o.b, vertices);
  Eigen::Matrix2Xd nodes;  // the moved cloud (refine = false)
  const Elasticity2D material =
      o.plane_strain ? Elasticity2D(PlaneStrain{o.E, o.nu}) : Elasticity2D(PlaneStress{o.E, o.nu});
  for (int k = 1; k <= o.increments; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    RingIncrement row;
    row.increment = k;
    row.a = mean_radius(inner, o.centre);
    row.b = mean_radius(outer, o.centre);
    const IncrementExact exact = increment_exact(o, k, row.a, row.b);
    ElasticityProblem p(Domain2D(ClosedPolyline(outer, boundary_tag::outer), {ClosedPolyline(inner, boundary_tag::inner)}),
                        material);
    p.spacing = o.spacing;
    p.cells.cut_cells = o.cut_cells;
    p.essential = o.essential;
    p.penalty = Penalty::relative(o.penalty_factor);
    if (!refine && nodes.cols() > 0) p.nodes = nodes;
    p.displacements.push_back({boundary_tag::inner, [exact](const Eigen::Vector2d& x) { return exact.inner_value(x); }});
    if (o.squeeze > 0)
      p.tractions.push_back(
          {boundary_tag::outer, [exact](const Eigen::Vector2d& x, const Eigen::Vector2d& n) { return exact.traction(x, n); }});
    ElasticityModel<LinearBasis<2>> model(std::move(p));
    const ElasticitySolution s = model.solve();
    EFG_REQUIRE(s.solved, "compress_ring (", to_string(out.method), ", increment ", k, "): ", s.factor.message);
    row.seconds = seconds_since(t0);
    row.nodes = model.nodes().cols();
    const ElasticField<ElasticityModel<LinearBasis<2>>::MLS> field(model.approximant(), material, s.U);
    const SampleRule rule = o.squeeze > 0 ? SampleRule{model.assembler().domain().points, model.assembler().domain().weights}
                                          : polar_rule(o.centre, row.a, row.b, o.spacing);
    const std::vector<FieldSample> samples = field.samples(rule.points);
    measure_increment(row, exact, rule, [&](Index q) { return samples[static_cast<std::size_t>(q)].strain; });
    if (k == o.increments && o.map_radial > 0 && o.squeeze == 0) {
      const Eigen::Matrix2Xd points = map_points(o, row.a, row.b);
      const std::vector<FieldSample> at = field.samples(points);
      record_map(out, o, exact, points, [&](Index q) { return at[static_cast<std::size_t>(q)].strain; });
    }
    out.increments.push_back(row);
    auto move = [&](Eigen::Matrix2Xd& x) {
      const std::vector<FieldSample> u = field.samples(x);
      for (Index i = 0; i < x.cols(); ++i) x.col(i) += u[static_cast<std::size_t>(i)].displacement;
    };
    move(inner);
    move(outer);
    if (!refine) {
      nodes = model.nodes();
      move(nodes);
    }
  }
  return out;
}

}  // namespace detail

/// Runs the experiment of the file comment with one method. Throws efg::Error for bad options
/// or a failed solve.
/// @param method EFG (refined or not) or FEM (initial mesh or remeshed).
/// @param options the experiment.
/// @return per-increment errors against the Lamé sequence and the eps_rr map of the last one
///         (empty when options.map_radial is 0).
/// @tparam Number double only: a template just to defer instantiation (EFG_DEFERRED_DOUBLE).
template <typename Number = double>
RingCompressionResult compress_ring(RingMethod method, const RingCompressionOptions& options) {
  detail::check_ring_options(options);
  if (method == RingMethod::fem_initial || method == RingMethod::fem_remeshed)
    return detail::compress_ring_fem<Number>(options, method == RingMethod::fem_remeshed);
  return detail::compress_ring_efg<Number>(options, method == RingMethod::efg_refined);
}

}  // namespace efg::apps
