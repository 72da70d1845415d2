#pragma once
/// @file
/// ElasticityAssembler<MLS>: the EFG weak form of 2D linear elasticity (the seed's eqs. 17-23).
///
/// ~~~
///   K_IJ  = sum_q w_q S_I^T D S_J          stiffness, eq. 19 with S_I of eq. 23
///   M_IJ  = sum_q w_q rho Phi_I^T Phi_J    mass, eq. 18
///   C     = lambda_1 M + lambda_2 K        Rayleigh damping, eq. 20: efg::rayleigh_damping in
///                                          efg/dynamics/second_order.hpp (K and M share one pattern)
///   R_I   = sum_q w_q Phi_I^T b            body force; sum over boundary points for tractions
///   K^b, R^b                               penalty terms, eqs. 21-22 (efg/assembly/penalty.hpp)
/// ~~~
///
/// MLS is an MLSApproximant<Basis, Weight> of dimension 2. Unknowns are interleaved per node:
/// U = (u_0x, u_0y, u_1x, u_1y, ...). Each matrix is built by its own call, so a static problem
/// never evaluates or stores a mass matrix; report() counts what was built (and how often shape
/// functions and gradients were evaluated) so tests can check it.
///
/// Layout and parallelism. The domain points' covering lists are found once (constructor) and
/// give the node-pair pattern (efg/assembly/sparsity.hpp); K and M are laid out from it, so K,
/// M and C share one pattern and C is a value-wise sum. Assembly walks the points in chunks
/// (bounded memory): shape functions of a chunk are evaluated in parallel (one MLS workspace per
/// thread), then each thread accumulates the 2x2 blocks of the matrix columns it owns (node
/// ranges balanced by work). Every entry is thus summed by one thread in point order: results
/// are bitwise identical for any thread count.
///
/// Variationally consistent integration (optional; Chen, Hillman & Rueter, IJNME 2013). Gauss
/// points on background cells do not integrate MLS gradients exactly (the shape functions are
/// rational and their supports end inside cells), so the discrete divergence identity
/// ~~~
///   sum_q w_q grad phi_I(x_q) = sum_b w_b phi_I(x_b) n_b      (b: boundary points)
/// ~~~
/// fails and the patch test is missed by the quadrature error. use_consistent_integration()
/// corrects the TEST-function gradients, grad~ phi_I = grad phi_I + sum_p xi_Ip p(x), with one
/// small system per node chosen so that the identity (order 1) or its first-moment version
/// (order 2: also against p = x, y, which makes quadratic fields pass with a quadratic basis)
/// holds for the given quadrature. A field the basis reproduces is then solved exactly whatever
/// the Gauss order. The price: K becomes a Petrov-Galerkin matrix (not symmetric: solve it with
/// NearSymmetricSolver, efg/solve/near_symmetric.hpp), the correction needs a pass over the
/// domain points of its own (its shape functions are kept for the stiffness up to
/// AssemblyOptions::reuse_bytes, else evaluated twice), and the L2 error loses the extra order
/// the symmetric Galerkin form gives it (energy-norm accuracy improves, displacements get ~10x
/// worse at equal DOFs: docs/convergence.md).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "efg/approx/mls.hpp"
#include "efg/assembly/material.hpp"
#include "efg/assembly/parallel.hpp"
#include "efg/assembly/penalty.hpp"
#include "efg/assembly/sparsity.hpp"
#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/solve/linear.hpp"

namespace efg {

/// Integration points with weights, and (boundaries only) outward unit normals.
struct WeightedPoints2D {
  Eigen::Matrix2Xd points;   ///< one column per point
  Eigen::VectorXd weights;   ///< one finite weight >= 0 per point
  Eigen::Matrix2Xd normals;  ///< empty, or one unit normal per point

  Index size() const { return points.cols(); }

