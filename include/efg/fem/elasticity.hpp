#pragma once
/// @file
/// 2D linear elasticity with the FEM reference elements (P1, Q4, P2 of efg/fem/), sharing the
/// material (efg/assembly/material.hpp) and the sparse SPD solver (efg/solve/linear.hpp) with EFG.
///
/// ~~~
///   assemble(mesh, material, problem)  the reduced system K u_free = f over the free DOFs:
///       displacement conditions are imposed exactly by eliminating the prescribed DOFs (their
///       columns move to the right-hand side), tractions are integrated with Gauss points on the
///       boundary sides, elastic supports (Robin, t = -k u) likewise into K, the body force with
///       the element's stiffness rule.
///   solve(mesh, material, problem)     assemble + factorise + solve; all 2 n_nodes DOFs back,
///       with the time spent in each stage; solve_with<Solver>(...) picks the solver (e.g.
///       CholmodSolver of the efg::cholmod component).
///   mass_matrix(mesh, density)         the consistent mass matrix over all 2 n_nodes DOFs.
///   error_norms(mesh, material, u, exact, n)   L2 and energy norms of u_h - u and of u, with an
///       n-point-per-direction rule on each element (exact to degree 2n - 2).
/// ~~~
///
/// DOF numbering: 2 * node + component. Sparsity is built once from the node adjacency and the
/// element matrices are accumulated into it (no triplet list).

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SparseCore>

#include "efg/assembly/material.hpp"
#include "efg/assembly/penalty.hpp"
#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/fem/mesh.hpp"
#include "efg/solve/linear.hpp"

