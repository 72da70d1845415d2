#pragma once
/// @file
/// Background cells for EFG domain integration (the seed's section 2.5.2).
///
/// The domain's bounding box is covered by a regular grid of cells; by default the seed's rule
/// gives m_c^2 ~ n_t cells (n_t nodes), split between the axes by the box's aspect ratio so the
/// cells are nearly square (a square domain gets m_c x m_c with m_c = round(sqrt(n_t))). Then
/// ~~~
///  - density refinement: a cell holding more than `max_nodes_per_cell` nodes is split in four,
///    recursively (a quadtree), up to `max_density_levels` times;
///  - the visibility scheme: a cell the boundary passes through is split in four
///    `boundary_subdivision_levels` times, and its leaves keep only the Gauss points inside the
///    domain. Cells wholly outside are dropped; cells wholly inside keep every point.
/// ~~~
/// Each leaf gets an n_Q x n_Q Gauss–Legendre rule: fixed, or the seed's n_Q = ceil(sqrt(m)) + 2
/// with m the nodes inside the leaf.
///
/// Accuracy: a cell wholly inside is integrated with the Gauss rule's accuracy; a cut leaf
/// approximates the domain's indicator function by its surviving points, an error of the order
/// of (leaf size)^2 per cut leaf that shrinks with every subdivision level (tests state it).
/// CutCellRule::clip instead integrates a cut leaf on its exact polygon (the leaf intersected with the domain,
/// triangulated): the polygon's area to round-off with no subdivision at all, measured on the
/// plate with a hole at the accuracy the seed's scheme reaches only after ~4 levels.

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/geometry/domain.hpp"
#include "efg/integration/gauss.hpp"

