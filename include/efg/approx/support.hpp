#pragma once
/// @file
/// Support sizes by the seed's eq. 14: d_mI = d_max * c_I, with c_I found by neighbour search.
///
/// c_I is the distance from node I to its k-th nearest other node (circular supports), or, for
/// rectangular supports, per axis the largest offset |x_Jk - x_Ik| among those k neighbours.
/// When all k neighbours are aligned with I along an axis (offsets below 1e-3 of the radial
/// distance), that axis gets the node spacing along it instead: the offset to the nearest node
/// in the axis's cone (no larger offset along another axis). On a strongly anisotropic grid
/// (50:1) the k nearest neighbours all lie in one column, and the supports must still reach the
/// next column. An axis with no node in its cone (a cloud on a line) gets the radial distance.
/// With k at least the basis size m and d_max > 1 every node's support holds more than m nodes,
/// which is what keeps the moment matrix regular for reasonable clouds. Regularity at a given
/// point is still checked where shape functions are evaluated: MLSApproximant reports a clear
/// efg::Error for a point that is covered by too few nodes or by a degenerate set.

#include <algorithm>
#include <cmath>

#include "efg/approx/node_cloud.hpp"

namespace efg {

/// How make_node_cloud sizes the supports (eq. 14).
struct SupportRule {
  double dmax = 2.0;        ///< scaling parameter d_max of eq. 14
  Index neighbours = 0;     ///< k; 0 means "the basis size" (set by the caller that knows it)
  /// circular (one radius) or rectangular (one half-width per axis)
  SupportShape shape = SupportShape::circular;
};

namespace detail {

/// The offset along axis d from node i to its nearest (Euclidean) node lying in the cone of
/// axis d (offset along d at least that along every other axis), searching up to 4096
/// neighbours; `fallback` when there is none (a cloud on a line or plane).
template <int Dim>
double spacing_along(const NodeCloud<Dim>& cloud, Index i, int d, Index first_count, double fallback) {
  constexpr Index kMaxSpacingSearch = 4096;
  const auto xi = cloud.position(i);
  for (Index count = std::min(2 * first_count, cloud.size());; count = std::min(2 * count, cloud.size())) {
    for (Index j : cloud.nearest(xi, count)) {  // nearest first
      const Eigen::Matrix<double, Dim, 1> offset = (cloud.position(j) - xi).cwiseAbs();
      if (offset[d] > 0 && offset[d] >= offset.maxCoeff()) return offset[d];
    }
    if (count == cloud.size() || count >= kMaxSpacingSearch) return fallback;
  }
}

}  // namespace detail

/// A cloud whose support sizes follow eq. 14.
/// @param positions node coordinates, one column per node; more than rule.neighbours columns.
/// @param rule d_max > 0 and k >= 1 (make_node_cloud does not fill in k = 0: callers that know
///             the basis, like ElasticityModel, do).
/// @return the cloud with d_max times the k-th neighbour distance (per axis when rectangular).
/// @throws efg::Error for a bad rule, too few nodes, or positions NodeCloud refuses.
template <int Dim>
NodeCloud<Dim> make_node_cloud(typename NodeCloud<Dim>::Points positions, const SupportRule& rule) {
  EFG_REQUIRE(std::isfinite(rule.dmax) && rule.dmax > 0, "make_node_cloud: dmax = ", rule.dmax,
              ", expected a finite positive number");
  const Index n = positions.cols();
  const Index k = rule.neighbours;
  EFG_REQUIRE(k >= 1, "make_node_cloud: neighbours = ", k, ", expected at least 1");
  EFG_REQUIRE(n > k, "make_node_cloud: ", n, " nodes cannot give each node ", k,
              " neighbours; expected more than ", k, " nodes");
  // A provisional cloud gives validated positions and a kd-tree; its supports (the extent of the
  // cloud) only set the scale below which two nodes count as duplicates.
  const double extent = (positions.rowwise().maxCoeff() - positions.rowwise().minCoeff()).norm();
  const NodeCloud<Dim> probe(positions, Eigen::VectorXd::Constant(n, std::isfinite(extent) && extent > 0 ? extent : 1.0));
  typename NodeCloud<Dim>::Points sizes(Dim, n);
  for (Index i = 0; i < n; ++i) {
    const typename NodeCloud<Dim>::Point xi = probe.position(i);
    const std::vector<Index> near = probe.nearest(xi, k + 1);  // includes node i itself
    if (rule.shape == SupportShape::circular) {
      const double c = (probe.position(near.back()) - xi).norm();
      sizes.col(i).setConstant(rule.dmax * c);
    } else {
      Eigen::Matrix<double, Dim, 1> c = Eigen::Matrix<double, Dim, 1>::Zero();
      for (Index j : near) c = c.cwiseMax((probe.position(j) - xi).cwiseAbs());
      const double radial = (probe.position(near.back()) - xi).norm();
      for (int d = 0; d < Dim; ++d)  // an axis along which all k neighbours are aligned with i
        if (!(c[d] > 1e-3 * radial)) c[d] = detail::spacing_along(probe, i, d, k + 1, radial);
      sizes.col(i) = rule.dmax * c;
    }
  }
  return NodeCloud<Dim>(std::move(positions), std::move(sizes), rule.shape);
}

}  // namespace efg
