#pragma once
/// @file
/// Essential conditions by Nitsche's method, the third way after the penalty (eqs. 21-22) and
/// Lagrange multipliers (efg/assembly/lagrange.hpp).
///
/// On a boundary part Gamma_u with outward unit normal n, prescribed displacement g and the
/// component projector P = diag(mask) (a symmetry condition u_x = 0 constrains x alone, so only
/// the x components of traction and displacement enter), the symmetric Nitsche terms are
/// ~~~
///   K^N_IJ = - int [ Phi_I^T P (sigma(Phi_J) n) + (sigma(Phi_I) n)^T P Phi_J ] + int beta Phi_I^T P Phi_J
///   R^N_I  = - int (sigma(Phi_I) n)^T P g + int beta Phi_I^T P g
/// ~~~
/// with sigma(Phi_J) n = N_n D S_J, N_n = [[nx, 0, ny], [0, ny, nx]] and S_J the strain operator
/// of eq. 23. Solve (K + K^N) U = R + R^N. Unlike the penalty, the method is consistent: the
/// exact solution satisfies the discrete equations whatever beta, because the reaction traction
/// sigma(u) n is part of the weak form instead of being supplied by an O(1/alpha) violation of
/// the condition. beta only has to make K + K^N positive definite: it must exceed
/// C * E_eff / h, C the constant of the inverse estimate ||sigma(v) n||^2_Gamma <= C/h a(v, v)
/// of the approximation space; below that bound K + K^N is indefinite and SparseSPDSolver
/// reports it (FactorStatus::not_positive_definite), it never returns a silently wrong answer.
/// Close above the bound K + K^N is nearly singular and the error grows: keep a margin.
///
/// Scaling of beta (the penalty's, efg/assembly/penalty.hpp): relative mode takes
/// ~~~
///   beta(x) = f * max diag(K) / h(x),   h(x) = largest support radius of the nodes covering x,
/// ~~~
/// which is unit-free and mesh-independent in meaning; absolute mode takes beta as given
/// (force per length^2).
///
/// Choice of f, measured with tests/assembly/nitsche_test.cpp (cubic spline, 4x4 Gauss on cells
/// of one node spacing; f* = smallest f with K + K^N positive definite, found by bisection):
/// ~~~
///   linear basis, dmax 1.5   cantilever f* = 1.5 .. 2.3       patch (two clamped edges) 3.6 .. 4.0
///   linear basis, dmax 2     cantilever f* = 9.1 .. 13        patch 12.5 .. 23
///   linear basis, dmax 3     cantilever f* = 92 .. 138        patch 101 .. 168
///   linear, dmax 2.5 / 4     cantilever 33 x 9 jittered f* = 53 / 325
///   quadratic, dmax 2 / 2.5 / 4                         f* = 43 / 125 / 436
/// ~~~
/// (cantilever: 33 x 9 to 129 x 33 nodes, regular and 0.3-jittered; f* does not change with
/// refinement, so the scaling is right in h, but it grows with the support size roughly like
/// dmax^5: max diag(K) falls like (spacing / support)^4 while the inverse constant grows.)
/// Accuracy is flat from ~10 f* to f ~ 1e3 (cantilever energy error within 2% of its best on
/// regular and jittered clouds; 1e4 costs 15% on the jittered one), then Nitsche tends to the
/// penalty solution with alpha = beta (difference ~0.2 / f) and, like it, over-constrains the
/// boundary trace from f ~ 1e5 on.
/// Default f = 1e3: 40x above every measured bound at dmax <= 2, 6x at dmax 3, 2.3x for the
/// quadratic basis at dmax 4; at larger supports or higher orders raise f (the solver reports
/// an indefinite system). Measured numbers: docs/convergence.md ("Nitsche's method").
///
/// Layout: 2x2 blocks on the node-pair pattern of the boundary points' covering lists (like
/// ElasticityAssembler::penalty). Shape functions are evaluated in parallel in chunks; the blocks
/// are accumulated by one thread in point order, so results are bitwise identical for any thread
/// count, and K^N is exactly symmetric.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "efg/assembly/elasticity.hpp"
#include "efg/assembly/material.hpp"
#include "efg/assembly/parallel.hpp"
#include "efg/assembly/penalty.hpp"
#include "efg/assembly/sparsity.hpp"
#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/solve/linear.hpp"

namespace efg {

/// The measured default of the relative Nitsche factor f (see the file comment).
inline constexpr double default_nitsche_factor = 1e3;

/// The stabilisation beta of Nitsche's method.
struct NitscheParameter {
  enum class Scaling { relative, absolute };
  Scaling scaling = Scaling::relative;    ///< relative: value is f; absolute: value is beta
  double value = default_nitsche_factor;  ///< f or beta, finite and > 0