namespace efg {

/// How a leaf cell the boundary passes through is integrated.
enum class CutCellRule {
  /// The seed's visibility scheme: the leaf's n_Q x n_Q points, minus those outside.
  drop_outside_points,
  /// The leaf clipped to the domain polygon, triangulated, n_Q x n_Q collapsed Gauss points per
  /// triangle: exact area when the boundary crosses the leaf as one chain (the common case once
  /// cells are small); other leaves (several chains, a vertex on the cell edge, a whole hole
  /// inside) fall back to dropping outside points. Subdivision is then not needed for
  /// accuracy (boundary_subdivision_levels = 0 is exact for polygon moments).
  clip
};

struct BackgroundCellOptions {
  int cells_x = 0;  ///< cells along x; 0: from the seed's rule (or from cells_y and the aspect ratio)
  int cells_y = 0;  ///< cells along y; 0: likewise
  int gauss_order = 4;  ///< n_Q per cell; 0: the seed's rule n_Q = ceil(sqrt(m)) + 2
  int max_nodes_per_cell = 0;  ///< split cells holding more nodes than this; 0: no density refinement
  int max_density_levels = 6;  ///< at most this many density splits below a grid cell
  int boundary_subdivision_levels = 3;  ///< splits of cells the boundary passes through
  CutCellRule cut_cells = CutCellRule::drop_outside_points;  ///< the seed's scheme by default
  /// Refuse (efg::Error naming the estimate) options whose estimated quadrature point count, or
  /// grid cell count, exceeds this: about 60 bytes each, so the default is ~1.2 GB. The
  /// estimate counts the grid cells inside the domain and, per cell the boundary crosses, the
  /// leaves its subdivision makes (doubling per level), each with n_Q^2 points.
  double max_points = 2e7;
};

/// One leaf cell that carries quadrature points.
struct BackgroundCell {
  Eigen::AlignedBox2d box;
  int level = 0;           ///< number of splits below its grid cell
  bool cut = false;        ///< the boundary passes through it
  bool clipped = false;    ///< cut and integrated on its clipped polygon (CutCellRule::clip)
  Index node_count = 0;    ///< nodes inside the cell (half-open box)
  int gauss_order = 0;     ///< n_Q of its n_Q x n_Q rule
  Index first_point = 0;   ///< its points are [first_point, first_point + point_count)
  Index point_count = 0;
};

/// Quadrature points over a domain: positions, weights (Jacobian included) and the cell of each.
struct QuadraturePoints2D {
  Eigen::Matrix2Xd points;
  Eigen::VectorXd weights;
  std::vector<Index> cell;
  Index size() const { return weights.size(); }
};

namespace detail {

/// Liang–Barsky: the parameter range [t0, t1] of a + t (b - a), t in [0, 1], inside the closed
/// box; false when the segment misses it.
inline bool clip_segment_to_box(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::AlignedBox2d& box,
                                double& t0, double& t1) {
  t0 = 0;
  t1 = 1;
  const Eigen::Vector2d d = b - a;
  for (int axis = 0; axis < 2; ++axis) {
    const double lo = box.min()[axis] - a[axis], hi = box.max()[axis] - a[axis];
    if (d[axis] == 0) {
      if (lo > 0 || hi < 0) return false;
      continue;
    }
    double ta = lo / d[axis], tb = hi / d[axis];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

/// Ear clipping of a simple counter-clockwise polygon into triangles. Vertices with no turn
/// (collinear neighbours) are removed first; false if no ear is found (not simple, or too
/// degenerate to trust), so the caller can fall back.
inline bool ear_clip(std::vector<Eigen::Vector2d> poly, std::vector<std::array<Eigen::Vector2d, 3>>& triangles) {
  triangles.clear();
  double scale = 0;
  for (const auto& p : poly) scale = std::max(scale, (p - poly.front()).squaredNorm());
  const double flat = 1e-13 * scale;  // |cross| below this is no turn
  auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
    return orient(a, b, c);
  };
  bool removed = true;
  while (removed && poly.size() >= 3) {
    removed = false;
    for (std::size_t i = 0; i < poly.size() && poly.size() >= 3; ++i) {
      const std::size_t n = poly.size();
      const auto& prev = poly[(i + n - 1) % n];
      const auto& next = poly[(i + 1) % n];
      if (std::abs(cross(prev, poly[i], next)) <= flat && (poly[i] - prev).dot(next - poly[i]) >= 0) {
        poly.erase(poly.begin() + static_cast<std::ptrdiff_t>(i));
        removed = true;
      }
    }
  }
  if (poly.size() < 3) return false;
  while (poly.size() > 3) {
    const std::size_t n = poly.size();
    bool clipped = false;
    for (std::size_t i = 0; i < n && !clipped; ++i) {
      const Eigen::Vector2d& a = poly[(i + n - 1) % n];
      const Eigen::Vector2d& b = poly[i];
      const Eigen::Vector2d& c = poly[(i + 1) % n];
      if (cross(a, b, c) <= flat) continue;  // reflex or flat: not an ear
      bool empty = true;
      for (std::size_t j = 0; j < n && empty; ++j) {
        if (j == i || j == (i + n - 1) % n || j == (i + 1) % n) continue;
        const Eigen::Vector2d& p = poly[j];
        if (cross(a, b, p) >= 0 && cross(b, c, p) >= 0 && cross(c, a, p) >= 0) empty = false;
      }
      if (!empty) continue;
      triangles.push_back({a, b, c});
      poly.erase(poly.begin() + static_cast<std::ptrdiff_t>(i));
      clipped = true;
    }
    if (!clipped) return false;
  }
  if (cross(poly[0], poly[1], poly[2]) <= flat) return false;
  triangles.push_back({poly[0], poly[1], poly[2]});
  return true;
}

}  // namespace detail

class BackgroundCells {
public:
  /// Cells over `domain` for the cloud `nodes` (one column per node; may be empty when the cell
  /// counts are given, the Gauss order is fixed and there is no density refinement).
  /// @param domain the domain; read during construction only, not kept.
  /// @param nodes the cloud the cell counts and refinement follow.
  /// @param options grid, Gauss order, refinement and cut-cell rule (checked, with the cost).
  BackgroundCells(const Domain2D& domain, const Eigen::Matrix2Xd& nodes, const BackgroundCellOptions& options = {})
      : domain_(&domain), options_(options) {
    validate(nodes);
    const Eigen::AlignedBox2d box = domain.bounding_box();
    const Eigen::Vector2d extent = box.sizes();
    choose_counts(nodes.cols(), extent);
    check_cost(domain, nodes.cols(), extent);
    nodes_ = &nodes;
    tolerance_ = domain.boundary_tolerance();
    Index offset = 0;
    for (const auto& loop : domain.loops()) {
      loop_offset_.push_back(offset);
      offset += loop.size();
    }

    // Bucket nodes and segments into the grid cells.
    const Eigen::Vector2d cell_size(extent.x() / nx_, extent.y() / ny_);
    std::vector<std::vector<Index>> cell_nodes(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_));
    auto column = [&](double x) {
      return static_cast<int>(std::clamp(std::floor((x - box.min().x()) / cell_size.x()), 0.0, nx_ - 1.0));
    };
    auto row = [&](double y) {
      return static_cast<int>(std::clamp(std::floor((y - box.min().y()) / cell_size.y()), 0.0, ny_ - 1.0));
    };
    for (Index k = 0; k < nodes.cols(); ++k) {
      const Eigen::Vector2d p = nodes.col(k);
      if (!box.contains(p)) continue;  // nodes outside the box hold no cell
      cell_nodes[static_cast<std::size_t>(row(p.y())) * nx_ + column(p.x())].push_back(k);
    }
    std::vector<std::vector<Index>> cell_segments(cell_nodes.size());
    const auto& segments = domain.segments();
    for (std::size_t s = 0; s < segments.size(); ++s) {
      const auto& seg = segments[s];
      const int c0 = column(std::min(seg.start.x(), seg.end.x()) - tolerance_);
      const int c1 = column(std::max(seg.start.x(), seg.end.x()) + tolerance_);
      const int r0 = row(std::min(seg.start.y(), seg.end.y()) - tolerance_);
      const int r1 = row(std::max(seg.start.y(), seg.end.y()) + tolerance_);
      for (int r = r0; r <= r1; ++r)
        for (int c = c0; c <= c1; ++c)
          cell_segments[static_cast<std::size_t>(r) * nx_ + c].push_back(static_cast<Index>(s));
    }

