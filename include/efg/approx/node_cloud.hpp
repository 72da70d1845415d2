#pragma once
/// @file
/// NodeCloud<Dim>: node positions, per-node supports, and the query "which supports cover x".
///
/// Supports are circular (a radius per node, the influence domain |x - x_I| < d_I) or
/// rectangular (a half-width per node and axis, |x_k - x_Ik| < d_Ik for every k; the seed's
/// tensor-product domains). Sizes may vary from node to node. The cloud is immutable once built
/// and cheap to copy (its data and kd-trees are shared), and every query is const and thread-safe.
///
/// Covering query with varying sizes: nodes are grouped into levels whose support sizes lie
/// within a factor of two; each level has its own nanoflann kd-tree and is searched with the
/// largest support of that level, then filtered exactly. A strongly graded cloud thus costs a
/// few small searches, never a search with the largest support of the whole cloud.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nanoflann.hpp>

#include "efg/config.hpp"
#include "efg/error.hpp"

namespace efg {

/// A node's support: a ball of one radius, or a box with a half-width per axis (tensor product).
enum class SupportShape { circular, rectangular };

/// @param s the shape to name.
/// @return "circular" or "rectangular" (for output and messages).
inline const char* to_string(SupportShape s) { return s == SupportShape::circular ? "circular" : "rectangular"; }

namespace detail {

#if NANOFLANN_VERSION >= 0x150
using KdSearchParams = nanoflann::SearchParameters;
#else
using KdSearchParams = nanoflann::SearchParams;
#endif

/// nanoflann dataset over a subset of the columns of a position matrix.
template <int Dim>
struct PointSubset {
  const Eigen::Matrix<double, Dim, Eigen::Dynamic>* positions = nullptr;
  std::vector<Index> members;  // global node indices
  std::size_t kdtree_get_point_count() const { return members.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const {
    return (*positions)(static_cast<Index>(d), members[i]);
  }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};

template <int Dim>
using SubsetTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointSubset<Dim>>, PointSubset<Dim>, Dim,
                                        std::uint32_t>;

/// Collects every point closer than a squared radius; no sorting, no allocation once warm.
struct RadiusCollector {
  double radius_sq;
  std::vector<std::uint32_t>* out;
  std::size_t size() const { return out->size(); }
  bool full() const { return true; }
  double worstDist() const { return radius_sq; }
  bool addPoint(double dist_sq, std::uint32_t index) {
    if (dist_sq < radius_sq) out->push_back(index);
    return true;
  }
};

template <int Dim>
struct SupportLevel {
  PointSubset<Dim> subset;
  double search_radius = 0;  // the largest circumscribed support radius in this level
  std::unique_ptr<SubsetTree<Dim>> tree;
};

}  // namespace detail

/// Reusable scratch space for covering queries (one per thread).
struct CoverQueryBuffer {
  std::vector<std::uint32_t> hits;
};

/// Nodes in Dim dimensions with a compact support each, and kd-trees to find the nodes covering
/// a point. Immutable once built, and cheap to copy (copies share the data), so one cloud serves
/// any number of threads.
template <int Dim>
class NodeCloud {
  static_assert(Dim >= 1 && Dim <= 3, "NodeCloud: Dim must be 1, 2 or 3");

public:
  static constexpr int dim = Dim;
  /// Accepted magnitudes: |coordinate| and support sizes up to 1e150, sizes from 1e-150, so that
  /// squared distances (and second derivatives, ~1 / size^2) stay normal doubles.
  static constexpr double max_coordinate = 1e150;
  static constexpr double min_support_size = 1e-150;
  using Point = Eigen::Matrix<double, Dim, 1>;
  using Points = Eigen::Matrix<double, Dim, Eigen::Dynamic>;

  NodeCloud() = default;

