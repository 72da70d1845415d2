#pragma once
/// @file
/// Meshes for the FEM reference: Mesh<Element> with tagged boundary sides, a validity check, and
/// structured generators for the cantilever rectangle, the quarter plate with a hole and rings
/// between two star-shaped curves (the elastic annulus, the LV wall).
///
/// Element requirements (P1, Q4, P2 in efg/fem/{p1,q4,p2}.hpp provide them):
/// ~~~
///   name, num_nodes, num_vertices, order, is_simplex, num_sides, side_nodes, sides (local node
///   indices of each side: start, end[, middle], counter-clockwise), Values / Gradients types,
///   shape(xi), shape_gradients(xi) on the reference cell, stiffness_rule(affine),
///   accurate_rule(n).
/// ~~~

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/fem/p1.hpp"
#include "efg/fem/p2.hpp"
#include "efg/fem/q4.hpp"
#include "efg/fem/quadrature.hpp"
#include "efg/geometry/domain.hpp"

namespace efg::fem {

/// Shape functions of a boundary side on s in [-1, 1]; nodes (start, end[, middle]).
/// @tparam SideNodes 2 (linear side) or 3 (quadratic).
/// @param s position on the side, -1 at the start node, 1 at the end.
/// @return the SideNodes values, summing to 1.
template <int SideNodes>
Eigen::Matrix<double, SideNodes, 1> side_shape(double s) {
  static_assert(SideNodes == 2 || SideNodes == 3, "side_shape: sides have 2 or 3 nodes");
  Eigen::Matrix<double, SideNodes, 1> n;
  if constexpr (SideNodes == 2)
    n << (1 - s) / 2, (1 + s) / 2;
  else
    n << s * (s - 1) / 2, s * (s + 1) / 2, 1 - s * s;
  return n;
}

template <int SideNodes>
Eigen::Matrix<double, SideNodes, 1> side_shape_derivative(double s) {
  Eigen::Matrix<double, SideNodes, 1> d;
  if constexpr (SideNodes == 2)
    d << -0.5, 0.5;
  else
    d << s - 0.5, s + 0.5, -2 * s;
  return d;
}

/// Nodes, elements and tagged boundary sides of an Element (P1, Q4, P2).
template <class Element>
struct Mesh {
  using Connectivity = Eigen::Matrix<Index, Element::num_nodes, Eigen::Dynamic>;
  using Sides = Eigen::Matrix<Index, Element::side_nodes, Eigen::Dynamic>;

  Eigen::Matrix2Xd nodes;   ///< node positions, one column per node
  Connectivity elements;    ///< node indices of each element, one column per element
  /// Boundary sides by tag (the integer tags of efg/geometry/domain.hpp, boundary_tag::left
  /// etc.), each oriented with the domain on its left (outward normal = tangent turned clockwise).
  std::map<int, Sides> boundaries;

  /// @return the node count.
  Index num_nodes() const { return nodes.cols(); }
  /// @return the element count.
  Index num_elements() const { return elements.cols(); }
  /// @return 2 per node, DOF 2 node + component.
  Index num_dofs() const { return 2 * nodes.cols(); }

  /// @param tag a boundary tag of the mesh.
  /// @return its sides, one column each.
  /// @throws efg::Error naming the tags the mesh has when `tag` is not one of them.
  const Sides& boundary(int tag) const {
    const auto it = boundaries.find(tag);
    if (it == boundaries.end()) {
      std::string known;
      for (const auto& [name, sides] : boundaries) known += (known.empty() ? "" : ", ") + std::to_string(name);
      ::efg::detail::throw_error("fem mesh: no boundary tagged ", tag, "; the mesh has tags ", known);
    }
    return it->second;
  }

  /// @param e element, 0 <= e < num_elements() (unchecked).
  /// @return the node positions of element e as a 2 x num_nodes matrix.
  Eigen::Matrix<double, 2, Element::num_nodes> element_nodes(Index e) const {
    Eigen::Matrix<double, 2, Element::num_nodes> X;
    for (int a = 0; a < Element::num_nodes; ++a) X.col(a) = nodes.col(elements(a, e));
    return X;
  }