  /// Copies `points`, `weights` and, when Q has them, `normals` from any rule type.
  /// @param q QuadraturePoints2D, BoundaryQuadrature or any type with those members.
  /// @return the copy.
  template <class Q>
  static WeightedPoints2D from(const Q& q) {
    WeightedPoints2D w;
    w.points = q.points;
    w.weights = q.weights;
    if constexpr (has_normals<Q>::value) w.normals = q.normals;
    return w;
  }

private:
  template <class T, class = void>
  struct has_normals : std::false_type {};
  template <class T>
  struct has_normals<T, std::void_t<decltype(std::declval<const T&>().normals)>> : std::true_type {};
};

namespace detail {

/// One finite non-negative weight per finite point and, when `need_normals`, one outward unit
/// normal per point; `what` names the set in the message (e.g. "ElasticityAssembler: domain").
inline void check_weighted_points(const WeightedPoints2D& w, const std::string& what, bool need_normals) {
  EFG_REQUIRE(w.weights.size() == w.points.cols(), what, " has ", w.points.cols(), " points but ", w.weights.size(),
              " weights; expected one weight per point");
  EFG_REQUIRE(!need_normals || w.normals.cols() == w.points.cols(), what, " has ", w.points.cols(), " points but ",
              w.normals.cols(), " normals; expected one outward unit normal per point");
  for (Index p = 0; p < w.size(); ++p) {
    EFG_REQUIRE(w.points.col(p).allFinite(), what, " point ", p, " is not finite");
    EFG_REQUIRE(std::isfinite(w.weights[p]) && w.weights[p] >= 0, what, " weight ", p, " = ", w.weights[p],
                "; expected a finite non-negative weight");
    EFG_REQUIRE(!need_normals || (w.normals.col(p).allFinite() && std::abs(w.normals.col(p).norm() - 1) < 1e-6), what,
                " normal ", p, " = (", w.normals(0, p), ", ", w.normals(1, p), "); expected a unit vector");
  }
}

/// max diag(K): the scale of relative penalty and Nitsche parameters (K has `dofs` unknowns).
/// `who` names the caller, `parameter` the relative parameter ("penalty", "beta").
inline double stiffness_scale(const SparseMatrix& K, Index dofs, const char* who, const char* parameter) {
  EFG_REQUIRE(K.rows() == dofs && K.cols() == dofs, who, ": relative ", parameter, " needs the stiffness matrix (", dofs,
              " x ", dofs, "), got ", K.rows(), " x ", K.cols());
  const double scale = K.diagonal().maxCoeff();
  EFG_REQUIRE(std::isfinite(scale) && scale > 0, who, ": max diag(K) = ", scale, ", expected a finite positive number");
  return scale;
}

/// h(x) of the relative scalings: the largest support radius of the n nodes covering x.
template <int Dim>
double largest_support_radius(const NodeCloud<Dim>& cloud, const std::int32_t* nodes, Index n) {
  double h = 0;
  for (Index k = 0; k < n; ++k) h = std::max(h, cloud.support_radius(nodes[k]));
  return h;
}

}  // namespace detail

struct AssemblyOptions {
  int threads = 1;        ///< worker threads (results do not depend on it)
  Index chunk = 16384;    ///< points whose shape functions are held at once
  /// Consistent integration evaluates the domain's shape functions for its correction pass and
  /// again for the stiffness; up to this many bytes of them (24 per node-point entry) are kept
  /// from the first pass for the second instead (0: always evaluate twice). The same K either
  /// way. Kept chunks cost fresh memory where evaluated ones reuse the last chunk's: measured a
  /// gain up to ~50 MB kept (quadratic cantilever, 1.3k-19k DOFs: K 9-22 % faster) and a wash
  /// at 80-250 MB, hence the default.
  std::size_t reuse_bytes = std::size_t{64} << 20;

  void check() const {
    detail::require_threads(threads, "AssemblyOptions");
    EFG_REQUIRE(chunk >= 1, "AssemblyOptions: chunk = ", chunk, ", expected >= 1");
  }
};

/// What an assembler built, and where its time went (seconds of wall time).
struct AssemblyReport {
  int stiffness_assemblies = 0;
  int mass_assemblies = 0;
  int load_assemblies = 0;      ///< body-force and traction vectors
  int penalty_assemblies = 0;
  Index value_evaluations = 0;     ///< points whose shape functions were evaluated (any order)
  Index gradient_evaluations = 0;  ///< of those, with first derivatives
  Index node_pairs = 0;            ///< node pairs of the domain pattern (both orders)
  int consistency_corrections = 0;  ///< times the consistent-integration corrections were computed
  double covering_seconds = 0, pattern_seconds = 0, shape_seconds = 0, accumulate_seconds = 0, correction_seconds = 0;
};

/// The penalty terms of eqs. 21-22 on their own pattern; add them to K and R.
struct PenaltyTerms {
  SparseMatrix K;
  Eigen::VectorXd R;
};

template <class MLS>
class ElasticityAssembler {
  static_assert(MLS::dim == 2, "ElasticityAssembler: the MLS approximant must be two-dimensional");

public:
  using Vector2d = Eigen::Vector2d;
  using BodyForce = std::function<Vector2d(const Vector2d& x)>;
  using Traction = std::function<Vector2d(const Vector2d& x, const Vector2d& normal)>;