    std::vector<Eigen::Vector2d> points;
    std::vector<double> weights;
    for (int r = 0; r < ny_; ++r)
      for (int c = 0; c < nx_; ++c) {
        // The last row and column end exactly on the box.
        const Eigen::Vector2d lo(box.min().x() + c * cell_size.x(), box.min().y() + r * cell_size.y());
        const Eigen::Vector2d hi(c + 1 == nx_ ? box.max().x() : box.min().x() + (c + 1) * cell_size.x(),
                                 r + 1 == ny_ ? box.max().y() : box.min().y() + (r + 1) * cell_size.y());
        const std::size_t k = static_cast<std::size_t>(r) * nx_ + c;
        refine(Eigen::AlignedBox2d(lo, hi), 0, 0, 0, cell_nodes[k], cell_segments[k], points, weights);
      }
    quadrature_.points.resize(2, static_cast<Index>(points.size()));
    quadrature_.weights.resize(static_cast<Index>(weights.size()));
    for (std::size_t i = 0; i < points.size(); ++i) {
      quadrature_.points.col(static_cast<Index>(i)) = points[i];
      quadrature_.weights[static_cast<Index>(i)] = weights[i];
    }
    nodes_ = nullptr;  // neither the nodes nor the domain is kept
    domain_ = nullptr;
  }

  /// @return the leaves that carry quadrature points, in the order their points appear.
  const std::vector<BackgroundCell>& cells() const { return cells_; }
  /// @return all quadrature points, weights and the cell of each.
  const QuadraturePoints2D& quadrature() const { return quadrature_; }
  /// @return the grid's cell count along x (before refinement).
  int cells_x() const { return nx_; }
  /// @return the grid's cell count along y (before refinement).
  int cells_y() const { return ny_; }
  /// @return the options, as given.
  const BackgroundCellOptions& options() const { return options_; }

private:
  const Domain2D* domain_;                   // valid during construction only
  BackgroundCellOptions options_;
  const Eigen::Matrix2Xd* nodes_ = nullptr;  // valid during construction only
  double tolerance_ = 0;
  int nx_ = 1, ny_ = 1;
  std::vector<BackgroundCell> cells_;
  QuadraturePoints2D quadrature_;
  std::vector<GaussRule1D> rules_;  // rules_[n] is the n-point rule, made on first use
  std::vector<Index> loop_offset_;  // index of each loop's first segment in domain.segments()

