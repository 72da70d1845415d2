#pragma once
/// @file
/// The state-space form of eq. 17 on the dense path: continuous, and discretised exactly with
/// Van Loan process noise.
///
/// The seed's eqs. 30-34, for small models:
/// ~~~
///   x = [U; U'],   x' = A_c x + B_c f,   A_c = [0 I; -M^-1 K  -M^-1 C],   B_c = [0; M^-1]      (33, 34)
///   x_{k+1} = A x_k + B f_k + v_k,   A = e^{A_c dT},   B = int_0^dT e^{A_c s} ds B_c            (30)
/// ~~~
///
/// The input is the force f = R + R^b (n entries) held constant over a step (zero-order hold):
/// the seed's w = [0; R + R^b] with its 2n x 2n B_c gives the same B w. A and B come from ONE
/// exponential of the augmented matrix [A_c B_c; 0 0] dT = [A B; 0 I] (Van Loan 1978), never from
/// A_c^-1 (e^{A_c dT} - I) B_c as eq. 30 writes it: A_c is singular whenever K has rigid-body
/// modes (no essential conditions), and ill-conditioned when they are only weakly held.
/// M^-1 is never formed: M^-1 K, M^-1 C and M^-1 are solved with M's sparse factor.
///
/// Process noise: Q_d = int_0^dT e^{A_c s} Q_c e^{A_c^T s} ds from a continuous Q_c by Van Loan's
/// method, exp([-A_c Q_c; 0 A_c^T] h) = [* F12; 0 F22], Q(h) = F22^T F12. At a stiff step the
/// block e^{-A_c h} overflows (dT |Re lambda| > ~700), so Q(h) is taken at h = dT / 2^k with
/// |A_c| h <= 1 and doubled k times, Q(2h) = Q(h) + A(h) Q(h) A(h)^T: sums of positive
/// semidefinite terms, no cancellation, finite for any stiffness.
///
/// The exponentials are Eigen's (unsupported/Eigen/MatrixFunctions: Pade with scaling and
/// squaring). This path costs O(n^3) time and O(n^2) memory in n = 2 x unknowns states; the
/// modal path (efg/dynamics/modal.hpp) is the one for large models (docs/dynamics.md measures
/// where each stops being practical).

#include <cmath>
#include <utility>

#include <Eigen/Core>
#include <unsupported/Eigen/MatrixFunctions>

#include "efg/config.hpp"
#include "efg/dynamics/second_order.hpp"
#include "efg/error.hpp"
#include "efg/solve/linear.hpp"

namespace efg {

/// x' = A x + B f with x = [U; U'] (2n states) and f the force (n inputs): eqs. 33-34.
struct ContinuousStateSpace {
  Eigen::MatrixXd A;  ///< 2n x 2n
  Eigen::MatrixXd B;  ///< 2n x n, [0; M^-1]

  /// @return 2n, the size of the state [U; U'].
  Index state_size() const { return A.rows(); }
  /// Q_c = B S B^T of a white force noise.
  /// @param S the spectral density, n x n (one row per unknown), finite, symmetric PSD.
  /// @return Q_c, 2n x 2n, for discrete_process_noise.
  Eigen::MatrixXd force_noise(const Eigen::MatrixXd& S) const {
    EFG_REQUIRE(S.rows() == B.cols() && S.cols() == B.cols(), "ContinuousStateSpace::force_noise: S is ", S.rows(),
                " x ", S.cols(), "; expected ", B.cols(), " x ", B.cols(), " (one row per unknown)");
    EFG_REQUIRE(S.allFinite(), "ContinuousStateSpace::force_noise: S has non-finite entries");
    return B * S * B.transpose();
  }
};

/// The size limit of the dense path.
struct DenseStateSpaceOptions {
  /// Refuse more states than this (the exponentials hold several (2n + n)^2 dense matrices):
  /// 6000 states take about 3 GB.
  Index max_states = 6000;
};

/// Eqs. 33-34 with M^-1 applied through M's factor (M^-1 is never formed).
/// @tparam MassSolver an efg direct solver (compute, info, report, solve) that factors M:
///         SparseSPDSolver (sparse LDL^T) by default.
/// @param system M, C, K (K holding K + K^b).
/// @param options the state limit: 2n above max_states is refused.
/// @return A_c (2n x 2n) and B_c (2n x n).
/// @throws efg::Error for too many states or an M that cannot be factored.
template <class MassSolver = SparseSPDSolver>
ContinuousStateSpace continuous_state_space(const SecondOrderSystem& system, DenseStateSpaceOptions options = {}) {
  system.check("continuous_state_space");
  const Index n = system.size();
  EFG_REQUIRE(2 * n <= options.max_states, "continuous_state_space: ", 2 * n, " states exceed max_states = ",
              options.max_states, " of the dense path (", 2 * n, "^2 doubles per matrix); use the modal path "
              "(efg/dynamics/modal.hpp) or raise max_states");
  MassSolver mass(system.M);
  EFG_REQUIRE(mass.info() == Eigen::Success, "continuous_state_space: the mass matrix cannot be factored (",
              mass.report().message, "); expected M symmetric positive definite");
  ContinuousStateSpace cs;
  cs.A = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  cs.A.topRightCorner(n, n).setIdentity();
  cs.A.bottomLeftCorner(n, n) = -mass.solve(Eigen::MatrixXd(system.K));
  cs.A.bottomRightCorner(n, n) = -mass.solve(Eigen::MatrixXd(system.C));
  cs.B = Eigen::MatrixXd::Zero(2 * n, n);
  cs.B.bottomRows(n) = mass.solve(Eigen::MatrixXd::Identity(n, n));
  return cs;
}

/// x_{k+1} = A x_k + B f_k + v_k, cov(v_k) = Q (eq. 30); dt the step. Models the
/// LinearGaussianModel concept of efg/estimation/kalman.hpp. A is 2n x 2n, B 2n x n and Q
/// 2n x 2n (empty: no process noise).
struct DiscreteStateSpace {
  Eigen::MatrixXd A, B, Q;
  double dt = 0;  ///< the step, s