namespace efg::fem {

// Conventions shared with the EFG assembly: PrescribedValue g(x) and ComponentMask from
// efg/assembly/penalty.hpp, tractions t(x, outward unit normal), integer boundary tags of
// efg/geometry/domain.hpp.
using BodyForce = std::function<Eigen::Vector2d(const Eigen::Vector2d& x)>;
using Traction = std::function<Eigen::Vector2d(const Eigen::Vector2d& x, const Eigen::Vector2d& normal)>;

/// u_c = g_c at the nodes of a tagged boundary, for the components in `components` (a
/// symmetry plane prescribes one).
struct DisplacementCondition {
  int boundary = 0;
  PrescribedValue value;
  ComponentMask components = ComponentMask::both();
};

/// Traction t(x, outward unit normal) on a tagged boundary.
struct TractionCondition {
  int boundary = 0;
  Traction value;
};

/// An elastic support t = -stiffness u on a tagged boundary (a Robin condition): adds
/// stiffness * int N N^T ds to K. It holds a free body without fixing any point (the boundary
/// viscosity of the elastic annulus, the penalty matrix of u = 0 in the EFG model).
struct ElasticSupport {
  int boundary = 0;
  double stiffness = 0;
};

/// Boundary conditions and loads of an FEM elasticity problem (the mesh and material are apart).
struct ElasticityProblem {
  std::vector<DisplacementCondition> displacements;  ///< prescribed exactly at the boundary nodes
  std::vector<TractionCondition> tractions;          ///< integrated over the tagged sides
  std::vector<ElasticSupport> supports;              ///< added to K
  BodyForce body_force;  ///< force per unit area; empty means none
  int boundary_points = 4; ///< Gauss points per boundary side (exact to degree 7)
};

/// The reduced system over the free DOFs.
struct FemSystem {
  SparseMatrix K;                 ///< stiffness, free x free, both triangles stored
  Eigen::VectorXd f;              ///< load minus the prescribed columns
  std::vector<Index> free_index;  ///< DOF -> row of K, or -1 for a prescribed DOF
  Eigen::VectorXd prescribed;     ///< all DOFs: the prescribed values, 0 where free
};

/// What solve and solve_with return: the displacement and the cost.
struct FemSolution {
  Eigen::VectorXd u;  ///< all 2 n_nodes DOFs, (u_x, u_y) of node i at 2i, 2i + 1
  Index free_dofs = 0;         ///< unknowns of the reduced system
  Index nonzeros = 0;          ///< stored entries of K
  double assemble_seconds = 0; ///< pattern, element matrices, loads
  double solve_seconds = 0;    ///< ordering, factorisation and triangular solves
};

namespace detail {

template <class Element>
struct ElementGeometry {
  Eigen::Matrix<double, 2, Element::num_nodes> gradients;  ///< dN/dx, dN/dy
  double det = 0;
};

template <class Element>
ElementGeometry<Element> map_gradients(const Eigen::Matrix<double, 2, Element::num_nodes>& X,
                                       const typename Element::Gradients& reference) {
  ElementGeometry<Element> g;
  const Eigen::Matrix2d J = X * reference.transpose();  // J(i, j) = dx_i / dxi_j
  g.det = J.determinant();
  // Through a named 2 x 2 matrix: GCC 12's -Wmaybe-uninitialized flags the aliasing temporary
  // of `J.inverse().transpose() * reference` inside Eigen at -O1 (the sanitizer build).
  const Eigen::Matrix2d inverse_transpose = J.inverse().transpose();
  g.gradients.noalias() = inverse_transpose * reference;
  return g;
}

/// Strain-displacement matrix (Voigt xx, yy, xy; engineering shear) from physical gradients.
template <int N>
Eigen::Matrix<double, 3, 2 * N> strain_matrix(const Eigen::Matrix<double, 2, N>& G) {
  Eigen::Matrix<double, 3, 2 * N> B = Eigen::Matrix<double, 3, 2 * N>::Zero();
  for (int a = 0; a < N; ++a) {
    B(0, 2 * a) = G(0, a);
    B(1, 2 * a + 1) = G(1, a);
    B(2, 2 * a) = G(1, a);
    B(2, 2 * a + 1) = G(0, a);
  }
  return B;
}

struct PreparedRule {
  QuadratureRule rule;
  std::vector<Eigen::MatrixXd> gradients;  // reference gradients per point
  std::vector<Eigen::VectorXd> values;
};

template <class Element>
PreparedRule prepare(const QuadratureRule& rule) {
  PreparedRule p{rule, {}, {}};
  for (Index q = 0; q < rule.size(); ++q) {
    p.gradients.emplace_back(Element::shape_gradients(rule.points.col(q)));
    p.values.emplace_back(Element::shape(rule.points.col(q)));
  }
  return p;
}

/// Sorted node neighbourhoods (nodes sharing an element, the node included) in CSR form.
template <class Element>
void node_adjacency(const Mesh<Element>& mesh, std::vector<Index>& offsets, std::vector<Index>& neighbours) {
  const Index n = mesh.num_nodes();
  std::vector<Index> count(n + 1, 0);
  for (Index e = 0; e < mesh.num_elements(); ++e)
    for (int a = 0; a < Element::num_nodes; ++a) ++count[mesh.elements(a, e) + 1];
  for (Index i = 0; i < n; ++i) count[i + 1] += count[i];
  std::vector<Index> node_elements(count[n]);
  std::vector<Index> fill(count.begin(), count.end() - 1);
  for (Index e = 0; e < mesh.num_elements(); ++e)
    for (int a = 0; a < Element::num_nodes; ++a) node_elements[fill[mesh.elements(a, e)]++] = e;
  offsets.assign(1, 0);
  offsets.reserve(n + 1);
  neighbours.clear();
  std::vector<Index> local;
  for (Index i = 0; i < n; ++i) {
    local.clear();
    for (Index k = count[i]; k < count[i + 1]; ++k)
      for (int a = 0; a < Element::num_nodes; ++a) local.push_back(mesh.elements(a, node_elements[k]));
    std::sort(local.begin(), local.end());
    local.erase(std::unique(local.begin(), local.end()), local.end());
    neighbours.insert(neighbours.end(), local.begin(), local.end());
    offsets.push_back(static_cast<Index>(neighbours.size()));
  }
}

/// The stored pattern (all values 0) of a matrix over the free DOFs: the column of free DOF
/// (node i, component c) holds the free DOFs of i's neighbours, rows sorted. free_index maps
/// each DOF 2 * node + c to its row, or -1.
template <class Element>
SparseMatrix dof_pattern(const Mesh<Element>& mesh, const std::vector<Index>& free_index, Index n_free, const char* who) {
  std::vector<Index> offsets, neighbours;
  node_adjacency(mesh, offsets, neighbours);
  std::vector<int> outer(static_cast<std::size_t>(n_free) + 1, 0);
  std::vector<int> inner;
  inner.reserve(static_cast<std::size_t>(2 * neighbours.size()));
  for (Index node = 0, column = 0; node < mesh.num_nodes(); ++node)
    for (int c = 0; c < 2; ++c) {
      if (free_index[2 * node + c] < 0) continue;
      for (Index k = offsets[node]; k < offsets[node + 1]; ++k)
        for (int r = 0; r < 2; ++r) {
          const Index row = free_index[2 * neighbours[k] + r];
          if (row >= 0) inner.push_back(static_cast<int>(row));
        }
      outer[++column] = static_cast<int>(inner.size());
    }
  EFG_REQUIRE(inner.size() < static_cast<std::size_t>(std::numeric_limits<int>::max()), who, ": ", inner.size(),
              " stored entries exceed the 32-bit index range of SparseMatrix");
  SparseMatrix A(n_free, n_free);
  A.resizeNonZeros(static_cast<Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), A.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), A.innerIndexPtr());
  std::fill(A.valuePtr(), A.valuePtr() + A.nonZeros(), 0.0);
  return A;
}

