#pragma once
/// @file
/// MLSApproximant<Basis, Weight>: moving-least-squares shape functions over a NodeCloud.
///
/// ~~~
///   Basis   a complete polynomial space, see efg/approx/basis.hpp (e.g. Monomial<2, 1>)
///   Weight  a weight function of r in [0, 1], see efg/approx/weight.hpp (e.g. CubicSpline)
/// ~~~
///
/// At a point x with covering nodes I, phi_I(x) = w_I(x) p_I^T A(x)^{-1} p(x), the seed's eq. 9,
/// with A = sum_I w_I p_I p_I^T (eq. 5). Derivatives are exact (eq. 10, including the derivatives
/// of A^{-1} and B), in the form gamma = A^{-1} p, A gamma_,i = p_,i - A_,i gamma, and so on.
///
/// Numerics: the basis is evaluated in local coordinates y = (x_I - x) / s, with s the largest
/// support radius among the covering nodes, so |y| <= 1 whatever the node spacing or coordinate
/// magnitude; the moment matrix is then Jacobi-equilibrated before its Cholesky factorisation.
/// A point covered by fewer nodes than the basis has terms, or by a degenerate set of nodes
/// (reciprocal condition number of the equilibrated matrix below MLSOptions::min_rcond), raises
/// efg::Error that names the point, the node count and the condition: never a silent NaN.
///
/// Batch kernel: evaluate_batch runs orders 0 and 1 four points at a time, one per SIMD lane
/// (detail::Lanes, efg/approx/mls_lanes.hpp; AVX2 chosen at run time on x86-64, never forced by
/// flags), with the scalar kernel's operations lane by lane, so the tables agree with evaluate()
/// to round-off (bit for bit in a build without FMA contraction). docs/approximation.md explains
/// the padding of shorter covering lists and the fallback to the scalar kernel on errors.
///
/// Cost: only the requested derivative order is computed. evaluate() with a caller-owned
/// MLSWorkspace and ShapeFunctions does not allocate once the buffers are warm; the approximant
/// is immutable, so one instance serves any number of threads, each with its own workspace.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "efg/approx/basis.hpp"
#include "efg/approx/mls_lanes.hpp"
#include "efg/approx/node_cloud.hpp"
#include "efg/approx/shape_functions.hpp"
#include "efg/approx/weight.hpp"
#include "efg/assembly/parallel.hpp"
#include "efg/config.hpp"
#include "efg/error.hpp"

// Inline every call inside the per-neighbour loops (weight function, basis), which GCC otherwise
// leaves out-of-line once a translation unit has instantiated many kernels.
#if defined(__GNUC__) || defined(__clang__)
#define EFG_MLS_FLATTEN __attribute__((flatten))
#else
#define EFG_MLS_FLATTEN
#endif

// The batch kernel's AVX2 variant (x86-64 with GCC or Clang; define EFG_MLS_NO_AVX2 to leave it
// out): compiled by a target attribute and chosen at run time, never by the consumer's flags.
#if !defined(EFG_MLS_AVX2)
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(EFG_MLS_NO_AVX2)
#define EFG_MLS_AVX2 1
#else
#define EFG_MLS_AVX2 0
#endif
#endif

namespace efg {

/// How MLSApproximant obtains the reciprocal condition number it guards with min_rcond.
enum class RcondMethod {
  /// 1 / (|S|_1 |S^{-1}|_1) with S^{-1} formed column by column (basis_size solves).
  exact,
  /// The same quantity with |S^{-1}|_1 estimated from two solves (LINPACK's +-1 right-hand
  /// side, then one Hager step). The estimate bounds |S^{-1}|_1 from below, so the reported
  /// rcond is never below the exact one and may exceed it (by a small factor in practice; for
  /// adversarial matrices by more): a cover slightly worse than min_rcond can pass. Singular
  /// and collinear covers are still rejected by the pivots.
  estimate
};

/// Numerical guards of MLSApproximant.
struct MLSOptions {
  /// Smallest accepted estimate of the reciprocal condition number of the equilibrated moment
  /// matrix. Below it the nodes around the point are degenerate (too few, collinear, ...).
  double min_rcond = 1e-12;
  /// How the rcond compared with min_rcond is obtained (exact by default).
  RcondMethod rcond = RcondMethod::exact;
};

/// Scratch space for one thread of evaluation.
template <int Dim, int BasisSize>
struct MLSWorkspace {
  using BasisVector = Eigen::Matrix<double, BasisSize, 1>;
  std::vector<Index> nodes;
  CoverQueryBuffer cover;
  std::vector<BasisVector> p;     // p(y_I) per covering node
  std::vector<double> weights;    // per node: w, dw/dx_i, d2w/dx_i dx_j (packed)
  std::vector<double> dots;       // per node: p_I . gamma, p_I . gamma_,i
};

namespace detail {
template <class T, class = void>
struct is_basis : std::false_type {};
template <class T>
struct is_basis<T, std::void_t<decltype(T::dim), decltype(T::size), decltype(T::order),
                               decltype(T::linear_term(0)), decltype(T::quadratic_term(0, 0))>> : std::true_type {};
template <class T, class = void>
struct has_exponents : std::false_type {};
template <class T>
struct has_exponents<T, std::void_t<decltype(T::exponents()[0][0])>> : std::true_type {};
template <class T, class = void>
struct has_singular_factor : std::false_type {};
template <class T>
struct has_singular_factor<T, std::void_t<decltype(std::declval<const T&>().singular_factor(0.0)),
                                          decltype(std::declval<const T&>().regular_part(0.0))>> : std::true_type {};
template <class T, class = void>
struct is_weight : std::false_type {};
template <class T>
struct is_weight<T, std::enable_if_t<std::is_same<decltype(std::declval<const T&>()(0.0)), WeightDerivatives>::value>>
    : std::true_type {};
}  // namespace detail

namespace detail {
#if EFG_MLS_AVX2
/// Off: evaluate_batch keeps the baseline two-double vectors even on an AVX2 CPU (to compare
/// the two, or to test the baseline path there). On by default.
inline std::atomic<bool> mls_batch_allow_wide{true};
/// @return true when evaluate_batch uses the AVX2 batch kernel: the CPU has AVX2 and
///         mls_batch_allow_wide is on.
inline bool mls_batch_wide() {
  static const bool cpu_has_avx2 = __builtin_cpu_supports("avx2");
  return cpu_has_avx2 && mls_batch_allow_wide.load(std::memory_order_relaxed);
}
#endif

// Calls f(std::integral_constant<int, I>{}) for I = 0, 1, ...: loops of a compile-time length
// fully unrolled, so that small accumulators live in registers.
template <class F, int... I>
inline void unroll(std::integer_sequence<int, I...>, F&& f) {
  (f(std::integral_constant<int, I>{}), ...);
}

// Row and column of the t-th entry of the lower triangle of an m x m matrix, column by column.
template <int M>
struct LowerTriangle {
  static constexpr int size = M * (M + 1) / 2;
  struct Entries {
    int row[size], col[size];
  };
  static constexpr Entries make() {
    Entries e{};
    int t = 0;
    for (int b = 0; b < M; ++b)
      for (int a = b; a < M; ++a) {
        e.row[t] = a;
        e.col[t] = b;
        ++t;
      }
    return e;
  }
  static constexpr Entries entries = make();
};
}  // namespace detail

/// MLS shape functions of a Basis and a WeightFunction over a NodeCloud (see the file comment
/// for the formulas, the numerics and the template requirements). Immutable: one instance
/// serves any number of threads, each with its own Workspace.
template <class Basis, class Weight = CubicSpline>
class MLSApproximant {
  static_assert(detail::is_basis<Basis>::value,
                "MLSApproximant: Basis must provide dim, size, order, eval(y, p), linear_term(i) and "
                "quadratic_term(i, j); see efg/approx/basis.hpp");
  static_assert(detail::is_weight<Weight>::value,
                "MLSApproximant: Weight must be callable as WeightDerivatives operator()(double r) const; "
                "see efg/approx/weight.hpp");
  static_assert(Basis::order >= 1, "MLSApproximant: the basis must contain at least the linear terms");

public:
  static constexpr int dim = Basis::dim;
  static constexpr int basis_size = Basis::size;
  static constexpr int hsize = hessian_size<dim>;
  using Point = Eigen::Matrix<double, dim, 1>;
  using Points = Eigen::Matrix<double, dim, Eigen::Dynamic>;
  using Cloud = NodeCloud<dim>;
  using Shape = ShapeFunctions<dim>;
  using Table = ShapeTable<dim>;
  using Workspace = MLSWorkspace<dim, basis_size>;
  using BasisType = Basis;
  using WeightType = Weight;

