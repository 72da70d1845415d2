// fem::mass_matrix (consistent, both components: sums to density x area, exact kinetic energy of
// a linear field, symmetric, components uncoupled) and fem::ElementLocator / fem::locate (the
// right element and reference point on the ring mesh, affine and not; tolerance; points outside
// are an efg::Error naming them).
#include <cmath>
#include <random>
#include <string>

#include <Eigen/Eigenvalues>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "efg/fem/elasticity.hpp"
#include "efg/fem/locate.hpp"
#include "efg/integration/gauss.hpp"
#include "support/error_of.hpp"
#include "support/mesh_area.hpp"
#include "support/type_names.hpp"

namespace mass_locate_test {

using efg::Index;
using efg::fem::P1;
using efg::fem::P2;
using efg::fem::Q4;
using testing::AllOf;
using testing::HasSubstr;

template <class T>
class MassOf : public ::testing::Test {};
using Elements = ::testing::Types<P1, Q4, P2>;
TYPED_TEST_SUITE(MassOf, Elements, efg::test::NamedTypes);

TYPED_TEST(MassOf, SumsToDensityTimesAreaPerComponentAndIsSymmetric) {
  using E = TypeParam;
  const auto mesh = efg::fem::ring_mesh<E>([](double t) { return 2 + 0.5 * std::cos(2 * t); },
                                           [](double t) { return 4 + std::cos(t); }, {5, -3}, 2, 16);
  const double density = 1.7;
  const efg::SparseMatrix M = efg::fem::mass_matrix(mesh, density);
  ASSERT_EQ(M.rows(), mesh.num_dofs());
  ASSERT_EQ(M.cols(), mesh.num_dofs());
  const Eigen::MatrixXd D(M);
  EXPECT_LT((D - D.transpose()).cwiseAbs().maxCoeff(), 1e-14 * D.cwiseAbs().maxCoeff());
  double sum[2][2] = {{0, 0}, {0, 0}};
  for (Index i = 0; i < D.rows(); ++i)
    for (Index j = 0; j < D.cols(); ++j) sum[i % 2][j % 2] += D(i, j);
  const double expected = density * efg::test::mesh_area(mesh);
  EXPECT_NEAR(sum[0][0], expected, 1e-12 * expected);
  EXPECT_NEAR(sum[1][1], expected, 1e-12 * expected);
  EXPECT_EQ(sum[0][1], 0.0) << "the components are not coupled";
  EXPECT_EQ(sum[1][0], 0.0);
  // Positive definite: the smallest eigenvalue of the consistent mass matrix is positive.
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(D).eigenvalues().minCoeff(), 0.0);
}

// U^T M U = density int |v|^2 dA for the linear field v = (1 + 2x - y, 0.5x + 3y) on
// [0, 2] x [0, 1], which every element reproduces; the integral by 3 x 3 Gauss (exact for the
// quadratic |v|^2), independent of the element code.
TYPED_TEST(MassOf, KineticEnergyOfALinearFieldIsExact) {
  using E = TypeParam;
  const auto mesh = efg::fem::rectangle_mesh<E>({0, 0}, {2, 1}, 5, 3);
  auto v = [](const Eigen::Vector2d& x) { return Eigen::Vector2d(1 + 2 * x.x() - x.y(), 0.5 * x.x() + 3 * x.y()); };
  Eigen::VectorXd U(mesh.num_dofs());
  for (Index i = 0; i < mesh.num_nodes(); ++i) U.segment<2>(2 * i) = v(mesh.nodes.col(i));
  const double density = 0.8;
  const double energy = U.dot(efg::fem::mass_matrix(mesh, density) * U);
  const efg::GaussRule1D g = efg::gauss_legendre(3);
  double exact = 0;
  for (Index i = 0; i < 3; ++i)
    for (Index j = 0; j < 3; ++j) {
      const Eigen::Vector2d x(1 + g.points[i], 0.5 + 0.5 * g.points[j]);  // [-1, 1]^2 -> [0, 2] x [0, 1]
      exact += g.weights[i] * g.weights[j] * 0.5 * v(x).squaredNorm();
    }
  exact *= density;
  EXPECT_NEAR(energy, exact, 1e-12 * exact);
}

TEST(Mass, BadDensityIsNamed) {
  const auto mesh = efg::fem::rectangle_mesh<P1>({0, 0}, {1, 1}, 2, 2);
  EXPECT_THAT(efg::test::error_of([&] { efg::fem::mass_matrix(mesh, 0.0); }), HasSubstr("density = 0"));
  EXPECT_THAT(efg::test::error_of([&] { efg::fem::mass_matrix(mesh, std::nan("")); }), HasSubstr("density = nan"));
}