  /// @return 2n, the size of the state [U; U'].
  Index state_size() const { return A.rows(); }
  /// @return n, the force's entries.
  Index input_size() const { return B.cols(); }

  /// @param x a state (2n entries; not checked).
  /// @return A x.
  Eigen::VectorXd propagate(const Eigen::VectorXd& x) const { return A * x; }
  /// @param x a state (2n entries).
  /// @param f the force held over the step (n entries; efg::Error otherwise).
  /// @return A x + B f.
  Eigen::VectorXd propagate(const Eigen::VectorXd& x, const Eigen::VectorXd& f) const {
    EFG_REQUIRE(f.size() == B.cols(), "DiscreteStateSpace::propagate: the input has ", f.size(), " entries; expected ",
                B.cols());
    return A * x + B * f;
  }
  /// @param P a state covariance (2n x 2n).
  /// @return A P A^T + Q, the predicted covariance.
  Eigen::MatrixXd propagate_covariance(const Eigen::MatrixXd& P) const {
    Eigen::MatrixXd next = A * P * A.transpose();
    if (Q.size() != 0) next += Q;
    return next;
  }
  /// @param P any number of rows, 2n columns.
  /// @return P A^T (for the smoother's gain).
  Eigen::MatrixXd times_transition_transpose(const Eigen::MatrixXd& P) const { return P * A.transpose(); }
};

namespace detail {

inline void check_step(double dt, const char* who) {
  EFG_REQUIRE(std::isfinite(dt) && dt > 0, who, ": dt = ", dt, "; expected a finite positive time step");
}

template <class Matrix>
void require_finite_result(const Matrix& m, const char* who, const char* what) {
  EFG_REQUIRE(m.allFinite(), who, ": the ", what, " came out non-finite; the system is too stiff or too large for "
              "the dense exponential (use the modal path, efg/dynamics/modal.hpp)");
}

}  // namespace detail

namespace detail {

/// e^Z after a diagonal similarity balancing (Parlett-Reinsch, powers of 2, so exact): the
/// velocity block of a stiff model is omega^2 times its displacement block, and Pade with
/// scaling and squaring loses about log10(omega^2) digits on the unbalanced matrix.
template <class Matrix>
Matrix balanced_exp(Matrix Z) {
  const Index n = Z.rows();
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(n);
  for (bool converged = false; !converged;) {
    converged = true;
    for (Index i = 0; i < n; ++i) {
      double c = Z.col(i).cwiseAbs().sum() - std::abs(Z(i, i)), r = Z.row(i).cwiseAbs().sum() - std::abs(Z(i, i));
      if (c == 0 || r == 0) continue;
      const double total = c + r;
      double f = 1;
      while (c < r / 2) f *= 2, c *= 4;
      while (c >= 2 * r) f /= 2, c /= 4;
      if ((c + r) / f < 0.95 * total) {
        converged = false;
        scale[i] *= f;
        Z.row(i) /= f;
        Z.col(i) *= f;
      }
    }
  }
  Matrix E = Z.exp();
  return scale.asDiagonal() * E * scale.cwiseInverse().asDiagonal();
}

}  // namespace detail

/// A and B of eq. 30 from one exponential of the augmented matrix. Q is left empty.
/// @tparam Number double only: a template just to defer instantiation (EFG_DEFERRED_DOUBLE).
/// @param cs A_c and B_c (continuous_state_space), finite.
/// @param dt the step > 0, s.
/// @return A, B and dt; Q empty.
/// @throws efg::Error for mismatched or non-finite matrices, or an A or B that comes out
///         non-finite (too stiff for the dense exponential: use the modal path).
template <typename Number = double>
DiscreteStateSpace discretize(const ContinuousStateSpace& cs, double dt) {
  EFG_DEFERRED_DOUBLE(Number);
  detail::check_step(dt, "discretize");
  const Index n = cs.A.rows(), m = cs.B.cols();
  EFG_REQUIRE(cs.A.cols() == n && cs.B.rows() == n && n > 0, "discretize: A is ", cs.A.rows(), " x ", cs.A.cols(),
              " and B ", cs.B.rows(), " x ", cs.B.cols(), "; expected A square and B with as many rows");
  EFG_REQUIRE(cs.A.allFinite() && cs.B.allFinite(), "discretize: A or B has non-finite entries");
  Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(n + m, n + m);
  Z.topLeftCorner(n, n) = cs.A * dt;
  Z.topRightCorner(n, m) = cs.B * dt;
  const Eigen::MatrixXd E = detail::balanced_exp(std::move(Z));
  DiscreteStateSpace d;
  d.A = E.topLeftCorner(n, n);
  d.B = E.topRightCorner(n, m);
  d.dt = dt;
  detail::require_finite_result(d.A, "discretize", "transition matrix");
  detail::require_finite_result(d.B, "discretize", "input matrix");
  return d;
}

namespace detail {

/// Smallest k >= 0 with norm * dt / 2^k <= 1.
inline int halvings_to_unit_norm(double norm_times_dt) {
  int k = 0;
  while (norm_times_dt > 1 && k < 1100) {
    norm_times_dt *= 0.5;
    ++k;
  }
  return k;
}

}  // namespace detail

/// Q_d = int_0^dt e^{A s} Q_c e^{A^T s} ds by Van Loan's method (with doubling at stiff steps).
/// @tparam Number double only: a template just to defer instantiation (EFG_DEFERRED_DOUBLE).
/// @param A the continuous A_c, square, finite.
/// @param Qc the continuous noise intensity, of A's size, symmetric (ContinuousStateSpace::force_noise).
/// @param dt the step > 0, s.
/// @return Q_d, symmetric positive semidefinite, finite at any stiffness.
/// @throws efg::Error for mismatched sizes, non-finite entries, a non-symmetric Q_c, or a
///         result that comes out non-finite.
template <typename Number = double>
Eigen::MatrixXd discrete_process_noise(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Qc, double dt) {
  EFG_DEFERRED_DOUBLE(Number);
  detail::check_step(dt, "discrete_process_noise");
  const Index n = A.rows();
  EFG_REQUIRE(A.cols() == n && n > 0 && Qc.rows() == n && Qc.cols() == n, "discrete_process_noise: A is ", A.rows(),
              " x ", A.cols(), " and Q_c ", Qc.rows(), " x ", Qc.cols(), "; expected both square of one size");
  EFG_REQUIRE(A.allFinite() && Qc.allFinite(), "discrete_process_noise: A or Q_c has non-finite entries");
  EFG_REQUIRE((Qc - Qc.transpose()).norm() <= 1e-12 * Qc.norm(), "discrete_process_noise: Q_c is not symmetric (|Q_c - "
              "Q_c^T| = ", (Qc - Qc.transpose()).norm(), ")");
  const int k = detail::halvings_to_unit_norm(A.cwiseAbs().colwise().sum().maxCoeff() * dt);
  const double h = std::ldexp(dt, -k);
  Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  Z.topLeftCorner(n, n) = -A * h;
  Z.topRightCorner(n, n) = Qc * h;
  Z.bottomRightCorner(n, n) = A.transpose() * h;
  const Eigen::MatrixXd F = detail::balanced_exp(std::move(Z));
  Eigen::MatrixXd Q = F.bottomRightCorner(n, n).transpose() * F.topRightCorner(n, n);
  Q = 0.5 * (Q + Q.transpose()).eval();
  if (k > 0) {
    Eigen::MatrixXd T = F.bottomRightCorner(n, n).transpose();  // e^{A h}
    for (int j = 0; j < k; ++j) {
      Q += T * Q * T.transpose();
      Q = 0.5 * (Q + Q.transpose()).eval();
      T = (T * T).eval();
    }
  }
  detail::require_finite_result(Q, "discrete_process_noise", "process-noise covariance");
  return Q;
}

/// A, B and Q of eq. 30 for a white force noise.
/// @tparam Number double only: a template just to defer instantiation (EFG_DEFERRED_DOUBLE).
/// @param cs A_c and B_c (continuous_state_space), finite.
/// @param dt the step > 0, s.
/// @param S_force the force's spectral density, n x n, symmetric PSD.
/// @return A, B, Q and dt.
/// @throws efg::Error as discretize(cs, dt) and discrete_process_noise do.
template <typename Number = double>
DiscreteStateSpace discretize(const ContinuousStateSpace& cs, double dt, const Eigen::MatrixXd& S_force) {
  DiscreteStateSpace d = discretize<Number>(cs, dt);
  d.Q = discrete_process_noise<Number>(cs.A, cs.force_noise(S_force), dt);
  return d;
}

}  // namespace efg
