#pragma once
/// @file
/// Closed-form solutions of 2D linear elasticity used to verify EFG and FEM.
///
/// ~~~
///   TimoshenkoCantilever  the end-loaded cantilever of Timoshenko & Goodier, in the form used by
///                         Belytschko, Lu & Gu (1994): beam x in [0, L], y in [-D/2, D/2], a
///                         parabolic shear traction of resultant P pointing down (-y) on x = L,
///                         the exact displacements imposed on x = 0.
///   KirschPlate           an infinite plate with a circular hole of radius a centred at the
///                         origin under uniaxial tension sigma along x at infinity.
///   LameRing              a thick ring a <= |x - c| <= b whose inner surface is moved radially
///                         by delta (u_r(a) = delta), the outer surface traction-free (Lamé):
///                         u_r = A r + B / r, eps_rr = A - B / r^2, eps_tt = A + B / r^2.
/// ~~~
///
/// Stresses are Voigt vectors (sigma_xx, sigma_yy, sigma_xy); points are (x, y). Plane strain is
/// the plane-stress formula with E' = E / (1 - nu^2) and nu' = nu / (1 - nu). Parameters are
/// checked on every call, so a bad value raises efg::Error naming it instead of returning NaN.

#include <cmath>

#include <Eigen/Core>

#include "efg/error.hpp"

namespace efg {

namespace detail {
inline void require_isotropic_parameters(const char* who, double E, double nu, bool plane_strain) {
  EFG_REQUIRE(std::isfinite(E) && E > 0, who, ": Young's modulus E = ", E, ", expected a finite value > 0");
  const double nu_max = 0.5;
  EFG_REQUIRE(std::isfinite(nu) && nu > -1 && (plane_strain ? nu < nu_max : nu <= nu_max), who,
              ": Poisson's ratio nu = ", nu, ", expected -1 < nu ", plane_strain ? "< 0.5 (plane strain)" : "<= 0.5");
}
inline void require_finite_point(const char* who, const Eigen::Vector2d& x) {
  EFG_REQUIRE(std::isfinite(x.x()) && std::isfinite(x.y()), who, ": point (", x.x(), ", ", x.y(),
              ") is not finite");
}
inline Eigen::Vector2d voigt_traction(const Eigen::Vector3d& s, const Eigen::Vector2d& n) {
  return {s(0) * n.x() + s(2) * n.y(), s(2) * n.x() + s(1) * n.y()};
}
inline void require_unit_normal(const char* who, const Eigen::Vector2d& n) {
  EFG_REQUIRE(std::isfinite(n.x()) && std::isfinite(n.y()) && std::abs(n.norm() - 1) < 1e-8, who,
              ": normal (", n.x(), ", ", n.y(), ") expected a finite unit vector");
}
}  // namespace detail

struct TimoshenkoCantilever {
  double L = 48;     ///< length (x in [0, L])
  double D = 12;     ///< depth (y in [-D/2, D/2])
  double E = 3e7;    ///< Young's modulus
  double nu = 0.3;   ///< Poisson's ratio
  double P = 1000;   ///< resultant of the end load, acting in -y
  bool plane_strain = false;

  /// @return the second moment of area of the unit-thickness section, D^3 / 12.
  double inertia() const { return D * D * D / 12; }
  /// @return Young's modulus of the plane-stress formulas (converted for plane strain).
  double effective_E() const { return plane_strain ? E / (1 - nu * nu) : E; }
  /// @return Poisson's ratio of the plane-stress formulas (converted for plane strain).
  double effective_nu() const { return plane_strain ? nu / (1 - nu) : nu; }

