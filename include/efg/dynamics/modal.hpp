#pragma once
/// @file
/// The modal path: eq. 17 as independent oscillators, each stepped exactly.
///
/// With Rayleigh damping C = lambda_1 M + lambda_2 K (K holding K + K^b), the M-orthonormal modes
/// of K phi = omega^2 M phi (Phi^T M Phi = I, Phi^T K Phi = diag omega^2) turn eq. 17 into
/// ~~~
///   q_i'' + c_i q_i' + omega_i^2 q_i = phi_i^T f,   c_i = lambda_1 + lambda_2 omega_i^2,   U = Phi q.
/// ~~~
/// Each 2 x 2 system z' = A_i z + e_2 g, A_i = [0 1; -omega_i^2 -c_i], is discretised in closed
/// form. With Z = A_i dT, whose eigenvalues z_1, z_2 have sum s = -c_i dT and product
/// p = omega_i^2 dT^2, Cayley-Hamilton gives (E[..] the divided differences of exp)
/// ~~~
///   e^Z = (1 - p F2) I + F1 Z,   int_0^dT e^{A_i t} dt e_2 = [dT^2 F2; dT F1],
///   F1 = E[z_1, z_2],   F2 = E[0, z_1, z_2],
/// ~~~
/// one formula for under-, critically and over-damped modes and rigid modes (omega = 0, p = 0).
/// F1, F2 and the diagonal of e^Z are real functions of (s, p), evaluated without cancellation:
/// a Taylor series in the complete symmetric polynomials h_k(z_1, z_2) (real recurrence
/// h_k = s h_{k-1} - p h_{k-2}) when max |z| <= 1; otherwise e^m sin(w)/w, e^m (cos w -+ m sin(w)/w)
/// for a complex pair m +- i w, and for real roots the divided-difference forms (cosh and
/// sinh(d)/d of the half gap d when nearly critical), F2 from the fast root.
/// All modes then advance in O(m) per step, and a filter's covariance in O(m^2).
///
/// A reduced model keeps the m lowest modes (efg/dynamics/sparse_modes.hpp finds them for large
/// sparse models with Spectra); docs/dynamics.md measures its error against the full model.
/// The lowest modes miss the quasi-static response to loads whose shape they do not hold (a
/// ring's thickening under inner pressure lies beyond its 160 lowest modes); with_static_corrections
/// adds the static responses K^+ f of given loads to the basis (load-dependent Ritz vectors, the
/// idea of the mode-acceleration method) and returns M-orthonormal, K-diagonal shapes again.
///
/// Process noise: a white modal force noise of spectral density S (m x m) gives
/// Q = int_0^dT e^{A s} G S G^T e^{A^T s} ds; it is integrated by 16-point Gauss-Legendre at
/// h = dT / 2^k (every mode's |z| <= 1 there, so the integrand is a smooth entire function and
/// the rule exact to round-off) and doubled k times, Q(2h) = Q(h) + E(h) Q(h) E(h)^T (sums of
/// PSD terms: stable at any stiffness).

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "efg/config.hpp"
#include "efg/dynamics/second_order.hpp"
#include "efg/error.hpp"
#include "efg/integration/gauss.hpp"
#include "efg/solve/linear.hpp"  // Eigen/SparseCholesky: with_static_corrections' default solver

namespace efg {

/// M-orthonormal mode shapes (columns) and their omega^2, ascending.
struct Modes {
  Eigen::MatrixXd shapes;         ///< n x m, Phi^T M Phi = I
  Eigen::VectorXd omega_squared;  ///< m, >= 0