  /// @param cloud nodes and supports (make_node_cloud sizes them by eq. 14); not empty. The
  ///              supports must cover each evaluation point with at least basis_size nodes in
  ///              general position, which evaluate() checks point by point.
  /// @param weight the weight function, applied to the normalised distance (per axis for
  ///               rectangular supports).
  /// @param options min_rcond in [0, 1): 0 accepts any invertible moment matrix.
  /// @throws efg::Error for an empty cloud or min_rcond outside [0, 1).
  explicit MLSApproximant(Cloud cloud, Weight weight = Weight{}, MLSOptions options = {})
      : cloud_(std::move(cloud)), weight_(weight), options_(options) {
    EFG_REQUIRE(!cloud_.empty(), "MLSApproximant: the node cloud is empty; expected at least ", basis_size,
                " nodes");
    EFG_REQUIRE(options_.min_rcond >= 0 && options_.min_rcond < 1, "MLSApproximant: min_rcond = ",
                options_.min_rcond, ", expected 0 <= min_rcond < 1");
    EFG_REQUIRE(options_.rcond == RcondMethod::exact || options_.rcond == RcondMethod::estimate,
                "MLSApproximant: rcond method ", static_cast<int>(options_.rcond),
                ", expected RcondMethod::exact or RcondMethod::estimate");
  }

  /// @return the nodes, as given.
  const Cloud& cloud() const { return cloud_; }
  /// @return the weight function, as given.
  const Weight& weight() const { return weight_; }
  /// @return the guards, as given.
  const MLSOptions& options() const { return options_; }

  /// Shape functions (and derivatives up to `order`, 0..2) of the nodes covering x.
  /// @param x evaluation point, finite.
  /// @param order 0 values, 1 + gradients, 2 + Hessians; only what is asked is computed.
  /// @param[out] out the shape functions; reusing one across calls avoids allocation.
  /// @param ws the calling thread's scratch space.
  /// @throws efg::Error when x is covered by fewer than basis_size nodes or by a degenerate set
  ///         (rcond below MLSOptions::min_rcond), naming x, the node count and the condition.
  void evaluate(const Point& x, int order, Shape& out, Workspace& ws) const {
    check_point(x);
    cloud_.covering(x, ws.nodes, ws.cover);
    evaluate_nodes(x, ws.nodes, order, out, ws);
  }

  /// As evaluate(x, order, out, ws), allocating its own buffers (convenient, not for loops).
  /// @param x evaluation point, finite.
  /// @param order 0, 1 or 2.
  /// @return the shape functions of the nodes covering x.
  Shape evaluate(const Point& x, int order = 0) const {
    Shape out;
    Workspace ws;
    evaluate(x, order, out, ws);
    return out;
  }

  /// As evaluate(), with the covering nodes already known (the neighbour search excluded).
  /// Nodes whose supports do not cover x contribute zero and may be listed.
  /// @param x evaluation point, finite.
  /// @param nodes node indices, at least basis_size of them, each in [0, cloud().size()).
  /// @param order 0, 1 or 2.
  /// @param[out] out the shape functions, one entry per listed node, in the order given.
  /// @param ws the calling thread's scratch space.
  void evaluate_nodes(const Point& x, const std::vector<Index>& nodes, int order, Shape& out, Workspace& ws) const {
    EFG_REQUIRE(order >= 0 && order <= 2, "MLSApproximant: derivative order ", order, ", expected 0, 1 or 2");
    check_point(x);
    const Index n = static_cast<Index>(nodes.size());
    EFG_REQUIRE(n >= basis_size, "MLSApproximant: point ", format(x), " is covered by ", n,
                " node(s); the basis of ", basis_size, " terms needs at least ", basis_size,
                " (enlarge the supports, e.g. a larger dmax)");
    // One pass validates the indices and finds the local scale s, the largest support radius.
    double s = 0;
    for (const Index I : nodes) {
      EFG_REQUIRE(I >= 0 && I < cloud_.size(), "MLSApproximant: node index ", I, " out of range [0, ",
                  cloud_.size(), ")");
      s = std::max(s, cloud_.support_radius(I));
    }
    const bool circular = cloud_.shape() == SupportShape::circular;
    switch (order) {
      case 0: circular ? compute<0, true>(x, nodes, s, out, ws) : compute<0, false>(x, nodes, s, out, ws); break;
      case 1: circular ? compute<1, true>(x, nodes, s, out, ws) : compute<1, false>(x, nodes, s, out, ws); break;
      default: circular ? compute<2, true>(x, nodes, s, out, ws) : compute<2, false>(x, nodes, s, out, ws); break;
    }
  }

