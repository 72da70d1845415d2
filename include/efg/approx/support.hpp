#pragma once
// Support sizes by the seed's eq. 14: d_mI = d_max * c_I, with c_I found by neighbour search.
//
// c_I is the distance from node I to its k-th nearest other node (circular supports), or, for
// rectangular supports, per axis the largest offset |x_Jk - x_Ik| among those k neighbours.
// With k at least the basis size m and d_max > 1 every node's support holds more than m nodes,
// which is what keeps the moment matrix regular for reasonable clouds. Regularity at a given
// point is still checked where shape functions are evaluated: MLSApproximant reports a clear
// efg::Error for a point that is covered by too few nodes or by a degenerate set.

#include <cmath>

#include "efg/approx/node_cloud.hpp"

namespace efg {

struct SupportRule {
  double dmax = 2.0;        ///< scaling parameter d_max of eq. 14
  Index neighbours = 0;     ///< k; 0 means "the basis size" (set by the caller that knows it)
  SupportShape shape = SupportShape::circular;
};

/// A cloud whose support sizes follow eq. 14.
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
      // An axis along which all neighbours are aligned gets the radial distance instead.
      const double radial = (probe.position(near.back()) - xi).norm();
      for (int d = 0; d < Dim; ++d)
        if (!(c[d] > 1e-3 * radial)) c[d] = radial;
      sizes.col(i) = rule.dmax * c;
    }
  }
  return NodeCloud<Dim>(std::move(positions), std::move(sizes), rule.shape);
}

}  // namespace efg