  /// `domain` holds the integration points and weights of the domain (background cells).
  /// @param mls the approximant (copied; cheap, the cloud is shared). Points it cannot evaluate
  ///            raise MLSApproximant's efg::Error, naming the point, when a matrix is built.
  /// @param material the material.
  /// @param domain points and weights, finite, weights >= 0.
  /// @param options threads and chunk size.
  ElasticityAssembler(const MLS& mls, Elasticity2D material, WeightedPoints2D domain, AssemblyOptions options = {})
      : mls_(mls), material_(material), domain_(std::move(domain)), options_(options) {
    options_.check();
    check_points(domain_, "domain", false);
    auto t0 = clock::now();
    lists_ = covering_lists(mls_.cloud(), domain_.points, options_.threads);
    for (Index p = 0; p < lists_.point_count(); ++p)
      EFG_REQUIRE(lists_.size(p) >= MLS::basis_size, "ElasticityAssembler: domain point ", p, " (",
                  domain_.points(0, p), ", ", domain_.points(1, p), ") is covered by ", lists_.size(p),
                  " node(s); the basis needs at least ", MLS::basis_size, " (enlarge the supports or move the point)");
    auto t1 = clock::now();
    pattern_ = NodePairPattern(mls_.cloud().size(), {&lists_}, options_.threads);
    split_columns();
    auto t2 = clock::now();
    report_.covering_seconds += seconds(t0, t1);
    report_.pattern_seconds += seconds(t1, t2);
    report_.node_pairs = pattern_.pair_count();
  }

  Index node_count() const { return mls_.cloud().size(); }
  Index dof_count() const { return 2 * node_count(); }
  const MLS& approximant() const { return mls_; }
  const Elasticity2D& material() const { return material_; }
  const WeightedPoints2D& domain() const { return domain_; }
  const NodePairPattern& pattern() const { return pattern_; }
  const AssemblyReport& report() const { return report_; }

  /// Stiffness K (eq. 19), full storage: symmetric, or the Petrov-Galerkin matrix (rows: the
  /// corrected test functions) after use_consistent_integration().
  /// @return K, dof_count() square.
  SparseMatrix stiffness() {
    SparseMatrix K = pattern_.block_matrix(2);
    assemble_domain(&K, nullptr);
    ++report_.stiffness_assemblies;
    return K;
  }

  /// Mass M (eq. 18); evaluates shape-function values only.
  /// @return M, on the same pattern as K.
  SparseMatrix mass() {
    SparseMatrix M = pattern_.block_matrix(2);
    assemble_domain(nullptr, &M);
    ++report_.mass_assemblies;
    return M;
  }

  /// K and M in one pass over the points (dynamic problems).
  /// @return (K, M).
  std::pair<SparseMatrix, SparseMatrix> stiffness_and_mass() {
    SparseMatrix K = pattern_.block_matrix(2), M = pattern_.block_matrix(2);
    assemble_domain(&K, &M);
    ++report_.stiffness_assemblies;
    ++report_.mass_assemblies;
    return {std::move(K), std::move(M)};
  }

  /// R_I = sum_q w_q phi_I(x_q) b(x_q) over the domain points.
  /// @param b force per unit area (per volume in plane strain), finite at every point.
  /// @return R, dof_count() entries.
  Eigen::VectorXd body_force(const BodyForce& b) {
    EFG_REQUIRE(static_cast<bool>(b), "ElasticityAssembler::body_force: empty function");
    Eigen::VectorXd R = Eigen::VectorXd::Zero(dof_count());
    for_each_point_values(domain_, lists_, [&](Index p, const std::int32_t* nodes, Index n, const double* phi) {
      const Vector2d f = b(domain_.points.col(p));
      require_finite(f, "body force", domain_.points.col(p));
      add_load(R, nodes, n, phi, domain_.weights[p] * f);
    });
    ++report_.load_assemblies;
    return R;
  }

  /// R_I = sum_q w_q phi_I(x_q) t(x_q, n_q) over boundary points with normals.
  /// @param boundary points, line weights and outward unit normals (boundary_quadrature).
  /// @param t traction t(x, n), force per unit length, finite.
  /// @return R, dof_count() entries.
  Eigen::VectorXd traction(const WeightedPoints2D& boundary, const Traction& t) {
    EFG_REQUIRE(static_cast<bool>(t), "ElasticityAssembler::traction: empty function");
    check_points(boundary, "traction boundary", true);
    const CoveringLists lists = covering_lists(mls_.cloud(), boundary.points, options_.threads);
    Eigen::VectorXd R = Eigen::VectorXd::Zero(dof_count());
    for_each_point_values(boundary, lists, [&](Index p, const std::int32_t* nodes, Index n, const double* phi) {
      const Vector2d f = t(boundary.points.col(p), boundary.normals.col(p));
      require_finite(f, "traction", boundary.points.col(p));
      add_load(R, nodes, n, phi, boundary.weights[p] * f);
    });
    ++report_.load_assemblies;
    return R;
  }