  /// @return m, the number of modes.
  Index count() const { return omega_squared.size(); }
  /// @return n, the unknowns of the system the shapes belong to.
  Index unknowns() const { return shapes.rows(); }
};

namespace detail {

/// Clamps round-off negatives of rigid modes to 0; a clearly negative omega^2 means K is
/// indefinite, which is an error.
inline void clamp_rigid_modes(Eigen::VectorXd& omega2, double scale, const char* who) {
  for (Index i = 0; i < omega2.size(); ++i) {
    EFG_REQUIRE(std::isfinite(omega2[i]), who, ": omega^2 of mode ", i, " is ", omega2[i]);
    EFG_REQUIRE(omega2[i] >= -1e-8 * scale, who, ": omega^2 of mode ", i, " is ", omega2[i], " (largest ", scale,
                "); expected K + K^b positive semidefinite");
    omega2[i] = std::max(omega2[i], 0.0);
  }
}

}  // namespace detail

/// All modes (or the `count` lowest) of a system by a dense generalized eigen-decomposition:
/// O(n^3), for small models. The large-model path is lowest_modes (efg/dynamics/sparse_modes.hpp).
/// @tparam EigenSolver Eigen's generalized symmetric eigensolver (a template parameter also so
///         that including this header instantiates none).
/// @param system K (with K^b) and M, densified; C is not used.
/// @param count how many of the lowest modes, 1..n, or -1 for all n.
/// @return the modes, omega^2 >= 0 ascending (round-off negatives of rigid modes clamped to 0).
/// @throws efg::Error when the eigenproblem fails (M not positive definite) or an omega^2 is
///         clearly negative (K indefinite).
template <class EigenSolver = Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd>>
Modes dense_modes(const SecondOrderSystem& system, Index count = -1) {
  system.check("dense_modes");
  const Index n = system.size();
  EFG_REQUIRE(count == -1 || (count >= 1 && count <= n), "dense_modes: count = ", count, "; expected 1..", n,
              " or -1 for all");
  EigenSolver eig(Eigen::MatrixXd(system.K), Eigen::MatrixXd(system.M), Eigen::ComputeEigenvectors | Eigen::Ax_lBx);
  EFG_REQUIRE(eig.info() == Eigen::Success, "dense_modes: the generalized eigenproblem failed; expected M symmetric "
              "positive definite");
  const Index m = count == -1 ? n : count;
  Modes modes;
  modes.omega_squared = eig.eigenvalues().head(m);
  modes.shapes = eig.eigenvectors().leftCols(m);
  detail::clamp_rigid_modes(modes.omega_squared, std::abs(eig.eigenvalues()[n - 1]), "dense_modes");
  return modes;
}

/// `modes` with the vectors `added` in their span: each added vector is M-orthogonalised
/// against the basis so far (twice) and kept unless the basis already holds it (M-norm below
/// 1e-8 of its norm before); Rayleigh-Ritz on the enlarged basis B, the small problem
/// B^T K B v = omega^2 B^T M B v, gives the returned shapes B v, M-orthonormal with B^T K B
/// diagonal, so ModalStateSpace steps each exactly as a mode (the Ritz values as omega^2).
/// @tparam EigenSolver a dense generalized symmetric eigensolver with Eigen's interface, as for
///         dense_modes.
/// @param system M and K (the damping is not used).
/// @param modes M-orthonormal shapes of the system (dense_modes, lowest_modes), at least one.
/// @param added n x l, one vector per column, finite (e.g. kinematic fields the lowest modes miss).
/// @return at most m + l shapes and their omega^2, ascending.
/// @throws efg::Error for sizes that do not match or non-finite vectors.
template <class EigenSolver = Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd>>
Modes with_ritz_vectors(const SecondOrderSystem& system, const Modes& modes, const Eigen::MatrixXd& added) {
  system.check("with_ritz_vectors");
  const Index n = system.size(), m = modes.count();
  EFG_REQUIRE(m >= 1 && modes.unknowns() == n && modes.shapes.cols() == m, "with_ritz_vectors: ", m, " modes of ",
              modes.unknowns(), " unknowns; expected at least one mode of the system's ", n);
  EFG_REQUIRE(added.rows() == n && added.allFinite(), "with_ritz_vectors: the vectors are ", added.rows(), " x ",
              added.cols(), (added.allFinite() ? "" : " with non-finite entries"), "; expected ", n,
              " finite rows (one per unknown)");
  Eigen::MatrixXd basis(n, m + added.cols());
  basis.leftCols(m) = modes.shapes;
  Index size = m;
  for (Index l = 0; l < added.cols(); ++l) {
    Eigen::VectorXd u = added.col(l);
    const double before = std::sqrt(std::max(0.0, u.dot(system.M * u)));
    if (!(before > 0)) continue;
    for (int sweep = 0; sweep < 2; ++sweep) {
      const Eigen::VectorXd Mu = system.M * u;
      u -= basis.leftCols(size) * (basis.leftCols(size).transpose() * Mu);
    }
    const double after = std::sqrt(std::max(0.0, u.dot(system.M * u)));
    if (!(after > 1e-8 * before)) continue;
    basis.col(size++) = u / after;
  }
  const Eigen::MatrixXd B = basis.leftCols(size);
  Eigen::MatrixXd K_r = B.transpose() * (system.K * B), M_r = B.transpose() * (system.M * B);
  K_r = (0.5 * (K_r + K_r.transpose())).eval();
  M_r = (0.5 * (M_r + M_r.transpose())).eval();
  const EigenSolver ritz(K_r, M_r, Eigen::ComputeEigenvectors | Eigen::Ax_lBx);
  EFG_REQUIRE(ritz.info() == Eigen::Success, "with_ritz_vectors: the Rayleigh-Ritz problem failed; expected M "
              "positive definite on the basis");
  Modes out;
  out.omega_squared = ritz.eigenvalues();
  out.shapes = B * ritz.eigenvectors();
  detail::clamp_rigid_modes(out.omega_squared, std::abs(out.omega_squared[size - 1]), "with_ritz_vectors");
  return out;
}

/// `modes` with the static responses of `loads` added (see the file comment): each load's part
/// that works on the rigid modes (omega^2 <= 1e-8 of the largest) is removed, u = (K + s M)^-1 f
/// with the shift s = 1e-6 of the largest omega^2 of `modes` (K of a free body is singular),
/// and the responses join the basis by with_ritz_vectors.
/// @tparam Solver a sparse symmetric positive definite factorisation with Eigen's interface
///         (compute, info, solve); the default is Eigen's simplicial LDL^T.
/// @param system M and K (the damping is not used).
/// @param modes M-orthonormal shapes of the system (dense_modes, lowest_modes), at least one.
/// @param loads n x l, one load per column, finite.
/// @return at most m + l shapes and their omega^2 (the Ritz values), ascending.
/// @throws efg::Error for sizes that do not match, non-finite loads or K + s M not positive definite.
template <class Solver = Eigen::SimplicialLDLT<SparseMatrix>>
Modes with_static_corrections(const SecondOrderSystem& system, const Modes& modes, const Eigen::MatrixXd& loads) {
  system.check("with_static_corrections");
  const Index n = system.size(), m = modes.count();
  EFG_REQUIRE(m >= 1 && modes.unknowns() == n && modes.shapes.cols() == m, "with_static_corrections: ", m,
              " modes of ", modes.unknowns(), " unknowns; expected at least one mode of the system's ", n);
  EFG_REQUIRE(loads.rows() == n && loads.allFinite(), "with_static_corrections: loads are ", loads.rows(), " x ",
              loads.cols(), (loads.allFinite() ? "" : " with non-finite entries"), "; expected ", n,
              " finite rows (one per unknown)");
  const double largest = modes.omega_squared.maxCoeff();
  std::vector<Index> rigid;
  for (Index i = 0; i < m; ++i)
    if (modes.omega_squared[i] <= 1e-8 * largest) rigid.push_back(i);
  const Eigen::MatrixXd R = modes.shapes(Eigen::all, rigid);
  const double shift = largest > 0 ? 1e-6 * largest : 1e-6;
  Solver solver;
  solver.compute(SparseMatrix(system.K + shift * system.M));
  EFG_REQUIRE(solver.info() == Eigen::Success, "with_static_corrections: K + ", shift,
              " M is not positive definite; expected K positive semidefinite and M positive definite");
  Eigen::MatrixXd responses(n, loads.cols());
  for (Index l = 0; l < loads.cols(); ++l) {
    Eigen::VectorXd f = loads.col(l);
    if (R.cols() > 0) f -= system.M * (R * (R.transpose() * f));
    responses.col(l) = solver.solve(f);
  }
  return with_ritz_vectors(system, modes, responses);
}

/// The exact one-step map of q'' + c q' + omega^2 q = g (g constant over the step):
/// [q; q']_{k+1} = [a00 a01; a10 a11] [q; q']_k + [b0; b1] g.
struct OscillatorStep {
  double a00 = 1, a01 = 0, a10 = 0, a11 = 1, b0 = 0, b1 = 0;
};

namespace detail {

/// For the roots z1, z2 of z^2 - s z + p (s <= 0, p >= 0): F1 = E[z1, z2], F2 = E[0, z1, z2]
/// and the diagonal of e^Z, e00 = 1 - p F2 and e11 = e00 + s F1, each formed without
/// cancellation (a decayed stiff mode's e00, e11 keep their relative accuracy).
struct ExpDividedDifferences {
  double F1 = 1, F2 = 0.5, e00 = 1, e11 = 1;
};

inline ExpDividedDifferences exp_divided_differences(double s, double p) {
  ExpDividedDifferences r;
  const double D = s * s - 4 * p;
  const double radius = D >= 0 ? 0.5 * (std::abs(s) + std::sqrt(D)) : std::sqrt(p);
  if (radius <= 1) {
    // Taylor: E[x_0..x_j] = sum_k h_k(x_0..x_j) / (k + j)!, and h_k(0, z1, z2) = h_k(z1, z2).
    double h_prev = 0, h = 1, factorial_1 = 1, factorial_2 = 2;  // (k+1)!, (k+2)!
    r.F1 = r.F2 = 0;
    for (int k = 0; k < 30; ++k) {
      r.F1 += h / factorial_1;
      r.F2 += h / factorial_2;
      const double h_next = s * h - p * h_prev;
      h_prev = h;
      h = h_next;
      factorial_1 *= k + 2;
      factorial_2 *= k + 3;
    }
    r.e00 = 1 - p * r.F2;
    r.e11 = r.e00 + s * r.F1;
    return r;
  }
  const double m = 0.5 * s, em = std::exp(m);
  if (D < 0) {  // complex pair m +- i w
    const double w = 0.5 * std::sqrt(-D), sinc = std::sin(w) / w, c = std::cos(w);
    r.F1 = em * sinc;
    r.e00 = em * (c - m * sinc);
    r.e11 = em * (c + m * sinc);
    r.F2 = (1 - r.e00) / p;
    return r;
  }
  const double z_fast = 0.5 * (s - std::sqrt(D));  // |z_fast| = radius > 1
  const double z_slow = p / z_fast;
  const double d = 0.5 * (z_slow - z_fast);
  if (d > 0.5) {
    const double e_slow = std::exp(z_slow), e_fast = std::exp(z_fast), gap = z_slow - z_fast;
    r.F1 = (e_slow - e_fast) / gap;
    r.e00 = (z_slow * e_fast - z_fast * e_slow) / gap;
    r.e11 = (z_slow * e_slow - z_fast * e_fast) / gap;
  } else {  // nearly critical: cosh and sinh(d)/d of the half gap
    const double sinhc = d == 0 ? 1.0 : std::sinh(d) / d, ch = std::cosh(d);
    r.F1 = em * sinhc;
    r.e00 = em * (ch - m * sinhc);
    r.e11 = em * (ch + m * sinhc);
  }
  const double phi1_slow = z_slow == 0 ? 1.0 : std::expm1(z_slow) / z_slow;
  r.F2 = (r.F1 - phi1_slow) / z_fast;
  return r;
}

}  // namespace detail

/// Exact discretisation of one mode over dt (see the file comment): closed form for every
/// damping, including omega = 0 and c = 0.
/// @param omega2 omega^2 >= 0, 1/s^2 (0: a rigid mode).
/// @param damping c >= 0, 1/s (RayleighDamping::modal).
/// @param dt the step > 0, s.
/// @return the one-step map, accurate to round-off even for omega dt or c dt >> 1.
/// @throws efg::Error for values out of range, non-finite, or c dt, omega^2 dt^2 that overflow.
inline OscillatorStep exact_oscillator_step(double omega2, double damping, double dt) {
  EFG_REQUIRE(std::isfinite(omega2) && omega2 >= 0, "exact_oscillator_step: omega^2 = ", omega2,
              "; expected a finite non-negative value");
  EFG_REQUIRE(std::isfinite(damping) && damping >= 0, "exact_oscillator_step: damping c = ", damping,
              "; expected a finite non-negative value");
  EFG_REQUIRE(std::isfinite(dt) && dt > 0, "exact_oscillator_step: dt = ", dt, "; expected a finite positive step");
  const double s = -damping * dt, p = omega2 * dt * dt;
  EFG_REQUIRE(std::isfinite(s) && std::isfinite(p), "exact_oscillator_step: c dt = ", -s, " or omega^2 dt^2 = ", p,
              " overflows");
  const detail::ExpDividedDifferences e = detail::exp_divided_differences(s, p);
  OscillatorStep step;
  step.a00 = e.e00;
  step.a01 = dt * e.F1;
  step.a10 = -omega2 * dt * e.F1;
  step.a11 = e.e11;
  step.b0 = dt * dt * e.F2;
  step.b1 = dt * e.F1;
  return step;
}

/// The exact discrete system of a set of modes, state x = [q; q'] (2m entries), input the
/// physical force f (n entries, projected as Phi^T f). Models the LinearGaussianModel concept
/// of efg/estimation/kalman.hpp; every operation is O(m) per state vector. Use the alias
/// ModalStateSpace.
/// @tparam Number double only: a template just to defer instantiation (EFG_DEFERRED_DOUBLE).
template <typename Number = double>
class BasicModalStateSpace {
  EFG_DEFERRED_DOUBLE(Number);

public:
  /// `modes` of a Rayleigh-damped system (modal damping c_i = damping.modal(omega_i^2)).
  /// Without process noise until one of the set_*_noise functions is called.
  /// @param modes M-orthonormal, at least one, finite shapes (dense_modes, lowest_modes).
  /// @param damping lambda_1, lambda_2 (>= 0) of the system the modes belong to.
  /// @param dt the step > 0, s.
  /// @throws efg::Error for an invalid dt, damping or modes.
  BasicModalStateSpace(Modes modes, RayleighDamping damping, double dt) : modes_(std::move(modes)), damping_(damping), dt_(dt) {
    damping_.check();
    EFG_REQUIRE(std::isfinite(dt) && dt > 0, "ModalStateSpace: dt = ", dt, "; expected a finite positive step");
    const Index m = modes_.count();
    EFG_REQUIRE(m >= 1 && modes_.shapes.cols() == m && modes_.shapes.allFinite(), "ModalStateSpace: ", m,
                " frequencies and ", modes_.shapes.cols(), " finite shapes; expected at least one mode with one shape each");
    fill_steps();
  }

