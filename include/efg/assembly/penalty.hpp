#pragma once
/// @file
/// Essential (displacement) conditions and the penalty parameter alpha of eqs. 21-22.
///
/// A DisplacementCondition prescribes u = g(x) on a boundary given by integration points and
/// weights (any segment rule, e.g. Gauss points along tagged edges), for both components or
/// only one (a symmetry condition u_x = 0 constrains x alone). A PointDisplacement does the same
/// at an isolated point.
///
/// Penalty scaling. The seed's rule alpha = f * max diag(K) leaves a length unit open (K^b is a
/// boundary integral, K is not). Here, in relative mode, a boundary point x gets
/// ~~~
///   alpha(x) = f * max diag(K) / h(x),   h(x) = largest support radius of the nodes covering x,
/// ~~~
/// and an isolated point alpha = f * max diag(K). The penalty rows then dominate the stiffness
/// rows by about f whatever the units and the node spacing (all coordinates scaled by 1e-6 give
/// the same system), and f means the same thing on every cloud. Absolute mode takes alpha as
/// given (force per length^2 on boundaries, force per length at points).
///
/// Choice of f: MLS shape functions do not interpolate, so a penalty forces the (approximate)
/// boundary trace onto g; too large an f over-constrains it and ruins the accuracy and the
/// conditioning, too small leaves the condition loose. Measured on the Timoshenko cantilever
/// (linear basis, dmax 2, 4x4 Gauss, 65 x 17 nodes; tests/stability/elasticity_extreme_test.cpp):
/// ~~~
///   f        1e1     1e2     1e3     1e4     1e5     1e6     1e7     1e9     1e13
///   energy   8.3e-3  5.3e-3  5.2e-3  5.2e-3  5.5e-3  1.2e-2  4.7e-2  8.1e-2  1.1    (relative)
///   L2       2.3e-2  2.2e-3  1.8e-4  2.6e-5  9.0e-6  4.6e-4  2.6e-3  4.2e-3  3.7e-2
/// ~~~
/// On 129 x 33 and 257 x 65 nodes f = 1e4 lets the L2 error stall (3.4e-6, 3.7e-6) while 1e5
/// keeps converging (1.7e-6, 2.7e-7). f = 1e5 keeps the energy error within 6% of its best and
/// the L2 error and tip deflection at their best; from 1e6 on the boundary over-constrains.
/// The penalty's consistency error is
/// O(1/f): a patch test needs f ~ 1e8 to show the quadrature error alone.

#include <array>
#include <cmath>
#include <functional>

#include <Eigen/Core>

#include "efg/error.hpp"

namespace efg {

/// The measured default of the relative penalty factor f (see the file comment).
inline constexpr double default_penalty_factor = 1e5;

/// The penalty parameter alpha of eqs. 21-22, relative to the stiffness or given directly.
struct Penalty {
  enum class Scaling { relative, absolute };
  Scaling scaling = Scaling::relative;  ///< relative: value is f; absolute: value is alpha
  double value = default_penalty_factor;  ///< f or alpha, finite and > 0

  /// alpha = f * max diag(K) / h (boundaries), f * max diag(K) (points).
  /// @param factor f > 0; too small leaves the condition loose (error O(1/f)), too large
  ///               over-constrains the boundary and worsens conditioning (file comment).
  /// @return the parameter; using it needs K.
  static Penalty relative(double factor) { return Penalty{Scaling::relative, factor}; }
  /// alpha given directly.
  /// @param alpha > 0, in units of stiffness per length (boundaries) or stiffness (points).
  /// @return the parameter.
  static Penalty absolute(double alpha) { return Penalty{Scaling::absolute, alpha}; }

  void check() const {
    EFG_REQUIRE(std::isfinite(value) && value > 0, "Penalty: ",
                scaling == Scaling::relative ? "relative factor f = " : "absolute alpha = ", value,
                ", expected a finite positive number");
  }
};

/// Which displacement components a condition prescribes.
struct ComponentMask {
  bool x = true;  ///< u_x prescribed
  bool y = true;  ///< u_y prescribed
  static ComponentMask both() { return {true, true}; }
  static ComponentMask only_x() { return {true, false}; }
  static ComponentMask only_y() { return {false, true}; }
  bool any() const { return x || y; }
  bool operator[](int c) const { return c == 0 ? x : y; }
};

using PrescribedValue = std::function<Eigen::Vector2d(const Eigen::Vector2d&)>;

/// u_c = g_c(x) on a boundary, for the components in `components`.
struct DisplacementCondition {
  Eigen::Matrix2Xd points;   ///< integration points on the boundary
  Eigen::VectorXd weights;   ///< their weights (length elements)
  PrescribedValue value;     ///< g(x); components not prescribed are ignored
  ComponentMask components = ComponentMask::both();  ///< which of u_x, u_y are prescribed
};

/// u_c(x) = g_c at one point.
struct PointDisplacement {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();   ///< x, covered by the nodes
  Eigen::Vector2d value = Eigen::Vector2d::Zero();   ///< g
  ComponentMask components = ComponentMask::both();  ///< which of u_x, u_y are prescribed
};

/// @return g(x) = 0 (clamped or symmetry conditions).
inline PrescribedValue zero_displacement() {
  return [](const Eigen::Vector2d&) { return Eigen::Vector2d::Zero(); };
}

}  // namespace efg