  /// K^b and R^b (eqs. 21-22) for the given conditions; alpha from `penalty` (relative mode
  /// needs the stiffness K for max diag(K)). Add the result: (K + terms.K) U = R + terms.R.
  /// @param boundaries conditions on boundary integration points.
  /// @param points conditions at single points.
  /// @param penalty relative (needs K) or absolute alpha.
  /// @param K the stiffness, for a relative penalty; ignored otherwise.
  /// @return K^b on its own pattern and R^b.
  PenaltyTerms penalty(const std::vector<DisplacementCondition>& boundaries,
                       const std::vector<PointDisplacement>& points, const Penalty& penalty,
                       const SparseMatrix& K = SparseMatrix()) {
    penalty.check();
    const double scale = penalty.scaling == Penalty::Scaling::relative
                             ? detail::stiffness_scale(K, dof_count(), "ElasticityAssembler::penalty", "penalty")
                             : 1.0;
    // Points of every condition, with their alpha * weight and the prescribed values.
    std::vector<Eigen::Matrix2Xd> point_sets;
    for (std::size_t c = 0; c < boundaries.size(); ++c) {
      const DisplacementCondition& d = boundaries[c];
      EFG_REQUIRE(static_cast<bool>(d.value), "ElasticityAssembler::penalty: condition ", c, " has no value function");
      EFG_REQUIRE(d.components.any(), "ElasticityAssembler::penalty: condition ", c, " prescribes no component");
      WeightedPoints2D w{d.points, d.weights, {}};
      check_points(w, "displacement condition", false);
      point_sets.push_back(d.points);
    }
    Eigen::Matrix2Xd isolated(2, static_cast<Index>(points.size()));
    for (std::size_t k = 0; k < points.size(); ++k) {
      EFG_REQUIRE(points[k].point.allFinite() && points[k].value.allFinite(), "ElasticityAssembler::penalty: point "
                  "condition ", k, " at (", points[k].point.x(), ", ", points[k].point.y(), ") value (",
                  points[k].value.x(), ", ", points[k].value.y(), ") is not finite");
      EFG_REQUIRE(points[k].components.any(), "ElasticityAssembler::penalty: point condition ", k,
                  " prescribes no component");
      isolated.col(static_cast<Index>(k)) = points[k].point;
    }
    point_sets.push_back(isolated);

    std::vector<CoveringLists> lists;
    for (const auto& s : point_sets) lists.push_back(covering_lists(mls_.cloud(), s, options_.threads));
    std::vector<const CoveringLists*> list_ptrs;
    for (std::size_t s = 0; s < lists.size(); ++s) {
      for (Index p = 0; p < lists[s].point_count(); ++p)
        EFG_REQUIRE(lists[s].size(p) >= MLS::basis_size, "ElasticityAssembler::penalty: constraint point (",
                    point_sets[s](0, p), ", ", point_sets[s](1, p), ") is covered by ", lists[s].size(p),
                    " node(s); expected at least ", MLS::basis_size);
      list_ptrs.push_back(&lists[s]);
    }
    const NodePairPattern pattern(node_count(), list_ptrs, options_.threads);
    PenaltyTerms terms{pattern.block_matrix(2), Eigen::VectorXd::Zero(dof_count())};
    double* values = terms.K.valuePtr();
    auto accumulate = [&](const std::int32_t* nodes, Index n, const double* phi, double alpha_w, ComponentMask mask,
                          const Vector2d& g) {
      for (Index j = 0; j < n; ++j) {
        const Index b = nodes[j];
        const std::int32_t* adj = pattern.neighbours(b);
        Index pos = 0;
        const double s = alpha_w * phi[j];
        for (int c = 0; c < 2; ++c)
          if (mask[c]) terms.R[2 * b + c] += s * g[c];
        for (Index i = 0; i < n; ++i) {
          while (adj[pos] != nodes[i]) ++pos;
          for (int c = 0; c < 2; ++c)
            if (mask[c]) values[pattern.column_start(2, b, c) + 2 * pos + c] += s * phi[i];
        }
      }
    };
    for (std::size_t s = 0; s < lists.size(); ++s) {
      const bool is_points = s + 1 == lists.size();
      WeightedPoints2D set{point_sets[s], Eigen::VectorXd::Ones(point_sets[s].cols()), {}};
      for_each_point_values(set, lists[s], [&](Index p, const std::int32_t* nodes, Index n, const double* phi) {
        const Vector2d x = point_sets[s].col(p);
        double alpha_w;
        ComponentMask mask;
        Vector2d g;
        if (is_points) {
          const PointDisplacement& c = points[static_cast<std::size_t>(p)];
          alpha_w = penalty.scaling == Penalty::Scaling::relative ? penalty.value * scale : penalty.value;
          mask = c.components;
          g = c.value;
        } else {
          const DisplacementCondition& c = boundaries[s];
          double alpha = penalty.value;
          if (penalty.scaling == Penalty::Scaling::relative) {
            alpha = penalty.value * scale / detail::largest_support_radius(mls_.cloud(), nodes, n);
          }
          alpha_w = alpha * c.weights[p];
          mask = c.components;
          g = c.value(x);
          require_finite(g, "prescribed displacement", x);
        }
        accumulate(nodes, n, phi, alpha_w, mask, g);
      });
    }
    ++report_.penalty_assemblies;
    return terms;
  }

