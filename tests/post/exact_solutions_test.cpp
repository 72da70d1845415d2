// Checks that the closed-form solutions are solutions: equilibrium, compatibility of the
// displacement with the stress through Hooke's law, the boundary conditions, and the textbook
// values (cantilever tip deflection, Kirsch stress concentration).
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "efg/post/exact_solutions.hpp"
#include "support/fpe_guard.hpp"

namespace {

using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

// Compliance (strain = C sigma, engineering shear strain), written out independently of the
// library's material code so the check is not circular.
Matrix3d compliance(double E, double nu, bool plane_strain) {
  Matrix3d C = Matrix3d::Zero();
  if (plane_strain) {
    const double f = (1 + nu) / E;
    C << f * (1 - nu), -f * nu, 0, -f * nu, f * (1 - nu), 0, 0, 0, 2 * f;
  } else {
    C << 1 / E, -nu / E, 0, -nu / E, 1 / E, 0, 0, 0, 2 * (1 + nu) / E;
  }
  return C;
}

template <class Solution>
Vector3d strain_by_differences(const Solution& s, const Vector2d& x, double h) {
  const Vector2d ex(h, 0), ey(0, h);
  const Vector2d dudx = (s.displacement(x + ex) - s.displacement(x - ex)) / (2 * h);
  const Vector2d dudy = (s.displacement(x + ey) - s.displacement(x - ey)) / (2 * h);
  return {dudx.x(), dudy.y(), dudx.y() + dudy.x()};
}

template <class Solution>
Vector2d divergence_by_differences(const Solution& s, const Vector2d& x, double h) {
  const Vector2d ex(h, 0), ey(0, h);
  const Vector3d dsdx = (s.stress(x + ex) - s.stress(x - ex)) / (2 * h);
  const Vector3d dsdy = (s.stress(x + ey) - s.stress(x - ey)) / (2 * h);
  return {dsdx(0) + dsdy(2), dsdx(2) + dsdy(1)};
}

std::vector<Vector2d> cantilever_points(const efg::TimoshenkoCantilever& beam) {
  std::vector<Vector2d> points;
  for (int i = 0; i <= 6; ++i)
    for (int j = 0; j <= 4; ++j) points.emplace_back(0.05 * beam.L + 0.9 * beam.L * i / 6, beam.D * (j / 4.0 - 0.5) * 0.95);
  return points;
}

std::vector<Vector2d> plate_points(double a) {
  std::vector<Vector2d> points;
  for (double r : {1.05, 1.5, 2.5, 4.0})
    for (double t : {0.1, 0.5, 0.9, 1.3, 2.0, 2.9, -1.0}) points.emplace_back(a * r * std::cos(t), a * r * std::sin(t));
  return points;
}

TEST(TimoshenkoCantilever, TipDeflectionIsTheTextbookValue) {
  // P/(6EI) [(4 + 5 nu) D^2 L / 4 + 2 L^3] = 230688 / 2.592e7 = 8.9e-3 exactly for the defaults,
  // downwards; the tolerance is round-off.
  const efg::TimoshenkoCantilever beam;
  EXPECT_NEAR(beam.tip_deflection(), -8.900e-3, 1e-15);
  EXPECT_DOUBLE_EQ(beam.displacement({beam.L, 0}).y(), beam.tip_deflection());
  // The root is the centre of rotation constraint used by the textbook: u = 0 at (0, 0).
  EXPECT_EQ(beam.displacement({0, 0}), Vector2d::Zero());
}

TEST(TimoshenkoCantilever, StressIsInEquilibrium) {
  // The stress is a polynomial of degree 2 in y and 1 in x, so central differences are exact up
  // to round-off: |div sigma| relative to P / D^2 (the size of the stress gradient) below 1e-8.
  for (bool plane_strain : {false, true}) {
    efg::TimoshenkoCantilever beam;
    beam.plane_strain = plane_strain;
    const double scale = beam.P / (beam.D * beam.D);
    for (const Vector2d& x : cantilever_points(beam))
      EXPECT_LT(divergence_by_differences(beam, x, 1e-3).norm(), 1e-8 * scale) << x.transpose();
  }
}

TEST(TimoshenkoCantilever, DisplacementIsCompatibleWithStress) {
  // u is a cubic polynomial: central differences have error h^2/6 u''' ~ 1e-14 and round-off
  // ~1e-15 against strains of ~1e-5, so 1e-8 relative is a real check of every coefficient.
  for (bool plane_strain : {false, true}) {
    for (double nu : {0.0, 0.3, 0.49}) {
      efg::TimoshenkoCantilever beam;
      beam.plane_strain = plane_strain;
      beam.nu = nu;
      const Matrix3d C = compliance(beam.E, beam.nu, plane_strain);
      for (const Vector2d& x : cantilever_points(beam)) {
        const Vector3d expected = C * beam.stress(x);
        const Vector3d measured = strain_by_differences(beam, x, 1e-3);
        const double scale = (C * beam.stress({0, beam.D / 2})).norm();
        EXPECT_LT((measured - expected).norm(), 1e-8 * scale)
            << "plane_strain " << plane_strain << " nu " << nu << " at " << x.transpose();
      }
    }
  }
}

TEST(TimoshenkoCantilever, BoundaryConditions) {
  const efg::TimoshenkoCantilever beam;
  // Top and bottom edges are traction-free (exactly: the shear is zero at y = +-D/2).
  for (double x : {0.0, 7.0, 24.0, 48.0}) {
    EXPECT_NEAR(beam.traction({x, beam.D / 2}, {0, 1}).norm(), 0.0, 1e-12);
    EXPECT_NEAR(beam.traction({x, -beam.D / 2}, {0, -1}).norm(), 0.0, 1e-12);
  }
  // The end traction is parabolic with resultant -P and zero moment; 2-point Gauss integrates the
  // quadratic exactly, so the tolerance is round-off on P.
  const double g = beam.D / 2 / std::sqrt(3.0);
  Vector2d resultant = Vector2d::Zero();
  double moment = 0;
  for (double y : {-g, g}) {
    const Vector2d t = beam.end_traction(y);
    resultant += t * beam.D / 2;
    moment += -t.x() * y * beam.D / 2;
  }
  EXPECT_NEAR(resultant.x(), 0.0, 1e-10);
  EXPECT_NEAR(resultant.y(), -beam.P, 1e-10);
  EXPECT_NEAR(moment, 0.0, 1e-10);
  EXPECT_NEAR(beam.end_traction(0).y(), -1.5 * beam.P / beam.D, 1e-10);  // peak of the parabola
  // The fixed-end values are the displacement at x = 0.
  EXPECT_EQ(beam.fixed_end_displacement(3.0), beam.displacement({0, 3.0}));
  // The root carries the bending moment P L (sigma_xx linear in y with that moment).
  double root_moment = 0;
  for (double y : {-g, g}) root_moment += beam.stress({0, y})(0) * y * beam.D / 2;
  EXPECT_NEAR(root_moment, beam.P * beam.L, 1e-9 * beam.P * beam.L);
}

TEST(TimoshenkoCantilever, PlaneStrainUsesEffectiveConstants) {
  // Plane strain changes E and nu only: E' = E / (1 - nu^2), nu' = nu / (1 - nu); stress is unchanged.
  efg::TimoshenkoCantilever beam;
  beam.plane_strain = true;
  EXPECT_DOUBLE_EQ(beam.effective_E(), 3e7 / 0.91);
  EXPECT_DOUBLE_EQ(beam.effective_nu(), 0.3 / 0.7);
  const efg::TimoshenkoCantilever stress_beam;
  EXPECT_EQ(beam.stress({10, 2}), stress_beam.stress({10, 2}));
  EXPECT_GT(beam.tip_deflection(), stress_beam.tip_deflection());  // stiffer in plane strain
}

TEST(TimoshenkoCantilever, BadParametersAreNamed) {
  efg::test::FpeTrapsOff guard;  // NaN is fed on purpose
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const efg::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  efg::TimoshenkoCantilever beam;
  beam.nu = 0.5;
  beam.plane_strain = true;
  EXPECT_NE(message([&] { beam.displacement({1, 1}); }).find("nu = 0.5"), std::string::npos);
  beam = {};
  beam.E = -1;
  EXPECT_NE(message([&] { beam.stress({1, 1}); }).find("E = -1"), std::string::npos);
  beam = {};
  beam.D = 0;
  EXPECT_NE(message([&] { beam.tip_deflection(); }).find("depth D = 0"), std::string::npos);
  beam = {};
  EXPECT_NE(message([&] { beam.displacement({std::nan(""), 1}); }).find("not finite"), std::string::npos);
  EXPECT_NE(message([&] { beam.traction({1, 1}, {1, 1}); }).find("unit vector"), std::string::npos);
  EXPECT_THROW(beam.traction({1, 1}, {1, 1}), efg::Error);
}

TEST(KirschPlate, StressConcentrationAtTheHole) {
  // Classical values: sigma_xx = 3 sigma at the top of the hole, sigma_yy = -sigma at its side.
  efg::KirschPlate plate;
  plate.a = 2;
  plate.sigma = 5;
  EXPECT_NEAR(plate.stress({0, 2})(0), 15.0, 1e-12);
  EXPECT_NEAR(plate.stress({0, 2})(1), 0.0, 1e-12);
  EXPECT_NEAR(plate.stress({2, 0})(0), 0.0, 1e-12);
  EXPECT_NEAR(plate.stress({2, 0})(1), -5.0, 1e-12);
}

TEST(KirschPlate, StressIsInEquilibrium) {
  // h = 1e-4 a: truncation h^2 sigma''' ~ 1e-7 sigma/a, round-off eps sigma / h ~ 1e-12.
  const efg::KirschPlate plate;
  for (const Vector2d& x : plate_points(plate.a))
    EXPECT_LT(divergence_by_differences(plate, x, 1e-4).norm(), 1e-6 * plate.sigma / plate.a) << x.transpose();
}

TEST(KirschPlate, DisplacementIsCompatibleWithStress) {
  // Same differences as above; strains are ~sigma/E, checked to 1e-6 of that.
  for (bool plane_strain : {false, true}) {
    efg::KirschPlate plate;
    plate.plane_strain = plane_strain;
    plate.E = 2e5;
    plate.nu = 0.25;
    const Matrix3d C = compliance(plate.E, plate.nu, plane_strain);
    for (const Vector2d& x : plate_points(plate.a)) {
      const Vector3d expected = C * plate.stress(x);
      const Vector3d measured = strain_by_differences(plate, x, 1e-4);
      EXPECT_LT((measured - expected).norm(), 1e-6 * plate.sigma / plate.E)
          << "plane_strain " << plane_strain << " at " << x.transpose();
    }
  }
}

TEST(KirschPlate, BoundaryConditions) {
  const efg::KirschPlate plate;
  // The hole is traction-free (outward normal of the plate points into the hole).
  for (double t = 0; t < 6.28; t += 0.37) {
    const Vector2d x(plate.a * std::cos(t), plate.a * std::sin(t));
    EXPECT_NEAR(plate.traction(x, -x.normalized()).norm(), 0.0, 1e-12) << "theta " << t;
  }
  // Far field: the perturbation is at most 2.5 sigma (a/r)^2 (the largest a^2/r^2 coefficient),
  // so at r = 1e4 a it is below 3e-8 sigma; it must not be larger.
  for (double t : {0.0, 0.7, 1.6, 3.0}) {
    const Vector2d x(1e4 * std::cos(t), 1e4 * std::sin(t));
    EXPECT_LT((plate.stress(x) - Vector3d(plate.sigma, 0, 0)).norm(), 3e-8 * plate.sigma) << "theta " << t;
  }
  // Symmetry of the quarter model: u_y = 0 on y = 0, u_x = 0 on x = 0.
  for (double r : {1.0, 1.7, 5.0}) {
    EXPECT_NEAR(plate.displacement({r, 0}).y(), 0.0, 1e-15);
    EXPECT_NEAR(plate.displacement({0, r}).x(), 0.0, 1e-15);
  }
}

TEST(KirschPlate, BadInputIsNamed) {
  efg::test::FpeTrapsOff guard;
  efg::KirschPlate plate;
  try {
    plate.stress({0.4, 0});
    ADD_FAILURE() << "a point inside the hole was accepted";
  } catch (const efg::Error& e) {
    EXPECT_NE(std::string(e.what()).find("inside the hole"), std::string::npos) << e.what();
  }
  plate.nu = 0.625;  // exactly representable, so the message prints it as written
  try {
    plate.displacement({2, 0});
    ADD_FAILURE() << "nu = 0.625 was accepted";
  } catch (const efg::Error& e) {
    EXPECT_NE(std::string(e.what()).find("nu = 0.625"), std::string::npos) << e.what();
  }
  plate = {};
  plate.a = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(plate.stress({2, 0}), efg::Error);
}

}  // namespace