  /// u^h(x) = sum_I phi_I(x) u_I for nodal values u (one per node).
  /// @param x evaluation point, finite.
  /// @param u nodal parameters, exactly cloud().size() of them.
  /// @return the approximation at x (not u_I at a node: MLS does not interpolate).
  double approximate(const Point& x, const Eigen::Ref<const Eigen::VectorXd>& u) const {
    EFG_REQUIRE(u.size() == cloud_.size(), "MLSApproximant::approximate: ", u.size(),
                " nodal values for ", cloud_.size(), " nodes; expected one value per node");
    return evaluate(x, 0).interpolate(u);
  }

  /// Shape functions at many points (one column each), split over `threads` threads
  /// (1..1024, as AssemblyOptions::threads) in contiguous blocks. Orders 0 and 1 run the batch
  /// kernel, four points at a time in SIMD lanes (see the file comment); it performs the scalar
  /// kernel's operations lane by lane, so the table equals pointwise evaluate() to round-off
  /// (bit for bit unless the compiler contracts scalar and vector code differently) and does
  /// not depend on the thread count. Order 2 runs the scalar kernel point by point.
  /// @param points one column per point.
  /// @param order 0, 1 or 2.
  /// @param threads 1..1024 (else efg::Error).
  /// @return the table of all points, in column order.
  /// @throws efg::Error as evaluate() for the first point (in column order) it rejects.
  Table evaluate_batch(const Points& points, int order, int threads = 1) const {
    detail::require_threads(threads, "MLSApproximant::evaluate_batch");
    EFG_REQUIRE(order >= 0 && order <= 2, "MLSApproximant: derivative order ", order, ", expected 0, 1 or 2");
    return batch_table(points, nullptr, order, threads);
  }

  /// As evaluate_batch(points, order, threads) with the covering lists already known (the
  /// neighbour search excluded), as evaluate_nodes() is to evaluate().
  /// @param points one column per point.
  /// @param nodes one node list per point (nodes[p] for column p), each as evaluate_nodes()
  ///              takes it: at least basis_size valid indices; non-covering ones contribute zero.
  /// @param order 0, 1 or 2.
  /// @param threads 1..1024 (else efg::Error).
  /// @return the table of all points, in column order, entries in the order of each list.
  /// @throws efg::Error when nodes.size() != points.cols(), and as evaluate_nodes().
  Table evaluate_batch(const Points& points, const std::vector<std::vector<Index>>& nodes, int order,
                       int threads = 1) const {
    detail::require_threads(threads, "MLSApproximant::evaluate_batch");
    EFG_REQUIRE(order >= 0 && order <= 2, "MLSApproximant: derivative order ", order, ", expected 0, 1 or 2");
    EFG_REQUIRE(static_cast<Index>(nodes.size()) == points.cols(), "MLSApproximant::evaluate_batch: ", nodes.size(),
                " node lists for ", points.cols(), " points; expected one list per point");
    return batch_table(points, &nodes, order, threads);
  }

  /// 2-norm condition number of the (equilibrated) moment matrix at x, from its eigenvalues.
  /// For diagnostics: evaluate() reports the 1-norm value as ShapeFunctions::rcond().
  /// @param x evaluation point, finite.
  /// @return lambda_max / lambda_min, or infinity when the matrix is singular.
  double moment_condition(const Point& x) const {
    Workspace ws;
    check_point(x);
    cloud_.covering(x, ws.nodes, ws.cover);
    Matrix A = Matrix::Zero();
    const double s = local_scale(ws.nodes);
    for (Index I : ws.nodes) {
      BasisVector p;
      Basis::eval((Point(cloud_.position(I)) - x) / s, p);
      A.noalias() += weight_at<0>(x, I, 1.0 / s, nullptr) * p * p.transpose();
    }
    const BasisVector d = A.diagonal().cwiseMax(std::numeric_limits<double>::min()).cwiseSqrt().cwiseInverse();
    const Matrix scaled = d.asDiagonal() * A * d.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<Matrix> eigen(scaled, Eigen::EigenvaluesOnly);
    const auto& ev = eigen.eigenvalues();  // ascending
    return ev[0] > 0 ? ev[basis_size - 1] / ev[0] : std::numeric_limits<double>::infinity();
  }

private:
  using BasisVector = Eigen::Matrix<double, basis_size, 1>;
  using Matrix = Eigen::Matrix<double, basis_size, basis_size>;
  static constexpr int weight_stride = 1 + dim + hsize;

  static std::string format(const Point& x) {
    std::string s = "(";
    for (int d = 0; d < dim; ++d) s += detail::concat(d ? ", " : "", x[d]);
    return s + ")";
  }

  static void check_point(const Point& x) {
    EFG_REQUIRE(x.allFinite(), "MLSApproximant: evaluation point ", format(x), " is not finite");
  }

  double local_scale(const std::vector<Index>& nodes) const {
    double s = 0;
    for (Index I : nodes) s = std::max(s, cloud_.support_radius(I));
    return s;
  }

  // The per-axis factor of a rectangular support: the weight itself, or its regular part for a
  // weight with a separate singular factor (SingularWeight).
  WeightDerivatives rectangular_factor(double r) const {
    if constexpr (detail::has_singular_factor<Weight>::value)
      return weight_.regular_part(r);
    else
      return weight_(r);
  }