  /// The modal state space of a system by dense_modes.
  /// @param system Rayleigh-damped (make_second_order_system); efg::Error otherwise.
  /// @param dt the step > 0, s.
  /// @param count the lowest modes kept, 1..n, or -1 for all.
  /// @return the state space, without process noise.
  static BasicModalStateSpace of(const SecondOrderSystem& system, double dt, Index count = -1) {
    EFG_REQUIRE(system.rayleigh, "ModalStateSpace::of: the system's damping is not Rayleigh (C = lambda_1 M + "
                "lambda_2 (K + K^b)); build it with make_second_order_system or use the dense path");
    return BasicModalStateSpace(dense_modes(system, count), system.damping, dt);
  }

  /// @return m, the modes kept.
  Index mode_count() const { return modes_.count(); }
  /// @return 2m, the state [q; q'].
  Index state_size() const { return 2 * mode_count(); }
  /// @return the step, s.
  double dt() const { return dt_; }
  /// @return the modes (shapes and omega^2).
  const Modes& modes() const { return modes_; }
  /// The exact one-step map of mode i.
  /// @param i the mode, 0..m-1 (efg::Error otherwise).
  /// @return its exact_oscillator_step over dt.
  OscillatorStep step(Index i) const {
    EFG_REQUIRE(i >= 0 && i < mode_count(), "ModalStateSpace::step: mode ", i, "; expected 0..", mode_count() - 1);
    return {a00_[i], a01_[i], a10_[i], a11_[i], b0_[i], b1_[i]};
  }