  void validate(const Eigen::Matrix2Xd& nodes) const {
    const auto& o = options_;
    EFG_REQUIRE(o.cells_x >= 0 && o.cells_y >= 0, "BackgroundCells: cells_x = ", o.cells_x, ", cells_y = ", o.cells_y,
                ", expected >= 0 (0: the seed's rule)");
    EFG_REQUIRE(o.cells_x <= 100000 && o.cells_y <= 100000, "BackgroundCells: cells_x = ", o.cells_x,
                ", cells_y = ", o.cells_y, ", expected at most 100000 per axis");
    EFG_REQUIRE(o.gauss_order >= 0 && o.gauss_order <= 64, "BackgroundCells: gauss_order = ", o.gauss_order,
                ", expected 0 (the seed's rule) or 1..64");
    EFG_REQUIRE(o.max_nodes_per_cell >= 0, "BackgroundCells: max_nodes_per_cell = ", o.max_nodes_per_cell,
                ", expected >= 0 (0: no density refinement)");
    EFG_REQUIRE(o.max_density_levels >= 0 && o.max_density_levels <= 20, "BackgroundCells: max_density_levels = ",
                o.max_density_levels, ", expected 0..20");
    EFG_REQUIRE(o.boundary_subdivision_levels >= 0 && o.boundary_subdivision_levels <= 20,
                "BackgroundCells: boundary_subdivision_levels = ", o.boundary_subdivision_levels, ", expected 0..20");
    EFG_REQUIRE(o.max_points >= 1, "BackgroundCells: max_points = ", o.max_points, ", expected >= 1");
    for (Index k = 0; k < nodes.cols(); ++k)
      EFG_REQUIRE(detail::all_finite(nodes.col(k)), "BackgroundCells: node ", k, " = (", nodes(0, k), ", ", nodes(1, k),
                  "), expected finite coordinates");
    const bool needs_nodes = (o.cells_x == 0 && o.cells_y == 0) || o.gauss_order == 0 || o.max_nodes_per_cell > 0;
    EFG_REQUIRE(nodes.cols() > 0 || !needs_nodes,
                "BackgroundCells: no nodes given, but the options need them (the seed's cell count, the seed's "
                "Gauss rule or density refinement); expected nodes or fixed cells_x/cells_y and gauss_order");
  }

  void choose_counts(Index node_count, const Eigen::Vector2d& extent) {
    const double aspect = extent.x() / extent.y();  // > 0: the domain has area
    auto clamp_count = [](double v) { return static_cast<int>(std::clamp(std::round(v), 1.0, 100000.0)); };
    if (options_.cells_x > 0 && options_.cells_y > 0) {
      nx_ = options_.cells_x;
      ny_ = options_.cells_y;
    } else if (options_.cells_x > 0) {
      nx_ = options_.cells_x;
      ny_ = clamp_count(nx_ / aspect);
    } else if (options_.cells_y > 0) {
      ny_ = options_.cells_y;
      nx_ = clamp_count(ny_ * aspect);
    } else {
      const double n = static_cast<double>(node_count);
      nx_ = clamp_count(std::sqrt(n * aspect));
      ny_ = clamp_count(std::sqrt(n / aspect));
    }
  }