  /// Switches stiffness() to variationally consistent integration (see the file comment).
  /// `boundary`: Gauss points on the WHOLE boundary of the domain the cells integrate (outer
  /// loop and holes), with outward unit normals; use the rule of the traction and Nitsche terms
  /// so that the identity holds with the same points. `order`: 1 makes linear fields exact,
  /// 2 quadratic ones (needs a basis of order >= 2).
  /// @param boundary the whole boundary's Gauss points with outward unit normals.
  /// @param order 1 or 2.
  void use_consistent_integration(const WeightedPoints2D& boundary, int order = 1) {
    EFG_REQUIRE(order == 1 || order == 2, "ElasticityAssembler::use_consistent_integration: order = ", order,
                ", expected 1 (linear fields) or 2 (quadratic fields)");
    EFG_REQUIRE(order <= MLS::BasisType::order, "ElasticityAssembler::use_consistent_integration: order = ", order,
                " needs a basis of order >= ", order, "; this basis has order ", MLS::BasisType::order);
    check_points(boundary, "consistent-integration boundary", true);
    EFG_REQUIRE(boundary.size() > 0, "ElasticityAssembler::use_consistent_integration: the boundary rule is empty");
    consistency_order_ = order;
    correction_boundary_ = boundary;
    correction_.clear();
  }

  /// @return 0: plain Gauss quadrature (symmetric K); 1 or 2: the consistent-integration order.
  int consistency_order() const { return consistency_order_; }
  bool symmetric_stiffness() const { return consistency_order_ == 0; }

  /// The correction coefficients xi (computed on first use): node I, component k (0: x, 1: y),
  /// term p (1, then (x - x_I)/s_I, (y - y_I)/s_I for order 2) at index (I * 2 + k) * terms + p.
  /// @return the coefficients (efg::Error when consistent integration is off).
  const std::vector<double>& consistency_corrections() {
    EFG_REQUIRE(consistency_order_ > 0, "ElasticityAssembler::consistency_corrections: consistent integration is "
                "off; call use_consistent_integration() first");
    if (correction_.empty()) compute_corrections();
    return correction_;
  }

private:
  using clock = std::chrono::steady_clock;
  using Shape = typename MLS::Shape;
  using Workspace = typename MLS::Workspace;

  static double seconds(clock::time_point a, clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  }

  static void require_finite(const Vector2d& v, const char* what, const Vector2d& x) {
    EFG_REQUIRE(v.allFinite(), "ElasticityAssembler: ", what, " at (", x.x(), ", ", x.y(), ") is (", v.x(), ", ",
                v.y(), "); expected finite values");
  }

  static void check_points(const WeightedPoints2D& w, const char* what, bool need_normals) {
    detail::check_weighted_points(w, detail::concat("ElasticityAssembler: ", what), need_normals);
  }

  void add_load(Eigen::VectorXd& R, const std::int32_t* nodes, Index n, const double* phi, const Vector2d& f) const {
    for (Index k = 0; k < n; ++k) {
      R[2 * nodes[k]] += phi[k] * f.x();
      R[2 * nodes[k] + 1] += phi[k] * f.y();
    }
  }

  // Shape functions of points [first, last) of a set: values (and gradients) per entry, in the
  // order of the covering lists; evaluated in parallel, entry layout independent of threads.
  // Orders 0 and 1 go through the approximant's batch kernel (four points per SIMD lane group,
  // the scalar kernel's results to round-off), order 2 point by point.
  void evaluate_chunk(const WeightedPoints2D& set, const CoveringLists& lists, Index first, Index last, int order,
                      std::vector<double>& values, std::vector<double>& gradients) {
    if (order <= 1) {
      const Index count = last - first;
      batch_lists_.resize(static_cast<std::size_t>(count));
      for (Index p = first; p < last; ++p)
        batch_lists_[static_cast<std::size_t>(p - first)].assign(lists.data(p), lists.data(p) + lists.size(p));
      batch_points_ = set.points.middleCols(first, count);
      typename MLS::Table table = mls_.evaluate_batch(batch_points_, batch_lists_, order, options_.threads);
      values = std::move(table.values);
      if (order >= 1) gradients = std::move(table.gradients);
      else gradients.clear();
      report_.value_evaluations += count;
      if (order >= 1) report_.gradient_evaluations += count;
      return;
    }
    const Index base = lists.begin(first), entries = lists.begin(last) - base;
    values.resize(static_cast<std::size_t>(entries));
    gradients.resize(order >= 1 ? static_cast<std::size_t>(2 * entries) : 0);
    detail::parallel_blocks(last - first, options_.threads, [&](Index a, Index b, Index) {
      Shape shape;
      Workspace ws;
      std::vector<Index> nodes;
      for (Index p = first + a; p < first + b; ++p) {
        nodes.assign(lists.data(p), lists.data(p) + lists.size(p));
        mls_.evaluate_nodes(set.points.col(p), nodes, order, shape, ws);
        const Index e = lists.begin(p) - base;
        std::copy(shape.value_data(), shape.value_data() + shape.size(), values.data() + e);
        if (order >= 1)
          std::copy(shape.gradient_data(), shape.gradient_data() + 2 * shape.size(), gradients.data() + 2 * e);
      }
    });
    report_.value_evaluations += last - first;
    if (order >= 1) report_.gradient_evaluations += last - first;
  }

