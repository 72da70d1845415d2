#pragma once
// Background cells for EFG domain integration (the seed's section 2.5.2).
//
// The domain's bounding box is covered by a regular grid of cells; by default the seed's rule
// gives m_c^2 ~ n_t cells (n_t nodes), split between the axes by the box's aspect ratio so the
// cells are nearly square (a square domain gets m_c x m_c with m_c = round(sqrt(n_t))). Then
//  - density refinement: a cell holding more than `max_nodes_per_cell` nodes is split in four,
//    recursively (a quadtree), up to `max_density_levels` times;
//  - the visibility scheme: a cell the boundary passes through is split in four
//    `boundary_subdivision_levels` times, and its leaves keep only the Gauss points inside the
//    domain. Cells wholly outside are dropped; cells wholly inside keep every point.
// Each leaf gets an n_Q x n_Q Gauss–Legendre rule: fixed, or the seed's n_Q = ceil(sqrt(m)) + 2
// with m the nodes inside the leaf.
//
// Accuracy: a cell wholly inside is integrated with the Gauss rule's accuracy; a cut leaf
// approximates the domain's indicator function by its surviving points, an error of the order
// of (leaf size)^2 per cut leaf that shrinks with every subdivision level (tests state it).

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/geometry/domain.hpp"
#include "efg/integration/gauss.hpp"

namespace efg {

struct BackgroundCellOptions {
  int cells_x = 0;  ///< cells along x; 0: from the seed's rule (or from cells_y and the aspect ratio)
  int cells_y = 0;  ///< cells along y; 0: likewise
  int gauss_order = 4;  ///< n_Q per cell; 0: the seed's rule n_Q = ceil(sqrt(m)) + 2
  int max_nodes_per_cell = 0;  ///< split cells holding more nodes than this; 0: no density refinement
  int max_density_levels = 6;  ///< at most this many density splits below a grid cell
  int boundary_subdivision_levels = 3;  ///< splits of cells the boundary passes through
};

/// One leaf cell that carries quadrature points.
struct BackgroundCell {
  Eigen::AlignedBox2d box;
  int level = 0;           ///< number of splits below its grid cell
  bool cut = false;        ///< the boundary passes through it (points outside were dropped)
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

class BackgroundCells {
public:
  /// Cells over `domain` for the cloud `nodes` (one column per node; may be empty when the cell
  /// counts are given, the Gauss order is fixed and there is no density refinement).
  BackgroundCells(const Domain2D& domain, const Eigen::Matrix2Xd& nodes, const BackgroundCellOptions& options = {})
      : domain_(&domain), options_(options) {
    validate(nodes);
    const Eigen::AlignedBox2d box = domain.bounding_box();
    const Eigen::Vector2d extent = box.sizes();
    choose_counts(nodes.cols(), extent);
    nodes_ = &nodes;
    tolerance_ = domain.boundary_tolerance();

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
        for (int c = c0; c <= c1; ++c) cell_segments[static_cast<std::size_t>(r) * nx_ + c].push_back(static_cast<Index>(s));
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
    nodes_ = nullptr;
  }

  /// The leaves that carry quadrature points, in the order their points appear.
  const std::vector<BackgroundCell>& cells() const { return cells_; }
  const QuadraturePoints2D& quadrature() const { return quadrature_; }
  /// The grid's cell counts along x and y (before refinement).
  int cells_x() const { return nx_; }
  int cells_y() const { return ny_; }
  const BackgroundCellOptions& options() const { return options_; }

private:
  const Domain2D* domain_;
  BackgroundCellOptions options_;
  const Eigen::Matrix2Xd* nodes_ = nullptr;  // valid during construction only
  double tolerance_ = 0;
  int nx_ = 1, ny_ = 1;
  std::vector<BackgroundCell> cells_;
  QuadraturePoints2D quadrature_;
  std::vector<GaussRule1D> rules_;  // rules_[n] is the n-point rule, made on first use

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
    for (Index k = 0; k < nodes.cols(); ++k)
      EFG_REQUIRE(nodes.col(k).allFinite(), "BackgroundCells: node ", k, " = (", nodes(0, k), ", ", nodes(1, k),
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

  const GaussRule1D& rule(int n) {
    if (static_cast<int>(rules_.size()) <= n) rules_.resize(static_cast<std::size_t>(n) + 1);
    auto& r = rules_[static_cast<std::size_t>(n)];
    if (r.order() == 0) r = gauss_legendre(n);
    return r;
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
    const bool dense = options_.max_nodes_per_cell > 0 && static_cast<Index>(nodes.size()) > options_.max_nodes_per_cell &&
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
      const Eigen::AlignedBox2d quarters[4] = {Eigen::AlignedBox2d(lo, mid),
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
    const QuadratureRule2D q = tensor_gauss_rule(rule(order), box);
    BackgroundCell cell;
    cell.box = box;
    cell.level = level;
    cell.cut = cut;
    cell.node_count = m;
    cell.gauss_order = order;
    cell.first_point = static_cast<Index>(points.size());
    for (Index k = 0; k < q.size(); ++k) {
      const Eigen::Vector2d p = q.points.col(k);
      if (cut && !domain_->contains(p)) continue;  // the visibility scheme
      points.push_back(p);
      weights.push_back(q.weights[k]);
      quadrature_.cell.push_back(static_cast<Index>(cells_.size()));
    }
    cell.point_count = static_cast<Index>(points.size()) - cell.first_point;
    if (cell.point_count > 0) cells_.push_back(cell);
  }
};

/// The quadrature points of BackgroundCells(domain, nodes, options).
inline QuadraturePoints2D domain_quadrature(const Domain2D& domain, const Eigen::Matrix2Xd& nodes,
                                            const BackgroundCellOptions& options = {}) {
  return BackgroundCells(domain, nodes, options).quadrature();
}

}  // namespace efg