  // Refuses the run before any allocation when the grid or its quadrature points would exceed
  // max_points (a 100000 x 100000 grid, 20 boundary subdivision levels).
  void check_cost(const Domain2D& domain, Index node_count, const Eigen::Vector2d& extent) const {
    const double grid_cells = static_cast<double>(nx_) * static_cast<double>(ny_);
    const int order = options_.gauss_order > 0
                          ? options_.gauss_order
                          : static_cast<int>(std::ceil(std::sqrt(static_cast<double>(node_count) / grid_cells))) + 2;
    const double per_leaf = static_cast<double>(order) * order;
    const Eigen::Vector2d cell_size(extent.x() / nx_, extent.y() / ny_);
    // Grid cells each segment passes through; segments along the box's sides cut none.
    const Eigen::AlignedBox2d box = domain.bounding_box();
    auto on_side = [&](const BoundarySegment& seg, int axis) {
      const double a = seg.start[axis];
      return a == seg.end[axis] && (a == box.min()[axis] || a == box.max()[axis]);
    };
    double crossings = 0;
    std::vector<bool> loop_cuts(domain.loops().size(), false);  // a cutting loop starts in a cell
    for (const auto& seg : domain.segments()) {
      if (on_side(seg, 0) || on_side(seg, 1)) continue;
      const Eigen::Vector2d d = (seg.end - seg.start).cwiseAbs();
      crossings += d.x() / cell_size.x() + d.y() / cell_size.y();
      loop_cuts[static_cast<std::size_t>(seg.loop)] = true;
    }
    const auto cutting_loops = static_cast<double>(std::count(loop_cuts.begin(), loop_cuts.end(), true));
    const double cut_cells = std::min(std::ceil(crossings) + cutting_loops, grid_cells);
    const double inside_cells = grid_cells * std::clamp(domain.area() / box.volume(), 0.0, 1.0);
    // A cut cell splits into four, about two of them cut again: 2^levels cut leaves and as many
    // whole ones per original cut cell.
    const double subdivided_leaves = cut_cells * 2 * (std::ldexp(1.0, options_.boundary_subdivision_levels) - 1);
    const double points = std::ceil((inside_cells + subdivided_leaves) * per_leaf);
    EFG_REQUIRE(grid_cells <= options_.max_points && points <= options_.max_points,
                "BackgroundCells: the options ask for ", nx_, " x ", ny_, " grid cells, ", cut_cells, " of them cut by the boundary and split ",
                options_.boundary_subdivision_levels, " times, ", order, " x ", order,
                " Gauss points per leaf: about ", points, " quadrature points, beyond max_points = ",
                options_.max_points, "; expected fewer cells, fewer boundary_subdivision_levels (CutCellRule::clip "
                "needs none), a lower gauss_order, or a larger max_points");
  }

  const GaussRule1D& rule(int n) {
    if (static_cast<int>(rules_.size()) <= n) rules_.resize(static_cast<std::size_t>(n) + 1);
    auto& r = rules_[static_cast<std::size_t>(n)];
    if (r.order() == 0) r = gauss_legendre(n);
    return r;
  }

