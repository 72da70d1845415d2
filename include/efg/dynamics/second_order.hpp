#pragma once
/// @file
/// The second-order system of eq. 17, M U'' + C U' + (K + K^b) U = R + R^b, Rayleigh damping and
/// the lumped mass (the header's own comment has the details).
// The EFG dynamics of eq. 17, M U'' + C U' + (K + K^b) U = R + R^b, as a SecondOrderSystem
// (M, C, K with K holding K + K^b), and the pieces it is made of: Rayleigh damping (eq. 20,
// the one definition in efg) and the lumped (row-sum) mass.
//
// Eigen only. Matrices are efg::SparseMatrix in full symmetric storage, as the assembler
// (efg/assembly/elasticity.hpp) returns them; the state-space, modal and time-stepping headers
// beside this one take a SecondOrderSystem.

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/solve/linear.hpp"

namespace efg {

/// C = mass * M + stiffness * K (eq. 20). With stiffness-proportional damping on K + K^b, the
/// modal path (efg/dynamics/modal.hpp) decouples eq. 17 exactly.
struct RayleighDamping {
  double mass = 0;       ///< lambda_1, 1/s
  double stiffness = 0;  ///< lambda_2, s

  void check() const {
    EFG_REQUIRE(std::isfinite(mass) && std::isfinite(stiffness) && mass >= 0 && stiffness >= 0,
                "RayleighDamping: lambda_1 = ", mass, ", lambda_2 = ", stiffness,
                ", expected finite non-negative coefficients");
  }
  /// Damping of a mode of circular frequency squared omega2: c = lambda_1 + lambda_2 omega^2.
  /// @param omega2 omega^2 >= 0, 1/s^2.
  /// @return c, 1/s (the mode's equation is q'' + c q' + omega^2 q = f).
  double modal(double omega2) const { return mass + stiffness * omega2; }
};

namespace detail {

inline bool same_pattern(const SparseMatrix& a, const SparseMatrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && a.isCompressed() && b.isCompressed() &&
         a.nonZeros() == b.nonZeros() &&
         std::equal(a.outerIndexPtr(), a.outerIndexPtr() + a.outerSize() + 1, b.outerIndexPtr()) &&
         std::equal(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros(), b.innerIndexPtr());
}

}  // namespace detail

/// C = lambda_1 M + lambda_2 K (eq. 20). When M and K share one pattern (both from one
/// ElasticityAssembler) C is their value-wise sum on it; otherwise (K + K^b, a lumped M) the
/// sparse sum.
/// @param M, K square, one size.
/// @param damping lambda_1, lambda_2 >= 0 (checked).
/// @return C.
inline SparseMatrix rayleigh_damping(const SparseMatrix& M, const SparseMatrix& K, RayleighDamping damping) {
  damping.check();
  EFG_REQUIRE(M.rows() == M.cols() && K.rows() == K.cols() && M.rows() == K.rows(), "rayleigh_damping: M is ",
              M.rows(), " x ", M.cols(), " and K is ", K.rows(), " x ", K.cols(), "; expected square matrices of one size");
  if (!detail::same_pattern(M, K)) {
    SparseMatrix C = damping.mass * M + damping.stiffness * K;
    C.makeCompressed();
    return C;
  }
  SparseMatrix C = M;
  Eigen::Map<Eigen::VectorXd>(C.valuePtr(), C.nonZeros()) =
      damping.mass * Eigen::Map<const Eigen::VectorXd>(M.valuePtr(), M.nonZeros()) +
      damping.stiffness * Eigen::Map<const Eigen::VectorXd>(K.valuePtr(), K.nonZeros());
  return C;
}

/// Row-sum lumped mass: diag(M_ii = sum_j M_ij). `dofs_per_node` unknowns are interleaved per
/// node (2 for the elasticity assembler) so that a non-positive entry names its node. MLS
/// shape functions of a positive weight give positive row sums on a well-covered cloud; a
/// node whose support holds no integration point gets 0, which is an error here (the mass
/// matrix would be singular).
/// @param M the consistent mass.
/// @param dofs_per_node unknowns per node, >= 1, dividing M.rows().
/// @return the diagonal matrix of row sums.
inline SparseMatrix lumped_mass(const SparseMatrix& M, int dofs_per_node = 2) {
  EFG_REQUIRE(dofs_per_node >= 1, "lumped_mass: dofs_per_node = ", dofs_per_node, ", expected >= 1");
  EFG_REQUIRE(M.rows() == M.cols() && M.rows() > 0 && M.rows() % dofs_per_node == 0, "lumped_mass: M is ", M.rows(),
              " x ", M.cols(), "; expected a non-empty square matrix with ", dofs_per_node, " unknowns per node");
  Eigen::VectorXd sums = Eigen::VectorXd::Zero(M.rows());
  for (Index k = 0; k < M.outerSize(); ++k)
    for (SparseMatrix::InnerIterator it(M, k); it; ++it) sums[it.row()] += it.value();
  for (Index i = 0; i < sums.size(); ++i)
    EFG_REQUIRE(std::isfinite(sums[i]) && sums[i] > 0, "lumped_mass: the lumped mass of node ", i / dofs_per_node,
                " (unknown ", i, ") is ", sums[i], "; expected a positive value (is the node's support empty of "
                "integration points, or the density non-positive?)");
  SparseMatrix L(M.rows(), M.cols());
  L.reserve(Eigen::VectorXi::Ones(M.cols()));
  for (Index i = 0; i < sums.size(); ++i) L.insert(i, i) = sums[i];
  L.makeCompressed();
  return L;
}

/// M U'' + C U' + K U = f: eq. 17 with K = K + K^b and f = R + R^b. n = K.rows() unknowns.
struct SecondOrderSystem {
  SparseMatrix M, C, K;
  /// Set when C = damping.mass * M + damping.stiffness * K exactly (make_second_order_system
  /// sets it); the modal path needs it.
  bool rayleigh = false;
  RayleighDamping damping;

