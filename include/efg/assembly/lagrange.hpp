#pragma once
/// @file
/// Essential conditions by Lagrange multipliers, the seed's second way (after the penalty).
///
/// The multiplier field is discretised by point collocation: each prescribed component c at a
/// point x_k gives one constraint sum_I phi_I(x_k) U_2I+c = g_c(x_k), i.e. a row of G U = g, and
/// one multiplier (the reaction force there). Place the points at the boundary nodes of the
/// constrained segment (one per node spacing): more constraints than the boundary trace has
/// degrees of freedom make G rank deficient.
///
/// The saddle-point system [K G^T; G 0] [U; lambda] = [R; g] is indefinite, so it is solved by
/// Eigen's SparseLU (COLAMD ordering, partial pivoting) — adequate for the constraint counts of
/// boundary conditions; a Schur complement on K's Cholesky factor would be the choice for many
/// thousands of constraints. Failure (a singular system, e.g. dependent constraints) is reported
/// in SaddlePointSolution::info and SaddlePointSolution::message, never as NaN.

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>

#include "efg/assembly/penalty.hpp"
#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/solve/linear.hpp"

namespace efg {

/// G (constraints x DOFs) and g of G U = g.
struct MultiplierConstraints {
  SparseMatrix G;      ///< one row per constraint, 2 n columns
  Eigen::VectorXd g;   ///< prescribed values
  /// @return the number of constraints.
  Index count() const { return g.size(); }
};

/// One constraint per prescribed component of each point.
/// @tparam MLS as for ElasticityAssembler.
/// @param mls the approximant; each point must be covered by it.
/// @param points the conditions (collocation_points turns a boundary condition into them).
/// @return G (shape-function rows) and g.
template <class MLS>
MultiplierConstraints collocation_constraints(const MLS& mls, const std::vector<PointDisplacement>& points) {
  static_assert(MLS::dim == 2, "collocation_constraints: the MLS approximant must be two-dimensional");
  std::vector<Eigen::Triplet<double>> t;
  std::vector<double> g;
  typename MLS::Shape s;
  typename MLS::Workspace ws;
  for (std::size_t k = 0; k < points.size(); ++k) {
    const PointDisplacement& p = points[k];
    EFG_REQUIRE(p.point.allFinite() && p.value.allFinite(), "collocation_constraints: point ", k, " at (",
                p.point.x(), ", ", p.point.y(), ") with value (", p.value.x(), ", ", p.value.y(), ") is not finite");
    EFG_REQUIRE(p.components.any(), "collocation_constraints: point ", k, " prescribes no component");
    mls.evaluate(p.point, 0, s, ws);
    for (int c = 0; c < 2; ++c) {
      if (!p.components[c]) continue;
      const int row = static_cast<int>(g.size());
      for (Index e = 0; e < s.size(); ++e) t.emplace_back(row, static_cast<int>(2 * s.node(e) + c), s.value(e));
      g.push_back(p.value[c]);
    }
  }
  MultiplierConstraints out;
  out.G.resize(static_cast<Index>(g.size()), 2 * mls.cloud().size());
  out.G.setFromTriplets(t.begin(), t.end());
  out.g = Eigen::Map<const Eigen::VectorXd>(g.data(), static_cast<Index>(g.size()));
  return out;
}

/// Point conditions at `at` (one column per point) with the values of a boundary condition.
/// @param condition supplies the value function and the components.
/// @param at the collocation points (e.g. the nodes lying on the condition's boundary).
/// @return one PointDisplacement per column.
inline std::vector<PointDisplacement> collocation_points(const DisplacementCondition& condition,
                                                         const Eigen::Matrix2Xd& at) {
  EFG_REQUIRE(static_cast<bool>(condition.value), "collocation_points: the condition has no value function");
  std::vector<PointDisplacement> out;
  for (Index k = 0; k < at.cols(); ++k) out.push_back({at.col(k), condition.value(at.col(k)), condition.components});
  return out;
}

/// What solve_saddle_point returns; check info (or message) before using U.
struct SaddlePointSolution {
  Eigen::ComputationInfo info = Eigen::InvalidInput;  ///< Eigen::Success when solved
  std::string message;         ///< why it failed; empty on success
  Eigen::VectorXd U;           ///< nodal parameters
  Eigen::VectorXd multipliers; ///< one per constraint: minus the reaction force it exerts
};

/// The saddle-point matrix [K G^T; G 0] in compressed column storage, built column by column.
/// @param K square, n x n.
/// @param G m x n.
/// @return the (n + m) x (n + m) matrix.
inline SparseMatrix saddle_point_matrix(const SparseMatrix& K, const SparseMatrix& G) {
  EFG_REQUIRE(K.rows() == K.cols(), "saddle_point_matrix: K is ", K.rows(), " x ", K.cols(), "; expected square");
  EFG_REQUIRE(G.cols() == K.rows(), "saddle_point_matrix: G has ", G.cols(), " columns; expected ", K.rows(),
              " (one per DOF)");
  const Index n = K.rows(), m = G.rows();
  const SparseMatrix Gt = G.transpose();
  SparseMatrix A(n + m, n + m);
  A.reserve(K.nonZeros() + 2 * G.nonZeros());
  for (Index j = 0; j < n; ++j) {
    A.startVec(j);
    for (SparseMatrix::InnerIterator it(K, j); it; ++it) A.insertBack(it.row(), j) = it.value();
    for (SparseMatrix::InnerIterator it(G, j); it; ++it) A.insertBack(n + it.row(), j) = it.value();
  }
  for (Index k = 0; k < m; ++k) {
    A.startVec(n + k);
    for (SparseMatrix::InnerIterator it(Gt, k); it; ++it) A.insertBack(it.row(), n + k) = it.value();
  }
  A.finalize();
  return A;
}

/// Solves [K G^T; G 0] [U; lambda] = [R; g] with SparseLU under `Ordering` (a template so that
/// including this header does not instantiate SparseLU).
/// @param K the stiffness, finite.
/// @param R the load, K.rows() entries, finite.
/// @param c the constraints.
/// @return U and the multipliers, or info != Success and a message (singular system, residual
///         too large); never NaN.
template <class Ordering = Eigen::COLAMDOrdering<int>>
SaddlePointSolution solve_saddle_point(const SparseMatrix& K, const Eigen::VectorXd& R, const MultiplierConstraints& c) {
  EFG_REQUIRE(R.size() == K.rows(), "solve_saddle_point: R has ", R.size(), " rows; expected ", K.rows());
  EFG_REQUIRE(c.G.rows() == c.g.size(), "solve_saddle_point: G has ", c.G.rows(), " rows but g has ", c.g.size(),
              " entries");
  detail::check_finite(K, "solve_saddle_point");
  EFG_REQUIRE(R.allFinite() && c.g.allFinite(), "solve_saddle_point: non-finite right-hand side");
  SparseMatrix A = saddle_point_matrix(K, c.G);
  A.makeCompressed();
  Eigen::SparseLU<SparseMatrix, Ordering> lu;
  lu.analyzePattern(A);
  lu.factorize(A);
  SaddlePointSolution out;
  out.info = lu.info();
  if (lu.info() != Eigen::Success) {
    out.message = "solve_saddle_point: SparseLU failed (" + lu.lastErrorMessage() +
                  "); the constraints may be dependent or the unconstrained part singular";
    return out;
  }
  Eigen::VectorXd b(K.rows() + c.count());
  b << R, c.g;
  const Eigen::VectorXd x = lu.solve(b);
  // A singular system can still factorise with round-off pivots: check the residual.
  const double residual = x.allFinite() ? (A * x - b).norm() : std::numeric_limits<double>::infinity();
  if (!(residual <= 1e-8 * b.norm())) {
    out.info = Eigen::NumericalIssue;
    out.message = detail::concat("solve_saddle_point: the saddle-point system is singular (relative residual ",
                                 residual / b.norm(), "); the constraints are dependent and conflicting, or the "
                                 "unconstrained part is singular");
    return out;
  }
  out.U = x.head(K.rows());
  out.multipliers = x.tail(c.count());
  return out;
}

}  // namespace efg