  /// A x, in O(m).
  /// @param x a state (2m entries; efg::Error otherwise).
  /// @return the state one step later without input.
  Eigen::VectorXd propagate(const Eigen::VectorXd& x) const {
    check_rows(x.rows(), "propagate");
    return apply_transition(x);
  }
  /// A x + B f, f the physical force held over the step.
  /// @param x a state (2m entries).
  /// @param f the force on the unknowns (n entries), projected as Phi^T f.
  /// @return the state one step later.
  Eigen::VectorXd propagate(const Eigen::VectorXd& x, const Eigen::VectorXd& f) const {
    Eigen::VectorXd next = propagate(x);
    const Eigen::VectorXd g = modal_force(f);
    const Index m = mode_count();
    next.head(m).array() += b0_.array() * g.array();
    next.tail(m).array() += b1_.array() * g.array();
    return next;
  }
  /// A P A^T + Q, in O(m^2).
  /// @param P a state covariance (2m x 2m).
  /// @return the predicted covariance, symmetrised.
  Eigen::MatrixXd propagate_covariance(const Eigen::MatrixXd& P) const {
    check_rows(P.rows(), "propagate_covariance");
    Eigen::MatrixXd next = apply_transition(Eigen::MatrixXd(apply_transition(P).transpose()));
    if (Q_.size() != 0) next += Q_;
    return 0.5 * (next + next.transpose());
  }
  /// P A^T (the smoother's gain).
  /// @param P any number of rows, 2m columns.
  /// @return P A^T, of P's shape.
  Eigen::MatrixXd times_transition_transpose(const Eigen::MatrixXd& P) const {
    check_rows(P.cols(), "times_transition_transpose");
    return apply_transition(Eigen::MatrixXd(P.transpose())).transpose();
  }