  /// Circular supports: `radii[I]` is the support radius d_I of node I (column I of positions).
  /// @param positions one column per node; finite, |coordinate| <= max_coordinate.
  /// @param radii one per node, finite, in [min_support_size, max_coordinate].
  /// @throws efg::Error for mismatched sizes, non-finite or out-of-range values.
  NodeCloud(Points positions, const Eigen::VectorXd& radii) {
    EFG_REQUIRE(radii.size() == positions.cols(), "NodeCloud: ", positions.cols(), " node positions but ",
                radii.size(), " support radii; expected one radius per node");
    Points half_widths = radii.transpose().replicate(Dim, 1);
    build(std::move(positions), std::move(half_widths), SupportShape::circular);
  }

  /// Rectangular (tensor-product) supports: column I of `half_widths` holds d_Ik for each axis.
  /// @param positions one column per node, as for circular supports.
  /// @param half_widths one column per node; with `shape` circular every column must be constant.
  /// @param shape how half_widths is read.
  /// @throws efg::Error for mismatched sizes, unequal circular sizes or out-of-range values.
  NodeCloud(Points positions, Points half_widths, SupportShape shape) {
    EFG_REQUIRE(half_widths.cols() == positions.cols(), "NodeCloud: ", positions.cols(), " node positions but ",
                half_widths.cols(), " support columns; expected one per node");
    if (shape == SupportShape::circular) {
      for (Index i = 0; i < half_widths.cols(); ++i)
        EFG_REQUIRE((half_widths.col(i).array() == half_widths(0, i)).all(), "NodeCloud: node ", i,
                    " has a circular support with unequal sizes per axis; expected one radius");
    }
    build(std::move(positions), std::move(half_widths), shape);
  }

  /// @return the number of nodes (0 for a default-constructed cloud).
  Index size() const { return data_ ? data_->positions.cols() : 0; }
  bool empty() const { return size() == 0; }
  SupportShape shape() const { return data_ ? data_->shape : SupportShape::circular; }
  // A default-constructed cloud is empty: whole-cloud accessors answer for zero nodes and the
  // per-node ones refuse every index, as they refuse an index out of range.
  const Points& positions() const { return data_ ? data_->positions : no_points(); }
  /// @return support sizes, one column per node (for circular supports every row equals the radius).
  const Points& support_sizes() const { return data_ ? data_->half_widths : no_points(); }
  auto position(Index i) const {
    require_node(i, "position");
    return data_->positions.col(i);
  }
  /// @param i node index, 0 <= i < size() (else efg::Error).
  /// @return the radius of the smallest ball around node i that contains its support.
  double support_radius(Index i) const {
    require_node(i, "support_radius");
    return data_->outer_radius[static_cast<std::size_t>(i)];
  }
  double max_support_radius() const { return data_ ? data_->max_outer_radius : 0.0; }
  int level_count() const { return data_ ? static_cast<int>(data_->levels.size()) : 0; }

  /// @param i node index, 0 <= i < size() (else efg::Error).
  /// @param x any point.
  /// @return true when x lies strictly inside the support of node i (where its weight is nonzero).
  bool covers(Index i, const Point& x) const {
    require_node(i, "covers");
    return covers_unchecked(i, x);
  }

  /// Indices, ascending, of all nodes whose support covers x (x finite).
  /// @param x the point.
  /// @param[out] out the nodes (cleared first; empty when no support covers x).
  /// @param buffer scratch space of the calling thread; no allocation once warm.
  void covering(const Point& x, std::vector<Index>& out, CoverQueryBuffer& buffer) const {
    out.clear();
    if (!data_) return;
    for (const auto& level : data_->levels) {
      buffer.hits.clear();
      detail::RadiusCollector collector{level.search_radius * level.search_radius, &buffer.hits};
      level.tree->findNeighbors(collector, x.data(), detail::KdSearchParams());
      for (std::uint32_t local : buffer.hits) {
        const Index node = level.subset.members[local];
        if (covers_unchecked(node, x)) out.push_back(node);
      }
    }
    std::sort(out.begin(), out.end());
  }

