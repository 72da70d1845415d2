#pragma once
/// @file
/// Node clouds for a Domain2D: regular grid, jittered grid, graded (denser near a point or a
/// curve) and boundary nodes. Each returns a 2 x n matrix, one column per node, without
/// duplicates; every node lies inside the closed domain. Users may of course pass their own
/// nodes to the MLS and cell classes instead.
///
/// Common layout: the boundary carries its own nodes (boundary_nodes), placed along each loop
/// by arc length with the loop's corners (tag changes, turns sharper than 30 degrees) always
/// included; interior nodes closer than half the local spacing to the boundary are dropped so
/// no interior node crowds a boundary node.
///
/// Randomness is explicit: a 64-bit seed drives a SplitMix64 generator, so a cloud depends on
/// its arguments only (and is the same on every platform).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/geometry/domain.hpp"

namespace efg {

/// Local node spacing h(x) > 0 (used by the variable-spacing generators).
using SpacingFunction = std::function<double(const Eigen::Vector2d&)>;
/// A distance d(x) >= 0 to some feature (a point, a curve).
using DistanceFunction = std::function<double(const Eigen::Vector2d&)>;

namespace detail {

/// SplitMix64: tiny, seedable, portable. uniform() is in [0, 1) with 53 random bits.
struct SplitMix64 {
  std::uint64_t state;
  explicit SplitMix64(std::uint64_t seed) : state(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double symmetric() { return 2 * uniform() - 1; }  ///< in [-1, 1)
};

inline double checked_spacing(const SpacingFunction& spacing, const Eigen::Vector2d& x, const char* who) {
  const double h = spacing(x);
  EFG_REQUIRE(std::isfinite(h) && h > 0, who, ": spacing function gives ", h, " at (", x.x(), ", ", x.y(),
              "), expected a finite positive spacing");
  return h;
}

inline Eigen::Matrix2Xd to_matrix(const std::vector<Eigen::Vector2d>& points) {
  Eigen::Matrix2Xd m(2, static_cast<Index>(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i) m.col(static_cast<Index>(i)) = points[i];
  return m;
}

/// For each point, whether a boundary segment is closer than threshold[i]. A bucket grid of the
/// points (bucket size = the largest threshold) limits each segment to the buckets near it.
inline std::vector<bool> near_boundary(const Domain2D& domain, const std::vector<Eigen::Vector2d>& points,
                                       const std::vector<double>& threshold) {
  std::vector<bool> near(points.size(), false);
  if (points.empty()) return near;
  const double reach = *std::max_element(threshold.begin(), threshold.end());
  if (!(reach > 0)) return near;
  const Eigen::AlignedBox2d box = domain.bounding_box();
  const Eigen::Vector2d origin = box.min() - Eigen::Vector2d::Constant(reach);
  const Eigen::Vector2d extent = box.sizes() + Eigen::Vector2d::Constant(2 * reach);
  // Buckets no smaller than `reach`, and not more than ~4 per point.
  const double cap = std::sqrt(extent.x() * extent.y() / (4.0 * static_cast<double>(points.size()) + 1));
  const double bucket = std::max(reach, cap);
  const int bx = std::max(1, static_cast<int>(std::ceil(extent.x() / bucket)));
  const int by = std::max(1, static_cast<int>(std::ceil(extent.y() / bucket)));
  auto cx = [&](double x) {
    return static_cast<int>(std::clamp(std::floor((x - origin.x()) / bucket), 0.0, bx - 1.0));
  };
  auto cy = [&](double y) {
    return static_cast<int>(std::clamp(std::floor((y - origin.y()) / bucket), 0.0, by - 1.0));
  };
  std::vector<std::vector<Index>> buckets(static_cast<std::size_t>(bx) * static_cast<std::size_t>(by));
  for (std::size_t i = 0; i < points.size(); ++i)
    buckets[static_cast<std::size_t>(cy(points[i].y())) * bx + cx(points[i].x())].push_back(static_cast<Index>(i));
  for (const auto& s : domain.segments()) {
    const int x0 = cx(std::min(s.start.x(), s.end.x()) - reach), x1 = cx(std::max(s.start.x(), s.end.x()) + reach);
    const int y0 = cy(std::min(s.start.y(), s.end.y()) - reach), y1 = cy(std::max(s.start.y(), s.end.y()) + reach);
    for (int j = y0; j <= y1; ++j)
      for (int i = x0; i <= x1; ++i)
        for (Index k : buckets[static_cast<std::size_t>(j) * bx + i]) {
          const auto u = static_cast<std::size_t>(k);
          if (near[u]) continue;
          const double t = threshold[u];
          if (segment_distance_sq(points[u], s.start, s.end) < t * t) near[u] = true;
        }
  }
  return near;
}

}  // namespace detail

/// Nodes along every boundary loop with local spacing h(x): between consecutive corners the
/// number of intervals is round(integral of ds / h) (at least 1) and nodes are placed at equal
/// steps of that integral; a loop without corners (a circle) gets at least 3 nodes.
/// @param domain the domain.
/// @param spacing h(x) > 0 and finite on the boundary (else efg::Error).
/// @return the nodes, loop by loop, corners included once.
inline Eigen::Matrix2Xd boundary_nodes(const Domain2D& domain, const SpacingFunction& spacing) {
  EFG_REQUIRE(static_cast<bool>(spacing), "boundary_nodes: empty spacing function");
  std::vector<Eigen::Vector2d> out;
  const double cos_corner = std::cos(efg::pi / 6);  // turns sharper than 30 degrees
  for (const auto& loop : domain.loops()) {
    const Index n = loop.size();
    auto vertex = [&](Index i) -> Eigen::Vector2d { return loop.vertices.col(((i % n) + n) % n); };
    auto tag = [&](Index i) { return loop.tags[static_cast<std::size_t>(((i % n) + n) % n)]; };
    std::vector<Index> corners;
    for (Index i = 0; i < n; ++i) {
      const Eigen::Vector2d din = (vertex(i) - vertex(i - 1)).normalized();
      const Eigen::Vector2d dout = (vertex(i + 1) - vertex(i)).normalized();
      if (tag(i - 1) != tag(i) || din.dot(dout) < cos_corner) corners.push_back(i);
    }
    const bool smooth = corners.empty();
    if (smooth) corners.push_back(0);
    for (std::size_t c = 0; c < corners.size(); ++c) {
      const Index first = corners[c];
      const Index last = c + 1 < corners.size() ? corners[c + 1] : corners[0] + n;  // chain first..last
      // Sample the chain finely and accumulate the integral of ds / h by the midpoint rule.
      std::vector<Eigen::Vector2d> samples{vertex(first)};
      std::vector<double> integral{0.0};
      for (Index i = first; i < last; ++i) {
        const Eigen::Vector2d a = vertex(i), b = vertex(i + 1);
        const double len = (b - a).norm();
        const double h_mid = detail::checked_spacing(spacing, 0.5 * (a + b), "boundary_nodes");
        const int pieces = static_cast<int>(std::clamp(std::ceil(4 * len / h_mid), 1.0, 1e6));
        for (int p = 1; p <= pieces; ++p) {
          const double t0 = static_cast<double>(p - 1) / pieces, t1 = static_cast<double>(p) / pieces;
          const Eigen::Vector2d mid = a + 0.5 * (t0 + t1) * (b - a);
          const double h = pieces == 1 ? h_mid : detail::checked_spacing(spacing, mid, "boundary_nodes");
          samples.push_back(p == pieces ? b : Eigen::Vector2d(a + t1 * (b - a)));
          integral.push_back(integral.back() + (t1 - t0) * len / h);
        }
      }
      const double total = integral.back();
      const Index intervals = std::max<Index>(smooth ? 3 : 1, static_cast<Index>(std::llround(total)));
      EFG_REQUIRE(intervals <= 50000000, "boundary_nodes: ", intervals,
                  " nodes on one boundary chain, expected a spacing that gives at most 5e7");
      out.push_back(vertex(first));
      std::size_t s = 0;
      for (Index k = 1; k < intervals; ++k) {
        const double target = total * static_cast<double>(k) / static_cast<double>(intervals);
        while (s + 1 < integral.size() && integral[s + 1] < target) ++s;
        const double span = integral[s + 1] - integral[s];
        const double t = span > 0 ? (target - integral[s]) / span : 0.0;
        out.push_back((1 - t) * samples[s] + t * samples[s + 1]);
      }
    }
  }
  return detail::to_matrix(out);
}

/// Boundary nodes with a constant spacing (each corner-to-corner chain of length L gets
/// round(L / spacing) equal intervals).
/// @param domain the domain.
/// @param spacing > 0.
/// @return the nodes, loop by loop.
inline Eigen::Matrix2Xd boundary_nodes(const Domain2D& domain, double spacing) {
  EFG_REQUIRE(std::isfinite(spacing) && spacing > 0, "boundary_nodes: spacing = ", spacing,
              ", expected finite and > 0");
  return boundary_nodes(domain, [spacing](const Eigen::Vector2d&) { return spacing; });
}

namespace detail {

/// The regular grid over the bounding box (round(extent / spacing) intervals per axis, ending
/// exactly on the box) restricted to interior points at least half a spacing from the boundary.
inline std::vector<Eigen::Vector2d> interior_grid(const Domain2D& domain, double spacing, const char* who,
                                                  double* grid_spacing) {
  EFG_REQUIRE(std::isfinite(spacing) && spacing > 0, who, ": spacing = ", spacing, ", expected finite and > 0");
  const Eigen::AlignedBox2d box = domain.bounding_box();
  const Eigen::Vector2d extent = box.sizes();
  const double nxd = std::max(1.0, std::round(extent.x() / spacing));
  const double nyd = std::max(1.0, std::round(extent.y() / spacing));
  EFG_REQUIRE((nxd + 1) * (nyd + 1) <= 1e8, who, ": spacing = ", spacing, " gives a ", nxd, " x ", nyd,
              " grid, expected at most 1e8 grid points");
  const int nx = static_cast<int>(nxd), ny = static_cast<int>(nyd);
  const double hx = extent.x() / nx, hy = extent.y() / ny;
  *grid_spacing = std::min(hx, hy);
  std::vector<Eigen::Vector2d> candidates;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const Eigen::Vector2d p(i == nx ? box.max().x() : box.min().x() + i * hx,
                              j == ny ? box.max().y() : box.min().y() + j * hy);
      if (domain.locate(p) == PointLocation::inside) candidates.push_back(p);
    }
  const std::vector<double> threshold(candidates.size(), 0.5 * *grid_spacing);
  const std::vector<bool> near = near_boundary(domain, candidates, threshold);
  std::vector<Eigen::Vector2d> kept;
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (!near[i]) kept.push_back(candidates[i]);
  return kept;
}

inline Eigen::Matrix2Xd append(const Eigen::Matrix2Xd& first, const std::vector<Eigen::Vector2d>& second) {
  Eigen::Matrix2Xd all(2, first.cols() + static_cast<Index>(second.size()));
  all.leftCols(first.cols()) = first;
  for (std::size_t i = 0; i < second.size(); ++i) all.col(first.cols() + static_cast<Index>(i)) = second[i];
  return all;
}

}  // namespace detail

/// Boundary nodes at `spacing` followed by the interior points of the regular grid over the
/// bounding box (round(extent / spacing) intervals per axis). On a rectangle whose sides are
/// multiples of the spacing this is exactly the (nx + 1) x (ny + 1) grid.
/// @param domain the domain.
/// @param spacing > 0, with at most 1e8 grid points over the bounding box (else efg::Error).
/// @return boundary nodes first, then interior ones.
inline Eigen::Matrix2Xd grid_nodes(const Domain2D& domain, double spacing) {
  double h = 0;
  const std::vector<Eigen::Vector2d> interior = detail::interior_grid(domain, spacing, "grid_nodes", &h);
  return detail::append(boundary_nodes(domain, spacing), interior);
}

/// grid_nodes with each interior node moved by up to `amplitude` x (grid spacing) along each
/// axis (uniform, from `seed`); 0 <= amplitude < 0.5 keeps neighbours apart. A node whose move
/// would take it outside, or within a quarter spacing of the boundary, keeps its grid position,
/// so the count equals grid_nodes'. Boundary nodes stay on the boundary, unmoved.
/// @param domain, spacing as for grid_nodes.
/// @param amplitude 0 <= amplitude < 0.5.
/// @param seed the same seed gives the same cloud.
/// @return the cloud, in grid_nodes' order.
inline Eigen::Matrix2Xd jittered_nodes(const Domain2D& domain, double spacing, double amplitude, std::uint64_t seed) {
  EFG_REQUIRE(amplitude >= 0 && amplitude < 0.5, "jittered_nodes: amplitude = ", amplitude,
              ", expected 0 <= amplitude < 0.5 (a fraction of the spacing)");
  double h = 0;
  std::vector<Eigen::Vector2d> interior = detail::interior_grid(domain, spacing, "jittered_nodes", &h);
  detail::SplitMix64 random(seed);
  std::vector<Eigen::Vector2d> moved(interior.size());
  for (std::size_t i = 0; i < interior.size(); ++i) {
    const double dx = random.symmetric(), dy = random.symmetric();
    moved[i] = interior[i] + amplitude * h * Eigen::Vector2d(dx, dy);
  }
  const std::vector<bool> near = detail::near_boundary(domain, moved, std::vector<double>(moved.size(), 0.25 * h));
  for (std::size_t i = 0; i < interior.size(); ++i)
    if (!near[i] && domain.locate(moved[i]) == PointLocation::inside) interior[i] = moved[i];
  return detail::append(boundary_nodes(domain, spacing), interior);
}

/// Nodes with local spacing h(x): boundary nodes at h(x), and in the interior one node per leaf
/// of a quadtree over the bounding box whose leaves are split until no larger than h at their
/// centre (the node at the leaf centre moved by up to 0.2 leaf sizes, from `seed`), keeping
/// those inside and at least h/2 from the boundary.
/// @param domain the domain.
/// @param spacing h(x) > 0 and finite over the bounding box.
/// @param seed the same seed gives the same cloud.
/// @return boundary nodes first, then interior ones.
inline Eigen::Matrix2Xd graded_nodes(const Domain2D& domain, const SpacingFunction& spacing, std::uint64_t seed) {
  EFG_REQUIRE(static_cast<bool>(spacing), "graded_nodes: empty spacing function");
  const Eigen::AlignedBox2d box = domain.bounding_box();
  const Eigen::Vector2d extent = box.sizes();
  // Square root cells about the size of the largest spacing found at a few probe points.
  double h_probe = 0;
  for (int j = 0; j <= 4; ++j)
    for (int i = 0; i <= 4; ++i)
      h_probe = std::max(h_probe, detail::checked_spacing(
                                      spacing, box.min() + Eigen::Vector2d(extent.x() * i / 4, extent.y() * j / 4),
                                      "graded_nodes"));
  const double root = std::min(h_probe, std::max(extent.x(), extent.y()));
  const int nx = std::max(1, static_cast<int>(std::ceil(extent.x() / root - 1e-9)));
  const int ny = std::max(1, static_cast<int>(std::ceil(extent.y() / root - 1e-9)));
  EFG_REQUIRE(static_cast<double>(nx) * ny <= 1e7, "graded_nodes: spacing ", root, " over a box of ", extent.x(),
              " x ", extent.y(), " gives too many cells, expected at most 1e7");
  // Centre the root grid on the box so the layout is symmetric.
  const Eigen::Vector2d origin = box.center() - 0.5 * root * Eigen::Vector2d(nx, ny);
  detail::SplitMix64 random(seed);
  std::vector<Eigen::Vector2d> candidates;
  std::vector<double> local;
  const std::size_t limit = 50000000;
  std::function<void(const Eigen::Vector2d&, double, int)> split = [&](const Eigen::Vector2d& lo, double size,
                                                                      int depth) {
    const Eigen::Vector2d c = lo + Eigen::Vector2d::Constant(0.5 * size);
    const double h = detail::checked_spacing(spacing, c, "graded_nodes");
    if (size > h * (1 + 1e-9) && depth < 40) {
      const double half = 0.5 * size;
      split(lo, half, depth + 1);
      split(lo + Eigen::Vector2d(half, 0), half, depth + 1);
      split(lo + Eigen::Vector2d(0, half), half, depth + 1);
      split(lo + Eigen::Vector2d(half, half), half, depth + 1);
      return;
    }
    EFG_REQUIRE(candidates.size() < limit, "graded_nodes: more than ", limit,
                " nodes; expected a spacing function that is not so small");
    const double dx = random.symmetric(), dy = random.symmetric();
    const Eigen::Vector2d p = c + 0.2 * size * Eigen::Vector2d(dx, dy);
    if (domain.locate(p) == PointLocation::inside) {
      candidates.push_back(p);
      local.push_back(0.5 * detail::checked_spacing(spacing, p, "graded_nodes"));
    }
  };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) split(origin + root * Eigen::Vector2d(i, j), root, 0);
  const std::vector<bool> near = detail::near_boundary(domain, candidates, local);
  std::vector<Eigen::Vector2d> interior;
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (!near[i]) interior.push_back(candidates[i]);
  return detail::append(boundary_nodes(domain, spacing), interior);
}

/// Spacing growing linearly from h_min at distance 0 of a feature to h_max at distance
/// `transition_length` and beyond: h = h_min + (h_max - h_min) min(1, d / transition_length).
/// @param h_min, h_max 0 < h_min <= h_max.
/// @param distance d(x) >= 0 to the feature (distance_to_point, distance_to_polyline).
/// @param transition_length > 0.
/// @return h(x).
inline SpacingFunction graded_spacing(double h_min, double h_max, DistanceFunction distance, double transition_length) {
  EFG_REQUIRE(std::isfinite(h_min) && h_min > 0 && std::isfinite(h_max) && h_max >= h_min, "graded_spacing: h_min = ",
              h_min, ", h_max = ", h_max, ", expected finite with 0 < h_min <= h_max");
  EFG_REQUIRE(std::isfinite(transition_length) && transition_length > 0, "graded_spacing: transition_length = ",
              transition_length, ", expected finite and > 0");
  EFG_REQUIRE(static_cast<bool>(distance), "graded_spacing: empty distance function");
  return [=](const Eigen::Vector2d& x) {
    const double d = distance(x);
    EFG_REQUIRE(d >= 0 && !std::isnan(d), "graded_spacing: distance function gives ", d, " at (", x.x(), ", ", x.y(),
                "), expected >= 0");
    return h_min + (h_max - h_min) * std::min(1.0, d / transition_length);
  };
}

/// graded_nodes with graded_spacing(h_min, h_max, distance, transition_length).
/// @param domain the domain.
/// @param h_min, h_max, distance, transition_length as for graded_spacing.
/// @param seed the same seed gives the same cloud.
/// @return as for graded_nodes.
inline Eigen::Matrix2Xd graded_nodes(const Domain2D& domain, double h_min, double h_max, DistanceFunction distance,
                                     double transition_length, std::uint64_t seed) {
  return graded_nodes(domain, graded_spacing(h_min, h_max, std::move(distance), transition_length), seed);
}

/// @param p a finite point.
/// @return d(x) = |x - p|.
inline DistanceFunction distance_to_point(const Eigen::Vector2d& p) {
  EFG_REQUIRE(detail::all_finite(p), "distance_to_point: point (", p.x(), ", ", p.y(), "), expected finite");
  return [p](const Eigen::Vector2d& x) { return (x - p).norm(); };
}

/// Distance to the polyline through the columns of `points` (closed: also the last-to-first
/// segment). A single point is allowed.
/// @param points at least one, finite.
/// @param closed include the closing segment.
/// @return d(x).
inline DistanceFunction distance_to_polyline(const Eigen::Matrix2Xd& points, bool closed = false) {
  EFG_REQUIRE(points.cols() >= 1, "distance_to_polyline: no points, expected at least 1");
  EFG_REQUIRE(detail::all_finite(points), "distance_to_polyline: non-finite coordinates, expected finite");
  return [points, closed](const Eigen::Vector2d& x) {
    const Index n = points.cols();
    double best = (x - points.col(0)).squaredNorm();
    const Index segments = closed && n > 2 ? n : n - 1;
    for (Index i = 0; i < segments; ++i)
      best = std::min(best, detail::segment_distance_sq(x, points.col(i), points.col((i + 1) % n)));
    return std::sqrt(best);
  };
}

}  // namespace efg
