#pragma once
/// @file
/// ElasticityProblem and ElasticityModel: a 2D EFG elasticity problem stated once, built and
/// solved with documented defaults. The defaults, how to replace each, and the template
/// requirements are in the header's own comment (the source listing).
// One way to state a 2D EFG elasticity problem and have it built and solved.
//
//   efg::ElasticityProblem p(efg::Domain2D::rectangle({0, -6}, {48, 6}), efg::Elasticity2D{efg::PlaneStress{3e7, 0.3}});
//   p.spacing = 1.5;
//   p.tractions.push_back({efg::boundary_tag::right, load});
//   p.displacements.push_back({efg::boundary_tag::left, exact});
//   efg::ElasticityModel<efg::LinearBasis<2>> model(p);
//   efg::ElasticitySolution s = model.solve();          // or model.solve<efg::CholmodSolver>()
//
// Defaults, and how each part is replaced:
//   nodes       grid_nodes(domain, spacing); set `nodes` to use any cloud instead.
//   supports    SupportRule (dmax 2, circular, k = the basis size when neighbours = 0).
//   integration domain_quadrature(domain, nodes, cells) with cells_x / cells_y from the spacing
//               (one cell per node spacing) when left 0; set `domain_points` to use any rule.
//   boundaries  boundary_quadrature(domain, {tag}, boundary_gauss, spacing) per condition
//               (spacing 0: sqrt(area / nodes)); a condition's own `points` replace it.
//   essential   penalty (Penalty::relative(default_penalty_factor)), Nitsche
//               (NitscheParameter::relative(default_nitsche_factor)) or Lagrange multipliers
//               collocated at the nodes lying on the condition's tag.
//   solver      solve<SPDSolver>(): SPDSolver (default SparseSPDSolver, Eigen only) for a
//               symmetric system, NearSymmetricSolver<SPDSolver> after consistent integration,
//               a saddle-point solve with multipliers. solve_with(solver) takes a solver the
//               caller made (its options, its statistics afterwards) for penalty or Nitsche: any
//               direct solver for a symmetric system, or HypreSolver (CG + AMG, component
//               hypre; a solve that stops short is solved = false); after consistent integration one that
//               factors non-symmetric matrices (solves_nonsymmetric: SparseLUSolver,
//               NearSymmetricSolver<...>).
// The model keeps the approximant, assembler, stiffness and mass, so callers that need more
// (loads of their own, a time integration, another solver) take the parts and go on by hand.
//
// Template requirements of ElasticityModel<Basis, Weight>: those of MLSApproximant<Basis, Weight>
// with Basis::dim == 2.
// solve_with(Solver&): analyze(A) and factorize(A), or compute(A); info(), report(), solve(b);
// `name` when solves_nonsymmetric<Solver> is false.

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "efg/approx/mls.hpp"
#include "efg/approx/support.hpp"
#include "efg/assembly/elasticity.hpp"
#include "efg/assembly/lagrange.hpp"
#include "efg/assembly/nitsche.hpp"
#include "efg/assembly/penalty.hpp"
#include "efg/geometry/domain.hpp"
#include "efg/geometry/node_generators.hpp"
#include "efg/integration/boundary.hpp"
#include "efg/integration/quadtree.hpp"
#include "efg/solve/general.hpp"
#include "efg/solve/linear.hpp"
#include "efg/solve/near_symmetric.hpp"

namespace efg {

enum class EssentialMethod { penalty, nitsche, multipliers };

using TractionFunction = std::function<Eigen::Vector2d(const Eigen::Vector2d& x, const Eigen::Vector2d& normal)>;

/// A traction t(x, n) on the boundary segments tagged `tag`.
struct TagTraction {
  int tag = 0;
  TractionFunction value;
  std::optional<WeightedPoints2D> points = std::nullopt;  ///< replaces the tag's boundary quadrature (normals needed)
};

/// u_c = g_c(x) on the boundary segments tagged `tag`.
struct TagDisplacement {
  int tag = 0;
  PrescribedValue value;
  ComponentMask components = ComponentMask::both();
  std::optional<WeightedPoints2D> points = std::nullopt;  ///< replaces the tag's boundary quadrature (normals needed for Nitsche)
};

/// The statement of a problem; every field has a documented default (see the file comment).
struct ElasticityProblem {
  ElasticityProblem(Domain2D domain_, Elasticity2D material_) : domain(std::move(domain_)), material(material_) {}

