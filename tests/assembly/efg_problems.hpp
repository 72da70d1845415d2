#pragma once
// Shared set-ups for the EFG elasticity tests: tensor Gauss rules on rectangles and polar
// patches, grid clouds, and the Timoshenko cantilever and Kirsch plate solved end to end.
// Tests only: the library's own geometry and integration live in efg/geometry, efg/integration.

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>

#include "efg/assembly/elasticity.hpp"
#include "efg/assembly/lagrange.hpp"
#include "efg/efg.hpp"
#include "efg/post/exact_solutions.hpp"
#include "efg/post/fields.hpp"
#include "efg/problem/elasticity.hpp"
#include "efg/solve/general.hpp"
#include "efg/solve/linear.hpp"
#include "efg/solve/near_symmetric.hpp"

namespace efg::test {

/// Largest |entry| of a sparse matrix.
inline double max_abs(const SparseMatrix& A) {
  return Eigen::Map<const Eigen::VectorXd>(A.valuePtr(), A.nonZeros()).cwiseAbs().maxCoeff();
}

/// n-point Gauss-Legendre rule on [-1, 1] by Golub-Welsch.
inline void gauss_rule(int n, Eigen::VectorXd& x, Eigen::VectorXd& w) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
  for (int k = 1; k < n; ++k) J(k, k - 1) = J(k - 1, k) = k / std::sqrt(4.0 * k * k - 1);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(J);
  x = eig.eigenvalues();
  w = 2 * eig.eigenvectors().row(0).transpose().array().square();
}

/// cx x cy cells on [x0, x1] x [y0, y1], n x n Gauss points each.
inline WeightedPoints2D rectangle_rule(double x0, double x1, double y0, double y1, int cx, int cy, int n) {
  Eigen::VectorXd g, gw;
  gauss_rule(n, g, gw);
  WeightedPoints2D q;
  q.points.resize(2, static_cast<Index>(cx) * cy * n * n);
  q.weights.resize(q.points.cols());
  const double hx = (x1 - x0) / cx, hy = (y1 - y0) / cy;
  Index k = 0;
  for (int j = 0; j < cy; ++j)
    for (int i = 0; i < cx; ++i)
      for (int b = 0; b < n; ++b)
        for (int a = 0; a < n; ++a) {
          q.points(0, k) = x0 + hx * (i + 0.5 * (1 + g[a]));
          q.points(1, k) = y0 + hy * (j + 0.5 * (1 + g[b]));
          q.weights[k++] = 0.25 * hx * hy * gw[a] * gw[b];
        }
  return q;
}

/// The segment a -> b in m pieces with n Gauss points each; normals set to `normal`.
inline WeightedPoints2D segment_rule(const Eigen::Vector2d& a, const Eigen::Vector2d& b, int m, int n,
                                     const Eigen::Vector2d& normal) {
  Eigen::VectorXd g, gw;
  gauss_rule(n, g, gw);
  WeightedPoints2D q;
  q.points.resize(2, static_cast<Index>(m) * n);
  q.weights.resize(q.points.cols());
  q.normals = normal.replicate(1, q.points.cols());
  const double len = (b - a).norm() / m;
  Index k = 0;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) {
      const double t = (i + 0.5 * (1 + g[j])) / m;
      q.points.col(k) = a + t * (b - a);
      q.weights[k++] = 0.5 * len * gw[j];
    }
  return q;
}

/// The whole boundary of a rectangle, counter-clockwise, cx (cy) pieces along x (y) with n
/// Gauss points each and outward normals; the same points as segment_rule on each edge.
inline WeightedPoints2D rectangle_boundary(double x0, double x1, double y0, double y1, int cx, int cy, int n) {
  const WeightedPoints2D edges[4] = {segment_rule({x0, y0}, {x1, y0}, cx, n, {0, -1}), segment_rule({x1, y0}, {x1, y1}, cy, n, {1, 0}),
                                     segment_rule({x0, y1}, {x1, y1}, cx, n, {0, 1}), segment_rule({x0, y0}, {x0, y1}, cy, n, {-1, 0})};
  WeightedPoints2D all;
  Index total = 0;
  for (const auto& e : edges) total += e.size();
  all.points.resize(2, total);
  all.weights.resize(total);
  all.normals.resize(2, total);
  Index k = 0;
  for (const auto& e : edges) {
    all.points.middleCols(k, e.size()) = e.points;
    all.weights.segment(k, e.size()) = e.weights;
    all.normals.middleCols(k, e.size()) = e.normals;
    k += e.size();
  }
  return all;
}

/// nx x ny grid on the rectangle; interior nodes moved by up to `jitter` spacings (seeded).
inline Eigen::Matrix2Xd grid_cloud(double x0, double x1, double y0, double y1, int nx, int ny, double jitter = 0,
                                   unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Matrix2Xd p(2, static_cast<Index>(nx) * ny);
  const double hx = (x1 - x0) / (nx - 1), hy = (y1 - y0) / (ny - 1);
  Index k = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      double x = x0 + i * hx, y = y0 + j * hy;
      const double dx = u(rng), dy = u(rng);
      if (i > 0 && i < nx - 1) x += jitter * hx * dx;
      if (j > 0 && j < ny - 1) y += jitter * hy * dy;
      p(0, k) = x;
      p(1, k++) = y;
    }
  return p;
}

