// ElasticField: displacement, strain and stress anywhere from the nodal parameters.
#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "assembly/efg_problems.hpp"
#include "support/error_of.hpp"

namespace {

using Quadratic = efg::MLSApproximant<efg::QuadraticBasis<2>, efg::CubicSpline>;

// A quadratic basis reproduces a quadratic displacement field exactly when the nodal
// parameters are its nodal values: u, eps (engineering shear) and sigma = D eps match the
// closed form at arbitrary points to round-off (1e-10 relative), and the threaded batch equals
// the serial one bitwise.
TEST(ElasticField, ReproducesQuadraticField) {
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 2, 0, 1, 11, 6, 0.25);
  const Quadratic mls = efg::test::make_mls<efg::QuadraticBasis<2>>(nodes, 2.2);
  const efg::Elasticity2D material{efg::PlaneStrain{10.0, 0.2}};
  auto u = [](const Eigen::Vector2d& x) -> Eigen::Vector2d {
    return {0.1 * x.x() * x.x() - 0.2 * x.x() * x.y() + 0.05, 0.3 * x.y() * x.y() + 0.1 * x.x()};
  };
  auto eps = [](const Eigen::Vector2d& x) -> Eigen::Vector3d {
    return {0.2 * x.x() - 0.2 * x.y(), 0.6 * x.y(), -0.2 * x.x() + 0.1};
  };
  Eigen::VectorXd U(2 * nodes.cols());
  for (efg::Index I = 0; I < nodes.cols(); ++I) U.segment<2>(2 * I) = u(nodes.col(I));
  const efg::ElasticField<Quadratic> field(mls, material, U);
  const Eigen::Matrix2Xd probes = efg::test::rectangle_rule(0, 2, 0, 1, 3, 2, 3).points;
  const auto batch = field.samples(probes, 3);
  for (efg::Index p = 0; p < probes.cols(); ++p) {
    const Eigen::Vector2d x = probes.col(p);
    const efg::FieldSample s = field.sample(x);
    EXPECT_LT((s.displacement - u(x)).norm(), 1e-10);
    EXPECT_LT((s.strain - eps(x)).norm(), 1e-10);
    EXPECT_LT((s.stress - material.D() * eps(x)).norm(), 1e-9);
    EXPECT_LT((field.displacement(x) - u(x)).norm(), 1e-10);
    EXPECT_EQ(batch[static_cast<std::size_t>(p)].stress, s.stress);
  }
}

// samples() computes its covering lists in runs (NodeCloud::covering_each) and its shape
// functions by the batch kernel: every field equals sample() point by point bit for bit, for
// Gauss points in cell order (runs) and scattered (runs of one), 1 and 3 threads, more points
// than one chunk; a non-finite point raises sample()'s own error.
TEST(ElasticField, SamplesEqualPointwiseSamplesBitForBit) {
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 2, 0, 1, 21, 11, 0.3);
  const Quadratic mls = efg::test::make_mls<efg::QuadraticBasis<2>>(nodes, 1.9);
  const efg::Elasticity2D material{efg::PlaneStress{3.0, 0.3}};
  Eigen::VectorXd U(2 * nodes.cols());
  for (efg::Index k = 0; k < U.size(); ++k) U[k] = std::sin(0.37 * static_cast<double>(k));
  const efg::ElasticField<Quadratic> field(mls, material, U);
  const Eigen::Matrix2Xd ordered = efg::test::rectangle_rule(0, 2, 0, 1, 24, 12, 5).points;  // 7200 points
  Eigen::Matrix2Xd scattered(2, ordered.cols());
  for (efg::Index p = 0; p < ordered.cols(); ++p) scattered.col(p) = ordered.col((p * 7919) % ordered.cols());
  for (const Eigen::Matrix2Xd* points : {&ordered, static_cast<const Eigen::Matrix2Xd*>(&scattered)})
    for (int threads : {1, 3}) {
      const auto batch = field.samples(*points, threads);
      ASSERT_EQ(static_cast<efg::Index>(batch.size()), points->cols());
      for (efg::Index p = 0; p < points->cols(); ++p) {
        const efg::FieldSample s = field.sample(points->col(p));
        const efg::FieldSample& b = batch[static_cast<std::size_t>(p)];
        ASSERT_EQ(b.displacement, s.displacement) << "point " << p << ", threads " << threads;
        ASSERT_EQ(b.strain, s.strain) << "point " << p;
        ASSERT_EQ(b.stress, s.stress) << "point " << p;
      }
    }
  Eigen::Matrix2Xd bad = ordered.leftCols(10);
  bad(1, 7) = std::numeric_limits<double>::quiet_NaN();
  const std::string expected = efg::test::error_of([&] { field.sample(bad.col(7)); });
  EXPECT_FALSE(expected.empty());
  EXPECT_EQ(efg::test::error_of([&] { field.samples(bad, 2); }), expected);
}

}  // namespace
