#pragma once
/// @file
/// Gauss points along a domain's boundary segments, for tractions (natural conditions) and for
/// penalty / multiplier terms (essential conditions) on tagged parts of the boundary.
///
/// Each selected segment is split into ceil(length / max_segment_length) equal pieces and each
/// piece gets an n-point Gauss–Legendre rule; weights include the piece's length, so
/// sum_k w_k f(x_k) approximates the line integral of f over the selected segments.

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/geometry/domain.hpp"
#include "efg/integration/gauss.hpp"

namespace efg {

/// Points on the boundary with line weights, unit outward normals, and each point's tag and
/// segment index (into Domain2D::segments()).
struct BoundaryQuadrature {
  Eigen::Matrix2Xd points;
  Eigen::VectorXd weights;
  Eigen::Matrix2Xd normals;
  std::vector<int> tags;
  std::vector<Index> segments;
  Index size() const { return weights.size(); }
};

/// Gauss points on the segments whose tag is in `tags` (all segments when `tags` is empty).
/// A tag the domain does not use is an error (a typo would otherwise impose nothing).
/// One tag: boundary_quadrature(domain, {tag}, n); every segment: boundary_quadrature(domain, {}, n).
/// @param domain the domain whose boundary is integrated.
/// @param tags boundary tags the domain uses (efg::Error naming one it does not); empty: all.
/// @param gauss_order Gauss points per piece, 1..64.
/// @param max_segment_length > 0: longer segments are cut into equal pieces no longer than this
///                           (infinity: one piece per segment).
/// @return points, weights (arc length), outward normals, tags and segment indices.
inline BoundaryQuadrature boundary_quadrature(const Domain2D& domain, const std::vector<int>& tags, int gauss_order,
                                              double max_segment_length = std::numeric_limits<double>::infinity()) {
  EFG_REQUIRE(gauss_order >= 1 && gauss_order <= 64, "boundary_quadrature: gauss_order = ", gauss_order,
              ", expected 1..64");
  EFG_REQUIRE(!std::isnan(max_segment_length) && max_segment_length > 0, "boundary_quadrature: max_segment_length = ",
              max_segment_length, ", expected > 0 (infinity: no subdivision)");
  for (int t : tags)
    EFG_REQUIRE(domain.has_tag(t), "boundary_quadrature: tag ", t, " is not used by the domain's boundary");
  const GaussRule1D rule = gauss_legendre(gauss_order);
  const auto& segments = domain.segments();
  std::vector<Index> pieces(segments.size(), 0);
  Index total = 0;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    if (!tags.empty() && std::find(tags.begin(), tags.end(), segments[s].tag) == tags.end()) continue;
    const double ratio = segments[s].length() / max_segment_length;
    EFG_REQUIRE(ratio <= 1e7, "boundary_quadrature: max_segment_length = ", max_segment_length,
                " splits a segment of length ", segments[s].length(), " into more than 1e7 pieces");
    pieces[s] = std::max<Index>(1, static_cast<Index>(std::ceil(ratio - 1e-12)));
    total += pieces[s] * gauss_order;
  }
  BoundaryQuadrature q;
  q.points.resize(2, total);
  q.weights.resize(total);
  q.normals.resize(2, total);
  q.tags.reserve(static_cast<std::size_t>(total));
  q.segments.reserve(static_cast<std::size_t>(total));
  Index k = 0;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    if (pieces[s] == 0) continue;
    const auto& seg = segments[s];
    const Eigen::Vector2d normal = seg.normal();
    const double piece_fraction = 1.0 / static_cast<double>(pieces[s]);
    const double half_length = 0.5 * seg.length() * piece_fraction;
    for (Index p = 0; p < pieces[s]; ++p)
      for (int g = 0; g < gauss_order; ++g, ++k) {
        // Parameter t in [0, 1] along the segment.
        const double t = (static_cast<double>(p) + 0.5 * (1 + rule.points[g])) * piece_fraction;
        q.points.col(k) = (1 - t) * seg.start + t * seg.end;
        q.weights[k] = half_length * rule.weights[g];
        q.normals.col(k) = normal;
        q.tags.push_back(seg.tag);
        q.segments.push_back(static_cast<Index>(s));
      }
  }
  return q;
}

}  // namespace efg
