#pragma once
/// @file
/// Point location in a FEM mesh: which element holds x, and where in its reference cell.
///
/// ~~~
///   ElementLocator<Element> locator(mesh);   a bucket grid over the elements' bounding boxes
///                                            (cells about one element across, at most about
///                                            4 cells per element), built once in O(elements)
///   locator.locate(x[, tolerance])           the candidates of x's cell(s), each tested by
///                                            inverting its map (Newton; exact in one step on an
///                                            affine element): O(1) per point on a graded mesh
///   locate(mesh, x[, tolerance])             the same with a locator built for the one call
/// ~~~
///
/// A point on a side shared by two elements gets either. With tolerance > 0 a point outside
/// every element but within `tolerance` (a length) of one, measured to the polygon of its
/// vertices, gets that nearest element and its reference coordinates outside the cell (the
/// element's map extended: for P1 the linear field extrapolated), with `distance` > 0 — for
/// points of a curved domain that the mesh's straight sides cut off. Further out: efg::Error
/// naming the point.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/fem/mesh.hpp"

namespace efg::fem {

/// Where a point lies: element index, reference coordinates xi (P1: barycentric (1 - xi - eta,
/// xi, eta)), and its distance from the element (0 inside).
struct ElementPoint {
  Index element = -1;
  Eigen::Vector2d xi = Eigen::Vector2d::Zero();
  double distance = 0;
};

namespace detail {

// Reference coordinates of x in the element with nodes X: Newton on X N(xi) = x from the cell's
// centre (one step when the map is affine).
template <class Element>
Eigen::Vector2d inverse_map(const Eigen::Matrix<double, 2, Element::num_nodes>& X, const Eigen::Vector2d& x) {
  Eigen::Vector2d xi = Element::is_simplex ? Eigen::Vector2d(1.0 / 3, 1.0 / 3) : Eigen::Vector2d::Zero();
  for (int iteration = 0; iteration < 30; ++iteration) {
    const Eigen::Matrix2d J = X * Element::shape_gradients(xi).transpose();
    const Eigen::Vector2d step = J.inverse() * (x - X * Element::shape(xi));
    xi += step;
    if constexpr (Element::order == 1 && Element::is_simplex) break;  // affine: exact
    if (!(step.norm() > 1e-13)) break;
  }
  return xi;
}

template <class Element>
bool in_reference_cell(const Eigen::Vector2d& xi, double slack) {
  if constexpr (Element::is_simplex)
    return xi.x() >= -slack && xi.y() >= -slack && xi.x() + xi.y() <= 1 + slack;
  else
    return std::abs(xi.x()) <= 1 + slack && std::abs(xi.y()) <= 1 + slack;
}

inline double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double length2 = d.squaredNorm();
  const double t = length2 > 0 ? std::clamp((p - a).dot(d) / length2, 0.0, 1.0) : 0.0;
  return (p - (a + t * d)).norm();
}

}  // namespace detail