  /// beta(x) = f * max diag(K) / h(x).
  /// @param factor f > 0; below about f* of the file comment's table K + K^N is indefinite,
  ///               far above it Nitsche tends to the penalty method.
  /// @return the parameter; using it needs K.
  static NitscheParameter relative(double factor) { return NitscheParameter{Scaling::relative, factor}; }
  /// beta given directly (force per length^2).
  /// @param beta > 0.
  /// @return the parameter.
  static NitscheParameter absolute(double beta) { return NitscheParameter{Scaling::absolute, beta}; }

  void check() const {
    EFG_REQUIRE(std::isfinite(value) && value > 0, "NitscheParameter: ",
                scaling == Scaling::relative ? "relative factor f = " : "absolute beta = ", value,
                ", expected a finite positive number");
  }
};

/// u_c = g_c(x) on a boundary part, for the components in `components`. `boundary` holds the
/// integration points, their weights (length elements) and outward unit normals.
struct NitscheCondition {
  WeightedPoints2D boundary;  ///< points, weights and outward unit normals
  PrescribedValue value;      ///< g(x)
  ComponentMask components = ComponentMask::both();  ///< which of u_x, u_y are prescribed
};

namespace detail {

inline void check_nitsche_condition(const NitscheCondition& c, std::size_t k) {
  EFG_REQUIRE(static_cast<bool>(c.value), "nitsche_terms: condition ", k, " has no value function");
  EFG_REQUIRE(c.components.any(), "nitsche_terms: condition ", k, " prescribes no component");
  check_weighted_points(c.boundary, concat("nitsche_terms: condition ", k), true);
}

}  // namespace detail

/// K^N and R^N of Nitsche's method for `conditions`; add them: (K + terms.K) U = R + terms.R.
/// Relative mode needs the stiffness K (max diag(K)); absolute mode ignores it. `threads`
/// evaluates shape functions in parallel; the result does not depend on it.
/// @tparam MLS as for ElasticityAssembler (unknowns interleaved per node, as the assembler's).
/// @param mls the approximant.
/// @param material the material (Nitsche's terms use the boundary traction D eps n).
/// @param conditions each with a value function, a component and normals.
/// @param beta relative (needs K) or absolute.
/// @param K the stiffness, for a relative beta.
/// @param threads 1..1024.
/// @return K^N on its own pattern and R^N.
template <class MLS>
PenaltyTerms nitsche_terms(const MLS& mls, const Elasticity2D& material, const std::vector<NitscheCondition>& conditions,
                           const NitscheParameter& beta, const SparseMatrix& K = SparseMatrix(), int threads = 1) {
  static_assert(MLS::dim == 2, "nitsche_terms: the MLS approximant must be two-dimensional");
  detail::require_threads(threads, "nitsche_terms");
  beta.check();
  const Index node_count = mls.cloud().size(), dofs = 2 * node_count;
  const double scale = beta.scaling == NitscheParameter::Scaling::relative
                           ? detail::stiffness_scale(K, dofs, "nitsche_terms", "beta")
                           : 1.0;
  for (std::size_t k = 0; k < conditions.size(); ++k) detail::check_nitsche_condition(conditions[k], k);

  std::vector<CoveringLists> lists;
  std::vector<const CoveringLists*> list_ptrs;
  lists.reserve(conditions.size());
  for (std::size_t k = 0; k < conditions.size(); ++k) {
    const Eigen::Matrix2Xd& points = conditions[k].boundary.points;
    lists.push_back(covering_lists(mls.cloud(), points, threads));
    for (Index p = 0; p < lists.back().point_count(); ++p)
      EFG_REQUIRE(lists.back().size(p) >= MLS::basis_size, "nitsche_terms: condition ", k, " point ", p, " (",
                  points(0, p), ", ", points(1, p), ") is covered by ", lists.back().size(p),
                  " node(s); expected at least ", MLS::basis_size);
  }
  for (const auto& l : lists) list_ptrs.push_back(&l);
  const NodePairPattern pattern(node_count, list_ptrs, threads);
  PenaltyTerms terms{pattern.block_matrix(2), Eigen::VectorXd::Zero(dofs)};
  double* values = terms.K.valuePtr();
  const Eigen::Matrix3d D = material.D();

  constexpr Index chunk = 4096;
  std::vector<double> phi_all, grad_all;
  std::vector<double> traction;  // per covering node: P (sigma(Phi_j) n), 2x2 column-major
  for (std::size_t k = 0; k < conditions.size(); ++k) {
    const NitscheCondition& c = conditions[k];
    const CoveringLists& cl = lists[k];
    const double mask[2] = {c.components.x ? 1.0 : 0.0, c.components.y ? 1.0 : 0.0};
    for (Index first = 0; first < c.boundary.size(); first += chunk) {
      const Index last = std::min(c.boundary.size(), first + chunk);
      const Index base = cl.begin(first), entries = cl.begin(last) - base;
      phi_all.resize(static_cast<std::size_t>(entries));
      grad_all.resize(static_cast<std::size_t>(2 * entries));
      detail::parallel_blocks(last - first, threads, [&](Index a, Index b, Index) {
        typename MLS::Shape shape;
        typename MLS::Workspace ws;
        std::vector<Index> nodes;
        for (Index p = first + a; p < first + b; ++p) {
          nodes.assign(cl.data(p), cl.data(p) + cl.size(p));
          mls.evaluate_nodes(c.boundary.points.col(p), nodes, 1, shape, ws);
          const Index e = cl.begin(p) - base;
          std::copy(shape.value_data(), shape.value_data() + shape.size(), phi_all.data() + e);
          std::copy(shape.gradient_data(), shape.gradient_data() + 2 * shape.size(), grad_all.data() + 2 * e);
        }
      });
      for (Index p = first; p < last; ++p) {
        const Eigen::Vector2d x = c.boundary.points.col(p);
        const double w = c.boundary.weights[p], nx = c.boundary.normals(0, p), ny = c.boundary.normals(1, p);
        const std::int32_t* nodes = cl.data(p);
        const Index n = cl.size(p);
        const double* phi = phi_all.data() + (cl.begin(p) - base);
        const double* grad = grad_all.data() + 2 * (cl.begin(p) - base);
        const double beta_p = beta.scaling == NitscheParameter::Scaling::relative
                                  ? beta.value * scale / detail::largest_support_radius(mls.cloud(), nodes, n)
                                  : beta.value;
        const Eigen::Vector2d g = c.value(x);
        EFG_REQUIRE(g.allFinite(), "nitsche_terms: prescribed displacement at (", x.x(), ", ", x.y(), ") is (", g.x(),
                    ", ", g.y(), "); expected finite values");
        // PT_j(r, s) = p_r (N_n D S_j)(r, s): component r of the traction of the unit field u_js.
        traction.resize(static_cast<std::size_t>(4 * n));
        for (Index j = 0; j < n; ++j) {
          const double gx = grad[2 * j], gy = grad[2 * j + 1];
          for (int s = 0; s < 2; ++s) {
            // D S_j e_s: strain (gx, 0, gy) for s = x, (0, gy, gx) for s = y.
            const Eigen::Vector3d strain = s == 0 ? Eigen::Vector3d(gx, 0, gy) : Eigen::Vector3d(0, gy, gx);
            const Eigen::Vector3d sigma = D * strain;
            traction[static_cast<std::size_t>(4 * j + 2 * s)] = mask[0] * (nx * sigma[0] + ny * sigma[2]);
            traction[static_cast<std::size_t>(4 * j + 2 * s + 1)] = mask[1] * (ny * sigma[1] + nx * sigma[2]);
          }
        }
        auto PT = [&](Index j, int r, int s) { return traction[static_cast<std::size_t>(4 * j + 2 * s + r)]; };
        const Eigen::Vector2d Pg(mask[0] * g.x(), mask[1] * g.y());
        for (Index j = 0; j < n; ++j) {
          const Index J = nodes[j];
          for (int s = 0; s < 2; ++s)
            terms.R[2 * J + s] += w * (beta_p * phi[j] * Pg[s] - (PT(j, 0, s) * Pg[0] + PT(j, 1, s) * Pg[1]));
          const std::int32_t* adj = pattern.neighbours(J);
          Index pos = 0;
          for (Index i = 0; i < n; ++i) {
            while (adj[pos] != nodes[i]) ++pos;
            const double pp = phi[i] * phi[j];
            for (int s = 0; s < 2; ++s) {
              const Index col = pattern.column_start(2, J, s) + 2 * pos;
              for (int r = 0; r < 2; ++r) {
                // Block (I = nodes[i] component r, J component s); the two consistency products
                // swap roles in the transposed entry, so K^N is symmetric bit for bit.
                const double consistency = phi[i] * PT(j, r, s) + PT(i, s, r) * phi[j];
                const double stabilisation = r == s ? beta_p * pp * mask[r] : 0.0;
                values[col + r] += w * (stabilisation - consistency);
              }
            }
          }
        }
      }
    }
  }
  return terms;
}

/// The same with the approximant and material of an assembler.
/// @param assembler supplies the approximant and material.
/// @param conditions, beta, K, threads as above.
/// @return K^N and R^N.
template <class MLS>
PenaltyTerms nitsche_terms(const ElasticityAssembler<MLS>& assembler, const std::vector<NitscheCondition>& conditions,
                           const NitscheParameter& beta, const SparseMatrix& K = SparseMatrix(), int threads = 1) {
  return nitsche_terms(assembler.approximant(), assembler.material(), conditions, beta, K, threads);
}

}  // namespace efg