  /// @param p a finite point, normally of the beam (the formulas hold beyond it).
  /// @return the exact displacement (Timoshenko & Goodier's, as fixed at x = 0).
  Eigen::Vector2d displacement(const Eigen::Vector2d& p) const {
    check(p);
    const double x = p.x(), y = p.y();
    const double Ee = effective_E(), ne = effective_nu(), I = inertia();
    const double c = P / (6 * Ee * I);
    const double ux = c * y * ((6 * L - 3 * x) * x + (2 + ne) * (y * y - D * D / 4));
    const double uy = -c * (3 * ne * y * y * (L - x) + (4 + 5 * ne) * D * D * x / 4 + (3 * L - x) * x * x);
    return {ux, uy};
  }

  /// @param p a finite point, normally of the beam.
  /// @return (sigma_xx, sigma_yy, sigma_xy); independent of E, nu and of plane stress / strain.
  Eigen::Vector3d stress(const Eigen::Vector2d& p) const {
    check(p);
    const double x = p.x(), y = p.y(), I = inertia();
    return {P * (L - x) * y / I, 0.0, -P / (2 * I) * (D * D / 4 - y * y)};
  }

  /// @param p a boundary point.
  /// @param normal the outward unit normal there.
  /// @return sigma n.
  Eigen::Vector2d traction(const Eigen::Vector2d& p, const Eigen::Vector2d& normal) const {
    detail::require_unit_normal("TimoshenkoCantilever::traction", normal);
    return detail::voigt_traction(stress(p), normal);
  }
  /// @param y height on the free end x = L, |y| <= D / 2.
  /// @return the applied load there (outward normal +x): (0, -P/(2I)(D^2/4 - y^2)).
  Eigen::Vector2d end_traction(double y) const { return traction({L, y}, {1.0, 0.0}); }
  /// @param y height on the fixed end x = 0, |y| <= D / 2.
  /// @return the exact displacement to impose there.
  Eigen::Vector2d fixed_end_displacement(double y) const { return displacement({0.0, y}); }
  /// @return the vertical displacement of the end point (L, 0): -8.900e-3 for the default values.
  double tip_deflection() const { return displacement({L, 0.0}).y(); }

  void check(const Eigen::Vector2d& p) const {
    EFG_REQUIRE(std::isfinite(L) && L > 0, "TimoshenkoCantilever: length L = ", L, ", expected a finite value > 0");
    EFG_REQUIRE(std::isfinite(D) && D > 0, "TimoshenkoCantilever: depth D = ", D, ", expected a finite value > 0");
    EFG_REQUIRE(std::isfinite(P), "TimoshenkoCantilever: load P = ", P, ", expected a finite value");
    detail::require_isotropic_parameters("TimoshenkoCantilever", E, nu, plane_strain);
    detail::require_finite_point("TimoshenkoCantilever", p);
  }
};

struct KirschPlate {
  double a = 1;       ///< hole radius (hole centred at the origin)
  double sigma = 1;   ///< remote tension along x
  double E = 1e3;     ///< Young's modulus
  double nu = 0.3;    ///< Poisson's ratio
  bool plane_strain = false;

  double shear_modulus() const { return E / (2 * (1 + nu)); }
  /// @return Kolosov's constant: 3 - 4 nu (plane strain), (3 - nu) / (1 + nu) (plane stress).
  double kolosov() const { return plane_strain ? 3 - 4 * nu : (3 - nu) / (1 + nu); }

  /// @param p a point with r >= a (checked).
  /// @return (sigma_xx, sigma_yy, sigma_xy).
  Eigen::Vector3d stress(const Eigen::Vector2d& p) const {
    check(p);
    const double r = p.norm(), t = std::atan2(p.y(), p.x());
    const double q2 = a * a / (r * r), q4 = q2 * q2;
    const double c2 = std::cos(2 * t), c4 = std::cos(4 * t), s2 = std::sin(2 * t), s4 = std::sin(4 * t);
    return {sigma * (1 - q2 * (1.5 * c2 + c4) + 1.5 * q4 * c4),
            sigma * (-q2 * (0.5 * c2 - c4) - 1.5 * q4 * c4),
            sigma * (-q2 * (0.5 * s2 + s4) + 1.5 * q4 * s4)};
  }