  // w_I(x) and its derivatives up to Order in the local coordinates x / s (inv_s = 1 / s),
  // written to out[0 .. weight_stride) (if non-null).
  template <int Order>
  double weight_at(const Point& x, Index I, double inv_s, double* out) const {
    const auto xi = cloud_.position(I);
    const Point h = cloud_.support_sizes().col(I) * inv_s;
    double buf[weight_stride];
    double* o = out ? out : buf;
    if (cloud_.shape() == SupportShape::circular) {
      const double d = h[0];
      const Point dx = (x - xi) * inv_s;
      const double rho = dx.norm();
      const double r = rho / d;
      const WeightDerivatives W = weight_(r);
      o[0] = W.w;
      if (Order >= 1) {
        // q = (dw/dr) / r, with its limit d2w/dr2 at the node itself.
        const double q = rho > 0 ? W.dw / r : W.d2w;
        const double inv_d2 = 1.0 / (d * d);
        for (int i = 0; i < dim; ++i) o[1 + i] = q * dx[i] * inv_d2;
        if (Order >= 2) {
          const double c = rho > 0 ? (W.d2w - q) / (rho * rho) : 0.0;
          for (int i = 0; i < dim; ++i)
            for (int j = i; j < dim; ++j)
              o[1 + dim + hessian_index(dim, i, j)] = (c * dx[i] * dx[j] + (i == j ? q : 0.0)) * inv_d2;
        }
      }
    } else {
      // Product of per-axis factors q(r_k), r_k = |x_k - x_Ik| / h_k (see rectangular_factor).
      WeightDerivatives W[dim];
      double sign[dim];
      for (int k = 0; k < dim; ++k) {
        const double dxk = (x[k] - xi[k]) * inv_s;
        W[k] = rectangular_factor(std::abs(dxk) / h[k]);
        sign[k] = (dxk < 0 ? -1.0 : 1.0) / h[k];
      }
      double w = 1;
      for (int k = 0; k < dim; ++k) w *= W[k].w;
      o[0] = w;
      if (Order >= 1) {
        for (int i = 0; i < dim; ++i) {
          double g = W[i].dw * sign[i];
          for (int k = 0; k < dim; ++k)
            if (k != i) g *= W[k].w;
          o[1 + i] = g;
        }
        if (Order >= 2) {
          for (int i = 0; i < dim; ++i)
            for (int j = i; j < dim; ++j) {
              double v = i == j ? W[i].d2w * sign[i] * sign[i] : W[i].dw * sign[i] * W[j].dw * sign[j];
              for (int k = 0; k < dim; ++k)
                if (k != i && k != j) v *= W[k].w;
              o[1 + dim + hessian_index(dim, i, j)] = v;
            }
        }
      }
      if constexpr (detail::has_singular_factor<Weight>::value) {
        // w = Q(x) g(t), t = sum_k (dx_k / h_k)^2: product rule with dt/dx_i = 2 dx_i / h_i^2.
        if (o[0] == 0.0) return 0.0;
        double t = 0, dt[dim];
        for (int k = 0; k < dim; ++k) {
          const double dxk = (x[k] - xi[k]) * inv_s;
          t += dxk * dxk / (h[k] * h[k]);
          dt[k] = 2.0 * dxk / (h[k] * h[k]);
        }
        const WeightDerivatives G = weight_.singular_factor(t);
        double Q[weight_stride];
        std::copy(o, o + weight_stride, Q);
        o[0] = Q[0] * G.w;
        if (Order >= 1) {
          for (int i = 0; i < dim; ++i) o[1 + i] = Q[1 + i] * G.w + Q[0] * G.dw * dt[i];
          if (Order >= 2) {
            for (int i = 0; i < dim; ++i)
              for (int j = i; j < dim; ++j) {
                const int hij = 1 + dim + hessian_index(dim, i, j);
                const double g_ij = G.d2w * dt[i] * dt[j] + (i == j ? G.dw * 2.0 / (h[i] * h[i]) : 0.0);
                o[hij] = Q[hij] * G.w + Q[1 + i] * G.dw * dt[j] + Q[1 + j] * G.dw * dt[i] + Q[0] * g_ij;
              }
          }
        }
      }
    }
    return o[0];
  }

  // w_I(x) and its x-derivatives up to Order for a circular support of radius d, with
  // dx = x - x_I; as weight_at() but with one division instead of three.
  template <int Order>
  double circular_weight(const Point& dx, double d, double* o) const {
    const double rho2 = dx.squaredNorm();
    const double rho = std::sqrt(rho2);
    if (Order == 0) {
      o[0] = weight_(rho / d).w;
      return o[0];
    }
    const double rd = rho * d;
    if (!(rd >= std::numeric_limits<double>::min())) {
      // At the node itself (or so close that rho * d underflows): the limits of the formulas below.
      const WeightDerivatives W = weight_(rho / d);
      const double inv_d2 = 1.0 / (d * d);
      const double q = rho > 0 ? W.dw / (rho / d) : W.d2w;
      o[0] = W.w;
      for (int i = 0; i < dim; ++i) o[1 + i] = q * dx[i] * inv_d2;
      if (Order >= 2)
        for (int i = 0; i < dim; ++i)
          for (int j = i; j < dim; ++j) o[1 + dim + hessian_index(dim, i, j)] = i == j ? q * inv_d2 : 0.0;
      return o[0];
    }
    // r = rho / d; dw/dx_i = w'(r) dx_i / (rho d); d2w/dx_i dx_j = c dx_i dx_j + delta_ij w'(r) / (rho d)
    // with c = (w''(r) - w'(r) / r) / (rho d)^2.
    const double inv_rd = 1.0 / rd;
    const WeightDerivatives W = weight_(rho2 * inv_rd);
    const double g = W.dw * inv_rd;
    o[0] = W.w;
    for (int i = 0; i < dim; ++i) o[1 + i] = g * dx[i];
    if (Order >= 2) {
      const double c = (W.d2w - g * d * d) * inv_rd * inv_rd;
      for (int i = 0; i < dim; ++i)
        for (int j = i; j < dim; ++j)
          o[1 + dim + hessian_index(dim, i, j)] = c * dx[i] * dx[j] + (i == j ? g : 0.0);
    }
    return o[0];
  }

  template <class T>
  static void grow(std::vector<T>& v, std::size_t size) {
    if (v.size() < size) v.resize(size);
  }

  using Factor = detail::EquilibratedLdlt<basis_size, double>;

  // A^{-1} rhs with the factor (solves, not products with an explicit inverse, which lose digits
  // when S is ill-conditioned: measured on singular-weight Hessians, 5e-9 instead of 2e-10).
  static BasisVector solve(const Factor& F, const BasisVector& rhs) {
    double r[basis_size], u[basis_size];
    for (int i = 0; i < basis_size; ++i) r[i] = rhs[i];
    F.solve(r, u);
    return Eigen::Map<const BasisVector>(u);
  }

  // a . b summed in index order, the same order as the batch kernel's lanes.
  template <class T>
  static T dot(const T* a, const T* b) {
    T sum = a[0] * b[0];
    for (int i = 1; i < basis_size; ++i) sum += a[i] * b[i];
    return sum;
  }

  // Per covering node: the weight and its derivatives in the local coordinates x / s
  // (ws.weights), p_I = p((x_I - x) / s) (ws.p), and A += w_I p_I p_I^T (lower triangle). Zero
  // weights add exact zeros. Local coordinates keep every intermediate near 1 whatever the
  // cloud's scale (derivatives in x would form 1 / (rho d), which overflows below ~1e-154).
  template <int Order, bool Circular>
  EFG_MLS_FLATTEN void accumulate_moments(const Point& x, const std::vector<Index>& nodes, double inv_s, Workspace& ws,
                                          double (&A)[basis_size][basis_size]) const {
    const double* positions = cloud_.positions().data();
    const double* sizes = cloud_.support_sizes().data();
    const std::size_t un = nodes.size();
    // A local, fully unrolled accumulator that nothing can alias stays in registers.
    using Triangle = detail::LowerTriangle<basis_size>;
    double acc[Triangle::size] = {};
    for (std::size_t k = 0; k < un; ++k) {
      const Index I = nodes[k];
      Point y;  // (x - x_I) / s
      for (int d = 0; d < dim; ++d) y[d] = (x[d] - positions[I * dim + d]) * inv_s;
      double* wk = &ws.weights[k * weight_stride];
      const double w =
          Circular ? circular_weight<Order>(y, sizes[I * dim] * inv_s, wk) : weight_at<Order>(x, I, inv_s, wk);
      BasisVector& p = ws.p[k];
      Basis::eval(-y, p);
      double wp[basis_size];
      for (int b = 0; b < basis_size; ++b) wp[b] = w * p[b];
      detail::unroll(std::make_integer_sequence<int, Triangle::size>{}, [&](auto t) {
        constexpr int a = Triangle::entries.row[decltype(t)::value], b = Triangle::entries.col[decltype(t)::value];
        acc[t] += wp[b] * p[a];
      });
    }
    for (int t = 0; t < Triangle::size; ++t) A[Triangle::entries.row[t]][Triangle::entries.col[t]] = acc[t];
  }