  /// Phi^T f.
  /// @param f a force on the unknowns (n entries; efg::Error otherwise).
  /// @return the modal forces (m entries).
  Eigen::VectorXd modal_force(const Eigen::VectorXd& f) const {
    EFG_REQUIRE(f.size() == modes_.unknowns(), "ModalStateSpace: the force has ", f.size(), " entries; expected ",
                modes_.unknowns(), " (one per unknown)");
    return modes_.shapes.transpose() * f;
  }
  /// U = Phi q of a modal state.
  /// @param x a state (2m entries).
  /// @return the displacements of the unknowns (n entries).
  Eigen::VectorXd displacement(const Eigen::VectorXd& x) const {
    check_rows(x.rows(), "displacement");
    return modes_.shapes * x.head(mode_count());
  }
  /// The modal rows of a measurement y = D_U U on displacements.
  /// @param D_U p x n, one column per unknown (efg::Error otherwise).
  /// @return D = [D_U Phi, 0], p x 2m, for Measurement::D.
  Eigen::MatrixXd measurement_of_displacement(const Eigen::MatrixXd& D_U) const {
    EFG_REQUIRE(D_U.cols() == modes_.unknowns(), "ModalStateSpace::measurement_of_displacement: D has ", D_U.cols(),
                " columns; expected ", modes_.unknowns(), " (one per unknown)");
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(D_U.rows(), state_size());
    D.leftCols(mode_count()) = D_U * modes_.shapes;
    return D;
  }