template <class Basis, class Weight = CubicSpline>
MLSApproximant<Basis, Weight> make_mls(const Eigen::Matrix2Xd& nodes, double dmax,
                                       SupportShape shape = SupportShape::circular) {
  SupportRule rule;
  rule.shape = shape;
  rule.dmax = dmax;
  rule.neighbours = Basis::size;
  return MLSApproximant<Basis, Weight>(make_node_cloud<2>(nodes, rule));
}

struct CantileverSettings {
  int nx = 33, ny = 9;       ///< nodes along x and y
  double jitter = 0;         ///< node perturbation in spacings
  int gauss = 4;             ///< n x n Gauss points per cell (cells = node spacings)
  double dmax = 2.0;
  Penalty penalty{};
  double scale = 1.0;        ///< all lengths multiplied by this (the load P scaled to keep stresses)
  int threads = 1;
  bool lagrange = false;     ///< impose x = 0 by multipliers (collocated at its nodes) instead of the penalty
  double L = 48, D = 12, nu = 0.3;
  bool plane_strain = false;
  SupportShape shape = SupportShape::circular;
  int consistency = 0;       ///< 0: plain Gauss; 1, 2: variationally consistent integration (NearSymmetricSolver)
  bool sparse_lu = false;    ///< consistency > 0: solve by SparseLUSolver instead
};

struct CantileverResult {
  ErrorNorms errors;
  double tip_deflection = 0;      ///< u_y(L, 0), divided by `scale`
  double exact_tip = 0;
  Index dofs = 0;
  FactorReport factor;
  bool solved = false;
  double h = 0;
};

/// The Timoshenko cantilever (plane stress, L = 48, D = 12, E = 3e7, nu = 0.3, P = 1000) solved
/// by EFG with the exact displacement imposed on x = 0 and the parabolic traction on x = L,
/// stated through the problem layer (efg/problem/elasticity.hpp): the settings' grid cloud,
/// one background cell per node spacing, boundary pieces of one spacing along y.
template <class Basis, class Weight = CubicSpline>
CantileverResult solve_cantilever(const CantileverSettings& s) {
  TimoshenkoCantilever beam;
  beam.L = s.L;
  beam.D = s.D;
  beam.nu = s.nu;
  beam.plane_strain = s.plane_strain;
  const double c = s.scale;
  const double L = beam.L * c, D = beam.D * c;
  const int cx = s.nx - 1, cy = s.ny - 1;
  ElasticityProblem p(Domain2D::rectangle({0, -D / 2}, {L, D / 2}),
                      s.plane_strain ? Elasticity2D{PlaneStrain{beam.E, beam.nu}} : Elasticity2D{PlaneStress{beam.E, beam.nu}});
  p.nodes = grid_cloud(0, L, -D / 2, D / 2, s.nx, s.ny, s.jitter);
  // Boundary pieces of one spacing along y; along x too, as long as the cells are square (all
  // callers so far), which the consistent-integration boundary rule relies on.
  p.spacing = D / cy;
  p.support.dmax = s.dmax;
  p.support.shape = s.shape;
  p.cells.cells_x = cx;
  p.cells.cells_y = cy;
  p.cells.gauss_order = s.gauss;
  p.boundary_gauss = s.gauss;
  p.assembly.threads = s.threads;
  p.penalty = s.penalty;
  p.consistency = s.consistency;
  p.essential = s.lagrange ? EssentialMethod::multipliers : EssentialMethod::penalty;
  // Scaling lengths by c with the traction unchanged scales u by c: stresses stay put.
  auto exact_u = [&](const Eigen::Vector2d& x) -> Eigen::Vector2d { return c * beam.displacement(x / c); };
  auto exact_s = [&](const Eigen::Vector2d& x) -> Eigen::Vector3d { return beam.stress(x / c); };
  p.tractions.push_back({boundary_tag::right, [&](const Eigen::Vector2d& x, const Eigen::Vector2d& n) {
                           return beam.traction(x / c, n);
                         }});
  p.displacements.push_back({boundary_tag::left, exact_u});
  ElasticityModel<Basis, Weight> model(p);
  ElasticitySolution sol;
  if (s.consistency > 0 && s.sparse_lu) {
    SparseLUSolver lu;
    sol = model.solve_with(lu);
  } else {
    sol = model.solve();  // Petrov-Galerkin after consistent integration: NearSymmetricSolver
  }
  CantileverResult r;
  r.dofs = model.assembler().dof_count();
  r.h = L / cx / c;
  r.factor = sol.factor;
  if (!sol.solved) return r;
  r.solved = true;
  const ElasticField<MLSApproximant<Basis, Weight>> field(model.approximant(), p.material, sol.U);
  const auto eq = rectangle_rule(0, L, -D / 2, D / 2, cx, cy, 5);
  r.errors = error_norms(field, eq.points, eq.weights, exact_u, exact_s);
  r.tip_deflection = field.displacement({L, 0}).y() / c;
  r.exact_tip = beam.tip_deflection();
  return r;
}

}  // namespace efg::test
