// Boundary quadrature: perimeters, normals, integrals along tagged segments.
#include "efg/integration/boundary.hpp"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "support/fpe_guard.hpp"
#include "support/expect_error.hpp"

namespace {

using efg::Domain2D;
using efg::Index;
using Eigen::Vector2d;
const double pi = std::acos(-1.0);

using efg::test::expect_error;

TEST(BoundaryQuadrature, PerimeterAndClosedNormalIntegral) {
  // Weights sum to the polygon's perimeter; the integral of the normal over a closed polygon
  // is zero (sum of edge vectors rotated); both to round-off, relative 1e-14.
  const Domain2D plate = Domain2D::quarter_plate_with_hole(5, 1, 64);
  const Domain2D ring = Domain2D::annulus({0.3, -0.2}, 1, 2, 200, 100);
  for (const Domain2D* d : {&plate, &ring}) {
    const auto q = efg::boundary_quadrature(*d, {}, 3);
    EXPECT_NEAR(q.weights.sum(), d->perimeter(), 1e-14 * d->perimeter());
    const Vector2d normal_integral = q.normals * q.weights;
    EXPECT_NEAR(normal_integral.norm(), 0.0, 1e-14 * d->perimeter());
    // Divergence theorem: integral of x n_x over the boundary is the area.
    const double flux = (q.points.row(0).transpose().array() * q.normals.row(0).transpose().array() *
                         q.weights.array()).sum();
    EXPECT_NEAR(flux, d->area(), 1e-13 * d->area());
    for (Index k = 0; k < q.size(); ++k) EXPECT_NEAR(q.normals.col(k).norm(), 1.0, 1e-15);
  }
  // The annulus polygon's perimeter tends to 2 pi (1 + 2): error 2 pi r x^2 / 24 per circle.
  const auto q = efg::boundary_quadrature(ring, {}, 2);
  EXPECT_NEAR(q.weights.sum(), 6 * pi, 2e-3);
}

TEST(BoundaryQuadrature, TaggedSegmentsAndSubdivision) {
  // The right side x = 48 of the cantilever (length 12), split into pieces of at most 1: 12
  // pieces x 4 points, each with normal (1, 0). The parabolic shear profile (D^2/4 - y^2) is
  // integrated exactly (degree 2 <= 7): D^3 / 6 = 288.
  const Domain2D beam = Domain2D::rectangle({0, -6}, {48, 6});
  const auto q = efg::boundary_quadrature(beam, {efg::boundary_tag::right}, 4, 1.0);
  ASSERT_EQ(q.size(), 48);
  double shear = 0;
  for (Index k = 0; k < q.size(); ++k) {
    EXPECT_EQ(q.points(0, k), 48.0);
    EXPECT_EQ(q.normals.col(k), Vector2d(1, 0));
    EXPECT_EQ(q.tags[static_cast<std::size_t>(k)], efg::boundary_tag::right);
    shear += q.weights[k] * (36 - q.points(1, k) * q.points(1, k));
  }
  EXPECT_NEAR(shear, 288.0, 1e-12);
  // Two tags at once; the hole's normals point into the hole (out of the material).
  const Domain2D plate = Domain2D::quarter_plate_with_hole(5, 1, 32);
  const auto h = efg::boundary_quadrature(plate, {efg::boundary_tag::hole, efg::boundary_tag::left}, 2);
  double hole_length = 0;
  for (Index k = 0; k < h.size(); ++k) {
    if (h.tags[static_cast<std::size_t>(k)] != efg::boundary_tag::hole) continue;
    hole_length += h.weights[k];
    EXPECT_LT(h.normals.col(k).dot(h.points.col(k)), 0);
  }
  EXPECT_NEAR(hole_length, 32 * 2 * std::sin(pi / 128), 1e-14);  // 32 chords of angle pi / 64
  EXPECT_NEAR(h.weights.sum(), hole_length + 4.0, 1e-14);
}

TEST(BoundaryQuadrature, ExtremeScales) {
  // Lengths scale by s exactly up to round-off (relative 1e-14).
  for (double s : {1e-6, 1e6}) {
    const Domain2D d = Domain2D::rectangle({0, 0}, {100 * s, s});
    const auto q = efg::boundary_quadrature(d, {}, 2, 10 * s);
    EXPECT_NEAR(q.weights.sum(), 202 * s, 1e-14 * 202 * s);
    EXPECT_EQ(q.size(), 2 * (10 + 1) * 2);
  }
}

TEST(BoundaryQuadrature, BadInputIsNamed) {
  efg::test::FpeTrapsOff guard;  // NaN is fed on purpose
  const Domain2D d = Domain2D::rectangle({0, 0}, {1, 1});
  expect_error([&] { efg::boundary_quadrature(d, {42}, 2); }, "tag 42 is not used");
  expect_error([&] { efg::boundary_quadrature(d, {}, 0); }, "gauss_order = 0");
  expect_error([&] { efg::boundary_quadrature(d, {}, 2, 0.0); }, "max_segment_length = 0");
  expect_error([&] { efg::boundary_quadrature(d, {}, 2, std::nan("")); }, "max_segment_length = nan");
  expect_error([&] { efg::boundary_quadrature(d, {}, 2, 1e-9); }, "more than 1e7 pieces");
}

}  // namespace