template <class T>
class LocateOf : public ::testing::Test {};
TYPED_TEST_SUITE(LocateOf, Elements, efg::test::NamedTypes);

// Random points of every element of the ring mesh (Q4 and P2 elements there are not affine:
// trapezoids, curved-free P2 on chords) are found in that element (or a neighbour, on a shared
// side) at the reference point that maps back to them.
TYPED_TEST(LocateOf, FindsTheElementAndReferencePointOnTheRing) {
  using E = TypeParam;
  const auto mesh = efg::fem::ring_mesh<E>([](double t) { return 20 + 3 * std::cos(2 * t); },
                                           [](double t) { return 35 + 4 * std::sin(t); }, {64, 60}, 4, 40);
  const efg::fem::ElementLocator<E> locator(mesh);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0, 1);
  for (Index e = 0; e < mesh.num_elements(); ++e) {
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector2d xi(unit(rng), unit(rng));
      if constexpr (E::is_simplex) {
        if (xi.sum() > 1) xi = Eigen::Vector2d(1 - xi.y(), 1 - xi.x());
      } else {
        xi = 2 * xi - Eigen::Vector2d::Ones();
      }
      xi *= 0.98;  // off the sides, so the element is the only one
      if constexpr (E::is_simplex) xi += Eigen::Vector2d::Constant(0.01 / 3);
      const Eigen::Vector2d x = mesh.element_nodes(e) * E::shape(xi);
      const efg::fem::ElementPoint p = locator.locate(x);
      ASSERT_EQ(p.element, e) << "point (" << x.transpose() << ")";
      EXPECT_NEAR((p.xi - xi).norm(), 0.0, 1e-10);
      EXPECT_EQ(p.distance, 0.0);
    }
  }
  // A node (shared by up to six elements) is found in one of them, at one of its vertices.
  const Eigen::Vector2d node = mesh.nodes.col(mesh.elements(0, 5));
  const efg::fem::ElementPoint at_node = locator.locate(node);
  EXPECT_NEAR((mesh.element_nodes(at_node.element) * E::shape(at_node.xi) - node).norm(), 0.0, 1e-9);
  // The free function builds a locator for the one call.
  EXPECT_EQ(efg::fem::locate(mesh, mesh.element_nodes(17) * E::shape(E::is_simplex ? Eigen::Vector2d(0.3, 0.3)
                                                                                    : Eigen::Vector2d(0.1, -0.2)))
                .element,
            17);
}

// Outside the ring (the hole, beyond the outer side, far away, not finite): an efg::Error
// naming the point; just outside the outer side with a tolerance: the nearest element, its
// distance, and the linear map extended (P1).
TEST(Locate, OutsideIsNamedAndToleranceExtends) {
  const Eigen::Vector2d c(64, 60);
  const auto mesh = efg::fem::ring_mesh<P1>([](double) { return 20.0; }, [](double) { return 35.0; }, c, 4, 40);
  const efg::fem::ElementLocator<P1> locator(mesh);
  auto message = [&](const Eigen::Vector2d& x, double tolerance = 0) {
    return efg::test::error_of([&] { locator.locate(x, tolerance); });
  };
  EXPECT_THAT(message(c), AllOf(HasSubstr("x = (64, 60) is outside the mesh"), HasSubstr("P1, 320 elements")));
  EXPECT_THAT(message({1000, -5}), HasSubstr("x = (1000, -5) is outside"));
  EXPECT_THAT(message(c + Eigen::Vector2d(35.5, 0), 0.2), HasSubstr("none within 0.2"));
  EXPECT_THAT(message({std::nan(""), 0}), HasSubstr("expected a finite point"));
  EXPECT_THAT(message({70, 60}, -1), HasSubstr("tolerance = -1"));
  // Node 0 of the outer row sits at angle 0 on the circle; halfway along its side to the next
  // node the chord lies inside the circle by 35 (1 - cos(pi / 40)) = 0.108.
  const double half = 3.14159265358979323846 / 40;
  const Eigen::Vector2d on_circle = c + 35 * Eigen::Vector2d(std::cos(half), std::sin(half));
  EXPECT_THAT(message(on_circle), HasSubstr("outside the mesh"));
  const efg::fem::ElementPoint p = locator.locate(on_circle, 0.5);
  EXPECT_NEAR(p.distance, 35 * (1 - std::cos(half)), 1e-9);
  EXPECT_NEAR((mesh.element_nodes(p.element) * P1::shape(p.xi) - on_circle).norm(), 0.0, 1e-9) << "the map extended";
  EXPECT_LT(P1::shape(p.xi).minCoeff(), 0.0) << "a barycentric coordinate is negative outside";
}

}  // namespace mass_locate_test