  // fn(point, nodes, n, phi) for every point of a set, in point order (serial accumulation).
  template <class Fn>
  void for_each_point_values(const WeightedPoints2D& set, const CoveringLists& lists, Fn&& fn) {
    std::vector<double> values, gradients;
    for (Index first = 0; first < set.size(); first += options_.chunk) {
      const Index last = std::min(set.size(), first + options_.chunk);
      evaluate_chunk(set, lists, first, last, 0, values, gradients);
      const Index base = lists.begin(first);
      for (Index p = first; p < last; ++p)
        fn(p, lists.data(p), lists.size(p), values.data() + (lists.begin(p) - base));
    }
  }

  // Column ranges of equal work: work(J) = sum over points covering J of the list length.
  void split_columns() {
    const Index n = node_count();
    std::vector<double> work(static_cast<std::size_t>(n), 0.0);
    for (Index p = 0; p < lists_.point_count(); ++p)
      for (Index e = lists_.begin(p); e < lists_.end(p); ++e)
        work[static_cast<std::size_t>(lists_.nodes[static_cast<std::size_t>(e)])] += static_cast<double>(lists_.size(p));
    double total = 0;
    for (double w : work) total += w;
    const int T = options_.threads;
    column_bounds_.assign(1, 0);
    double acc = 0;
    for (Index J = 0; J < n && static_cast<int>(column_bounds_.size()) < T; ++J) {
      acc += work[static_cast<std::size_t>(J)];
      if (acc >= total * static_cast<double>(column_bounds_.size()) / T) column_bounds_.push_back(J + 1);
    }
    if (column_bounds_.back() != n) column_bounds_.push_back(n);
  }

  int correction_terms() const { return consistency_order_ == 2 ? 3 : 1; }

  // Terms p(x) of the correction of node I: 1, then local coordinates (order 2).
  void correction_basis(Index I, const double* x, double* p) const {
    p[0] = 1;
    if (consistency_order_ == 2) {
      const double s = mls_.cloud().support_radius(I);
      const auto xI = mls_.cloud().position(I);
      p[1] = (x[0] - xI[0]) / s;
      p[2] = (x[1] - xI[1]) / s;
    }
  }