  Domain2D domain;
  Elasticity2D material;
  double spacing = 0;                      ///< node spacing; > 0 unless `nodes` and `domain_points` are both given
  Eigen::Matrix2Xd nodes;                  ///< the cloud; empty: grid_nodes(domain, spacing)
  SupportRule support;                     ///< neighbours 0: the basis size
  BackgroundCellOptions cells;             ///< cells_x, cells_y 0: one cell per spacing
  std::optional<WeightedPoints2D> domain_points;  ///< replaces the background-cell quadrature
  int boundary_gauss = 4;                  ///< Gauss points per boundary piece (pieces <= spacing)
  std::vector<TagTraction> tractions;
  std::vector<TagDisplacement> displacements;
  EssentialMethod essential = EssentialMethod::penalty;
  Penalty penalty = Penalty::relative(default_penalty_factor);
  NitscheParameter nitsche = NitscheParameter::relative(default_nitsche_factor);
  int consistency = 0;                     ///< > 0: variationally consistent integration of this order
  AssemblyOptions assembly;
};

/// Wall time of each phase, seconds.
struct ProblemTimes {
  double setup = 0;     ///< nodes, supports, quadrature, covering
  double assembly = 0;  ///< stiffness, loads, essential terms, K + K^b
  double solve = 0;     ///< analyse + factor + backsolve (and the saddle-point solve)
  // The solve's parts; a solver without analyze() (NearSymmetricSolver) counts its compute()
  // as factor and its iterations as backsolve.
  double analyse = 0, factor = 0, backsolve = 0;
};

struct ElasticitySolution {
  bool solved = false;
  Eigen::VectorXd U;     ///< nodal parameters (2 per node, x then y)
  FactorReport factor;   ///< the factorisation's report; factor.message says why when !solved
  Index nonzeros = 0;    ///< stored entries of the matrix solved (K + K^b; K for multipliers)
  ProblemTimes times;
};

/// Whether a solver factors a non-symmetric matrix, so solve_with() may give it the system of
/// consistent integration; specialise for a solver of your own.
template <class Solver>
struct solves_nonsymmetric : std::false_type {};
template <>
struct solves_nonsymmetric<SparseLUSolver> : std::true_type {};
template <class SPDSolver>
struct solves_nonsymmetric<NearSymmetricSolver<SPDSolver>> : std::true_type {};

namespace detail {
template <class Solver, class = void>
struct has_analyze : std::false_type {};
template <class Solver>
struct has_analyze<Solver, std::void_t<decltype(std::declval<Solver&>().analyze(std::declval<const SparseMatrix&>()))>>
    : std::true_type {};
}  // namespace detail

/// A problem built: nodes, supports, approximant, assembler; matrices on first use; solved by
/// solve() or solve_with(). Basis and Weight: see the header comment.
template <class Basis, class Weight = CubicSpline>
class ElasticityModel {
  static_assert(Basis::dim == 2, "ElasticityModel: the basis must be two-dimensional");

public:
  using MLS = MLSApproximant<Basis, Weight>;
  using Assembler = ElasticityAssembler<MLS>;

  /// Builds the nodes, supports, quadrature and covering lists; assembles nothing yet.
  /// @param problem the statement (checked: efg::Error naming what is inconsistent).
  explicit ElasticityModel(ElasticityProblem problem) : p_(std::move(problem)) {
    const auto t0 = clock::now();
    check_problem();
    if (p_.nodes.cols() == 0) p_.nodes = grid_nodes(p_.domain, p_.spacing);
    SupportRule rule = p_.support;
    if (rule.neighbours == 0) rule.neighbours = Basis::size;
    mls_ = std::make_unique<MLS>(make_node_cloud<2>(p_.nodes, rule));
    WeightedPoints2D domain_points;
    if (p_.domain_points) {
      domain_points = *p_.domain_points;
    } else {
      BackgroundCellOptions& cells = p_.cells;  // filled in, so problem() tells the cells used
      const Eigen::AlignedBox2d box = p_.domain.bounding_box();
      if (cells.cells_x == 0) cells.cells_x = std::max(1, static_cast<int>(std::lround(box.sizes().x() / p_.spacing)));
      if (cells.cells_y == 0) cells.cells_y = std::max(1, static_cast<int>(std::lround(box.sizes().y() / p_.spacing)));
      const QuadraturePoints2D q = domain_quadrature(p_.domain, p_.nodes, cells);
      domain_points = {q.points, q.weights, {}};
    }
    assembler_ = std::make_unique<Assembler>(*mls_, p_.material, std::move(domain_points), p_.assembly);
    if (p_.consistency > 0)
      assembler_->use_consistent_integration(
          WeightedPoints2D::from(boundary_quadrature(p_.domain, {}, p_.boundary_gauss, boundary_piece())), p_.consistency);
    times_.setup = seconds_since(t0);
  }