  /// Sets Q for a white modal force noise (see the file comment).
  /// @param S the spectral density, m x m, finite, symmetric positive semidefinite.
  /// @throws efg::Error for a wrong size, non-symmetric S, or a Q that comes out non-finite.
  void set_modal_force_noise(const Eigen::MatrixXd& S) {
    const Index m = mode_count();
    EFG_REQUIRE(S.rows() == m && S.cols() == m && S.allFinite(), "ModalStateSpace::set_modal_force_noise: S is ",
                S.rows(), " x ", S.cols(), "; expected a finite ", m, " x ", m, " matrix");
    EFG_REQUIRE((S - S.transpose()).norm() <= 1e-12 * S.norm(), "ModalStateSpace::set_modal_force_noise: S is not "
                "symmetric");
    double radius = 0;
    for (Index i = 0; i < m; ++i)
      radius = std::max(radius, damping_.modal(modes_.omega_squared[i]) * dt_ + std::sqrt(modes_.omega_squared[i]) * dt_);
    int k = 0;
    while (std::ldexp(radius, -k) > 1 && k < 1100) ++k;
    const double h = std::ldexp(dt_, -k);
    // Base step: Q_ab(h) = S_ij int_0^h v_i(t)_a v_j(t)_b dt with v_i(t) = e^{A_i t} e_2.
    const GaussRule1D rule = gauss_legendre(16, 0, h);
    Eigen::MatrixXd V(2 * m, rule.order());  // v_i at the Gauss points, rows [q; q'] blocks
    for (int g = 0; g < rule.order(); ++g) {
      const double t = rule.points[g];
      for (Index i = 0; i < m; ++i) {
        const OscillatorStep st = exact_oscillator_step(modes_.omega_squared[i], damping_.modal(modes_.omega_squared[i]), t);
        V(i, g) = st.a01;
        V(m + i, g) = st.a11;
      }
    }
    Eigen::MatrixXd Sblock(2 * m, 2 * m);
    Sblock << S, S, S, S;
    Eigen::MatrixXd Q = (V * rule.weights.asDiagonal() * V.transpose()).cwiseProduct(Sblock);
    double tau = h;
    for (int j = 0; j < k; ++j) {
      const BasicModalStateSpace at_tau(modes_.omega_squared, damping_, tau);
      Q += at_tau.apply_transition(Eigen::MatrixXd(at_tau.apply_transition(Q).transpose()));
      Q = 0.5 * (Q + Q.transpose()).eval();
      tau *= 2;
    }
    EFG_REQUIRE(Q.allFinite(), "ModalStateSpace::set_modal_force_noise: the process noise came out non-finite");
    Q_ = std::move(Q);
  }
  /// Sets Q for a physical white force noise, S = Phi^T S_force Phi.
  /// @param S_force the spectral density on the unknowns, n x n, symmetric positive semidefinite.
  void set_force_noise(const Eigen::MatrixXd& S_force) {
    EFG_REQUIRE(S_force.rows() == modes_.unknowns() && S_force.cols() == modes_.unknowns(),
                "ModalStateSpace::set_force_noise: S is ", S_force.rows(), " x ", S_force.cols(), "; expected ",
                modes_.unknowns(), " x ", modes_.unknowns());
    set_modal_force_noise(modes_.shapes.transpose() * S_force * modes_.shapes);
  }
  /// Sets Q directly, e.g. a diagonal tuning.
  /// @param Q 2m x 2m, finite (efg::Error otherwise), symmetric positive semidefinite.
  void set_process_noise(Eigen::MatrixXd Q) {
    EFG_REQUIRE(Q.rows() == state_size() && Q.cols() == state_size() && Q.allFinite(),
                "ModalStateSpace::set_process_noise: Q is ", Q.rows(), " x ", Q.cols(), "; expected a finite ",
                state_size(), " x ", state_size(), " matrix");
    Q_ = std::move(Q);
  }
  /// @return Q, 2m x 2m (empty: no process noise set).
  const Eigen::MatrixXd& process_noise() const { return Q_; }

