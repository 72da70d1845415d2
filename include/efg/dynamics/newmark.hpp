#pragma once
/// @file
/// NewmarkIntegrator: deterministic time stepping of eq. 17 by the Newmark-beta family.
///
/// M U'' + C U' + K U = f(t), by default with the average acceleration rule, beta = 1/4,
/// gamma = 1/2: unconditionally stable, second order, no numerical damping; for undamped free
/// vibration it keeps the energy U'^T M U' + U^T K U exactly. One sparse LDL^T of
/// K + gamma/(beta dt) C + 1/(beta dt^2) M is computed at construction and reused every step.
/// It simulates the model the filters of efg/estimation assume; tests check it against the
/// exact discretisation (O(dt^2) apart).
///
/// Stiff components are neither damped nor resolved: a mode with omega dt >> 1 (the penalty
/// modes) keeps its amplitude at a wrong phase, and from a state that excites such modes the
/// error converges at less than second order (0.8-1.2 measured in tests/dynamics). The exact
/// discretisation (state_space.hpp, modal.hpp) has no such limit.

#include <cmath>

#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/dynamics/second_order.hpp"
#include "efg/error.hpp"
#include "efg/solve/linear.hpp"

namespace efg {

/// The Newmark parameters (the default is the average acceleration rule).
struct NewmarkOptions {
  double beta = 0.25;  ///< displacement weight of the new acceleration
  double gamma = 0.5;  ///< velocity weight of the new acceleration (> 1/2 damps numerically)

  /// Unconditional stability for linear systems: 1/2 <= gamma <= 2 beta <= 1.
  /// @throws efg::Error for other (or non-finite) values.
  void check() const {
    EFG_REQUIRE(std::isfinite(beta) && std::isfinite(gamma) && gamma >= 0.5 && 2 * beta >= gamma && beta <= 0.5,
                "NewmarkOptions: beta = ", beta, ", gamma = ", gamma,
                "; expected 1/2 <= gamma <= 2 beta <= 1 (unconditionally stable)");
  }
};

/// Newmark time stepping of a SecondOrderSystem. Use the alias NewmarkIntegrator.
/// @tparam Solver an efg direct solver (compute, info, report, solve) that factors the effective
///         stiffness and M: SparseSPDSolver by default.
template <class Solver = SparseSPDSolver>
class BasicNewmarkIntegrator {
public:
  /// Factors the effective stiffness once; call initialize() before stepping.
  /// @param system M, C, K (copied); checked by SecondOrderSystem::check.
  /// @param dt the time step (> 0, finite), in the system's time unit.
  /// @param options beta, gamma; checked by NewmarkOptions::check.
  /// @throws efg::Error when the effective stiffness cannot be factored (M not positive
  ///         definite, or K, C indefinite).
  BasicNewmarkIntegrator(const SecondOrderSystem& system, double dt, NewmarkOptions options = {})
      : system_(system), dt_(dt), options_(options) {
    options_.check();
    EFG_REQUIRE(std::isfinite(dt) && dt > 0, "NewmarkIntegrator: dt = ", dt, "; expected a finite positive step");
    system_.check("NewmarkIntegrator");
    const double b = options_.beta, g = options_.gamma;
    SparseMatrix K_eff = system_.K + (g / (b * dt)) * system_.C + (1 / (b * dt * dt)) * system_.M;
    K_eff.makeCompressed();
    effective_.compute(K_eff);
    EFG_REQUIRE(effective_.info() == Eigen::Success, "NewmarkIntegrator: the effective stiffness cannot be factored (",
                effective_.report().message, "); expected M positive definite and K, C positive semidefinite");
  }

  /// Sets U, U' at t = 0 and solves M U'' = f - C U' - K U for the initial acceleration; may
  /// be called again to restart.
  /// @param U the displacements at t = 0 (n entries, finite).
  /// @param V the velocities at t = 0 (n entries, finite).
  /// @param f the force at t = 0 (n entries, finite).
  /// @throws efg::Error for a wrong size, non-finite entries, or M that cannot be factored.
  void initialize(const Eigen::VectorXd& U, const Eigen::VectorXd& V, const Eigen::VectorXd& f) {
    check_vector(U, "U"), check_vector(V, "V"), check_vector(f, "f");
    Solver mass(system_.M);
    EFG_REQUIRE(mass.info() == Eigen::Success, "NewmarkIntegrator::initialize: M cannot be factored (",
                mass.report().message, ")");
    U_ = U, V_ = V;
    A_ = mass.solve(Eigen::VectorXd(f - system_.C * V - system_.K * U));
    time_ = 0;
    initialized_ = true;
  }

  /// Advances by dt (one backsolve).
  /// @param f_next the force at the end of the step, t + dt (n entries, finite).
  /// @throws efg::Error before initialize() or for a wrong-sized or non-finite force.
  void step(const Eigen::VectorXd& f_next) {
    EFG_REQUIRE(initialized_, "NewmarkIntegrator::step: call initialize() first");
    check_vector(f_next, "f");
    const double b = options_.beta, g = options_.gamma, dt = dt_;
    const Eigen::VectorXd rhs = f_next +
                                system_.M * (U_ / (b * dt * dt) + V_ / (b * dt) + (0.5 / b - 1) * A_) +
                                system_.C * (g / (b * dt) * U_ + (g / b - 1) * V_ + dt * (0.5 * g / b - 1) * A_);
    const Eigen::VectorXd U_next = effective_.solve(rhs);
    const Eigen::VectorXd A_next = (U_next - U_) / (b * dt * dt) - V_ / (b * dt) - (0.5 / b - 1) * A_;
    V_ += dt * ((1 - g) * A_ + g * A_next);
    U_ = U_next;
    A_ = A_next;
    time_ += dt;
  }

  /// @return U at time() (empty before initialize()).
  const Eigen::VectorXd& displacement() const { return U_; }
  /// @return U' at time() (empty before initialize()).
  const Eigen::VectorXd& velocity() const { return V_; }
  /// @return U'' at time() (empty before initialize()).
  const Eigen::VectorXd& acceleration() const { return A_; }
  /// @return the time reached: 0 after initialize(), plus dt per step().
  double time() const { return time_; }
  /// @return the time step.
  double dt() const { return dt_; }

private:
  void check_vector(const Eigen::VectorXd& v, const char* name) const {
    EFG_REQUIRE(v.size() == system_.size(), "NewmarkIntegrator: ", name, " has ", v.size(), " entries; expected ",
                system_.size());
    EFG_REQUIRE(v.allFinite(), "NewmarkIntegrator: ", name, " has non-finite entries");
  }

  SecondOrderSystem system_;
  double dt_;
  NewmarkOptions options_;
  Solver effective_;
  Eigen::VectorXd U_, V_, A_;
  double time_ = 0;
  bool initialized_ = false;
};

/// Newmark with the sparse LDL^T solver.
using NewmarkIntegrator = BasicNewmarkIntegrator<>;

}  // namespace efg