  /// @return the statement as built: generated nodes and cell counts filled in.
  const ElasticityProblem& problem() const { return p_; }
  const Eigen::Matrix2Xd& nodes() const { return p_.nodes; }
  const MLS& approximant() const { return *mls_; }
  Assembler& assembler() { return *assembler_; }
  const ProblemTimes& times() const { return times_; }

  /// @param tag a boundary tag of the domain (else efg::Error).
  /// @return Gauss points on the segments tagged `tag`, with weights and outward normals.
  WeightedPoints2D boundary_points(int tag) const {
    return WeightedPoints2D::from(boundary_quadrature(p_.domain, {tag}, p_.boundary_gauss, boundary_piece()));
  }

  /// @return the stiffness K, assembled on first use.
  const SparseMatrix& stiffness() {
    if (!K_) {
      const auto t0 = clock::now();
      K_ = assembler_->stiffness();
      times_.assembly += seconds_since(t0);
    }
    return *K_;
  }

  /// The mass matrix (the material's density); K comes from the same pass when not yet
  /// assembled, so a dynamics caller asks for mass() first and pays for one domain loop.
  /// @return M.
  const SparseMatrix& mass() {
    if (!M_) {
      const auto t0 = clock::now();
      auto [K, M] = assembler_->stiffness_and_mass();
      if (!K_) K_ = std::move(K);
      M_ = std::move(M);
      times_.assembly += seconds_since(t0);
    }
    return *M_;
  }

  /// @return the load vector of the tractions.
  Eigen::VectorXd load() {
    const auto t0 = clock::now();
    Eigen::VectorXd R = Eigen::VectorXd::Zero(assembler_->dof_count());
    for (const TagTraction& t : p_.tractions) R += assembler_->traction(t.points ? *t.points : boundary_points(t.tag), t.value);
    times_.assembly += seconds_since(t0);
    return R;
  }

  /// @return the penalty or Nitsche terms of the displacement conditions (zero for multipliers).
  PenaltyTerms essential_terms() {
    const SparseMatrix& K = stiffness();
    const auto t0 = clock::now();
    PenaltyTerms terms{SparseMatrix(K.rows(), K.cols()), Eigen::VectorXd::Zero(K.rows())};
    if (p_.displacements.empty() || p_.essential == EssentialMethod::multipliers) return terms;
    if (p_.essential == EssentialMethod::penalty) {
      std::vector<DisplacementCondition> conditions;
      for (const TagDisplacement& d : p_.displacements) {
        const WeightedPoints2D w = d.points ? *d.points : boundary_points(d.tag);
        conditions.push_back({w.points, w.weights, d.value, d.components});
      }
      terms = assembler_->penalty(conditions, {}, p_.penalty, K);
    } else {
      std::vector<NitscheCondition> conditions;
      for (const TagDisplacement& d : p_.displacements)
        conditions.push_back({d.points ? *d.points : boundary_points(d.tag), d.value, d.components});
      terms = nitsche_terms(*assembler_, conditions, p_.nitsche, K, p_.assembly.threads);
    }
    times_.assembly += seconds_since(t0);
    return terms;
  }

  /// @param tag a boundary tag.
  /// @return the nodes lying on the segments tagged `tag` (within the domain's boundary tolerance).
  std::vector<Index> nodes_on(int tag) const {
    std::vector<Index> on;
    const double tol = p_.domain.boundary_tolerance();
    for (Index I = 0; I < p_.nodes.cols(); ++I)
      for (const BoundarySegment& s : p_.domain.segments())
        if (s.tag == tag && detail::segment_distance_sq(p_.nodes.col(I), s.start, s.end) <= tol * tol) {
          on.push_back(I);
          break;
        }
    return on;
  }