  // Per node I and component k, solve  G_I xi_Ik = r_Ik - a_Ik  with
  //   G_I  = sum_q w_q p p^T                              (q in the support of I)
  //   a_Ik = sum_q w_q d_k phi_I p
  //   r_Ik = sum_b w_b phi_I p n_k - sum_q w_q phi_I d_k p
  // (discrete integration by parts against each term p). Accumulated in point order: deterministic.
  // keep: the stiffness pass follows, so the leading chunks' shape functions are kept for it
  // (kept_chunks_, up to AssemblyOptions::reuse_bytes).
  void compute_corrections(bool keep = false) {
    auto t0 = clock::now();
    const Index N = node_count();
    const int P = correction_terms();
    std::vector<double> G(static_cast<std::size_t>(N * P * P), 0.0), rhs(static_cast<std::size_t>(N * 2 * P), 0.0);
    std::vector<double> values, gradients;
    double p[3];
    kept_chunks_.clear();
    std::size_t kept_budget = options_.reuse_bytes;
    for (Index first = 0; first < domain_.size(); first += options_.chunk) {
      const Index last = std::min(domain_.size(), first + options_.chunk);
      evaluate_chunk(domain_, lists_, first, last, 1, values, gradients);
      const Index base = lists_.begin(first);
      for (Index q = first; q < last; ++q) {
        const double w = domain_.weights[q];
        const std::int32_t* nodes = lists_.data(q);
        const Index e0 = lists_.begin(q) - base;
        for (Index j = 0; j < lists_.size(q); ++j) {
          const Index I = nodes[j];
          correction_basis(I, domain_.points.col(q).data(), p);
          double* g = G.data() + I * P * P;
          double* r = rhs.data() + I * 2 * P;
          const double phi = values[static_cast<std::size_t>(e0 + j)];
          for (int a = 0; a < P; ++a) {
            for (int b = 0; b < P; ++b) g[a * P + b] += w * p[a] * p[b];
            for (int k = 0; k < 2; ++k) r[k * P + a] -= w * gradients[static_cast<std::size_t>(2 * (e0 + j) + k)] * p[a];
          }
          if (P == 3) {  // - w phi d_k p: d_x of (x - x_I)/s is 1/s on term 1, d_y on term 2
            const double s = mls_.cloud().support_radius(I);
            r[0 * P + 1] -= w * phi / s;
            r[1 * P + 2] -= w * phi / s;
          }
        }
      }
      const std::size_t bytes = sizeof(double) * (values.size() + gradients.size());
      if (keep && static_cast<Index>(kept_chunks_.size()) == first / options_.chunk && bytes <= kept_budget) {
        kept_budget -= bytes;
        kept_chunks_.push_back(KeptChunk{std::move(values), std::move(gradients)});
      }
    }
    const CoveringLists blists = covering_lists(mls_.cloud(), correction_boundary_.points, options_.threads);
    for_each_point_values(correction_boundary_, blists, [&](Index b, const std::int32_t* nodes, Index n, const double* phi) {
      const double w = correction_boundary_.weights[b];
      const double nx = correction_boundary_.normals(0, b), ny = correction_boundary_.normals(1, b);
      for (Index j = 0; j < n; ++j) {
        const Index I = nodes[j];
        correction_basis(I, correction_boundary_.points.col(b).data(), p);
        double* r = rhs.data() + I * 2 * P;
        for (int a = 0; a < P; ++a) {
          r[a] += w * phi[j] * p[a] * nx;
          r[P + a] += w * phi[j] * p[a] * ny;
        }
      }
    });
    correction_.assign(static_cast<std::size_t>(N * 2 * P), 0.0);
    for (Index I = 0; I < N; ++I) {
      Eigen::Map<const Eigen::MatrixXd> g(G.data() + I * P * P, P, P);
      Eigen::Map<const Eigen::MatrixXd> r(rhs.data() + I * 2 * P, P, 2);
      Eigen::Map<Eigen::MatrixXd> xi(correction_.data() + I * 2 * P, P, 2);
      if (g(0, 0) == 0) {
        // No domain point in the support: the node has no stiffness rows to correct.
        continue;
      }
      // At most 3 x 3: stack storage, no allocation per node.
      using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, 3, 3>;
      const Eigen::LDLT<Small> ldlt{Small(g)};
      const double rc = ldlt.rcond();
      EFG_REQUIRE(ldlt.info() == Eigen::Success && ldlt.isPositive() && rc > 1e-12,
                  "ElasticityAssembler: consistent integration of order ", consistency_order_, ": the domain points in "
                  "the support of node ", I, " (", mls_.cloud().position(I)[0], ", ", mls_.cloud().position(I)[1],
                  ") do not determine its correction (moment matrix rcond ", rc, "; expected > 1e-12): too few "
                  "integration points in the support");
      xi = ldlt.solve(Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::ColMajor, 3, 2>(r));
    }
    ++report_.consistency_corrections;
    report_.correction_seconds += seconds(t0, clock::now());
  }

  // Test-function gradients of a chunk: the trial gradients plus the correction.
  void corrected_gradients(Index first, Index last, const std::vector<double>& gradients, std::vector<double>& out) {
    out.resize(gradients.size());
    const Index base = lists_.begin(first);
    const int P = correction_terms();
    detail::parallel_blocks(last - first, options_.threads, [&](Index a, Index b, Index) {
      double p[3];
      for (Index q = first + a; q < first + b; ++q) {
        const std::int32_t* nodes = lists_.data(q);
        const Index e0 = lists_.begin(q) - base;
        for (Index j = 0; j < lists_.size(q); ++j) {
          const Index I = nodes[j];
          correction_basis(I, domain_.points.col(q).data(), p);
          const double* xi = correction_.data() + I * 2 * P;
          for (int k = 0; k < 2; ++k) {
            double c = 0;
            for (int t = 0; t < P; ++t) c += xi[k * P + t] * p[t];
            const std::size_t e = static_cast<std::size_t>(2 * (e0 + j) + k);
            out[e] = gradients[e] + c;
          }
        }
      }
    });
  }