  /// Displacement at a point with r >= a, without rigid motion: u_y = 0 on y = 0 and u_x = 0 on
  /// x = 0, the symmetry conditions of the quarter model.
  /// @param p a point with r >= a (checked).
  /// @return the displacement.
  Eigen::Vector2d displacement(const Eigen::Vector2d& p) const {
    check(p);
    const double r = p.norm(), t = std::atan2(p.y(), p.x());
    const double k = kolosov(), c = sigma * a / (8 * shear_modulus());
    const double ra = r / a, ar = a / r, ar3 = ar * ar * ar;
    const double ux = c * (ra * (k + 1) * std::cos(t) + 2 * ar * ((1 + k) * std::cos(t) + std::cos(3 * t)) -
                           2 * ar3 * std::cos(3 * t));
    const double uy = c * (ra * (k - 3) * std::sin(t) + 2 * ar * ((1 - k) * std::sin(t) + std::sin(3 * t)) -
                           2 * ar3 * std::sin(3 * t));
    return {ux, uy};
  }

  /// @param p a boundary point.
  /// @param normal the outward unit normal there.
  /// @return sigma n.
  Eigen::Vector2d traction(const Eigen::Vector2d& p, const Eigen::Vector2d& normal) const {
    detail::require_unit_normal("KirschPlate::traction", normal);
    return detail::voigt_traction(stress(p), normal);
  }

  void check(const Eigen::Vector2d& p) const {
    EFG_REQUIRE(std::isfinite(a) && a > 0, "KirschPlate: hole radius a = ", a, ", expected a finite value > 0");
    EFG_REQUIRE(std::isfinite(sigma), "KirschPlate: remote stress sigma = ", sigma, ", expected a finite value");
    detail::require_isotropic_parameters("KirschPlate", E, nu, plane_strain);
    detail::require_finite_point("KirschPlate", p);
    // The formulas continue analytically inside r < a; that is used where a polygonal or
    // quadratic approximation of the hole cuts slightly into it (FEM meshes). A point deeper
    // than a / 2 is surely a mistake.
    EFG_REQUIRE(p.norm() >= a / 2, "KirschPlate: point (", p.x(), ", ", p.y(), ") at r = ", p.norm(),
                " lies inside the hole of radius a = ", a, "; expected r >= a (r >= a / 2 is tolerated)");
  }
};

struct LameRing {
  double a = 30;                          ///< inner radius
  double b = 60;                          ///< outer radius
  Eigen::Vector2d c = Eigen::Vector2d::Zero();  ///< centre
  double E = 1e3;                         ///< Young's modulus
  double nu = 0.3;                        ///< Poisson's ratio
  double delta = -1;                      ///< prescribed radial displacement of the inner surface
  bool plane_strain = false;

  /// @return Young's modulus of the plane-stress formulas (converted for plane strain).
  double effective_E() const { return plane_strain ? E / (1 - nu * nu) : E; }
  /// @return Poisson's ratio of the plane-stress formulas (converted for plane strain).
  double effective_nu() const { return plane_strain ? nu / (1 - nu) : nu; }

  /// @return B of u_r = A r + B / r: sigma_rr(b) = 0 gives (1 + nu') A = (1 - nu') B / b^2, u_r(a) = delta the rest.
  double coefficient_B() const {
    check_parameters();
    const double ne = effective_nu();
    return delta / ((1 - ne) * a / ((1 + ne) * b * b) + 1 / a);
  }
  double coefficient_A() const {
    const double ne = effective_nu();
    return coefficient_B() * (1 - ne) / ((1 + ne) * b * b);
  }