  // ---- Batch kernel: batch_lanes points at once, one per lane -------------------------------
  // Every lane performs the scalar kernel's operations in the same order (compute<Order,
  // Circular> with T = Lanes instead of double). Lanes run the longest covering list of the
  // group; a lane past the end of its own list sees a padding node at distance 2 s with support
  // s, whose weight is exactly 0, so its sums gain exact zeros and its results are unchanged.
  static constexpr int batch_lanes = 4;
  using BaselineLane = detail::Lanes<batch_lanes>;  // two vectors of two doubles
#if EFG_MLS_AVX2
  using WideLane = detail::Lanes<batch_lanes, detail::WideChunks>;  // one vector of four doubles
#endif

  template <class Lane>
  struct LaneWorkspace {
    std::vector<Index> nodes[batch_lanes];  // covering lists (when searched here)
    CoverQueryBuffer cover;
    std::vector<Lane> p;           // per node slot: p(y_I), basis_size lanes
    std::vector<Lane> weights;     // per node slot: w, dw/dy_i
    std::vector<Lane> dots;        // per node slot: p_I . gamma
    std::vector<double> results;   // per node slot: phi, dphi/dx_i, batch_lanes doubles each
  };

  // p(y) in every lane: the exponent table of a Monomial basis, else Basis::eval lane by lane.
  template <class Lane>
  static void basis_lanes(const Lane (&y)[dim], Lane* p) {
    if constexpr (detail::has_exponents<Basis>::value) {
      Lane powers[dim][Basis::order + 1];
      for (int d = 0; d < dim; ++d) {
        powers[d][0] = Lane::fill(1.0);
        for (int e = 1; e <= Basis::order; ++e) powers[d][e] = powers[d][e - 1] * y[d];
      }
      for (int k = 0; k < basis_size; ++k) {
        Lane term = powers[0][Basis::exponents()[k][0]];
        for (int d = 1; d < dim; ++d) term = term * powers[d][Basis::exponents()[k][d]];
        p[k] = term;
      }
    } else {
      double values[basis_size][batch_lanes];
      for (int l = 0; l < batch_lanes; ++l) {
        Point yl;
        for (int d = 0; d < dim; ++d) yl[d] = y[d][l];
        BasisVector pl;
        Basis::eval(yl, pl);
        for (int k = 0; k < basis_size; ++k) values[k][l] = pl[k];
      }
      for (int k = 0; k < basis_size; ++k) p[k] = Lane::load(values[k]);
    }
  }

  // As circular_weight<Order> (Order 0 or 1) in every lane; a lane at a node itself (rho d
  // underflows) takes the scalar limit formulas.
  template <int Order, class Lane>
  Lane circular_weight_lanes(const Lane (&y)[dim], const Lane& d, Lane* o) const {
    Lane rho2 = y[0] * y[0];
    for (int i = 1; i < dim; ++i) rho2 += y[i] * y[i];
    const Lane rho = detail::lane_sqrt(rho2);
    Lane w, dw;
    if (Order == 0) {
      detail::weight_lanes(weight_, rho / d, w, dw);
      o[0] = w;
      return w;
    }
    const Lane rd = rho * d;
    const typename Lane::Mask regular = detail::lane_greater_equal(rd, Lane::fill(std::numeric_limits<double>::min()));
    const Lane inv_rd = 1.0 / detail::lane_select(regular, rd, Lane::fill(1.0));  // never divides by 0
    detail::weight_lanes(weight_, rho2 * inv_rd, w, dw);
    const Lane g = dw * inv_rd;
    o[0] = w;
    for (int i = 0; i < dim; ++i) o[1 + i] = g * y[i];
    if (!detail::lane_all(regular))
      for (int l = 0; l < batch_lanes; ++l) {
        if (regular.holds(l)) continue;
        Point yl;
        for (int i = 0; i < dim; ++i) yl[i] = y[i][l];
        double buf[weight_stride];
        circular_weight<Order>(yl, d[l], buf);
        for (int c = 0; c <= dim; ++c) o[c].set(l, buf[c]);
      }
    return o[0];
  }