  // The leaf's part inside the domain as a counter-clockwise polygon, when the boundary crosses
  // the leaf as one chain of consecutive segments of one loop that enters and leaves through
  // the leaf's edges with all its inner vertices strictly inside. The material lies left of the
  // chain, so the polygon is the chain followed by the leaf's edge walked counter-clockwise
  // from the exit back to the entry.
  bool clip_leaf(const Eigen::AlignedBox2d& box, const std::vector<Index>& cutting,
                 std::vector<Eigen::Vector2d>& polygon) const {
    const auto& segments = domain_->segments();
    const Index loop = segments[static_cast<std::size_t>(cutting.front())].loop;
    for (Index s : cutting)
      if (segments[static_cast<std::size_t>(s)].loop != loop) return false;
    const Index n = domain_->loops()[static_cast<std::size_t>(loop)].size();
    const Index offset = loop_offset_[static_cast<std::size_t>(loop)];
    const Index count = static_cast<Index>(cutting.size());
    if (count >= n) return false;
    std::vector<bool> in(static_cast<std::size_t>(n), false);
    for (Index s : cutting) in[static_cast<std::size_t>(s - offset)] = true;
    Index first = -1;
    for (Index i = 0; i < n; ++i)
      if (in[static_cast<std::size_t>(i)] && !in[static_cast<std::size_t>((i + n - 1) % n)]) {
        if (first >= 0) return false;  // more than one chain
        first = i;
      }
    if (first < 0) return false;
    auto seg = [&](Index k) -> const BoundarySegment& {
      return segments[static_cast<std::size_t>(offset + (first + k) % n)];
    };
    const Eigen::AlignedBox2d interior(box.min() + Eigen::Vector2d::Constant(tolerance_),
                                       box.max() - Eigen::Vector2d::Constant(tolerance_));
    for (Index k = 0; k + 1 < count; ++k)
      if (!interior.contains(seg(k).end)) return false;  // the chain touches the edge midway
    if (interior.contains(seg(0).start) || interior.contains(seg(count - 1).end)) return false;
    double t0 = 0, t1 = 1, u0 = 0, u1 = 1;
    if (!detail::clip_segment_to_box(seg(0).start, seg(0).end, box, t0, t1)) return false;
    if (!detail::clip_segment_to_box(seg(count - 1).start, seg(count - 1).end, box, u0, u1)) return false;
    const Eigen::Vector2d entry = snap_to_edge(seg(0).start + t0 * (seg(0).end - seg(0).start), box);
    const Eigen::Vector2d exit =
        snap_to_edge(seg(count - 1).start + u1 * (seg(count - 1).end - seg(count - 1).start), box);
    polygon.clear();
    polygon.push_back(entry);
    for (Index k = 0; k + 1 < count; ++k) polygon.push_back(seg(k).end);
    polygon.push_back(exit);
    // Walk the edge counter-clockwise from exit to entry, adding the corners passed.
    const double p_exit = edge_parameter(exit, box), p_entry = edge_parameter(entry, box);
    double gap = p_entry - p_exit;
    if (gap <= 0) gap += 4;
    if (gap < 1e-12 || gap > 4 - 1e-12) return false;  // entry and exit coincide
    const Eigen::Vector2d corners[4] = {Eigen::Vector2d(box.max().x(), box.min().y()), box.max(),
                                        Eigen::Vector2d(box.min().x(), box.max().y()), box.min()};
    for (int c = static_cast<int>(std::floor(p_exit)) + 1;; ++c) {
      const double pc = static_cast<double>(c);
      if (pc - p_exit >= gap) break;
      polygon.push_back(corners[(c - 1) % 4]);
    }
    double twice_area = 0;
    for (std::size_t i = 0; i < polygon.size(); ++i) {
      const auto& a = polygon[i];
      const auto& b = polygon[(i + 1) % polygon.size()];
      twice_area += a.x() * b.y() - a.y() * b.x();
    }
    const double box_area = box.volume();
    return twice_area > 0 && 0.5 * twice_area <= box_area * (1 + 1e-9);
  }

  // A point within round-off of the box's edge, moved exactly onto the nearest side.
  static Eigen::Vector2d snap_to_edge(Eigen::Vector2d p, const Eigen::AlignedBox2d& box) {
    const double d[4] = {std::abs(p.y() - box.min().y()), std::abs(p.x() - box.max().x()),
                         std::abs(p.y() - box.max().y()), std::abs(p.x() - box.min().x())};
    const int side = static_cast<int>(std::min_element(d, d + 4) - d);
    if (side == 0) p.y() = box.min().y();
    if (side == 1) p.x() = box.max().x();
    if (side == 2) p.y() = box.max().y();
    if (side == 3) p.x() = box.min().x();
    p = p.cwiseMax(box.min()).cwiseMin(box.max());
    return p;
  }

  // Position along the box's edge, counter-clockwise from the lower-left corner: side s covers
  // [s, s + 1) (bottom, right, top, left).
  static double edge_parameter(const Eigen::Vector2d& p, const Eigen::AlignedBox2d& box) {
    const Eigen::Vector2d lo = box.min(), hi = box.max(), size = box.sizes();
    if (p.y() == lo.y() && p.x() < hi.x()) return (p.x() - lo.x()) / size.x();
    if (p.x() == hi.x() && p.y() < hi.y()) return 1 + (p.y() - lo.y()) / size.y();
    if (p.y() == hi.y() && p.x() > lo.x()) return 2 + (hi.x() - p.x()) / size.x();
    return 3 + (hi.y() - p.y()) / size.y();  // left side (p.x() == lo.x())
  }