  /// Assembles what is not yet assembled and solves. Numerical failure is reported in the
  /// solution (solved = false, factor.message), not thrown.
  /// @tparam SPDSolver SparseSPDSolver, or CholmodSolver (efg/solve/cholmod.hpp).
  /// @return U, whether it solved, the factorisation's report and timings.
  template <class SPDSolver = SparseSPDSolver>
  ElasticitySolution solve() {
    if (p_.essential == EssentialMethod::multipliers && !p_.displacements.empty()) return solve_saddle_point_system();
    if (assembler_->symmetric_stiffness()) {
      SPDSolver solver;
      return solve_with(solver);
    }
    NearSymmetricSolver<SPDSolver> solver;
    return solve_with(solver);
  }

  /// As solve(), by the caller's `solver` (penalty or Nitsche), which keeps its factorisation
  /// and statistics; timed analyse / factor / backsolve apart.
  /// @param solver see the header comment for what it needs; not for multipliers (efg::Error).
  /// @return as for solve().
  template <class Solver>
  ElasticitySolution solve_with(Solver& solver) {
    EFG_REQUIRE(p_.essential != EssentialMethod::multipliers || p_.displacements.empty(),
                "ElasticityModel::solve_with: the displacements are imposed by multipliers, a saddle-point system; "
                "use solve()");
    if constexpr (!solves_nonsymmetric<Solver>::value)
      EFG_REQUIRE(assembler_->symmetric_stiffness(), "ElasticityModel::solve_with: consistency = ", p_.consistency,
                  " makes K non-symmetric, which ", Solver::name,
                  " does not factor (use SparseLUSolver or NearSymmetricSolver)");
    ElasticitySolution out;
    if (p_.displacements.empty()) {  // no factorisation reports this reliably: the rigid-mode
      out.factor.status = FactorStatus::singular;  // pivots are round-off of the stiffness's size
      out.factor.message = "ElasticityModel: no displacement conditions, so the body is free to move rigidly (3 "
                           "rigid-body modes make K singular); expected at least one TagDisplacement";
      out.times = times_;
      return out;
    }
    const SparseMatrix& K = stiffness();
    const Eigen::VectorXd R = load();
    const PenaltyTerms terms = essential_terms();
    auto t0 = clock::now();
    const SparseMatrix A = K + terms.K;
    const Eigen::VectorXd b = R + terms.R;
    times_.assembly += seconds_since(t0);
    out.nonzeros = A.nonZeros();
    t0 = clock::now();
    if constexpr (detail::has_analyze<Solver>::value) {
      solver.analyze(A);
      times_.analyse += seconds_since(t0);
      const auto t1 = clock::now();
      solver.factorize(A);
      times_.factor += seconds_since(t1);
    } else {
      solver.compute(A);
      times_.factor += seconds_since(t0);
    }
    out.factor = solver.report();
    if (solver.info() != Eigen::Success && out.factor.column >= 0 && out.factor.column < A.rows())
      out.factor.message += where_it_failed(out.factor.column);
    if (solver.info() == Eigen::Success) {
      const auto t1 = clock::now();
      out.U = solver.solve(b);
      // An iterative solve that stopped short keeps its best iterate and says why in report().
      out.solved = solver.info() == Eigen::Success;
      if (!out.solved) out.factor = solver.report();
      times_.backsolve += seconds_since(t1);
    }
    times_.solve += seconds_since(t0);
    out.times = times_;
    return out;
  }

private:
  using clock = std::chrono::steady_clock;
  static double seconds_since(clock::time_point t0) {
    return std::chrono::duration<double>(clock::now() - t0).count();
  }