/// Finds the element holding a point, by a bucket grid over the elements' bounding boxes.
template <class Element>
class ElementLocator {
public:
  /// Validates the mesh (efg::fem::validate) and buckets its elements; keeps a copy of the
  /// nodes and connectivity, so the mesh need not outlive the locator.
  /// @param mesh a valid mesh (efg::Error naming the element that is not).
  explicit ElementLocator(const Mesh<Element>& mesh) : nodes_(mesh.nodes), elements_(mesh.elements) {
    validate(mesh);
    const Index n_elements = elements_.cols();
    Eigen::Matrix2Xd lo(2, n_elements), hi(2, n_elements);
    double size = 0;
    for (Index e = 0; e < n_elements; ++e) {
      const auto X = element_nodes(e);
      lo.col(e) = X.rowwise().minCoeff();
      hi.col(e) = X.rowwise().maxCoeff();
      size += (hi.col(e) - lo.col(e)).maxCoeff();
    }
    origin_ = nodes_.rowwise().minCoeff();
    const Eigen::Vector2d extent = nodes_.rowwise().maxCoeff() - origin_;
    // Cells about one element across, at most about 4 per element.
    cell_ = std::max({size / static_cast<double>(n_elements), std::sqrt(extent.prod() / (4.0 * n_elements)),
                      1e-12 * std::max(1.0, extent.maxCoeff())});
    for (int d = 0; d < 2; ++d) cells_[d] = std::max<Index>(1, static_cast<Index>(std::ceil(extent[d] / cell_)));
    std::vector<Index> count(static_cast<std::size_t>(cells_[0] * cells_[1]) + 1, 0);
    auto for_cells = [&](Index e, auto&& f) {
      const auto a = cell_of(lo.col(e)), b = cell_of(hi.col(e));
      for (Index j = a[1]; j <= b[1]; ++j)
        for (Index i = a[0]; i <= b[0]; ++i) f(i + cells_[0] * j);
    };
    for (Index e = 0; e < n_elements; ++e) for_cells(e, [&](Index c) { ++count[static_cast<std::size_t>(c) + 1]; });
    for (std::size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
    offsets_ = count;
    bucket_.resize(static_cast<std::size_t>(count.back()));
    for (Index e = 0; e < n_elements; ++e)
      for_cells(e, [&](Index c) { bucket_[static_cast<std::size_t>(count[static_cast<std::size_t>(c)]++)] = e; });
  }

  Index num_elements() const { return elements_.cols(); }

  /// The element holding x (see the file comment for `tolerance`); efg::Error naming x when no
  /// element holds it or lies within `tolerance`.
  /// @param x a finite point.
  /// @param tolerance >= 0: how far outside the mesh a point may lie and still get its nearest
  ///                  element (0: only points in the mesh).
  /// @return the element, reference coordinates and distance.
  ElementPoint locate(const Eigen::Vector2d& x, double tolerance = 0) const {
    EFG_REQUIRE(x.allFinite(), "fem locate: x = (", x.x(), ", ", x.y(), "); expected a finite point");
    EFG_REQUIRE(std::isfinite(tolerance) && tolerance >= 0, "fem locate: tolerance = ", tolerance,
                "; expected a finite length >= 0");
    constexpr double slack = 1e-10;  // reference-cell round-off on shared sides
    ElementPoint best;
    best.distance = std::numeric_limits<double>::infinity();
    const Eigen::Vector2d reach = Eigen::Vector2d::Constant(tolerance + slack * cell_);
    const auto a = cell_of(x - reach), b = cell_of(x + reach);
    const Eigen::Vector2d far = origin_ + cell_ * Eigen::Vector2d(static_cast<double>(cells_[0]), static_cast<double>(cells_[1]));
    const bool near_grid = (x + reach).x() >= origin_.x() && (x + reach).y() >= origin_.y() && (x - reach).x() <= far.x() &&
                           (x - reach).y() <= far.y();
    for (Index j = a[1]; near_grid && j <= b[1]; ++j)
      for (Index i = a[0]; i <= b[0]; ++i) {
        const std::size_t c = static_cast<std::size_t>(i + cells_[0] * j);
        for (Index k = offsets_[c]; k < offsets_[c + 1]; ++k) {
          const Index e = bucket_[static_cast<std::size_t>(k)];
          const auto X = element_nodes(e);
          const Eigen::Vector2d xi = detail::inverse_map<Element>(X, x);
          if (detail::in_reference_cell<Element>(xi, slack)) return {e, xi, 0.0};
          if (tolerance > 0) {
            double distance = std::numeric_limits<double>::infinity();
            for (int v = 0; v < Element::num_vertices; ++v)
              distance = std::min(distance,
                                  detail::segment_distance(x, X.col(v), X.col((v + 1) % Element::num_vertices)));
            if (distance < best.distance) best = {e, xi, distance};
          }
        }
      }
    EFG_REQUIRE(best.distance <= tolerance, "fem locate: x = (", x.x(), ", ", x.y(), ") is outside the mesh (",
                Element::name, ", ", num_elements(), " elements",
                tolerance > 0 ? efg::detail::concat(", none within ", tolerance) : std::string(),
                "); expected a point of the meshed domain");
    return best;
  }

private:
  Eigen::Matrix<double, 2, Element::num_nodes> element_nodes(Index e) const {
    Eigen::Matrix<double, 2, Element::num_nodes> X;
    for (int a = 0; a < Element::num_nodes; ++a) X.col(a) = nodes_.col(elements_(a, e));
    return X;
  }

  std::array<Index, 2> cell_of(const Eigen::Vector2d& x) const {
    std::array<Index, 2> c{};
    for (int d = 0; d < 2; ++d) {
      const double t = std::floor((x[d] - origin_[d]) / cell_);
      c[d] = static_cast<Index>(std::clamp(t, 0.0, static_cast<double>(cells_[d] - 1)));
    }
    return c;
  }

  Eigen::Matrix2Xd nodes_;
  typename Mesh<Element>::Connectivity elements_;
  Eigen::Vector2d origin_;
  double cell_ = 1;
  std::array<Index, 2> cells_{1, 1};
  std::vector<Index> offsets_;  // CSR: elements of cell c are bucket_[offsets_[c] .. offsets_[c + 1])
  std::vector<Index> bucket_;
};

/// locate x in `mesh` with a locator built for this call (O(elements)); build an
/// ElementLocator once to locate many points.
/// @param mesh a valid mesh.
/// @param x, tolerance as for ElementLocator::locate.
/// @return as for ElementLocator::locate.
template <class Element>
ElementPoint locate(const Mesh<Element>& mesh, const Eigen::Vector2d& x, double tolerance = 0) {
  return ElementLocator<Element>(mesh).locate(x, tolerance);
}

}  // namespace efg::fem
