// Structured meshes: counts, areas, boundary tags with outward normals, P2 middle nodes on the
// hole; validate() names degenerate / inverted elements and bad indices.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "efg/fem/mesh.hpp"
#include "support/error_of.hpp"
#include "support/mesh_area.hpp"
#include "support/type_names.hpp"

namespace {

using efg::Index;
using efg::fem::P1;
using efg::fem::P2;
using efg::fem::Q4;
using efg::test::mesh_area;

template <class Element>
std::string message_of_validate(const efg::fem::Mesh<Element>& mesh) {
  try {
    efg::fem::validate(mesh);
  } catch (const efg::Error& e) {
    return e.what();
  }
  return "no error";
}

template <class T>
class MeshOf : public ::testing::Test {};
using Elements = ::testing::Types<P1, Q4, P2>;
TYPED_TEST_SUITE(MeshOf, Elements, efg::test::NamedTypes);

TYPED_TEST(MeshOf, RectangleCountsAreaAndBoundaries) {
  using E = TypeParam;
  const auto mesh = efg::fem::rectangle_mesh<E>({0, -6}, {48, 6}, 8, 2);
  const Index grid = E::order * 8 + 1, grid_y = E::order * 2 + 1;
  EXPECT_EQ(mesh.num_nodes(), grid * grid_y);
  EXPECT_EQ(mesh.num_elements(), E::is_simplex ? 32 : 16);
  EXPECT_NO_THROW(efg::fem::validate(mesh));
  EXPECT_NEAR(mesh_area(mesh), 48.0 * 12.0, 1e-10);  // exact geometry, round-off
  // Each tagged side lies on its edge, and the outward normal (tangent turned clockwise) points out.
  namespace tag = efg::boundary_tag;
  const struct { int tag; Eigen::Vector2d normal; Index count; } expected[] = {
      {tag::left, {-1, 0}, 2}, {tag::right, {1, 0}, 2}, {tag::bottom, {0, -1}, 8}, {tag::top, {0, 1}, 8}};
  ASSERT_EQ(mesh.boundaries.size(), 4u);
  for (const auto& side : expected) {
    const auto& sides = mesh.boundary(side.tag);
    EXPECT_EQ(sides.cols(), side.count) << side.tag;
    for (Index k = 0; k < sides.cols(); ++k) {
      const Eigen::Vector2d t = mesh.nodes.col(sides(1, k)) - mesh.nodes.col(sides(0, k));
      EXPECT_NEAR((Eigen::Vector2d(t.y(), -t.x()).normalized() - side.normal).norm(), 0.0, 1e-14) << side.tag;
      if constexpr (E::side_nodes == 3) {
        const Eigen::Vector2d mid = (mesh.nodes.col(sides(0, k)) + mesh.nodes.col(sides(1, k))) / 2;
        EXPECT_NEAR((mesh.nodes.col(sides(2, k)) - mid).norm(), 0.0, 1e-13) << side.tag;
      }
    }
  }
  EXPECT_EQ(mesh.nearest_node({48, 0}), mesh.nearest_node({47.9, 0.1}));
  EXPECT_NEAR((mesh.nodes.col(mesh.nearest_node({48, 0})) - Eigen::Vector2d(48, 0)).norm(), 0.0, 1e-14);
}

TYPED_TEST(MeshOf, PlateWithHoleIsValidAndConvergesToTheTrueArea) {
  using E = TypeParam;
  // Area b^2 - pi a^2 / 4; the polygonal hole of the linear elements misses O(h^2) of it, the
  // quadratic hole O(h^4): the error must fall by ~4 (linear) or ~16 (P2) per halving.
  const double a = 1, b = 5, exact = b * b - 3.14159265358979323846 / 4;
  double previous = 0;
  for (Index n : {4, 8, 16}) {
    const auto mesh = efg::fem::quarter_plate_with_hole_mesh<E>(b, a, n, 2 * n, 1.5);
    EXPECT_NO_THROW(efg::fem::validate(mesh));
    const double error = std::abs(mesh_area(mesh) - exact);
    if (previous > 0) {
      EXPECT_GT(previous / error, E::order == 2 ? 12.0 : 3.5) << "n " << n;
    }
    previous = error;
    namespace tag = efg::boundary_tag;
    ASSERT_EQ(mesh.boundaries.size(), 5u);
    for (int t : {tag::hole, tag::bottom, tag::left, tag::right, tag::top}) EXPECT_EQ(mesh.boundary(t).cols(), t == tag::hole ? 2 * n : n) << t;
    const auto& hole = mesh.boundary(tag::hole);
    for (Index k = 0; k < hole.size(); ++k) EXPECT_NEAR(mesh.nodes.col(hole(k)).norm(), a, 1e-14);
    for (Index k = 0; k < mesh.boundary(tag::right).size(); ++k)
      EXPECT_NEAR(mesh.nodes(0, mesh.boundary(tag::right)(k)), b, 1e-14);
    for (Index k = 0; k < mesh.boundary(tag::top).size(); ++k)
      EXPECT_NEAR(mesh.nodes(1, mesh.boundary(tag::top)(k)), b, 1e-14);
    for (Index k = 0; k < mesh.boundary(tag::left).size(); ++k)
      EXPECT_NEAR(mesh.nodes(0, mesh.boundary(tag::left)(k)), 0.0, 1e-14);
    for (Index k = 0; k < mesh.boundary(tag::bottom).size(); ++k)
      EXPECT_NEAR(mesh.nodes(1, mesh.boundary(tag::bottom)(k)), 0.0, 1e-14);
  }
}

TYPED_TEST(MeshOf, RingIsPeriodicValidAndOriented) {
  using E = TypeParam;
  // Ellipse-like radii about (5, -3): inner 2 + 0.5 cos 2t, outer 4 + cos t (star-shaped).
  const Eigen::Vector2d c(5, -3);
  const Index nr = 3, na = 24;
  const auto mesh = efg::fem::ring_mesh<E>([](double t) { return 2 + 0.5 * std::cos(2 * t); },
                                           [](double t) { return 4 + std::cos(t); }, c, nr, na);
  EXPECT_EQ(mesh.num_nodes(), (E::order * nr + 1) * E::order * na);  // the seam is not doubled
  EXPECT_EQ(mesh.num_elements(), E::is_simplex ? 2 * nr * na : nr * na);
  namespace tag = efg::boundary_tag;
  ASSERT_EQ(mesh.boundaries.size(), 2u);
  for (int t : {tag::inner, tag::outer}) {
    const auto& sides = mesh.boundary(t);
    ASSERT_EQ(sides.cols(), na) << t;
    for (Index k = 0; k < na; ++k) {
      // A closed chain: each side starts where the previous one ended.
      EXPECT_EQ(sides(0, (k + 1) % na), sides(1, k)) << t;
      // Outward normal (tangent turned clockwise) points away from the centre on the outer
      // boundary and towards it on the inner one (the body is on the left).
      const Eigen::Vector2d a = mesh.nodes.col(sides(0, k)), b = mesh.nodes.col(sides(1, k));
      const Eigen::Vector2d n((b - a).y(), -(b - a).x());
      EXPECT_EQ(n.dot((a + b) / 2 - c) > 0, t == tag::outer) << t;
    }
  }
  // The area is that of the smooth ring, pi (4^2 + 1/2) - pi (2^2 + 1/8), less what the 24
  // chords of each boundary cut off (P2 middle nodes sit on the chords too).
  const double exact = 3.14159265358979323846 * (16.5 - 4.125);
  EXPECT_NEAR(mesh_area(mesh), exact, 0.5);
  EXPECT_LT(mesh_area(mesh), exact);
}

TEST(Mesh, RingFromPolygonsMatchesTheirRadii) {
  // Circles as 40-gons: ray crossings lie on the polygons, so the boundary nodes do too.
  const Eigen::Vector2d c(64, 64);
  auto circle = [&](double r, int n) {
    Eigen::Matrix2Xd p(2, n);
    for (int k = 0; k < n; ++k) {
      const double t = 6.283185307179586 * k / n + 0.01;
      p.col(k) = c + r * Eigen::Vector2d(std::cos(t), std::sin(t));
    }
    return p;
  };
  const auto mesh = efg::fem::ring_mesh<P1>(circle(20, 40), circle(35, 40), c, 4, 30);
  for (Index k = 0; k < mesh.boundary(efg::boundary_tag::inner).size(); ++k) {
    const double r = (mesh.nodes.col(mesh.boundary(efg::boundary_tag::inner)(k)) - c).norm();
    EXPECT_GT(r, 20 * std::cos(3.14159265358979 / 40) - 1e-9);
    EXPECT_LE(r, 20 + 1e-9);
  }
  // Clockwise input gives the same mesh.
  const auto reversed = efg::fem::ring_mesh<P1>(circle(20, 40).rowwise().reverse(), circle(35, 40).rowwise().reverse(), c, 4, 30);
  EXPECT_NEAR((reversed.nodes - mesh.nodes).norm(), 0.0, 1e-9);
}

// Cells about `spacing` across: circles of radius 20 and 30 (as 200-gons) at 2 px give
// 2 pi 30 / 2 = 94 cells around and 10 / 2 = 5 across the wall.
TEST(Mesh, RingCellsFollowTheSpacing) {
  auto circle = [](double r) {
    Eigen::Matrix2Xd p(2, 200);
    for (int k = 0; k < 200; ++k) p.col(k) = r * Eigen::Vector2d(std::cos(0.0314159265358979 * k), std::sin(0.0314159265358979 * k));
    return p;
  };
  const auto [n_radial, n_angular] = efg::fem::ring_cells(circle(20), circle(30), 2.0);
  EXPECT_EQ(n_radial, 5);
  EXPECT_EQ(n_angular, 94);
  const auto coarse = efg::fem::ring_cells(circle(20), circle(30), 100.0);
  EXPECT_EQ(coarse.first, 1) << "at least one cell across";
  EXPECT_EQ(coarse.second, 8) << "at least 8 around";
  EXPECT_NE(efg::test::error_of([&] { efg::fem::ring_cells(circle(20), circle(30), 0.0); }).find("spacing = 0"),
            std::string::npos);
}

TEST(Mesh, RingBadInputIsNamed) {
  auto message = [](auto&& make) { return efg::test::error_of(make); };
  auto one = [](double) { return 1.0; };
  auto two = [](double) { return 2.0; };
  EXPECT_NE(message([&] { efg::fem::ring_mesh<P1>(two, one, {0, 0}, 2, 8); }).find("expected finite 0 < inner < outer"),
            std::string::npos);
  EXPECT_NE(message([&] { efg::fem::ring_mesh<P1>(one, two, {0, 0}, 2, 2); }).find("2 x 2 cells"), std::string::npos);
  EXPECT_NE(message([&] { efg::fem::ring_mesh<P1>(one, two, {0, 0}, 2, 8, 7, 7); }).find("tags are both 7"),
            std::string::npos);
  // A C-shaped outer polygon about the inner square: rays meet it twice or not at all.
  Eigen::Matrix2Xd inner(2, 4), c_shape(2, 8);
  inner << -1, 1, 1, -1, -1, -1, 1, 1;
  c_shape << -4, 4, 4, -2, -2, 4, 4, -4, -4, -4, -3, -3, 3, 3, 4, 4;
  EXPECT_NE(message([&] { efg::fem::ring_mesh<P1>(inner, c_shape, {0, 0}, 2, 16); }).find("meets the outer polygon"),
            std::string::npos);
}

TEST(Mesh, DegenerateAndInvertedElementsAreNamed) {
  auto mesh = efg::fem::rectangle_mesh<P1>({0, 0}, {2, 1}, 2, 1);
  // Collapse element 1 (nodes v00, v11, v01) by moving v11 onto the line through the others.
  auto collapsed = mesh;
  collapsed.nodes.col(collapsed.elements(1, 1)) = collapsed.nodes.col(collapsed.elements(0, 1));
  std::string message = message_of_validate(collapsed);
  EXPECT_NE(message.find("element 0"), std::string::npos) << message;  // shares the moved node
  EXPECT_NE(message.find("degenerate or inverted"), std::string::npos) << message;
  // Clockwise node order inverts the element.
  auto inverted = mesh;
  std::swap(inverted.elements(1, 2), inverted.elements(2, 2));
  message = message_of_validate(inverted);
  EXPECT_NE(message.find("element 2"), std::string::npos) << message;
  // A Q4 folded into a bow tie has a negative Jacobian at a corner.
  auto quad = efg::fem::rectangle_mesh<Q4>({0, 0}, {1, 1}, 1, 1);
  std::swap(quad.elements(2, 0), quad.elements(3, 0));
  message = message_of_validate(quad);
  EXPECT_NE(message.find("element 0"), std::string::npos) << message;
  // A P2 middle node pushed past the vertex folds the element.
  auto p2 = efg::fem::rectangle_mesh<P2>({0, 0}, {1, 1}, 1, 1);
  p2.nodes.col(p2.elements(3, 0)) = Eigen::Vector2d(1.2, -0.1);
  message = message_of_validate(p2);
  EXPECT_NE(message.find("degenerate or inverted"), std::string::npos) << message;
}

TEST(Mesh, BadIndicesTagsAndParametersAreNamed) {
  auto mesh = efg::fem::rectangle_mesh<Q4>({0, 0}, {1, 1}, 2, 2);
  auto bad = mesh;
  bad.elements(3, 1) = 99;
  std::string message = message_of_validate(bad);
  EXPECT_NE(message.find("refers to node 99"), std::string::npos) << message;
  bad = mesh;
  bad.boundaries[efg::boundary_tag::left](0, 0) = -1;
  message = message_of_validate(bad);
  EXPECT_NE(message.find("boundary tag 4 refers to node -1"), std::string::npos) << message;
  try {
    mesh.boundary(efg::boundary_tag::hole);
    ADD_FAILURE() << "unknown tag accepted";
  } catch (const efg::Error& e) {
    message = e.what();
    EXPECT_NE(message.find("no boundary tagged 5"), std::string::npos) << message;
    EXPECT_NE(message.find("the mesh has tags 1, 2, 3, 4"), std::string::npos) << message;  // what exists
  }
  efg::RectangleTags same;
  same.top = same.bottom;
  EXPECT_THROW(efg::fem::rectangle_mesh<P1>({0, 0}, {1, 1}, 2, 2, same), efg::Error);
  EXPECT_THROW(efg::fem::quarter_plate_with_hole_mesh<P1>(5, 1, 4, 4, 1.0, {}, efg::boundary_tag::top), efg::Error);
  try {
    efg::fem::quarter_plate_with_hole_mesh<P1>(5, 1, 4, 3);
    ADD_FAILURE() << "odd n_angular accepted";
  } catch (const efg::Error& e) {
    EXPECT_NE(std::string(e.what()).find("n_angular = 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(efg::fem::quarter_plate_with_hole_mesh<P1>(1, 2, 4, 4), efg::Error);  // side < radius
  EXPECT_THROW(efg::fem::rectangle_mesh<P1>({0, 0}, {1, 1}, 0, 3), efg::Error);
  EXPECT_THROW(efg::fem::rectangle_mesh<P1>({0, 0}, {-1, 1}, 2, 3), efg::Error);
}

}  // namespace