  /// @param r radius, a <= r <= b (not checked: the formula holds for any r > 0).
  /// @return the radial displacement u_r at r.
  double radial_displacement(double r) const { return coefficient_A() * r + coefficient_B() / r; }
  /// @param x a point of the ring (checked).
  /// @return the radial strain eps_rr at x.
  double radial_strain(const Eigen::Vector2d& x) const {
    const double r = radius(x);
    return coefficient_A() - coefficient_B() / (r * r);
  }
  /// @param x a point of the ring (checked).
  /// @return the hoop strain eps_tt at x.
  double hoop_strain(const Eigen::Vector2d& x) const {
    const double r = radius(x);
    return coefficient_A() + coefficient_B() / (r * r);
  }
  /// @param x a point of the ring (checked).
  /// @return sigma_rr and sigma_tt at x.
  Eigen::Vector2d polar_stress(const Eigen::Vector2d& x) const {
    const double err = radial_strain(x), ett = hoop_strain(x);
    const double ne = effective_nu(), k = effective_E() / (1 - ne * ne);
    return {k * (err + ne * ett), k * (ett + ne * err)};
  }

  /// @param x a point of the ring (checked).
  /// @return the radial displacement u_r (x - c) / r.
  Eigen::Vector2d displacement(const Eigen::Vector2d& x) const {
    const double r = radius(x);
    return radial_displacement(r) * (x - c) / r;
  }
  /// @param x a point of the ring (checked).
  /// @return (eps_xx, eps_yy, engineering gamma_xy).
  Eigen::Vector3d strain(const Eigen::Vector2d& x) const {
    const double r = radius(x), cs = (x.x() - c.x()) / r, sn = (x.y() - c.y()) / r;
    const double err = radial_strain(x), ett = hoop_strain(x);
    return {err * cs * cs + ett * sn * sn, err * sn * sn + ett * cs * cs, 2 * (err - ett) * sn * cs};
  }
  /// @param x a point of the ring (checked).
  /// @return (sigma_xx, sigma_yy, sigma_xy).
  Eigen::Vector3d stress(const Eigen::Vector2d& x) const {
    const double r = radius(x), cs = (x.x() - c.x()) / r, sn = (x.y() - c.y()) / r;
    const Eigen::Vector2d s = polar_stress(x);
    return {s(0) * cs * cs + s(1) * sn * sn, s(0) * sn * sn + s(1) * cs * cs, (s(0) - s(1)) * sn * cs};
  }
  /// @param x a boundary point.
  /// @param normal the outward unit normal there.
  /// @return sigma n.
  Eigen::Vector2d traction(const Eigen::Vector2d& x, const Eigen::Vector2d& normal) const {
    detail::require_unit_normal("LameRing::traction", normal);
    return detail::voigt_traction(stress(x), normal);
  }

  void check_parameters() const {
    EFG_REQUIRE(std::isfinite(a) && std::isfinite(b) && a > 0 && b > a, "LameRing: radii a = ", a, ", b = ", b,
                ", expected finite values with 0 < a < b");
    EFG_REQUIRE(c.allFinite(), "LameRing: centre (", c.x(), ", ", c.y(), ") is not finite");
    EFG_REQUIRE(std::isfinite(delta) && std::abs(delta) < a, "LameRing: inner displacement delta = ", delta,
                ", expected a finite value with |delta| < a = ", a);
    detail::require_isotropic_parameters("LameRing", E, nu, plane_strain);
  }
  void check(const Eigen::Vector2d& x) const {
    check_parameters();
    detail::require_finite_point("LameRing", x);
    // As for KirschPlate, the formulas continue analytically beyond the ring, which a polygonal
    // or moved boundary cuts slightly; a point far outside [a, b] is surely a mistake.
    const double r = (x - c).norm();
    EFG_REQUIRE(r >= a / 2 && r <= 2 * b, "LameRing: point (", x.x(), ", ", x.y(), ") at r = ", r,
                " from the centre; expected a <= r <= b (a / 2 <= r <= 2 b is tolerated) with a = ", a, ", b = ", b);
  }

private:
  double radius(const Eigen::Vector2d& x) const {
    check(x);
    return (x - c).norm();
  }
};

}  // namespace efg