  // The shape functions of batch_lanes points at once, appended to `table` for the first
  // `active` lanes (the others repeat a point and are discarded). Returns false, leaving the
  // table as it was, whenever some lane would make the scalar kernel raise an error (too few or
  // invalid nodes, a degenerate cover, overflowing derivatives): the caller then reruns those
  // points with the scalar kernel, which raises exactly its usual error.
  template <int Order, bool Circular, class Lane>
  EFG_MLS_FLATTEN bool compute_lanes(const Point (&x)[batch_lanes], const std::vector<Index>* const (&nodes)[batch_lanes],
                                     int active, Table& table, LaneWorkspace<Lane>& ws) const {
    static_assert(Order <= 1, "compute_lanes: values and gradients only");
    constexpr int slot = 1 + dim;  // weights and results per node slot
    std::size_t n[batch_lanes], n_max = 0;
    double inv_s_lane[batch_lanes];
    for (int l = 0; l < batch_lanes; ++l) {
      n[l] = nodes[l]->size();
      if (n[l] < static_cast<std::size_t>(basis_size)) return false;
      double s = 0;
      for (const Index I : *nodes[l]) {
        if (I < 0 || I >= cloud_.size()) return false;
        s = std::max(s, cloud_.support_radius(I));
      }
      inv_s_lane[l] = 1.0 / s;
      n_max = std::max(n_max, n[l]);
    }
    const Lane inv_s = Lane::load(inv_s_lane);
    grow(ws.p, n_max * basis_size);
    grow(ws.weights, n_max * slot);
    grow(ws.dots, n_max);
    grow(ws.results, n_max * slot * batch_lanes);

    const double* positions = cloud_.positions().data();
    const double* sizes = cloud_.support_sizes().data();
    using Triangle = detail::LowerTriangle<basis_size>;
    Lane acc[Triangle::size];
    for (Lane& a : acc) a = Lane::fill(0.0);
    for (std::size_t k = 0; k < n_max; ++k) {
      double y_lane[dim][batch_lanes], d_lane[batch_lanes], w_lane[slot][batch_lanes];
      detail::unroll(std::make_integer_sequence<int, batch_lanes>{}, [&](auto lane) {
        constexpr int l = decltype(lane)::value;
        const bool padding = k >= n[l];
        const Index I = padding ? 0 : (*nodes[l])[k];
        for (int d = 0; d < dim; ++d)
          y_lane[d][l] = padding ? (d == 0 ? 2.0 : 0.0) : (x[l][d] - positions[I * dim + d]) * inv_s_lane[l];
        d_lane[l] = padding ? 1.0 : sizes[I * dim] * inv_s_lane[l];
        if (!Circular) {
          double buf[weight_stride] = {};
          if (!padding) weight_at<Order>(x[l], I, inv_s_lane[l], buf);
          for (int c = 0; c < slot; ++c) w_lane[c][l] = buf[c];
        }
      });
      Lane y[dim], minus_y[dim];
      for (int d = 0; d < dim; ++d) {
        y[d] = Lane::gather(y_lane[d]);
        minus_y[d] = -y[d];
      }
      Lane* wk = &ws.weights[k * slot];
      if constexpr (Circular) {
        circular_weight_lanes<Order>(y, Lane::gather(d_lane), wk);
      } else {
        for (int c = 0; c < slot; ++c) wk[c] = Lane::gather(w_lane[c]);
      }
      basis_lanes(minus_y, &ws.p[k * basis_size]);
    }
    // The moment sums in a loop of their own: each node's weight above is a chain of a square
    // root, a division and the spline, and with the sums in the same loop too few nodes fitted
    // in the out-of-order window to overlap those chains (split: the kernel 10 % faster for the
    // linear basis, 25 % for the quadratic one; measured).
    for (std::size_t k = 0; k < n_max; ++k) {
      const Lane& w = ws.weights[k * slot];
      const Lane* p = &ws.p[k * basis_size];
      Lane wp[basis_size];
      for (int b = 0; b < basis_size; ++b) wp[b] = w * p[b];
      detail::unroll(std::make_integer_sequence<int, Triangle::size>{}, [&](auto t) {
        constexpr int a = Triangle::entries.row[decltype(t)::value], b = Triangle::entries.col[decltype(t)::value];
        acc[t] += wp[b] * p[a];
      });
    }
    Lane A[basis_size][basis_size];
    for (int t = 0; t < Triangle::size; ++t) A[Triangle::entries.row[t]][Triangle::entries.col[t]] = acc[t];

    detail::EquilibratedLdlt<basis_size, Lane> F;
    if (!F.factor(A)) return false;
    const Lane pivot_ratio = F.min_pivot / F.max_pivot;
    if (!detail::lane_all(detail::lane_greater_equal(pivot_ratio, Lane::fill(options_.min_rcond))) ||
        !detail::lane_all(detail::lane_greater(pivot_ratio, Lane::fill(0.0))))
      return false;
    Lane e0[basis_size], column0[basis_size];
    for (int i = 0; i < basis_size; ++i) e0[i] = Lane::fill(i == 0 ? 1.0 : 0.0);
    F.solve_equilibrated(e0, column0);
    const Lane rcond = options_.rcond == RcondMethod::exact ? F.exact_rcond(A, column0) : F.estimated_rcond(A);
    if (!detail::lane_all(detail::lane_greater_equal(rcond, Lane::fill(options_.min_rcond)))) return false;
    Lane gamma[basis_size];
    for (int i = 0; i < basis_size; ++i) gamma[i] = F.D[i] * column0[i] * F.D[0];

    // phi_I = w_I p_I . gamma and the right-hand sides of A gamma_,i = p_,i - A_,i gamma, as
    // in compute().
    Lane rhs[dim][basis_size];
    for (int i = 0; i < dim; ++i)
      for (int b = 0; b < basis_size; ++b) rhs[i][b] = Lane::fill(b == Basis::linear_term(i) ? 1.0 : 0.0);
    double* results = ws.results.data();
    for (std::size_t k = 0; k < n_max; ++k) {
      const Lane* wk = &ws.weights[k * slot];
      const Lane* p = &ws.p[k * basis_size];
      const Lane gp = dot(p, gamma);
      ws.dots[k] = gp;
      (wk[0] * gp).store(&results[k * slot * batch_lanes]);
      if (Order >= 1)
        for (int i = 0; i < dim; ++i) {
          const Lane c = wk[1 + i] * gp;
          for (int b = 0; b < basis_size; ++b) rhs[i][b] -= c * p[b];
        }
    }
    if (Order >= 1) {
      Lane gamma_d[dim][basis_size];
      for (int i = 0; i < dim; ++i) F.solve(rhs[i], gamma_d[i]);
      for (std::size_t k = 0; k < n_max; ++k) {
        const Lane* wk = &ws.weights[k * slot];
        const Lane* p = &ws.p[k * basis_size];
        for (int i = 0; i < dim; ++i) {
          const Lane grad = wk[1 + i] * ws.dots[k] + wk[0] * dot(p, gamma_d[i]);
          (grad * inv_s).store(&results[(k * slot + 1 + i) * batch_lanes]);
        }
      }
    }
    return append_lanes(nodes, n, active, Order, rcond, table, ws);
  }

  // Appends the first `active` lanes' results to the table, or leaves it unchanged and returns
  // false when a gradient is not finite (the scalar kernel's overflow error).
  template <class Lane>
  bool append_lanes(const std::vector<Index>* const (&nodes)[batch_lanes], const std::size_t (&n)[batch_lanes],
                    int active, int order, const Lane& rcond, Table& table, const LaneWorkspace<Lane>& ws) const {
    constexpr int slot = 1 + dim;
    const double* results = ws.results.data();
    for (int l = 0; l < active && order >= 1; ++l)
      for (std::size_t k = 0; k < n[l]; ++k)
        for (int i = 0; i < dim; ++i)
          if (!std::isfinite(results[(k * slot + 1 + i) * batch_lanes + l])) return false;
    // One resize per buffer per group and plain stores, instead of an insert and two resizes
    // per point (not timed alone: measured together with the huge pages, docs/benchmarks.md).
    std::size_t total = 0;
    for (int l = 0; l < active; ++l) total += n[l];
    const std::size_t first = table.nodes.size();
    table.nodes.resize(first + total);
    table.values.resize(first + total);
    if (order >= 1) table.gradients.resize((first + total) * dim);
    Index* node_out = table.nodes.data() + first;
    double* value_out = table.values.data() + first;
    double* gradient_out = order >= 1 ? table.gradients.data() + first * dim : nullptr;
    std::size_t end = first;
    for (int l = 0; l < active; ++l) {
      const Index* list = nodes[l]->data();
      for (std::size_t k = 0; k < n[l]; ++k) {
        node_out[k] = list[k];
        value_out[k] = results[k * slot * batch_lanes + l];
      }
      if (order >= 1) {
        for (std::size_t k = 0; k < n[l]; ++k)
          for (int i = 0; i < dim; ++i) gradient_out[k * dim + i] = results[(k * slot + 1 + i) * batch_lanes + l];
        gradient_out += n[l] * dim;
      }
      node_out += n[l];
      value_out += n[l];
      end += n[l];
      table.rconds.push_back(rcond[l]);
      table.offsets.push_back(static_cast<Index>(end));
    }
    return true;
  }