/// A(row, col) += value for an entry of dof_pattern's pattern.
inline void add_to_pattern(SparseMatrix& A, Index row, Index col, double value) {
  const int* begin = A.innerIndexPtr() + A.outerIndexPtr()[col];
  const int* end = A.innerIndexPtr() + A.outerIndexPtr()[col + 1];
  const int* at = std::lower_bound(begin, end, static_cast<int>(row));
  EFG_ASSERT(at != end && *at == row);
  A.valuePtr()[at - A.innerIndexPtr()] += value;
}

inline void require_finite_value(const Eigen::Vector2d& v, const char* what, const char* where, int tag,
                                 const Eigen::Vector2d& x) {
  EFG_REQUIRE(v.allFinite(), "fem ", what, " on ", where, tag, " at (", x.x(), ", ", x.y(), ") is (", v.x(), ", ",
              v.y(), "); expected finite values");
}

}  // namespace detail

/// K and f over the free DOFs (the nodes of displacement conditions are eliminated).
/// @param mesh a valid mesh carrying every tag the problem names.
/// @param material E, nu, plane model.
/// @param problem conditions and loads; boundary_points 1..64.
/// @return the reduced system and the DOF map.
template <class Element>
FemSystem assemble(const Mesh<Element>& mesh, const Elasticity2D& material, const ElasticityProblem& problem) {
  constexpr int N = Element::num_nodes, ND = 2 * N;
  validate(mesh);
  EFG_REQUIRE(problem.boundary_points >= 1 && problem.boundary_points <= 64, "fem assemble: boundary_points = ",
              problem.boundary_points, "; expected 1 .. 64");
  const Index n_dofs = mesh.num_dofs();
  FemSystem system;

  // Prescribed DOFs.
  std::vector<char> fixed(n_dofs, 0);
  system.prescribed = Eigen::VectorXd::Zero(n_dofs);
  for (const DisplacementCondition& c : problem.displacements) {
    EFG_REQUIRE(static_cast<bool>(c.value), "fem displacement condition on boundary ", c.boundary,
                " has no value function");
    EFG_REQUIRE(c.components.any(), "fem displacement condition on boundary ", c.boundary, " fixes no component");
    const auto& sides = mesh.boundary(c.boundary);
    for (Index k = 0; k < sides.size(); ++k) {
      const Index node = sides(k);
      const Eigen::Vector2d x = mesh.nodes.col(node);
      const Eigen::Vector2d v = c.value(x);
      detail::require_finite_value(v, "displacement", "boundary ", c.boundary, x);
      for (int d = 0; d < 2; ++d)
        if (c.components[d]) {
          fixed[2 * node + d] = 1;
          system.prescribed[2 * node + d] = v[d];
        }
    }
  }
  system.free_index.assign(n_dofs, -1);
  Index n_free = 0;
  for (Index g = 0; g < n_dofs; ++g)
    if (!fixed[g]) system.free_index[g] = n_free++;
  EFG_REQUIRE(n_free > 0, "fem assemble: every DOF is prescribed; expected at least one free DOF");
  const auto& free_index = system.free_index;

  SparseMatrix& K = system.K;
  K = detail::dof_pattern(mesh, free_index, n_free, "fem assemble");
  system.f = Eigen::VectorXd::Zero(n_free);

  const detail::PreparedRule affine_rule = detail::prepare<Element>(Element::stiffness_rule(true));
  const detail::PreparedRule curved_rule = detail::prepare<Element>(Element::stiffness_rule(false));
  const Eigen::Matrix3d& D = material.D();
  Eigen::Matrix<double, ND, ND> Ke;
  Eigen::Matrix<double, ND, 1> fe;
  std::array<Index, ND> dofs;
  for (Index e = 0; e < mesh.num_elements(); ++e) {
    const auto X = mesh.element_nodes(e);
    const detail::PreparedRule& rule = detail::is_affine<Element>(X) ? affine_rule : curved_rule;
    Ke.setZero();
    fe.setZero();
    for (Index q = 0; q < rule.rule.size(); ++q) {
      const auto geometry = detail::map_gradients<Element>(X, rule.gradients[q]);
      const auto B = detail::strain_matrix<N>(geometry.gradients);
      const double w = rule.rule.weights[q] * geometry.det;
      Ke.noalias() += (w * B.transpose()) * (D * B);
      if (problem.body_force) {
        const Eigen::Vector2d x = X * rule.values[q];
        const Eigen::Vector2d b = problem.body_force(x);
        detail::require_finite_value(b, "body force", "element ", static_cast<int>(e), x);
        for (int a = 0; a < N; ++a) fe.template segment<2>(2 * a) += w * rule.values[q][a] * b;
      }
    }
    for (int a = 0; a < N; ++a)
      for (int c = 0; c < 2; ++c) dofs[2 * a + c] = 2 * mesh.elements(a, e) + c;
    for (int j = 0; j < ND; ++j) {
      const Index col = free_index[dofs[j]];
      if (col < 0) {
        const double uj = system.prescribed[dofs[j]];
        if (uj != 0)
          for (int i = 0; i < ND; ++i) {
            const Index row = free_index[dofs[i]];
            if (row >= 0) system.f[row] -= Ke(i, j) * uj;
          }
        continue;
      }
      for (int i = 0; i < ND; ++i) {
        const Index row = free_index[dofs[i]];
        if (row >= 0) detail::add_to_pattern(K, row, col, Ke(i, j));
      }
      system.f[col] += fe[j];
    }
  }

  // Tractions: sum over Gauss points of N_a t(x, n) |dx/ds| on each side.
  const QuadratureRule line = line_rule(problem.boundary_points);
  constexpr int S = Element::side_nodes;
  for (const TractionCondition& c : problem.tractions) {
    EFG_REQUIRE(static_cast<bool>(c.value), "fem traction condition on boundary ", c.boundary,
                " has no value function");
    const auto& sides = mesh.boundary(c.boundary);
    for (Index k = 0; k < sides.cols(); ++k) {
      Eigen::Matrix<double, 2, S> X;
      for (int a = 0; a < S; ++a) X.col(a) = mesh.nodes.col(sides(a, k));
      for (Index q = 0; q < line.size(); ++q) {
        const double s = line.points(0, q);
        const auto Ns = side_shape<S>(s);
        const Eigen::Vector2d x = X * Ns;
        const Eigen::Vector2d tangent = X * side_shape_derivative<S>(s);
        const double length = tangent.norm();
        EFG_REQUIRE(length > 0, "fem traction on boundary ", c.boundary, ": side ", k, " has zero length");
        const Eigen::Vector2d normal(tangent.y() / length, -tangent.x() / length);
        const Eigen::Vector2d t = c.value(x, normal);
        detail::require_finite_value(t, "traction", "boundary ", c.boundary, x);
        for (int a = 0; a < S; ++a)
          for (int d = 0; d < 2; ++d) {
            const Index row = free_index[2 * sides(a, k) + d];
            if (row >= 0) system.f[row] += line.weights[q] * length * Ns[a] * t[d];
          }
      }
    }
  }
  // Elastic supports: k sum over Gauss points of N_a N_b |dx/ds| on each side.
  for (const ElasticSupport& c : problem.supports) {
    EFG_REQUIRE(std::isfinite(c.stiffness) && c.stiffness >= 0, "fem elastic support on boundary ", c.boundary,
                ": stiffness = ", c.stiffness, "; expected a finite value >= 0");
    const auto& sides = mesh.boundary(c.boundary);
    for (Index k = 0; k < sides.cols(); ++k) {
      Eigen::Matrix<double, 2, S> X;
      for (int a = 0; a < S; ++a) X.col(a) = mesh.nodes.col(sides(a, k));
      Eigen::Matrix<double, S, S> Me = Eigen::Matrix<double, S, S>::Zero();
      for (Index q = 0; q < line.size(); ++q) {
        const auto Ns = side_shape<S>(line.points(0, q));
        Me += (line.weights[q] * (X * side_shape_derivative<S>(line.points(0, q))).norm() * c.stiffness) * Ns * Ns.transpose();
      }
      for (int b = 0; b < S; ++b)
        for (int d = 0; d < 2; ++d) {
          const Index col = free_index[2 * sides(b, k) + d];
          const double ub = system.prescribed[2 * sides(b, k) + d];
          for (int a = 0; a < S; ++a) {
            const Index row = free_index[2 * sides(a, k) + d];
            if (row < 0) continue;
            if (col < 0)
              system.f[row] -= Me(a, b) * ub;
            else
              detail::add_to_pattern(K, row, col, Me(a, b));
          }
        }
    }
  }
  return system;
}