  Index size() const { return K.rows(); }

  /// Square, one size, finite; M and K symmetric within round-off (checked on the values).
  /// @param who the caller, named in the efg::Error.
  void check(const char* who) const {
    const Index n = K.rows();
    EFG_REQUIRE(n > 0, who, ": the system is empty; expected K with at least one row");
    for (const auto* A : {&M, &C, &K}) {
      const char* name = A == &M ? "M" : A == &C ? "C" : "K";
      EFG_REQUIRE(A->rows() == n && A->cols() == n, who, ": ", name, " is ", A->rows(), " x ", A->cols(),
                  "; expected ", n, " x ", n, " (the size of K)");
      detail::check_finite(*A, detail::concat(who, ": ", name));
      const double scale = A->nonZeros() == 0 ? 0.0 : Eigen::Map<const Eigen::VectorXd>(A->valuePtr(), A->nonZeros()).cwiseAbs().maxCoeff();
      const double asymmetry = SparseMatrix(*A - SparseMatrix(A->transpose())).norm();
      EFG_REQUIRE(asymmetry <= 1e-10 * scale * std::sqrt(static_cast<double>(n)), who, ": ", name,
                  " is not symmetric (|A - A^T|_F = ", asymmetry, ", max |a_ij| = ", scale,
                  "); expected full symmetric storage of a symmetric matrix");
    }
  }
};

/// The system of eq. 17 from the assembler's M, K and the essential-condition terms K^b
/// (empty for none), damped by C = lambda_1 M + lambda_2 (K + K^b).
/// @param M, K the assembler's mass and stiffness (one pattern).
/// @param K_conditions K^b, the essential-condition terms, or an empty matrix.
/// @param damping lambda_1, lambda_2.
/// @return M, C, K + K^b with the damping recorded for the modal path.
inline SecondOrderSystem make_second_order_system(const SparseMatrix& M, const SparseMatrix& K,
                                                  const SparseMatrix& K_conditions, RayleighDamping damping) {
  EFG_REQUIRE(K_conditions.size() == 0 || (K_conditions.rows() == K.rows() && K_conditions.cols() == K.cols()),
              "make_second_order_system: K^b is ", K_conditions.rows(), " x ", K_conditions.cols(), "; expected ",
              K.rows(), " x ", K.cols(), " (the size of K) or an empty matrix");
  EFG_REQUIRE(M.rows() == K.rows() && M.cols() == K.cols(), "make_second_order_system: M is ", M.rows(), " x ",
              M.cols(), " and K is ", K.rows(), " x ", K.cols(), "; expected one size");
  SecondOrderSystem s;
  s.M = M;
  s.M.makeCompressed();
  s.K = K_conditions.size() == 0 ? K : SparseMatrix(K + K_conditions);
  s.K.makeCompressed();
  s.C = rayleigh_damping(s.M, s.K, damping);
  s.rayleigh = true;
  s.damping = damping;
  s.check("make_second_order_system");
  return s;
}

}  // namespace efg