  // Points first .. first + active - 1 (active <= batch_lanes) through the batch kernel, with
  // the given covering lists or (lists == nullptr) the cloud's. False: see compute_lanes.
  template <class Lane>
  bool batch_group(const Points& points, const std::vector<std::vector<Index>>* lists, Index first, int active,
                   int order, Table& table, LaneWorkspace<Lane>& ws) const {
    Point x[batch_lanes];
    const std::vector<Index>* nodes[batch_lanes];
    for (int l = 0; l < batch_lanes; ++l) {
      if (l >= active) {  // repeat the last point; its results are discarded
        x[l] = x[active - 1];
        nodes[l] = nodes[active - 1];
        continue;
      }
      x[l] = points.col(first + l);
      if (!x[l].allFinite()) return false;
      if (lists) {
        nodes[l] = &(*lists)[static_cast<std::size_t>(first + l)];
      } else {
        cloud_.covering(x[l], ws.nodes[l], ws.cover);
        nodes[l] = &ws.nodes[l];
      }
    }
    const bool circular = cloud_.shape() == SupportShape::circular;
#if EFG_MLS_AVX2
    if constexpr (std::is_same<Lane, WideLane>::value) {
      if (order == 0)
        return circular ? compute_lanes_avx2<0, true>(x, nodes, active, table, ws)
                        : compute_lanes_avx2<0, false>(x, nodes, active, table, ws);
      return circular ? compute_lanes_avx2<1, true>(x, nodes, active, table, ws)
                      : compute_lanes_avx2<1, false>(x, nodes, active, table, ws);
    }
#endif
    if (order == 0)
      return circular ? compute_lanes<0, true>(x, nodes, active, table, ws)
                      : compute_lanes<0, false>(x, nodes, active, table, ws);
    return circular ? compute_lanes<1, true>(x, nodes, active, table, ws)
                    : compute_lanes<1, false>(x, nodes, active, table, ws);
  }

#if EFG_MLS_AVX2
  // compute_lanes on four-double vectors, compiled for AVX2 (everything inlined into it) and
  // called only when the CPU has AVX2: consumers' flags stay as they are. Not FMA: contracting
  // a * b + c would round differently from the scalar kernel.
  template <int Order, bool Circular>
  __attribute__((target("avx2"), flatten)) bool compute_lanes_avx2(const Point (&x)[batch_lanes],
                                                                    const std::vector<Index>* const (&nodes)[batch_lanes],
                                                                    int active, Table& table,
                                                                    LaneWorkspace<WideLane>& ws) const {
    return compute_lanes<Order, Circular, WideLane>(x, nodes, active, table, ws);
  }
#endif

  // Capacity for a block of `count` points (growing the table by doubling copies it and
  // touches fresh pages each time: as much time as the linear kernel itself, measured): the
  // exact entry count when the lists are given, else the first group's mean plus a quarter.
  // Huge pages only for the exact count: with given lists they made the whole batch 1.3-1.5x
  // faster, with the covering search they made the quadratic case 0-35 % slower and noisier
  // (measured; why was not measured: perhaps the kd-tree sharing the caches with the clearing
  // of whole 2 MB pages).
  static void reserve_like_first_group(Table& part, Index count,
                                       const std::vector<std::vector<Index>>* lists, Index first) {
    std::size_t entries = 0;
    if (lists) {
      for (Index p = first; p < first + count; ++p) entries += (*lists)[static_cast<std::size_t>(p)].size();
    } else {
      const double mean = static_cast<double>(part.nodes.size()) / static_cast<double>(part.point_count());
      entries = static_cast<std::size_t>(1.25 * mean * static_cast<double>(count)) + 64;
    }
    part.reserve(entries, static_cast<std::size_t>(count), lists != nullptr);
  }

  // evaluate_batch with optional covering lists: blocks over threads; within a block, groups of
  // batch_lanes points through the batch kernel (orders 0 and 1), any group it declines and
  // order 2 through the scalar kernel.
  Table batch_table(const Points& points, const std::vector<std::vector<Index>>* lists, int order, int threads) const {
    const Index count = points.cols();
    const Index blocks = std::max<Index>(1, std::min<Index>(threads, count));
    std::vector<Table> parts(static_cast<std::size_t>(blocks));
    detail::parallel_blocks(count, static_cast<int>(blocks), [&](Index first, Index last, Index b) {
      Table& part = parts[static_cast<std::size_t>(b)];
      part.order = order;
      Shape shape;
      Workspace ws;
      const auto scalar = [&](Index p) {
        if (lists)
          evaluate_nodes(points.col(p), (*lists)[static_cast<std::size_t>(p)], order, shape, ws);
        else
          evaluate(points.col(p), order, shape, ws);
        part.append(shape);
      };
      const auto groups = [&](auto&& lanes) {
        for (Index p = first; p < last; p += batch_lanes) {
          const int active = static_cast<int>(std::min<Index>(batch_lanes, last - p));
          if (order == 2 || !batch_group(points, lists, p, active, order, part, lanes))
            for (Index q = p; q < p + active; ++q) scalar(q);
          if (p == first) reserve_like_first_group(part, last - first, lists, first);
        }
      };
#if EFG_MLS_AVX2
      if (detail::mls_batch_wide()) {
        LaneWorkspace<WideLane> lanes;
        groups(lanes);
        return;
      }
#endif
      LaneWorkspace<BaselineLane> lanes;
      groups(lanes);
    });
    if (parts.size() == 1) return std::move(parts[0]);
    Table table;  // the blocks concatenated into buffers of the final size (no regrowth)
    table.order = order;
    std::size_t entries = 0, point_count = 0;
    for (const Table& part : parts) {
      entries += part.nodes.size();
      point_count += part.rconds.size();
    }
    table.reserve(entries, point_count);
    for (const Table& part : parts) table.append(part);
    return table;
  }