/// Assembles and solves with `Solver` (SparseSPDSolver, or CholmodSolver from
/// efg/solve/cholmod.hpp: anything constructible from SPDSolverOptions with compute(K), info(),
/// report() and solve(f)); throws efg::Error with the solver's report when K is not SPD (e.g.
/// too few displacement conditions to remove the rigid-body modes).
/// @param mesh, material, problem as for assemble.
/// @param options the solver's options (ordering, ...).
/// @return u over all DOFs (prescribed ones included), with counts and timings.
template <class Solver, class Element>
FemSolution solve_with(const Mesh<Element>& mesh, const Elasticity2D& material, const ElasticityProblem& problem,
                       SPDSolverOptions options = {}) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  FemSystem system = assemble(mesh, material, problem);
  const auto t1 = Clock::now();
  Solver solver(options);
  solver.compute(system.K);
  EFG_REQUIRE(solver.info() == Eigen::Success, "fem solve (", Element::name, ", ", system.K.rows(),
              " free DOFs): ", solver.report().message);
  const Eigen::VectorXd x = solver.solve(system.f);
  const auto t2 = Clock::now();
  FemSolution solution;
  solution.u = system.prescribed;
  for (Index g = 0; g < mesh.num_dofs(); ++g)
    if (system.free_index[g] >= 0) solution.u[g] = x[system.free_index[g]];
  solution.free_dofs = system.K.rows();
  solution.nonzeros = system.K.nonZeros();
  solution.assemble_seconds = std::chrono::duration<double>(t1 - t0).count();
  solution.solve_seconds = std::chrono::duration<double>(t2 - t1).count();
  return solution;
}