  /// The transition matrix as a dense matrix (tests, small m).
  /// @return A, 2m x 2m.
  Eigen::MatrixXd transition_matrix() const { return apply_transition(Eigen::MatrixXd::Identity(state_size(), state_size())); }
  /// The input matrix as a dense matrix (tests, small m).
  /// @return B, 2m x n, for the physical force.
  Eigen::MatrixXd input_matrix() const {
    const Index m = mode_count();
    Eigen::MatrixXd B(2 * m, modes_.unknowns());
    B.topRows(m) = b0_.asDiagonal() * modes_.shapes.transpose();
    B.bottomRows(m) = b1_.asDiagonal() * modes_.shapes.transpose();
    return B;
  }

private:
  /// The transition over another step (the noise doubling); shapes are not copied.
  BasicModalStateSpace(const Eigen::VectorXd& omega_squared, RayleighDamping damping, double dt)
      : damping_(damping), dt_(dt) {
    modes_.omega_squared = omega_squared;
    fill_steps();
  }

  void fill_steps() {
    const Index m = mode_count();
    a00_.resize(m), a01_.resize(m), a10_.resize(m), a11_.resize(m), b0_.resize(m), b1_.resize(m);
    for (Index i = 0; i < m; ++i) {
      const double w2 = modes_.omega_squared[i];
      const OscillatorStep st = exact_oscillator_step(w2, damping_.modal(w2), dt_);
      a00_[i] = st.a00, a01_[i] = st.a01, a10_[i] = st.a10, a11_[i] = st.a11, b0_[i] = st.b0, b1_[i] = st.b1;
    }
  }

  void check_rows(Index rows, const char* who) const {
    EFG_REQUIRE(rows == state_size(), "ModalStateSpace::", who, ": ", rows, " rows; expected ", state_size(),
                " (2 x ", mode_count(), " modes)");
  }

  /// A X for the block structure [diag a00, diag a01; diag a10, diag a11].
  template <class Derived>
  typename Derived::PlainObject apply_transition(const Eigen::MatrixBase<Derived>& X) const {
    const Index m = mode_count();
    typename Derived::PlainObject Y(X.rows(), X.cols());
    Y.topRows(m) = a00_.asDiagonal() * X.topRows(m) + a01_.asDiagonal() * X.bottomRows(m);
    Y.bottomRows(m) = a10_.asDiagonal() * X.topRows(m) + a11_.asDiagonal() * X.bottomRows(m);
    return Y;
  }

  Modes modes_;
  RayleighDamping damping_;
  double dt_ = 0;
  Eigen::VectorXd a00_, a01_, a10_, a11_, b0_, b1_;
  Eigen::MatrixXd Q_;
};

/// The modal state space (see BasicModalStateSpace).
using ModalStateSpace = BasicModalStateSpace<>;

}  // namespace efg