  void refine(const Eigen::AlignedBox2d& box, int level, int density_level, int boundary_level,
              const std::vector<Index>& nodes, const std::vector<Index>& candidates,
              std::vector<Eigen::Vector2d>& points, std::vector<double>& weights) {
    const auto& segments = domain_->segments();
    // Segments through the cell's interior; one lying along its edge does not cut it.
    Eigen::AlignedBox2d interior(box.min() + Eigen::Vector2d::Constant(tolerance_),
                                 box.max() - Eigen::Vector2d::Constant(tolerance_));
    std::vector<Index> cutting;
    for (Index s : candidates) {
      const auto& seg = segments[static_cast<std::size_t>(s)];
      if (detail::segment_meets_box(seg.start, seg.end, interior)) cutting.push_back(s);
    }
    const bool cut = !cutting.empty();
    const bool dense = options_.max_nodes_per_cell > 0 &&
                       static_cast<Index>(nodes.size()) > options_.max_nodes_per_cell &&
                       density_level < options_.max_density_levels;
    if (!cut && !domain_->contains(box.center())) return;  // wholly outside
    if (dense || (cut && boundary_level < options_.boundary_subdivision_levels)) {
      const Eigen::Vector2d mid = box.center();
      std::vector<Index> quarter_nodes[4];
      for (Index k : nodes) {
        const Eigen::Vector2d p = nodes_->col(k);
        quarter_nodes[(p.x() < mid.x() ? 0 : 1) + (p.y() < mid.y() ? 0 : 2)].push_back(k);
      }
      const Eigen::Vector2d lo = box.min(), hi = box.max();
      const Eigen::AlignedBox2d quarters[4] = {
          Eigen::AlignedBox2d(lo, mid),
          Eigen::AlignedBox2d(Eigen::Vector2d(mid.x(), lo.y()), Eigen::Vector2d(hi.x(), mid.y())),
          Eigen::AlignedBox2d(Eigen::Vector2d(lo.x(), mid.y()), Eigen::Vector2d(mid.x(), hi.y())),
          Eigen::AlignedBox2d(mid, hi)};
      for (int q = 0; q < 4; ++q)
        refine(quarters[q], level + 1, density_level + (dense ? 1 : 0), boundary_level + (dense ? 0 : 1),
               quarter_nodes[q], cutting, points, weights);
      return;
    }
    const Index m = static_cast<Index>(nodes.size());
    const int order = options_.gauss_order > 0
                          ? options_.gauss_order
                          : static_cast<int>(std::ceil(std::sqrt(static_cast<double>(m)) - 1e-12)) + 2;
    BackgroundCell cell;
    cell.box = box;
    cell.level = level;
    cell.cut = cut;
    cell.node_count = m;
    cell.gauss_order = order;
    cell.first_point = static_cast<Index>(points.size());
    std::vector<Eigen::Vector2d> polygon;
    if (cut && options_.cut_cells == CutCellRule::clip && clip_leaf(box, cutting, polygon)) {
      std::vector<std::array<Eigen::Vector2d, 3>> triangles;
      if (detail::ear_clip(polygon, triangles)) {
        cell.clipped = true;
        for (const auto& t : triangles) {
          const QuadratureRule2D q = triangle_gauss_rule(rule(order), t[0], t[1], t[2]);
          for (Index k = 0; k < q.size(); ++k) {
            points.push_back(q.points.col(k));
            weights.push_back(q.weights[k]);
            quadrature_.cell.push_back(static_cast<Index>(cells_.size()));
          }
        }
      }
    }
    if (!cell.clipped) {
      const QuadratureRule2D q = tensor_gauss_rule(rule(order), box);
      for (Index k = 0; k < q.size(); ++k) {
        const Eigen::Vector2d p = q.points.col(k);
        if (cut && !domain_->contains(p)) continue;  // the visibility scheme
        points.push_back(p);
        weights.push_back(q.weights[k]);
        quadrature_.cell.push_back(static_cast<Index>(cells_.size()));
      }
    }
    cell.point_count = static_cast<Index>(points.size()) - cell.first_point;
    if (cell.point_count > 0) cells_.push_back(cell);
  }
};

/// The quadrature points of BackgroundCells(domain, nodes, options).
/// @param domain, nodes, options as for BackgroundCells.
/// @return the points (the cells are not kept).
inline QuadraturePoints2D domain_quadrature(const Domain2D& domain, const Eigen::Matrix2Xd& nodes,
                                            const BackgroundCellOptions& options = {}) {
  return BackgroundCells(domain, nodes, options).quadrature();
}

}  // namespace efg