  template <int Order, bool Circular>
  void compute(const Point& x, const std::vector<Index>& nodes, double s, Shape& out, Workspace& ws) const {
    const Index n = static_cast<Index>(nodes.size());
    const auto un = static_cast<std::size_t>(n);
    grow(ws.p, un);
    grow(ws.weights, un * weight_stride);
    grow(ws.dots, un * (1 + dim));
    const double inv_s = 1.0 / s;

    double A[basis_size][basis_size] = {};
    accumulate_moments<Order, Circular>(x, nodes, inv_s, ws, A);
    // Jacobi equilibration, then L D L^T of the unit-diagonal matrix S = D A D.
    Factor F;
    if (!F.factor(A)) singular(x, n, 0.0);
    // The ratio of the extreme pivots bounds the reciprocal condition number from above, so a
    // small ratio rejects at once; otherwise the 1-norm value 1 / (|S|_1 |S^{-1}|_1) is computed
    // (RcondMethod::exact, from S^{-1}) or estimated, because the pivot ratio can overestimate
    // it by orders of magnitude.
    const double pivot_ratio = F.min_pivot / F.max_pivot;
    if (!(pivot_ratio >= options_.min_rcond) || !(pivot_ratio > 0)) singular(x, n, pivot_ratio);
    double e0[basis_size] = {1.0}, column0[basis_size];
    F.solve_equilibrated(e0, column0);
    const double rcond = options_.rcond == RcondMethod::exact ? F.exact_rcond(A, column0) : F.estimated_rcond(A);
    if (!(rcond >= options_.min_rcond)) singular(x, n, rcond);

    // gamma = A^{-1} p(x), where p(x) = p(0) = e_0 in local coordinates: D S^{-1} e_0 D_0.
    BasisVector gamma;
    for (int i = 0; i < basis_size; ++i) gamma[i] = F.D[i] * column0[i] * F.D[0];

    out.mutable_nodes().assign(nodes.begin(), nodes.end());
    out.resize(n, Order);
    out.set_rcond(rcond);
    double* phi = out.value_data();

    // phi_I = w_I p_I . gamma; with it the right-hand sides of
    // A gamma_,i = p_,i - A_,i gamma, where A_,i gamma = sum dw_I/dy_i (p_I . gamma) p_I.
    // Derivatives are taken in y = x / s and scaled to x at the end.
    BasisVector rhs[dim];
    for (int i = 0; i < dim; ++i) {
      rhs[i].setZero();
      rhs[i][Basis::linear_term(i)] = 1.0;
    }
    for (std::size_t k = 0; k < un; ++k) {
      const double* wk = &ws.weights[k * weight_stride];
      const BasisVector& p = ws.p[k];
      const double gp = dot(p.data(), gamma.data());
      ws.dots[k * (1 + dim)] = gp;
      phi[k] = wk[0] * gp;
      if (Order >= 1)
        for (int i = 0; i < dim; ++i) rhs[i].noalias() -= (wk[1 + i] * gp) * p;
    }
    if (Order == 0) return;

    BasisVector gamma_d[dim];
    for (int i = 0; i < dim; ++i) gamma_d[i] = solve(F, rhs[i]);
    // Gradients; with them the right-hand sides of
    // A gamma_,ij = p_,ij - A_,ij gamma - A_,i gamma_,j - A_,j gamma_,i.
    BasisVector rhs2[hsize];
    if (Order >= 2)
      for (int i = 0; i < dim; ++i)
        for (int j = i; j < dim; ++j) {
          BasisVector& r = rhs2[hessian_index(dim, i, j)];
          r.setZero();
          const int q = Basis::quadratic_term(i, j);
          if (q >= 0) r[q] = i == j ? 2.0 : 1.0;
        }
    double* grad = out.gradient_data();
    for (std::size_t k = 0; k < un; ++k) {
      const double* wk = &ws.weights[k * weight_stride];
      double* dk = &ws.dots[k * (1 + dim)];
      const BasisVector& p = ws.p[k];
      for (int i = 0; i < dim; ++i) {
        dk[1 + i] = dot(p.data(), gamma_d[i].data());
        grad[k * dim + i] = wk[1 + i] * dk[0] + wk[0] * dk[1 + i];
      }
      if (Order >= 2)
        for (int i = 0; i < dim; ++i)
          for (int j = i; j < dim; ++j) {
            const int h = hessian_index(dim, i, j);
            const double c = wk[1 + dim + h] * dk[0] + wk[1 + i] * dk[1 + j] + wk[1 + j] * dk[1 + i];
            rhs2[h].noalias() -= c * p;
          }
    }
    if (Order == 1) {
      scale_derivatives(x, out, inv_s, 1);
      return;
    }

    BasisVector gamma_dd[hsize];
    for (int h = 0; h < hsize; ++h) gamma_dd[h] = solve(F, rhs2[h]);
    double* hess = out.hessian_data();
    for (std::size_t k = 0; k < un; ++k) {
      const double* wk = &ws.weights[k * weight_stride];
      const double* dk = &ws.dots[k * (1 + dim)];
      const BasisVector& p = ws.p[k];
      for (int i = 0; i < dim; ++i)
        for (int j = i; j < dim; ++j) {
          const int h = hessian_index(dim, i, j);
          hess[k * hsize + h] = wk[1 + dim + h] * dk[0] + wk[1 + i] * dk[1 + j] + wk[1 + j] * dk[1 + i] +
                                wk[0] * dot(p.data(), gamma_dd[h].data());
        }
    }
    scale_derivatives(x, out, inv_s, 2);
  }

  // Derivatives in y = x / s to derivatives in x: gradients times 1 / s, Hessians times 1 / s^2.
  // A derivative that overflows (1 / s^2 beyond the double range) is an error, not an inf.
  static void scale_derivatives(const Point& x, Shape& out, double inv_s, int order) {
    const Index n = out.size();
    double* grad = out.gradient_data();
    for (Index e = 0; e < n * dim; ++e) grad[e] *= inv_s;
    if (order >= 2) {
      const double inv_s2 = inv_s * inv_s;
      double* hess = out.hessian_data();
      for (Index e = 0; e < n * hsize; ++e) hess[e] *= inv_s2;
    }
    const bool finite = std::all_of(grad, grad + n * dim, [](double v) { return std::isfinite(v); }) &&
                        (order < 2 || std::all_of(out.hessian_data(), out.hessian_data() + n * hsize,
                                                  [](double v) { return std::isfinite(v); }));
    EFG_REQUIRE(finite, "MLSApproximant: at point ", format(x), " the derivatives of order ", order,
                " overflow at the support scale ", 1 / inv_s, " (they scale as 1 / scale^", order,
                "); expected coordinates rescaled toward 1");
  }

  [[noreturn]] void singular(const Point& x, Index n, double rcond) const {
    detail::throw_error("MLSApproximant: the moment matrix at point ", format(x), " is singular or nearly so (",
                        n, " covering nodes, reciprocal condition number ", rcond, ", expected >= ",
                        options_.min_rcond, "); the nodes around it are too few or degenerate (e.g. collinear)");
  }

  Cloud cloud_;
  Weight weight_;
  MLSOptions options_;
};

}  // namespace efg