  /// Indices, ascending, of the nodes whose support may cover some point within `radius` of
  /// `centre`: a superset of covering(x) for every such x, to be narrowed by covering_among.
  /// One query for a run of nearby points (the Gauss points of a cell) instead of one each.
  /// @param centre a finite point; @param radius finite, >= 0 (else efg::Error for either).
  /// @param[out] out the candidates (cleared first).
  /// @param buffer scratch space of the calling thread.
  void covering_candidates(const Point& centre, double radius, std::vector<Index>& out,
                           CoverQueryBuffer& buffer) const {
    EFG_REQUIRE(centre.allFinite(), "NodeCloud::covering_candidates: centre is not finite");
    EFG_REQUIRE(radius >= 0 && std::isfinite(radius), "NodeCloud::covering_candidates: radius = ", radius,
                ", expected a finite radius >= 0");
    out.clear();
    if (!data_) return;
    // Widened against rounding: the computed squared distances carry absolute errors of a few
    // ulps of the coordinates, which matter when the supports are small against them.
    const double scale = centre.cwiseAbs().maxCoeff();
    for (const auto& level : data_->levels) {
      const double reach = (level.search_radius + radius) * (1 + 1e-9) + 1e-14 * scale;
      buffer.hits.clear();
      detail::RadiusCollector collector{reach * reach, &buffer.hits};
      level.tree->findNeighbors(collector, centre.data(), detail::KdSearchParams());
      for (std::uint32_t local : buffer.hits) out.push_back(level.subset.members[local]);
    }
    std::sort(out.begin(), out.end());
  }

  /// covering(x) from candidates that include it (covering_candidates of a ball holding x): the
  /// same nodes in the same order, by the exact test alone (the level test that covering()
  /// applies first is implied by it: the levels' search radii carry a margin of 4 ulps).
  /// @param x the point; @param candidates ascending node indices, 0 <= index < size() (else
  ///        efg::Error).
  /// @param[out] out the nodes of `candidates` whose support covers x (cleared first).
  void covering_among(const Point& x, const std::vector<Index>& candidates, std::vector<Index>& out) const {
    out.clear();
    for (const Index node : candidates) {
      if (static_cast<std::size_t>(node) >= static_cast<std::size_t>(size())) require_node(node, "covering_among");
      if (covers_unchecked(node, x)) out.push_back(node);
    }
  }

  /// @return the smallest support_radius(i) over the nodes (0 for an empty cloud).
  double min_support_radius() const { return data_ ? data_->min_outer_radius : 0.0; }

  /// covering() of columns first .. last-1 of `points`, handed to sink(p, nodes) in column
  /// order. Runs of consecutive points within a ball of half the smallest support radius (up
  /// to 64; the Gauss points of a background cell, listed cell by cell) share one
  /// covering_candidates query and are narrowed by covering_among: the same lists, 2.4-3.5x
  /// faster for Gauss points in cell order (docs/approximation.md). A run of one takes
  /// covering() as before, so points in no particular order cost what they did.
  /// @param points one column per point, finite (else efg::Error, naming the column).
  /// @param first, last the columns, 0 <= first <= last <= points.cols().
  /// @param sink called as sink(Index p, const std::vector<Index>& nodes) for p = first .. last-1.
  /// @param buffer scratch space of the calling thread.
  template <class Sink>
  void covering_each(const Eigen::Matrix<double, Dim, Eigen::Dynamic>& points, Index first, Index last,
                     Sink&& sink, CoverQueryBuffer& buffer) const {
    EFG_REQUIRE(0 <= first && first <= last && last <= points.cols(), "NodeCloud::covering_each: columns [", first,
                ", ", last, ") of ", points.cols(), "; expected 0 <= first <= last <= ", points.cols());
    const double run_radius = 0.5 * min_support_radius();
    constexpr Index max_run = 64;
    std::vector<Index> cover, candidates;
    for (Index p = first; p < last;) {
      EFG_REQUIRE(points.col(p).allFinite(), "NodeCloud::covering_each: point ", p, " is not finite");
      Point low = points.col(p), high = low;
      Index q = p + 1;
      for (; q < last && q - p < max_run; ++q) {
        const Point x = points.col(q);
        if (!x.allFinite()) break;  // refused when its run starts
        const Point new_low = low.cwiseMin(x), new_high = high.cwiseMax(x);
        if (0.5 * (new_high - new_low).norm() > run_radius) break;
        low = new_low;
        high = new_high;
      }
      if (q - p == 1) {
        covering(points.col(p), cover, buffer);
        sink(p, static_cast<const std::vector<Index>&>(cover));
      } else {
        covering_candidates(0.5 * (low + high), 0.5 * (high - low).norm(), candidates, buffer);
        for (Index r = p; r < q; ++r) {
          covering_among(points.col(r), candidates, cover);
          sink(r, static_cast<const std::vector<Index>&>(cover));
        }
      }
      p = q;
    }
  }