/// solve_with<SparseSPDSolver> (Eigen's SimplicialLDLT, core only).
/// @param mesh, material, problem, options as for solve_with.
/// @return as for solve_with.
template <class Element>
FemSolution solve(const Mesh<Element>& mesh, const Elasticity2D& material, const ElasticityProblem& problem,
                  SPDSolverOptions options = {}) {
  return solve_with<SparseSPDSolver>(mesh, material, problem, options);
}

/// The consistent mass matrix int density N_a N_b dA of both components (2 n x 2 n over all
/// DOFs, DOF 2 * node + component, the numbering of assemble with no displacement condition),
/// integrated exactly on affine elements (Element::accurate_rule(order + 2): degree 2 order + 2
/// on triangles); the entries of each component sum to density x the mesh's area.
/// @param mesh a valid mesh.
/// @param density > 0, mass per unit area.
/// @return M, 2 n x 2 n.
template <class Element>
SparseMatrix mass_matrix(const Mesh<Element>& mesh, double density) {
  constexpr int N = Element::num_nodes;
  validate(mesh);
  EFG_REQUIRE(std::isfinite(density) && density > 0, "fem mass_matrix: density = ", density,
              "; expected a finite positive density");
  const Index n_dofs = mesh.num_dofs();
  std::vector<Index> every(static_cast<std::size_t>(n_dofs));
  for (Index g = 0; g < n_dofs; ++g) every[static_cast<std::size_t>(g)] = g;
  SparseMatrix M = detail::dof_pattern(mesh, every, n_dofs, "fem mass_matrix");
  const detail::PreparedRule rule = detail::prepare<Element>(Element::accurate_rule(Element::order + 2));
  Eigen::Matrix<double, N, N> Me;
  for (Index e = 0; e < mesh.num_elements(); ++e) {
    const auto X = mesh.element_nodes(e);
    Me.setZero();
    for (Index q = 0; q < rule.rule.size(); ++q) {
      const double det = (X * rule.gradients[q].transpose()).determinant();
      const Eigen::Matrix<double, N, 1> Nq = rule.values[q];
      Me.noalias() += (density * rule.rule.weights[q] * det) * Nq * Nq.transpose();
    }
    for (int b = 0; b < N; ++b)
      for (int a = 0; a < N; ++a)
        for (int c = 0; c < 2; ++c)
          detail::add_to_pattern(M, 2 * mesh.elements(a, e) + c, 2 * mesh.elements(b, e) + c, Me(a, b));
  }
  return M;
}

