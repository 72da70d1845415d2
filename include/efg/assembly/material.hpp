#pragma once
/// @file
/// Isotropic linear-elastic materials in 2D: plane stress and plane strain.
///
/// Voigt order (xx, yy, xy) with engineering shear strain gamma_xy = du/dy + dv/dx, so that
/// sigma = D eps and the strain energy density is eps^T D eps / 2 (the seed's eqs. 19 and 23).

#include <cmath>

#include <Eigen/Core>

#include "efg/error.hpp"

namespace efg {

/// Thin plate loaded in its plane: sigma_zz = 0.
struct PlaneStress {
  double E;   ///< Young's modulus, > 0
  double nu;  ///< Poisson's ratio, -1 < nu < 0.5
};

/// Long body with eps_zz = 0.
struct PlaneStrain {
  double E;   ///< Young's modulus, > 0
  double nu;  ///< Poisson's ratio, -1 < nu < 0.5
};

/// Thin plate (sigma_zz = 0) or long body (eps_zz = 0).
enum class PlaneModel { stress, strain };

/// @param m the model to name.
/// @return "plane stress" or "plane strain".
inline const char* to_string(PlaneModel m) { return m == PlaneModel::stress ? "plane stress" : "plane strain"; }

/// An isotropic linear elastic material in plane stress or plane strain.
class Elasticity2D {
public:
  /// `density` (mass per unit area for plane stress, per unit volume for plane strain) enters
  /// only the mass matrix.
  /// @param m E > 0 and -1 < nu < 0.5 (else efg::Error).
  /// @param density > 0.
  explicit Elasticity2D(PlaneStress m, double density = 1.0) : Elasticity2D(PlaneModel::stress, m.E, m.nu, density) {}
  /// As the plane-stress constructor, for a body with eps_zz = 0.
  /// @param m E > 0 and -1 < nu < 0.5 (nu -> 0.5 locks: D grows without bound).
  /// @param density > 0.
  explicit Elasticity2D(PlaneStrain m, double density = 1.0) : Elasticity2D(PlaneModel::strain, m.E, m.nu, density) {}

  /// @return plane stress or strain.
  PlaneModel model() const { return model_; }
  /// @return E, as given.
  double youngs_modulus() const { return E_; }
  /// @return nu, as given.
  double poisson_ratio() const { return nu_; }
  /// @return the density, as given.
  double density() const { return density_; }
  /// @return the shear modulus E / (2 (1 + nu)).
  double shear_modulus() const { return E_ / (2 * (1 + nu_)); }

  /// @return the 3x3 constitutive matrix c of eq. 19 (Voigt xx, yy, xy; engineering shear).
  const Eigen::Matrix3d& D() const { return D_; }

  /// @param strain Voigt (eps_xx, eps_yy, gamma_xy).
  /// @return sigma = D eps (sigma_xx, sigma_yy, sigma_xy).
  Eigen::Vector3d stress(const Eigen::Vector3d& strain) const { return D_ * strain; }

  /// @param strain Voigt (eps_xx, eps_yy, gamma_xy).
  /// @return the out-of-plane stress: 0 in plane stress, nu (sigma_xx + sigma_yy) in plane strain.
  double stress_zz(const Eigen::Vector3d& strain) const {
    if (model_ == PlaneModel::stress) return 0.0;
    const Eigen::Vector3d s = stress(strain);
    return nu_ * (s[0] + s[1]);
  }

private:
  Elasticity2D(PlaneModel model, double E, double nu, double density) : model_(model), E_(E), nu_(nu), density_(density) {
    EFG_REQUIRE(std::isfinite(E) && E > 0, "Elasticity2D (", to_string(model), "): Young's modulus E = ", E,
                ", expected a finite positive number");
    EFG_REQUIRE(std::isfinite(nu) && nu > -1 && nu < 0.5, "Elasticity2D (", to_string(model),
                "): Poisson's ratio nu = ", nu, ", expected -1 < nu < 0.5");
    EFG_REQUIRE(std::isfinite(density) && density > 0, "Elasticity2D (", to_string(model), "): density = ", density,
                ", expected a finite positive number");
    D_.setZero();
    if (model == PlaneModel::stress) {
      const double c = E / (1 - nu * nu);
      D_(0, 0) = D_(1, 1) = c;
      D_(0, 1) = D_(1, 0) = c * nu;
      D_(2, 2) = c * (1 - nu) / 2;
    } else {
      const double c = E / ((1 + nu) * (1 - 2 * nu));
      D_(0, 0) = D_(1, 1) = c * (1 - nu);
      D_(0, 1) = D_(1, 0) = c * nu;
      D_(2, 2) = c * (1 - 2 * nu) / 2;
    }
  }

  PlaneModel model_;
  double E_, nu_, density_;
  Eigen::Matrix3d D_;
};

}  // namespace efg