  std::vector<Index> covering(const Point& x) const {
    std::vector<Index> out;
    CoverQueryBuffer buffer;
    covering(x, out, buffer);
    return out;
  }

  /// @param x the point.
  /// @param k how many, 1 <= k <= size() (else efg::Error).
  /// @return the k nearest nodes to x (itself included when x is a node), nearest first.
  std::vector<Index> nearest(const Point& x, Index k) const {
    EFG_REQUIRE(k >= 1 && k <= size(), "NodeCloud::nearest: k = ", k, ", expected 1 <= k <= ", size());
    std::vector<std::uint32_t> idx(static_cast<std::size_t>(k));
    std::vector<double> dist(static_cast<std::size_t>(k));
    nanoflann::KNNResultSet<double, std::uint32_t> result(static_cast<std::size_t>(k));
    result.init(idx.data(), dist.data());
    data_->all.tree->findNeighbors(result, x.data(), detail::KdSearchParams());
    std::vector<Index> out(static_cast<std::size_t>(result.size()));
    for (std::size_t j = 0; j < out.size(); ++j) out[j] = data_->all.subset.members[idx[j]];
    return out;
  }

private:
  static const Points& no_points() {
    static const Points none(Dim, 0);
    return none;
  }

  bool covers_unchecked(Index i, const Point& x) const {
    const auto xi = data_->positions.col(i);
    const auto h = data_->half_widths.col(i);
    if (data_->shape == SupportShape::circular) return (x - xi).squaredNorm() < h[0] * h[0];
    return ((x - xi).array().abs() < h.array()).all();
  }

  void require_node(Index i, const char* accessor) const {
    EFG_REQUIRE(i >= 0 && i < size(), "NodeCloud::", accessor, ": node index ", i, ", expected 0 <= index < ",
                size(), size() == 0 ? " (the cloud is empty)" : "");
  }

  struct Data {
    Points positions, half_widths;
    SupportShape shape = SupportShape::circular;
    std::vector<double> outer_radius;
    double max_outer_radius = 0, min_outer_radius = 0;
    detail::SupportLevel<Dim> all;  // every node; for nearest-neighbour queries
    std::vector<detail::SupportLevel<Dim>> levels;
  };

  static void make_tree(detail::SupportLevel<Dim>& level, const Points* positions) {
    level.subset.positions = positions;
    level.tree = std::make_unique<detail::SubsetTree<Dim>>(Dim, level.subset,
                                                           nanoflann::KDTreeSingleIndexAdaptorParams(16));
  }