namespace detail {
template <class Element>
void require_solution_size(const Mesh<Element>& mesh, const Eigen::VectorXd& u, const char* who) {
  EFG_REQUIRE(u.size() == mesh.num_dofs(), who, ": displacement vector has ", u.size(), " entries; expected ",
              mesh.num_dofs(), " (2 per node)");
}
}  // namespace detail

/// Displacement of the FE solution at reference point xi of element e.
/// @param mesh the mesh u was solved on.
/// @param u all DOFs (FemSolution::u).
/// @param e element, 0 <= e < num_elements().
/// @param xi reference coordinates (ElementLocator gives them for a physical point).
/// @return u_h there.
template <class Element>
Eigen::Vector2d displacement_at(const Mesh<Element>& mesh, const Eigen::VectorXd& u, Index e, const Eigen::Vector2d& xi) {
  detail::require_solution_size(mesh, u, "fem displacement_at");
  EFG_REQUIRE(e >= 0 && e < mesh.num_elements(), "fem displacement_at: element ", e, "; expected 0 <= e < ",
              mesh.num_elements());
  const auto Nv = Element::shape(xi);
  Eigen::Vector2d v = Eigen::Vector2d::Zero();
  for (int a = 0; a < Element::num_nodes; ++a) v += Nv[a] * u.template segment<2>(2 * mesh.elements(a, e));
  return v;
}