  void assemble_domain(SparseMatrix* K, SparseMatrix* M) {
    const int order = K ? 1 : 0;
    const Eigen::Matrix3d D = material_.D();
    const double rho = material_.density();
    double* kv = K ? K->valuePtr() : nullptr;
    double* mv = M ? M->valuePtr() : nullptr;
    const bool corrected = kv && consistency_order_ > 0;
    if (corrected && correction_.empty()) {
      try {
        compute_corrections(true);
      } catch (...) {
        kept_chunks_.clear();
        throw;
      }
    }
    std::vector<double> values, gradients, test_gradients;
    for (Index first = 0, c = 0; first < domain_.size(); first += options_.chunk, ++c) {
      const Index last = std::min(domain_.size(), first + options_.chunk);
      auto t0 = clock::now();
      if (c < static_cast<Index>(kept_chunks_.size())) {
        KeptChunk& kept = kept_chunks_[static_cast<std::size_t>(c)];
        values = std::move(kept.values);
        gradients = std::move(kept.gradients);
      } else {
        evaluate_chunk(domain_, lists_, first, last, order, values, gradients);
      }
      if (corrected) corrected_gradients(first, last, gradients, test_gradients);
      auto t1 = clock::now();
      const Index base = lists_.begin(first);
      detail::parallel_ranges(column_bounds_, [&](Index lo, Index hi, Index) {
        for (Index p = first; p < last; ++p) {
          const std::int32_t* nodes = lists_.data(p);
          const Index n = lists_.size(p);
          const std::int32_t* j0 = std::lower_bound(nodes, nodes + n, static_cast<std::int32_t>(lo));
          const std::int32_t* j1 = std::lower_bound(j0, nodes + n, static_cast<std::int32_t>(hi));
          if (j0 == j1) continue;
          const double w = domain_.weights[p];
          const Index e0 = lists_.begin(p) - base;
          // A mass-only pass evaluates no gradients: their buffers stay empty (null data), and
          // offsetting a null pointer is undefined even when it is never read.
          const double* phi = mv ? values.data() + e0 : nullptr;
          const double* grad = kv ? gradients.data() + 2 * e0 : nullptr;
          const double* test_grad = kv ? (corrected ? test_gradients.data() : gradients.data()) + 2 * e0 : nullptr;
          for (const std::int32_t* jb = j0; jb != j1; ++jb) {
            const Index j = jb - nodes, b = *jb;
            const std::int32_t* adj = pattern_.neighbours(b);
            const Index s0 = pattern_.column_start(2, b, 0), s1 = pattern_.column_start(2, b, 1);
            // D S_b w (3 x 2): columns for u_bx and u_by.
            double db[3][2] = {};
            if (kv) {
              const double bx = grad[2 * j] * w, by = grad[2 * j + 1] * w;
              for (int r = 0; r < 3; ++r) {
                db[r][0] = D(r, 0) * bx + D(r, 2) * by;
                db[r][1] = D(r, 1) * by + D(r, 2) * bx;
              }
            }
            const double mb = mv ? w * rho * phi[j] : 0.0;
            Index pos = 0;
            for (Index i = 0; i < n; ++i) {
              while (adj[pos] != nodes[i]) ++pos;
              if (kv) {
                // S_a^T (D S_b): rows u_ax = (ax, 0, ay) and u_ay = (0, ay, ax); a tests, b trials.
                const double ax = test_grad[2 * i], ay = test_grad[2 * i + 1];
                kv[s0 + 2 * pos] += ax * db[0][0] + ay * db[2][0];
                kv[s0 + 2 * pos + 1] += ay * db[1][0] + ax * db[2][0];
                kv[s1 + 2 * pos] += ax * db[0][1] + ay * db[2][1];
                kv[s1 + 2 * pos + 1] += ay * db[1][1] + ax * db[2][1];
              }
              if (mv) {
                const double m = mb * phi[i];
                mv[s0 + 2 * pos] += m;
                mv[s1 + 2 * pos + 1] += m;
              }
            }
          }
        }
      });
      auto t2 = clock::now();
      report_.shape_seconds += seconds(t0, t1);
      report_.accumulate_seconds += seconds(t1, t2);
    }
    kept_chunks_.clear();
    kept_chunks_.shrink_to_fit();
  }

  MLS mls_;
  Elasticity2D material_;
  WeightedPoints2D domain_;
  AssemblyOptions options_;
  CoveringLists lists_;
  std::vector<std::vector<Index>> batch_lists_;  // evaluate_chunk's covering lists, reused across chunks
  typename MLS::Points batch_points_;            // and its points
  NodePairPattern pattern_;
  std::vector<Index> column_bounds_;
  int consistency_order_ = 0;
  WeightedPoints2D correction_boundary_;
  std::vector<double> correction_;  // xi, see consistency_corrections()
  struct KeptChunk {
    std::vector<double> values, gradients;
  };
  std::vector<KeptChunk> kept_chunks_;  // the correction pass's leading chunks, for the stiffness pass
  AssemblyReport report_;
};

}  // namespace efg