  // The node of a failed pivot and how well its support is integrated: with fewer strain
  // samples (3 per quadrature point) in a support than unknowns of the nodes inside it (2 each),
  // K has zero-energy modes there that no boundary condition far away removes, e.g. a cluster
  // of nodes refined inside one coarse background cell.
  std::string where_it_failed(Index column) const {
    const Index I = column / 2;
    const auto& cloud = mls_->cloud();
    const Eigen::Vector2d xI = cloud.position(I);
    const Eigen::Vector2d h = cloud.support_sizes().col(I);
    const auto inside = [&](const Eigen::Vector2d& x) {
      const Eigen::Vector2d d = (x - xI).cwiseAbs();
      return cloud.shape() == SupportShape::circular ? d.norm() <= h[0] : (d.array() <= h.array()).all();
    };
    Index points = 0, nodes = 0;
    const Eigen::Matrix2Xd& q = assembler_->domain().points;
    for (Index k = 0; k < q.cols(); ++k) points += inside(q.col(k));
    for (Index J = 0; J < cloud.size(); ++J) nodes += inside(cloud.position(J));
    std::string out = detail::concat("; column ", column, " is u_", column % 2 == 0 ? "x" : "y", " of node ", I,
                                     " at (", xI.x(), ", ", xI.y(), "), whose support holds ", points,
                                     " domain quadrature points and ", nodes, " nodes");
    if (3 * points < 2 * nodes)
      out += detail::concat(": under-integrated there (", 3 * points, " strain samples for ", 2 * nodes,
                            " unknowns); expected finer background cells around it (cells, "
                            "BackgroundCellOptions::max_nodes_per_cell) or a higher gauss_order");
    return out;
  }

  ElasticitySolution solve_saddle_point_system() {
    ElasticitySolution out;
    const SparseMatrix& K = stiffness();
    const Eigen::VectorXd R = load();
    const auto t0 = clock::now();
    std::vector<PointDisplacement> at;
    for (const TagDisplacement& d : p_.displacements)
      for (Index I : nodes_on(d.tag)) at.push_back({p_.nodes.col(I), d.value(p_.nodes.col(I)), d.components});
    const SaddlePointSolution sol = solve_saddle_point(K, R, collocation_constraints(*mls_, at));
    out.factor.message = sol.message;
    out.solved = sol.info == Eigen::Success;
    if (out.solved) out.U = sol.U;
    out.nonzeros = K.nonZeros();
    times_.solve += seconds_since(t0);
    out.times = times_;
    return out;
  }

  // Boundary pieces no longer than a node spacing (without one: the mean spacing of the cloud,
  // sqrt(area / nodes), so the default boundary rule still resolves the shape functions).
  double boundary_piece() const {
    return p_.spacing > 0 ? p_.spacing : std::sqrt(p_.domain.area() / static_cast<double>(p_.nodes.cols()));
  }

  void check_problem() const {
    const bool own_cloud = p_.nodes.cols() > 0, own_rule = p_.domain_points.has_value();
    EFG_REQUIRE(std::isfinite(p_.spacing) && (p_.spacing > 0 || (p_.spacing == 0 && own_cloud && own_rule)),
                "ElasticityProblem: spacing = ", p_.spacing,
                ", expected a finite value > 0 (or 0 with both `nodes` and `domain_points` given)");
    EFG_REQUIRE(p_.boundary_gauss >= 1 && p_.boundary_gauss <= 64, "ElasticityProblem: boundary_gauss = ",
                p_.boundary_gauss, ", expected 1..64");
    EFG_REQUIRE(p_.consistency >= 0 && p_.consistency <= 2, "ElasticityProblem: consistency = ", p_.consistency,
                ", expected 0, 1 or 2");
    for (const TagTraction& t : p_.tractions) {
      EFG_REQUIRE(static_cast<bool>(t.value), "ElasticityProblem: traction on tag ", t.tag, " has no value function");
      EFG_REQUIRE(t.points || p_.domain.has_tag(t.tag), "ElasticityProblem: traction on tag ", t.tag,
                  ", which the domain's boundary does not use");
    }
    for (const TagDisplacement& d : p_.displacements) {
      EFG_REQUIRE(static_cast<bool>(d.value), "ElasticityProblem: displacement on tag ", d.tag, " has no value function");
      EFG_REQUIRE(d.points || p_.domain.has_tag(d.tag), "ElasticityProblem: displacement on tag ", d.tag,
                  ", which the domain's boundary does not use");
    }
  }

  ElasticityProblem p_;
  std::unique_ptr<MLS> mls_;              // heap-held: the assembler keeps a reference to it
  std::unique_ptr<Assembler> assembler_;
  std::optional<SparseMatrix> K_, M_;
  ProblemTimes times_;
};

}  // namespace efg