/// Strain (xx, yy, xy engineering) of the FE solution at reference point xi of element e.
/// @param mesh, u, e, xi as for displacement_at.
/// @return the Voigt strain there (constant per element for P1).
template <class Element>
Eigen::Vector3d strain_at(const Mesh<Element>& mesh, const Eigen::VectorXd& u, Index e, const Eigen::Vector2d& xi) {
  detail::require_solution_size(mesh, u, "fem strain_at");
  EFG_REQUIRE(e >= 0 && e < mesh.num_elements(), "fem strain_at: element ", e, "; expected 0 <= e < ",
              mesh.num_elements());
  const auto geometry = detail::map_gradients<Element>(mesh.element_nodes(e), Element::shape_gradients(xi));
  Eigen::Matrix<double, 2 * Element::num_nodes, 1> ue;
  for (int a = 0; a < Element::num_nodes; ++a) ue.template segment<2>(2 * a) = u.template segment<2>(2 * mesh.elements(a, e));
  return detail::strain_matrix<Element::num_nodes>(geometry.gradients) * ue;
}

/// ||u_h - u|| and ||u|| in L2 and in the energy norm sqrt(int eps^T D eps dA).
struct ErrorNorms {
  double l2_error = 0, l2_norm = 0, energy_error = 0, energy_norm = 0;
  double relative_l2() const { return l2_error / l2_norm; }
  double relative_energy() const { return energy_error / energy_norm; }
};

/// Errors against an exact solution providing displacement(x) and stress(x) (Voigt); the exact
/// strain is D^{-1} sigma. `points` Gauss points per direction on each element (collapsed on
/// triangles), exact to degree 2 points - 2 on affine elements.
/// @param mesh, material the FE problem's.
/// @param u all DOFs.
/// @param exact the exact solution (post/exact_solutions.hpp has three).
/// @param points Gauss points per direction on each element.
/// @return absolute errors and norms of the exact solution.
template <class Element, class Exact>
ErrorNorms error_norms(const Mesh<Element>& mesh, const Elasticity2D& material, const Eigen::VectorXd& u,
                       const Exact& exact, int points = 5) {
  detail::require_solution_size(mesh, u, "fem error_norms");
  EFG_REQUIRE(points >= 1 && points <= 64, "fem error_norms: points = ", points, "; expected 1 .. 64");
  EFG_REQUIRE(u.allFinite(), "fem error_norms: the displacement vector has non-finite entries");
  const detail::PreparedRule rule = detail::prepare<Element>(Element::accurate_rule(points));
  const Eigen::Matrix3d& D = material.D();
  const Eigen::Matrix3d C = D.inverse();
  constexpr int N = Element::num_nodes;
  ErrorNorms norms;
  Eigen::Matrix<double, 2 * N, 1> ue;
  for (Index e = 0; e < mesh.num_elements(); ++e) {
    const auto X = mesh.element_nodes(e);
    for (int a = 0; a < N; ++a) ue.template segment<2>(2 * a) = u.template segment<2>(2 * mesh.elements(a, e));
    for (Index q = 0; q < rule.rule.size(); ++q) {
      const auto geometry = detail::map_gradients<Element>(X, rule.gradients[q]);
      const double w = rule.rule.weights[q] * geometry.det;
      const Eigen::Vector2d x = X * rule.values[q];
      Eigen::Vector2d uh = Eigen::Vector2d::Zero();
      for (int a = 0; a < N; ++a) uh += rule.values[q][a] * ue.template segment<2>(2 * a);
      const Eigen::Vector3d eh = detail::strain_matrix<N>(geometry.gradients) * ue;
      const Eigen::Vector2d ux = exact.displacement(x);
      const Eigen::Vector3d ex = C * exact.stress(x);
      norms.l2_error += w * (uh - ux).squaredNorm();
      norms.l2_norm += w * ux.squaredNorm();
      norms.energy_error += w * (eh - ex).dot(D * (eh - ex));
      norms.energy_norm += w * ex.dot(D * ex);
    }
  }
  norms.l2_error = std::sqrt(norms.l2_error);
  norms.l2_norm = std::sqrt(norms.l2_norm);
  norms.energy_error = std::sqrt(norms.energy_error);
  norms.energy_norm = std::sqrt(norms.energy_norm);
  return norms;
}

}  // namespace efg::fem
