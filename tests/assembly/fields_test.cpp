// ElasticField: displacement, strain and stress anywhere from the nodal parameters.
#include <gtest/gtest.h>

#include "assembly/efg_problems.hpp"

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

}  // namespace
