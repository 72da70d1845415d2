#pragma once
/// @file
/// lowest_modes: the lowest modes of large sparse models by Spectra's shift-invert Lanczos
/// (component efg::spectra).
///
/// The m lowest modes of K phi = omega^2 M phi; this is the only efg header that includes
/// Spectra. (K - sigma M)^-1 M is applied through efg's SparseSPDSolver (sparse LDL^T, factored
/// once), with sigma slightly below 0 so that K - sigma M is positive definite even when K has
/// rigid-body modes; Lanczos runs in the M inner product, so the shapes come out
/// M-orthonormal as the modal path (efg/dynamics/modal.hpp) expects.

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>

#include "efg/config.hpp"
#include "efg/dynamics/modal.hpp"
#include "efg/dynamics/second_order.hpp"
#include "efg/error.hpp"
#include "efg/solve/linear.hpp"

namespace efg {

/// The shift and the Lanczos controls of lowest_modes.
struct LowestModesOptions {
  /// sigma = -shift * max(diag K) / max(diag M); small enough to leave the lowest modes'
  /// separation intact, large enough that K - sigma M factors with rigid modes present.
  double shift = 1e-8;
  /// Lanczos basis size: max(2 count + 1, count + basis_extra), capped at n.
  Index basis_extra = 20;
  Index max_iterations = 1000;  ///< Lanczos iterations (restarts) before giving up (>= 1)
  double tolerance = 1e-10;     ///< relative accuracy of the eigenvalues (0 < tolerance < 1)

  /// @throws efg::Error unless 0 < shift < 1, basis_extra >= 1, max_iterations >= 1 and
  ///         0 < tolerance < 1.
  void check() const {
    EFG_REQUIRE(std::isfinite(shift) && shift > 0 && shift < 1, "LowestModesOptions: shift = ", shift,
                "; expected 0 < shift < 1");
    EFG_REQUIRE(basis_extra >= 1 && max_iterations >= 1, "LowestModesOptions: basis_extra = ", basis_extra,
                ", max_iterations = ", max_iterations, "; expected both >= 1");
    EFG_REQUIRE(std::isfinite(tolerance) && tolerance > 0 && tolerance < 1, "LowestModesOptions: tolerance = ",
                tolerance, "; expected 0 < tolerance < 1");
  }
};

namespace detail {

/// Spectra's shift-invert operator y = (K - sigma M)^-1 x, through `Solver` (an efg direct
/// solver: compute, info, report, solve).
template <class Solver = SparseSPDSolver>
class ShiftInvertOperator {
public:
  using Scalar = double;
  ShiftInvertOperator(const SparseMatrix& K, const SparseMatrix& M) : K_(K), M_(M) {}
  Index rows() const { return K_.rows(); }
  Index cols() const { return K_.cols(); }
  void set_shift(double sigma) {
    SparseMatrix A = K_ - sigma * M_;
    A.makeCompressed();
    solver_.compute(A);
    EFG_REQUIRE(solver_.info() == Eigen::Success, "lowest_modes: K - sigma M (sigma = ", sigma,
                ") cannot be factored: ", solver_.report().message, "; expected K + K^b positive semidefinite and M "
                "positive definite");
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<Eigen::VectorXd>(y_out, rows()) = solver_.solve(Eigen::Map<const Eigen::VectorXd>(x_in, rows()));
  }

private:
  const SparseMatrix& K_;
  const SparseMatrix& M_;
  Solver solver_;
};

}  // namespace detail

/// The `count` lowest modes (ascending omega^2), M-orthonormal, by shift-invert Lanczos.
/// @tparam Solver an efg direct solver (compute, info, report, solve) that factors K - sigma M:
///         SparseSPDSolver by default (a template parameter also so that including this header
///         instantiates neither it nor Spectra's solver).
/// @param system K (with K^b) and M; C is not used.
/// @param count how many modes, 1..n-1 (dense_modes gives all n).
/// @param options the shift and Lanczos controls; checked by LowestModesOptions::check.
/// @return count modes, omega^2 >= 0 (round-off negatives of rigid modes clamped to 0).
/// @throws efg::Error when K - sigma M cannot be factored, Lanczos does not converge in
///         max_iterations, or an omega^2 is clearly negative (K indefinite).
template <class Solver = SparseSPDSolver>
Modes lowest_modes(const SecondOrderSystem& system, Index count, LowestModesOptions options = {}) {
  options.check();
  system.check("lowest_modes");
  const Index n = system.size();
  EFG_REQUIRE(count >= 1 && count < n, "lowest_modes: count = ", count, "; expected 1..", n - 1,
              " (use dense_modes for all modes)");
  const double scale_K = system.K.diagonal().maxCoeff(), scale_M = system.M.diagonal().maxCoeff();
  EFG_REQUIRE(scale_K > 0 && scale_M > 0, "lowest_modes: max diag(K) = ", scale_K, ", max diag(M) = ", scale_M,
              "; expected both positive");
  const double sigma = -options.shift * scale_K / scale_M;
  using Operator = detail::ShiftInvertOperator<Solver>;
  Operator op(system.K, system.M);
  Spectra::SparseSymMatProd<double> mass_product(system.M);
  const Index basis = std::min(n, std::max(2 * count + 1, count + options.basis_extra));
  Spectra::SymGEigsShiftSolver<Operator, Spectra::SparseSymMatProd<double>, Spectra::GEigsMode::ShiftInvert> eigs(
      op, mass_product, count, basis, sigma);
  eigs.init();
  eigs.compute(Spectra::SortRule::LargestMagn, options.max_iterations, options.tolerance, Spectra::SortRule::SmallestAlge);
  EFG_REQUIRE(eigs.info() == Spectra::CompInfo::Successful, "lowest_modes: Lanczos did not converge for ", count,
              " modes in ", options.max_iterations, " iterations (", eigs.num_iterations(),
              " run); raise max_iterations or basis_extra");
  Modes modes;
  modes.omega_squared = eigs.eigenvalues();
  modes.shapes = eigs.eigenvectors();
  detail::clamp_rigid_modes(modes.omega_squared, scale_K / scale_M, "lowest_modes");
  return modes;
}

}  // namespace efg