  /// @param x any point.
  /// @return the index of the node closest to x (efg::Error on an empty mesh).
  Index nearest_node(const Eigen::Vector2d& x) const {
    EFG_REQUIRE(num_nodes() > 0, "fem mesh: nearest_node on an empty mesh");
    Index best = 0;
    (nodes.colwise() - x).colwise().squaredNorm().minCoeff(&best);
    return best;
  }
};

namespace detail {

/// Whether a P2 element's middle nodes sit at the midpoints of straight sides (then the map is
/// affine); linear elements: whether the map is affine (triangle always, Q4 a parallelogram).
/// @param X the element's node positions.
/// @return true when the map from the reference cell is affine.
template <class Element>
bool is_affine(const Eigen::Matrix<double, 2, Element::num_nodes>& X) {
  const double h = (X.col(1) - X.col(0)).norm() + (X.col(2) - X.col(1)).norm();
  if constexpr (Element::order == 2) {
    for (const auto& side : Element::sides)
      if ((X.col(side[2]) - (X.col(side[0]) + X.col(side[1])) / 2).norm() > 1e-12 * h) return false;
    return true;
  } else if constexpr (!Element::is_simplex) {
    return (X.col(0) + X.col(2) - X.col(1) - X.col(3)).norm() <= 1e-12 * h;
  } else {
    return true;
  }
}

}  // namespace detail

/// Checks node indices, finite coordinates, boundary sides, and that every element has a
/// positive Jacobian at its vertices and its stiffness quadrature points (no degenerate or
/// inverted element). Throws efg::Error naming the element.
/// @param mesh the mesh to check.
template <class Element>
void validate(const Mesh<Element>& mesh) {
  const Index n = mesh.num_nodes();
  EFG_REQUIRE(n > 0 && mesh.num_elements() > 0, "fem mesh (", Element::name, "): ", n, " nodes and ",
              mesh.num_elements(), " elements; expected a non-empty mesh");
  EFG_REQUIRE(mesh.nodes.allFinite(), "fem mesh (", Element::name, "): node coordinates must be finite");
  for (Index e = 0; e < mesh.num_elements(); ++e)
    for (int a = 0; a < Element::num_nodes; ++a)
      EFG_REQUIRE(mesh.elements(a, e) >= 0 && mesh.elements(a, e) < n, "fem mesh (", Element::name, "): element ", e,
                  " refers to node ", mesh.elements(a, e), "; expected 0 <= node < ", n);
  for (const auto& [tag, sides] : mesh.boundaries)
    for (Index k = 0; k < sides.size(); ++k)
      EFG_REQUIRE(sides(k) >= 0 && sides(k) < n, "fem mesh (", Element::name, "): boundary tag ", tag,
                  " refers to node ", sides(k), "; expected 0 <= node < ", n);

  // Checked points: the vertices and the stiffness quadrature points.
  Eigen::Matrix2Xd vertices(2, Element::num_vertices);
  if constexpr (Element::is_simplex)
    vertices << 0, 1, 0, 0, 0, 1;
  else
    vertices << -1, 1, 1, -1, -1, -1, 1, 1;
  for (Index e = 0; e < mesh.num_elements(); ++e) {
    const auto X = mesh.element_nodes(e);
    double h2 = 0;
    for (int a = 0; a < Element::num_vertices; ++a)
      h2 = std::max(h2, (X.col(a) - X.col((a + 1) % Element::num_vertices)).squaredNorm());
    const QuadratureRule rule = Element::stiffness_rule(detail::is_affine<Element>(X));
    for (int set = 0; set < 2; ++set) {
      const Eigen::Matrix2Xd& points = set == 0 ? vertices : rule.points;
      for (Index q = 0; q < points.cols(); ++q) {
        const Eigen::Matrix2d J = X * Element::shape_gradients(points.col(q)).transpose();
        const double det = J.determinant();
        EFG_REQUIRE(det > 1e-12 * h2, "fem mesh (", Element::name, "): element ", e,
                    " is degenerate or inverted: det J = ", det, " at reference point (", points(0, q), ", ",
                    points(1, q), "), nodes ", mesh.elements.col(e).transpose(),
                    "; expected a positive Jacobian (counter-clockwise, non-collinear nodes)");
      }
    }
  }
}

/// A structured mesh of the image of [0, 1]^2 under `map` (orientation preserving), with nx x ny
/// cells (each split into two triangles for P1 / P2, along the diagonal from (i, j) to
/// (i + 1, j + 1)). P2 middle nodes are the midpoints of the straight sides. The sides s = 0,
/// s = 1, t = 0, t = 1 get the tags side_tags[0..3] (distinct).
/// @param nx, ny cells along s and t, >= 1 (at most 2e7 cells).
/// @param map (s, t) -> x, orientation preserving, so that no element is inverted.
/// @param side_tags tags of s = 0, s = 1, t = 0, t = 1.
/// @return the validated mesh.
template <class Element>
Mesh<Element> structured_mesh(Index nx, Index ny, const std::function<Eigen::Vector2d(double, double)>& map,
                              const std::array<int, 4>& side_tags) {
  EFG_REQUIRE(nx >= 1 && ny >= 1, "structured_mesh (", Element::name, "): ", nx, " x ", ny,
              " cells; expected at least 1 x 1");
  EFG_REQUIRE(nx <= 100000 && ny <= 100000 && nx * ny <= 20000000, "structured_mesh (", Element::name, "): ", nx,
              " x ", ny, " cells is too many; expected at most 2e7 cells");
  for (int a = 0; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b)
      EFG_REQUIRE(side_tags[a] != side_tags[b], "structured_mesh: side tags ", side_tags[a], " repeated; expected four distinct tags");
  constexpr int p = Element::order;
  const Index gx = p * nx + 1, gy = p * ny + 1;
  auto id = [gx](Index i, Index j) { return i + gx * j; };
  Mesh<Element> mesh;
  mesh.nodes.resize(2, gx * gy);
  for (Index j = 0; j < gy; j += p)
    for (Index i = 0; i < gx; i += p) mesh.nodes.col(id(i, j)) = map(double(i) / (gx - 1), double(j) / (gy - 1));
  if constexpr (p == 2) {
    for (Index j = 0; j < gy; ++j)
      for (Index i = 0; i < gx; ++i) {
        if (i % 2 == 0 && j % 2 == 0) continue;
        const Index i0 = i - i % 2, j0 = j - j % 2, i1 = i0 + (i % 2) * 2, j1 = j0 + (j % 2) * 2;
        mesh.nodes.col(id(i, j)) = (mesh.nodes.col(id(i0, j0)) + mesh.nodes.col(id(i1, j1))) / 2;
      }
  }

  const Index cells = nx * ny;
  mesh.elements.resize(Element::num_nodes, Element::is_simplex ? 2 * cells : cells);
  for (Index cj = 0; cj < ny; ++cj)
    for (Index ci = 0; ci < nx; ++ci) {
      const Index i = p * ci, j = p * cj, c = ci + nx * cj;
      const Index v00 = id(i, j), v10 = id(i + p, j), v11 = id(i + p, j + p), v01 = id(i, j + p);
      if constexpr (std::is_same_v<Element, Q4>) {
        mesh.elements.col(c) << v00, v10, v11, v01;
      } else if constexpr (p == 1) {
        mesh.elements.col(2 * c) << v00, v10, v11;
        mesh.elements.col(2 * c + 1) << v00, v11, v01;
      } else {
        mesh.elements.col(2 * c) << v00, v10, v11, id(i + 1, j), id(i + 2, j + 1), id(i + 1, j + 1);
        mesh.elements.col(2 * c + 1) << v00, v11, v01, id(i + 1, j + 1), id(i + 1, j + 2), id(i, j + 1);
      }
    }

  // Sides oriented with the domain on the left: t0 along +s, s1 along +t, t1 along -s, s0 along -t.
  auto side_list = [&](Index count, auto node_at) {
    typename Mesh<Element>::Sides sides(Element::side_nodes, count);
    for (Index k = 0; k < count; ++k) {
      sides(0, k) = node_at(p * k);
      sides(1, k) = node_at(p * k + p);
      if constexpr (p == 2) sides(2, k) = node_at(p * k + 1);
    }
    return sides;
  };
  mesh.boundaries[side_tags[2]] = side_list(nx, [&](Index k) { return id(k, 0); });
  mesh.boundaries[side_tags[1]] = side_list(ny, [&](Index k) { return id(gx - 1, k); });
  mesh.boundaries[side_tags[3]] = side_list(nx, [&](Index k) { return id(gx - 1 - k, gy - 1); });
  mesh.boundaries[side_tags[0]] = side_list(ny, [&](Index k) { return id(0, gy - 1 - k); });
  return mesh;
}

/// The rectangle [lower, upper] with nx x ny cells, sides tagged as Domain2D::rectangle does.
/// @param lower, upper finite corners, upper > lower in x and y.
/// @param nx, ny cells per direction, >= 1.
/// @param tags the four sides' tags.
/// @return the mesh.
template <class Element>
Mesh<Element> rectangle_mesh(const Eigen::Vector2d& lower, const Eigen::Vector2d& upper, Index nx, Index ny,
                             const RectangleTags& tags = {}) {
  EFG_REQUIRE(lower.allFinite() && upper.allFinite() && upper.x() > lower.x() && upper.y() > lower.y(),
              "rectangle_mesh: corners (", lower.x(), ", ", lower.y(), ") and (", upper.x(), ", ", upper.y(),
              "); expected finite corners with upper > lower in x and y");
  return structured_mesh<Element>(
      nx, ny,
      [&](double s, double t) {
        return Eigen::Vector2d(lower.x() + s * (upper.x() - lower.x()), lower.y() + t * (upper.y() - lower.y()));
      },
      {tags.left, tags.right, tags.bottom, tags.top});
}

/// The quarter plate [0, side]^2 minus the disc of `radius` at the origin, as one mapped grid:
/// s runs from the hole (s = 0) to the outer edges (s = 1) with nodes at s^grading (grading > 1
/// packs them towards the hole), t runs counter-clockwise from y = 0 to x = 0; the straight line
/// from the arc point at angle t pi/2 to the outer point at arc length 2 t side along
/// (side, 0) -> (side, side) -> (0, side). n_angular must be even so the corner is a node. P2
/// middle nodes on the hole lie on the circle. Tags as Domain2D::quarter_plate_with_hole: y = 0
/// bottom, x = side right, y = side top, x = 0 left, the arc hole_tag.
/// @param side > radius, the plate's edge length.
/// @param radius > 0, the hole's.
/// @param n_radial cells from the hole out, >= 1.
/// @param n_angular cells around, even.
/// @param grading 1..4 (1: uniform in s).
/// @param tags the straight sides' tags.
/// @param hole_tag the arc's tag.
/// @return the mesh.
template <class Element>
Mesh<Element> quarter_plate_with_hole_mesh(double side, double radius, Index n_radial, Index n_angular,
                                           double grading = 1.0, const RectangleTags& tags = {},
                                           int hole_tag = boundary_tag::hole) {
  EFG_REQUIRE(std::isfinite(side) && std::isfinite(radius) && radius > 0 && side > radius,
              "quarter_plate_with_hole_mesh: side = ", side, ", radius = ", radius, "; expected 0 < radius < side");
  EFG_REQUIRE(n_angular >= 2 && n_angular % 2 == 0, "quarter_plate_with_hole_mesh: n_angular = ", n_angular,
              "; expected an even number >= 2 (the corner (side, side) must be a node)");
  EFG_REQUIRE(std::isfinite(grading) && grading >= 1 && grading <= 4, "quarter_plate_with_hole_mesh: grading = ",
              grading, "; expected 1 <= grading <= 4");
  EFG_REQUIRE(tags.right != tags.top, "quarter_plate_with_hole_mesh: right and top tags are both ", tags.top,
              "; expected distinct tags");
  const double half_pi = 1.57079632679489661923;
  // The outer side s = 1 first gets the right tag for all of it, then its second half is moved to top.
  Mesh<Element> mesh = structured_mesh<Element>(
      n_radial, n_angular,
      [&](double s, double t) {
        const Eigen::Vector2d inner(radius * std::cos(t * half_pi), radius * std::sin(t * half_pi));
        const Eigen::Vector2d outer =
            t <= 0.5 ? Eigen::Vector2d(side, 2 * t * side) : Eigen::Vector2d((2 - 2 * t) * side, side);
        const double r = std::pow(s, grading);
        return Eigen::Vector2d((1 - r) * inner + r * outer);
      },
      {hole_tag, tags.right, tags.bottom, tags.left});
  EFG_REQUIRE(mesh.boundaries.count(tags.top) == 0, "quarter_plate_with_hole_mesh: top tag ", tags.top,
              " repeats another tag; expected five distinct tags");
  if constexpr (Element::order == 2) {
    const auto& hole = mesh.boundaries.at(hole_tag);
    for (Index k = 0; k < hole.cols(); ++k)
      mesh.nodes.col(hole(2, k)) *= radius / mesh.nodes.col(hole(2, k)).norm();
  }
  using Sides = typename Mesh<Element>::Sides;
  const Sides outer = mesh.boundaries.at(tags.right);
  const Index half = outer.cols() / 2;
  mesh.boundaries[tags.right] = outer.leftCols(half);
  mesh.boundaries[tags.top] = outer.rightCols(outer.cols() - half);
  return mesh;
}

/// A ring as one mapped grid, periodic around: node (i, j) lies at radial fraction i / n_radial
/// on the ray from `centre` at angle 2 pi j / n_angular (counter-clockwise from +x), between
/// radius inner_radius(angle) and outer_radius(angle). n_radial x n_angular cells (P1 / P2: two
/// triangles each); P2 middle nodes at the midpoints of straight sides. Inner sides get
/// inner_tag, outer sides outer_tag, both oriented with the body on the left. Requires
/// 0 < inner_radius < outer_radius at every node angle.
/// @param inner_radius, outer_radius radius as a function of the angle (radians, from +x).
/// @param centre finite.
/// @param n_radial >= 1 cells across the ring.
/// @param n_angular >= 3 cells around.
/// @param inner_tag, outer_tag the boundaries' tags.
/// @return the mesh.
template <class Element>
Mesh<Element> ring_mesh(const std::function<double(double)>& inner_radius, const std::function<double(double)>& outer_radius,
                        const Eigen::Vector2d& centre, Index n_radial, Index n_angular, int inner_tag = boundary_tag::inner,
                        int outer_tag = boundary_tag::outer) {
  EFG_REQUIRE(centre.allFinite(), "ring_mesh: centre (", centre.x(), ", ", centre.y(), ") is not finite");
  EFG_REQUIRE(n_radial >= 1 && n_angular >= 3, "ring_mesh: ", n_radial, " x ", n_angular,
              " cells (radial x around); expected at least 1 x 3");
  EFG_REQUIRE(n_radial <= 100000 && n_angular <= 100000, "ring_mesh: ", n_radial, " x ", n_angular,
              " cells is too many; expected at most 1e5 each way");
  EFG_REQUIRE(inner_tag != outer_tag, "ring_mesh: inner and outer tags are both ", inner_tag, "; expected distinct tags");
  const double two_pi = 6.28318530717958647692;
  const Index angles = Element::order * n_angular;
  auto angle_of = [&](Index j) { return two_pi * static_cast<double>(j) / static_cast<double>(angles); };
  std::vector<double> r_in(static_cast<std::size_t>(angles)), r_out(static_cast<std::size_t>(angles));
  for (Index j = 0; j < angles; j += Element::order) {
    const double a = inner_radius(angle_of(j)), b = outer_radius(angle_of(j));
    EFG_REQUIRE(std::isfinite(a) && std::isfinite(b) && a > 0 && b > a, "ring_mesh: at angle ", angle_of(j),
                " rad the radii are inner ", a, ", outer ", b, "; expected finite 0 < inner < outer");
    r_in[static_cast<std::size_t>(j)] = a;
    r_out[static_cast<std::size_t>(j)] = b;
  }
  // Two tags for the cut line (angle 0 = 2 pi) while the grid is open; removed below.
  int cut[2] = {0, 0};
  for (int c = std::numeric_limits<int>::min(), found = 0; found < 2; ++c)
    if (c != inner_tag && c != outer_tag) cut[found++] = c;
  Mesh<Element> mesh = structured_mesh<Element>(
      n_radial, n_angular,
      [&](double s, double t) {
        const Index j = static_cast<Index>(std::lround(t * static_cast<double>(angles))) % angles;
        const double r = (1 - s) * r_in[static_cast<std::size_t>(j)] + s * r_out[static_cast<std::size_t>(j)];
        return Eigen::Vector2d(centre + r * Eigen::Vector2d(std::cos(angle_of(j)), std::sin(angle_of(j))));
      },
      {inner_tag, outer_tag, cut[0], cut[1]});
  // Close the grid: the last row of nodes (angle 2 pi) is the first one (angle 0).
  const Index kept = (Element::order * n_radial + 1) * angles;
  auto wrap = [kept](Index node) { return node >= kept ? node - kept : node; };
  mesh.nodes.conservativeResize(2, kept);
  for (Index k = 0; k < mesh.elements.size(); ++k) mesh.elements(k) = wrap(mesh.elements(k));
  mesh.boundaries.erase(cut[0]);
  mesh.boundaries.erase(cut[1]);
  for (auto& entry : mesh.boundaries)
    for (Index k = 0; k < entry.second.size(); ++k) entry.second(k) = wrap(entry.second(k));
  validate(mesh);
  return mesh;
}

namespace detail {

// Distance from c along direction d to the one crossing with closed polygon P; throws unless
// there is exactly one (P star-shaped about c).
inline double ray_crossing(const Eigen::Matrix2Xd& P, const Eigen::Vector2d& c, const Eigen::Vector2d& d, const char* name) {
  double distance = -1;
  int hits = 0;
  for (Index k = 0, n = P.cols(); k < n; ++k) {
    const Eigen::Vector2d a = P.col(k), e = P.col((k + 1) % n) - a, w = a - c;
    const double den = d.x() * e.y() - d.y() * e.x();
    if (den == 0) continue;  // parallel edge
    const double t = (w.x() * e.y() - w.y() * e.x()) / den;  // along the ray
    const double s = (w.x() * d.y() - w.y() * d.x()) / den;  // along the edge, half-open [0, 1)
    if (t > 0 && s >= 0 && s < 1) {
      ++hits;
      distance = t;
    }
  }
  EFG_REQUIRE(hits == 1, "ring_mesh: the ray from the centre (", c.x(), ", ", c.y(), ") along (", d.x(), ", ", d.y(),
              ") meets the ", name, " polygon ", hits, " times; expected once (a polygon star-shaped about the centre)");
  return distance;
}

}  // namespace detail

/// The ring between closed polygons `inner` and `outer` (2 x n vertices, either orientation),
/// both star-shaped about `centre`: the radii of the overload above are where each ray from
/// `centre` crosses them. Throws efg::Error when a ray meets a polygon other than once, or
/// meets the outer one first.
/// @param inner, outer closed polygons, at least 3 finite vertices each.
/// @param centre a point both are star-shaped about.
/// @param n_radial, n_angular as for the overload above (ring_cells gives them for a spacing).
/// @param inner_tag, outer_tag the boundaries' tags.
/// @return the mesh.
template <class Element>
Mesh<Element> ring_mesh(const Eigen::Matrix2Xd& inner, const Eigen::Matrix2Xd& outer, const Eigen::Vector2d& centre,
                        Index n_radial, Index n_angular, int inner_tag = boundary_tag::inner,
                        int outer_tag = boundary_tag::outer) {
  EFG_REQUIRE(inner.cols() >= 3 && outer.cols() >= 3 && inner.allFinite() && outer.allFinite(), "ring_mesh: polygons of ",
              inner.cols(), " and ", outer.cols(), " vertices; expected finite polygons of at least 3 vertices each");
  auto along = [](double angle) { return Eigen::Vector2d(std::cos(angle), std::sin(angle)); };
  return ring_mesh<Element>([&](double a) { return detail::ray_crossing(inner, centre, along(a), "inner"); },
                            [&](double a) { return detail::ray_crossing(outer, centre, along(a), "outer"); }, centre,
                            n_radial, n_angular, inner_tag, outer_tag);
}

/// Cell counts (n_radial, n_angular) for ring_mesh between closed polygons `inner` and `outer`
/// with cells about `spacing` across: n_angular = outer perimeter / spacing (at least 8),
/// n_radial = mean wall thickness / spacing (at least 1), the thickness being the area between
/// the polygons over their mean perimeter.
/// @param inner, outer closed polygons.
/// @param spacing > 0, the target cell size.
/// @return (n_radial, n_angular).
inline std::pair<Index, Index> ring_cells(const Eigen::Matrix2Xd& inner, const Eigen::Matrix2Xd& outer, double spacing) {
  EFG_REQUIRE(std::isfinite(spacing) && spacing > 0, "ring_cells: spacing = ", spacing, "; expected a positive length");
  EFG_REQUIRE(inner.cols() >= 3 && outer.cols() >= 3 && inner.allFinite() && outer.allFinite(), "ring_cells: polygons of ",
              inner.cols(), " and ", outer.cols(), " vertices; expected finite polygons of at least 3 vertices each");
  auto perimeter_and_area = [](const Eigen::Matrix2Xd& P) {
    double length = 0, twice_area = 0;
    for (Index k = 0, n = P.cols(); k < n; ++k) {
      const Eigen::Vector2d a = P.col(k), b = P.col((k + 1) % n);
      length += (b - a).norm();
      twice_area += a.x() * b.y() - b.x() * a.y();
    }
    return std::pair<double, double>(length, std::abs(twice_area) / 2);
  };
  const auto [inner_length, inner_area] = perimeter_and_area(inner);
  const auto [outer_length, outer_area] = perimeter_and_area(outer);
  const double wall = std::abs(outer_area - inner_area) / ((inner_length + outer_length) / 2);
  return {std::max<Index>(1, std::lround(wall / spacing)), std::max<Index>(8, std::lround(outer_length / spacing))};
}

}  // namespace efg::fem
