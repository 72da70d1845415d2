#include "efg/assembly/material.hpp"

#include <limits>
#include <string>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "support/error_of.hpp"
#include "support/fpe_guard.hpp"

namespace {

using efg::test::error_of;

// Closed-form entries of D (exact up to round-off of a few operations).
TEST(Material, PlaneStressMatrix) {
  const efg::Elasticity2D m{efg::PlaneStress{3e7, 0.3}};
  const double c = 3e7 / (1 - 0.09);
  EXPECT_NEAR(m.D()(0, 0), c, 1e-9 * c);
  EXPECT_NEAR(m.D()(0, 1), 0.3 * c, 1e-9 * c);
  EXPECT_NEAR(m.D()(2, 2), 0.35 * c, 1e-9 * c);
  EXPECT_EQ(m.D()(0, 2), 0.0);
  EXPECT_EQ(m.model(), efg::PlaneModel::stress);
  // Shear stress from engineering shear strain: tau = G gamma.
  EXPECT_NEAR(m.stress(Eigen::Vector3d(0, 0, 1e-3))[2], m.shear_modulus() * 1e-3, 1e-9);
  EXPECT_EQ(m.stress_zz(Eigen::Vector3d(1, 1, 0)), 0.0);
}

TEST(Material, PlaneStrainMatrix) {
  const double E = 1000, nu = 0.25;
  const efg::Elasticity2D m{efg::PlaneStrain{E, nu}, 7.5};
  const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
  EXPECT_NEAR(m.D()(0, 0), lambda + 2 * mu, 1e-12 * E);
  EXPECT_NEAR(m.D()(1, 0), lambda, 1e-12 * E);
  EXPECT_NEAR(m.D()(2, 2), mu, 1e-12 * E);
  EXPECT_EQ(m.density(), 7.5);
  // Uniaxial strain eps_xx: sigma_zz = nu (sigma_xx + sigma_yy) = lambda eps_xx.
  EXPECT_NEAR(m.stress_zz(Eigen::Vector3d(1e-3, 0, 0)), lambda * 1e-3, 1e-12 * E);
}

// D stays symmetric positive definite up to the incompressible limit.
TEST(Material, NearlyIncompressibleStaysPositiveDefinite) {
  const efg::Elasticity2D m{efg::PlaneStrain{1.0, 0.4999}};
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m.D());
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
}

TEST(Material, BadInputNamed) {
  efg::test::FpeTrapsOff guard;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of([] { efg::Elasticity2D m{efg::PlaneStress{-1, 0.3}}; }).find("Young's modulus E = -1"),
            std::string::npos);
  EXPECT_NE(error_of([&] { efg::Elasticity2D m{efg::PlaneStress{nan, 0.3}}; }).find("Young's modulus"),
            std::string::npos);
  EXPECT_NE(error_of([] { efg::Elasticity2D m{efg::PlaneStrain{1, 0.5}}; }).find("Poisson's ratio nu = 0.5"),
            std::string::npos);
  EXPECT_NE(error_of([] { efg::Elasticity2D m{efg::PlaneStrain{1, -1}}; }).find("-1 < nu < 0.5"), std::string::npos);
  EXPECT_NE(error_of([] { efg::Elasticity2D m{efg::PlaneStress{1, 0.2}, 0.0}; }).find("density = 0"),
            std::string::npos);
}

}  // namespace