  void build(Points positions, Points half_widths, SupportShape shape) {
    const Index n = positions.cols();
    EFG_REQUIRE(n > 0, "NodeCloud: the cloud is empty; expected at least one node");
    EFG_REQUIRE(n < Index(std::numeric_limits<std::uint32_t>::max()), "NodeCloud: ", n,
                " nodes exceed the supported maximum of 2^32 - 1");
    for (Index i = 0; i < n; ++i) {
      for (int d = 0; d < Dim; ++d) {
        EFG_REQUIRE(std::isfinite(positions(d, i)), "NodeCloud: node ", i, " has coordinate ", d, " = ",
                    positions(d, i), "; expected a finite number");
        EFG_REQUIRE(std::isfinite(half_widths(d, i)) && half_widths(d, i) > 0, "NodeCloud: node ", i,
                    " has support size ", half_widths(d, i), " along axis ", d, "; expected a finite positive size");
        EFG_REQUIRE(std::abs(positions(d, i)) <= max_coordinate, "NodeCloud: node ", i, " has coordinate ", d,
                    " = ", positions(d, i),
                    "; expected |coordinate| <= 1e150 (squared distances must stay within the double range; "
                    "rescale the coordinates)");
        EFG_REQUIRE(half_widths(d, i) >= min_support_size && half_widths(d, i) <= max_coordinate, "NodeCloud: node ",
                    i, " has support size ", half_widths(d, i), " along axis ", d,
                    "; expected a size within [1e-150, 1e150] (squared distances must stay within the double "
                    "range; rescale the coordinates)");
      }
    }
    auto data = std::make_shared<Data>();
    data->positions = std::move(positions);
    data->half_widths = std::move(half_widths);
    data->shape = shape;
    data->outer_radius.resize(static_cast<std::size_t>(n));
    for (Index i = 0; i < n; ++i) {
      const double r = shape == SupportShape::circular ? data->half_widths(0, i) : data->half_widths.col(i).norm();
      data->outer_radius[static_cast<std::size_t>(i)] = r;
      data->max_outer_radius = std::max(data->max_outer_radius, r);
    }
    const double min_radius = *std::min_element(data->outer_radius.begin(), data->outer_radius.end());
    data->min_outer_radius = min_radius;

    data->all.subset.members.resize(static_cast<std::size_t>(n));
    for (Index i = 0; i < n; ++i) data->all.subset.members[static_cast<std::size_t>(i)] = i;
    make_tree(data->all, &data->positions);

    // Levels: support radii within [min * 2^l, min * 2^(l+1)).
    std::vector<std::vector<Index>> members;
    std::vector<double> radius;
    for (Index i = 0; i < n; ++i) {
      const double r = data->outer_radius[static_cast<std::size_t>(i)];
      const int l = std::min(60, static_cast<int>(std::floor(std::log2(r / min_radius))));
      if (static_cast<int>(members.size()) <= l) {
        members.resize(static_cast<std::size_t>(l + 1));
        radius.resize(static_cast<std::size_t>(l + 1), 0.0);
      }
      members[static_cast<std::size_t>(l)].push_back(i);
      radius[static_cast<std::size_t>(l)] = std::max(radius[static_cast<std::size_t>(l)], r);
    }
    for (std::size_t l = 0; l < members.size(); ++l) {
      if (members[l].empty()) continue;
      data->levels.emplace_back();
      auto& level = data->levels.back();
      level.subset.members = std::move(members[l]);
      level.search_radius = radius[l] * (1 + 4 * std::numeric_limits<double>::epsilon());
    }
    for (auto& level : data->levels) make_tree(level, &data->positions);

    // Duplicate nodes make the moment matrix rank deficient and are always a mistake.
    if (n > 1) {
      for (Index i = 0; i < n; ++i) {
        const Point xi = data->positions.col(i);
        std::uint32_t idx[2];
        double dist[2];
        nanoflann::KNNResultSet<double, std::uint32_t> result(2);
        result.init(idx, dist);
        data->all.tree->findNeighbors(result, xi.data(), detail::KdSearchParams());
        const double tol = 1e-12 * data->outer_radius[static_cast<std::size_t>(i)];
        for (std::size_t j = 0; j < result.size(); ++j) {
          const Index other = static_cast<Index>(idx[j]);
          const double apart = std::sqrt(dist[j]);
          if (other == i || apart > tol) continue;
          if (apart == 0)
            detail::throw_error("NodeCloud: nodes ", std::min(i, other), " and ", std::max(i, other),
                                " coincide (distance 0); expected distinct node positions");
          // Apart, but not at the scale of the supports (e.g. supports far too large for the cloud).
          detail::throw_error("NodeCloud: nodes ", std::min(i, other), " and ", std::max(i, other), " are ", apart,
                              " apart, below 1e-12 of node ", i, "'s support radius ",
                              data->outer_radius[static_cast<std::size_t>(i)],
                              ", so they coincide at that support size; expected distinct node positions or "
                              "smaller supports");
        }
      }
    }
    data_ = std::move(data);
  }

  std::shared_ptr<const Data> data_;
};

}  // namespace efg
