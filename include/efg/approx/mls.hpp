#pragma once
// MLSApproximant<Basis, Weight>: moving-least-squares shape functions over a NodeCloud.
//
//   Basis   a complete polynomial space, see efg/approx/basis.hpp (e.g. Monomial<2, 1>)
//   Weight  a weight function of r in [0, 1], see efg/approx/weight.hpp (e.g. CubicSpline)
//
// At a point x with covering nodes I, phi_I(x) = w_I(x) p_I^T A(x)^{-1} p(x), the seed's eq. 9,
// with A = sum_I w_I p_I p_I^T (eq. 5). Derivatives are exact (eq. 10, including the derivatives
// of A^{-1} and B), in the form gamma = A^{-1} p, A gamma_,i = p_,i - A_,i gamma, and so on.
//
// Numerics: the basis is evaluated in local coordinates y = (x_I - x) / s, with s the largest
// support radius among the covering nodes, so |y| <= 1 whatever the node spacing or coordinate
// magnitude; the moment matrix is then Jacobi-equilibrated before its Cholesky factorisation.
// A point covered by fewer nodes than the basis has terms, or by a degenerate set of nodes
// (estimated reciprocal condition number below MLSOptions::min_rcond), raises efg::Error that
// names the point, the node count and the estimate: never a silent NaN.
//
// Cost: only the requested derivative order is computed. evaluate() with a caller-owned
// MLSWorkspace and ShapeFunctions does not allocate once the buffers are warm; the approximant
// is immutable, so one instance serves any number of threads, each with its own workspace.

#include <algorithm>
#include <cmath>
#include <exception>
#include <thread>
#include <type_traits>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SVD>

#include "efg/approx/basis.hpp"
#include "efg/approx/node_cloud.hpp"
#include "efg/approx/shape_functions.hpp"
#include "efg/approx/weight.hpp"
#include "efg/config.hpp"
#include "efg/error.hpp"

namespace efg {

struct MLSOptions {
  /// Smallest accepted estimate of the reciprocal condition number of the equilibrated moment
  /// matrix. Below it the nodes around the point are degenerate (too few, collinear, ...).
  double min_rcond = 1e-12;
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
struct is_weight : std::false_type {};
template <class T>
struct is_weight<T, std::enable_if_t<std::is_same<decltype(std::declval<const T&>()(0.0)), WeightDerivatives>::value>>
    : std::true_type {};
}  // namespace detail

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

  explicit MLSApproximant(Cloud cloud, Weight weight = Weight{}, MLSOptions options = {})
      : cloud_(std::move(cloud)), weight_(weight), options_(options) {
    EFG_REQUIRE(!cloud_.empty(), "MLSApproximant: the node cloud is empty; expected at least ", basis_size,
                " nodes");
    EFG_REQUIRE(options_.min_rcond >= 0 && options_.min_rcond < 1, "MLSApproximant: min_rcond = ",
                options_.min_rcond, ", expected 0 <= min_rcond < 1");
  }

  const Cloud& cloud() const { return cloud_; }
  const Weight& weight() const { return weight_; }
  const MLSOptions& options() const { return options_; }

  /// Shape functions (and derivatives up to `order`, 0..2) of the nodes covering x.
  void evaluate(const Point& x, int order, Shape& out, Workspace& ws) const {
    check_point(x);
    cloud_.covering(x, ws.nodes, ws.cover);
    evaluate_nodes(x, ws.nodes, order, out, ws);
  }

  Shape evaluate(const Point& x, int order = 0) const {
    Shape out;
    Workspace ws;
    evaluate(x, order, out, ws);
    return out;
  }

  /// As evaluate(), with the covering nodes already known (the neighbour search excluded).
  /// Nodes whose supports do not cover x contribute zero and may be listed.
  void evaluate_nodes(const Point& x, const std::vector<Index>& nodes, int order, Shape& out, Workspace& ws) const {
    EFG_REQUIRE(order >= 0 && order <= 2, "MLSApproximant: derivative order ", order, ", expected 0, 1 or 2");
    check_point(x);
    const Index n = static_cast<Index>(nodes.size());
    EFG_REQUIRE(n >= basis_size, "MLSApproximant: point ", format(x), " is covered by ", n,
                " node(s); the basis of ", basis_size, " terms needs at least ", basis_size,
                " (enlarge the supports, e.g. a larger dmax)");
    for (Index k = 0; k < n; ++k) {
      const Index I = nodes[static_cast<std::size_t>(k)];
      EFG_REQUIRE(I >= 0 && I < cloud_.size(), "MLSApproximant: node index ", I, " out of range [0, ",
                  cloud_.size(), ")");
    }
    switch (order) {
      case 0: compute<0>(x, nodes, out, ws); break;
      case 1: compute<1>(x, nodes, out, ws); break;
      default: compute<2>(x, nodes, out, ws); break;
    }
  }

  /// u^h(x) = sum_I phi_I(x) u_I for nodal values u (one per node).
  double approximate(const Point& x, const Eigen::Ref<const Eigen::VectorXd>& u) const {
    EFG_REQUIRE(u.size() == cloud_.size(), "MLSApproximant::approximate: ", u.size(),
                " nodal values for ", cloud_.size(), " nodes; expected one value per node");
    return evaluate(x, 0).interpolate(u);
  }

  /// Shape functions at many points (one column each), split over `threads` threads in
  /// contiguous blocks; the result does not depend on the thread count.
  Table evaluate_batch(const Points& points, int order, int threads = 1) const {
    EFG_REQUIRE(threads >= 1, "MLSApproximant::evaluate_batch: threads = ", threads, ", expected >= 1");
    EFG_REQUIRE(order >= 0 && order <= 2, "MLSApproximant: derivative order ", order, ", expected 0, 1 or 2");
    const Index count = points.cols();
    const Index blocks = std::max<Index>(1, std::min<Index>(threads, count));
    std::vector<Table> parts(static_cast<std::size_t>(blocks));
    std::vector<std::exception_ptr> errors(static_cast<std::size_t>(blocks));
    auto run = [&](Index b) {
      try {
        Table& part = parts[static_cast<std::size_t>(b)];
        part.order = order;
        const Index first = count * b / blocks, last = count * (b + 1) / blocks;
        Shape shape;
        Workspace ws;
        for (Index p = first; p < last; ++p) {
          evaluate(points.col(p), order, shape, ws);
          part.append(shape);
        }
      } catch (...) {
        errors[static_cast<std::size_t>(b)] = std::current_exception();
      }
    };
    if (blocks == 1) {
      run(0);
    } else {
      std::vector<std::thread> pool;
      for (Index b = 0; b < blocks; ++b) pool.emplace_back(run, b);
      for (auto& t : pool) t.join();
    }
    for (auto& e : errors)
      if (e) std::rethrow_exception(e);
    Table table = std::move(parts[0]);
    table.order = order;
    for (std::size_t b = 1; b < parts.size(); ++b) table.append(parts[b]);
    return table;
  }

  /// 2-norm condition number of the (equilibrated) moment matrix at x, by SVD. For diagnostics:
  /// evaluate() uses a cheaper estimate.
  double moment_condition(const Point& x) const {
    Workspace ws;
    check_point(x);
    cloud_.covering(x, ws.nodes, ws.cover);
    Matrix A = Matrix::Zero();
    const double s = local_scale(ws.nodes);
    for (Index I : ws.nodes) {
      BasisVector p;
      Basis::eval((Point(cloud_.position(I)) - x) / s, p);
      A.noalias() += weight_at<0>(x, I, nullptr) * p * p.transpose();
    }
    const BasisVector d = A.diagonal().cwiseMax(std::numeric_limits<double>::min()).cwiseSqrt().cwiseInverse();
    const Matrix scaled = d.asDiagonal() * A * d.asDiagonal();
    Eigen::JacobiSVD<Matrix> svd(scaled);
    const auto& sv = svd.singularValues();
    return sv[basis_size - 1] > 0 ? sv[0] / sv[basis_size - 1] : std::numeric_limits<double>::infinity();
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

  // w_I(x) and its x-derivatives up to Order, written to out[0 .. weight_stride) (if non-null).
  template <int Order>
  double weight_at(const Point& x, Index I, double* out) const {
    const auto xi = cloud_.position(I);
    const auto h = cloud_.support_sizes().col(I);
    double buf[weight_stride];
    double* o = out ? out : buf;
    if (cloud_.shape() == SupportShape::circular) {
      const double d = h[0];
      const Point dx = x - xi;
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
      WeightDerivatives W[dim];
      double sign[dim];
      for (int k = 0; k < dim; ++k) {
        const double dxk = x[k] - xi[k];
        W[k] = weight_(std::abs(dxk) / h[k]);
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
    }
    return o[0];
  }

  template <int Order>
  void compute(const Point& x, const std::vector<Index>& nodes, Shape& out, Workspace& ws) const {
    const Index n = static_cast<Index>(nodes.size());
    const auto un = static_cast<std::size_t>(n);
    ws.p.resize(un);
    ws.weights.resize(un * weight_stride);
    ws.dots.resize(un * (1 + dim));
    const double s = local_scale(nodes);
    const double inv_s = 1.0 / s;

    // Moment matrix A = sum w_I p_I p_I^T (lower triangle).
    Matrix A = Matrix::Zero();
    for (std::size_t k = 0; k < un; ++k) {
      const Index I = nodes[k];
      double* wk = &ws.weights[k * weight_stride];
      const double w = weight_at<Order>(x, I, wk);
      BasisVector& p = ws.p[k];
      Basis::eval((Point(cloud_.position(I)) - x) * inv_s, p);
      if (w == 0.0) continue;
      for (int b = 0; b < basis_size; ++b) {
        const double wp = w * p[b];
        for (int a = b; a < basis_size; ++a) A(a, b) += wp * p[a];
      }
    }
    // Jacobi equilibration, then Cholesky of the unit-diagonal matrix.
    BasisVector D;
    for (int a = 0; a < basis_size; ++a) {
      if (!(A(a, a) > 0)) singular(x, n, 0.0);
      D[a] = 1.0 / std::sqrt(A(a, a));
    }
    Matrix S;
    for (int b = 0; b < basis_size; ++b)
      for (int a = b; a < basis_size; ++a) S(a, b) = S(b, a) = A(a, b) * D[a] * D[b];
    Eigen::LLT<Matrix, Eigen::Lower> llt;
    llt.compute(S);
    const auto L = llt.matrixLLT().diagonal();
    const double rcond = llt.info() == Eigen::Success ? std::pow(L.minCoeff() / L.maxCoeff(), 2) : 0.0;
    if (!(rcond >= options_.min_rcond) || !(rcond > 0)) singular(x, n, rcond);
    auto solve = [&](const BasisVector& rhs) -> BasisVector {
      return D.cwiseProduct(llt.solve(D.cwiseProduct(rhs)));
    };

    // gamma = A^{-1} p(x), where p(x) = p(0) = e_0 in local coordinates.
    BasisVector e0 = BasisVector::Zero();
    e0[0] = 1.0;
    const BasisVector gamma = solve(e0);

    out.resize(n, Order);
    std::copy(nodes.begin(), nodes.end(), out.mutable_nodes().begin());
    out.set_rcond(rcond);
    double* phi = out.value_data();

    BasisVector gamma_d[dim];
    for (std::size_t k = 0; k < un; ++k) {
      const double gp = ws.p[k].dot(gamma);
      ws.dots[k * (1 + dim)] = gp;
      phi[k] = ws.weights[k * weight_stride] * gp;
    }
    if (Order == 0) return;

    // A gamma_,i = p_,i - A_,i gamma, with A_,i gamma = sum dw_I/dx_i (p_I . gamma) p_I.
    BasisVector rhs[dim];
    for (int i = 0; i < dim; ++i) {
      rhs[i].setZero();
      rhs[i][Basis::linear_term(i)] = inv_s;
    }
    for (std::size_t k = 0; k < un; ++k) {
      const double* wk = &ws.weights[k * weight_stride];
      const double gp = ws.dots[k * (1 + dim)];
      for (int i = 0; i < dim; ++i) rhs[i].noalias() -= (wk[1 + i] * gp) * ws.p[k];
    }
    for (int i = 0; i < dim; ++i) gamma_d[i] = solve(rhs[i]);
    double* grad = out.gradient_data();
    for (std::size_t k = 0; k < un; ++k) {
      const double* wk = &ws.weights[k * weight_stride];
      double* dk = &ws.dots[k * (1 + dim)];
      for (int i = 0; i < dim; ++i) {
        dk[1 + i] = ws.p[k].dot(gamma_d[i]);
        grad[k * dim + i] = wk[1 + i] * dk[0] + wk[0] * dk[1 + i];
      }
    }
    if (Order == 1) return;

    // A gamma_,ij = p_,ij - A_,ij gamma - A_,i gamma_,j - A_,j gamma_,i.
    BasisVector rhs2[hsize];
    for (int i = 0; i < dim; ++i)
      for (int j = i; j < dim; ++j) {
        BasisVector& r = rhs2[hessian_index(dim, i, j)];
        r.setZero();
        const int q = Basis::quadratic_term(i, j);
        if (q >= 0) r[q] = (i == j ? 2.0 : 1.0) * inv_s * inv_s;
      }
    for (std::size_t k = 0; k < un; ++k) {
      const double* wk = &ws.weights[k * weight_stride];
      const double* dk = &ws.dots[k * (1 + dim)];
      for (int i = 0; i < dim; ++i)
        for (int j = i; j < dim; ++j) {
          const int h = hessian_index(dim, i, j);
          const double c = wk[1 + dim + h] * dk[0] + wk[1 + i] * dk[1 + j] + wk[1 + j] * dk[1 + i];
          rhs2[h].noalias() -= c * ws.p[k];
        }
    }
    BasisVector gamma_dd[hsize];
    for (int h = 0; h < hsize; ++h) gamma_dd[h] = solve(rhs2[h]);
    double* hess = out.hessian_data();
    for (std::size_t k = 0; k < un; ++k) {
      const double* wk = &ws.weights[k * weight_stride];
      const double* dk = &ws.dots[k * (1 + dim)];
      for (int i = 0; i < dim; ++i)
        for (int j = i; j < dim; ++j) {
          const int h = hessian_index(dim, i, j);
          hess[k * hsize + h] = wk[1 + dim + h] * dk[0] + wk[1 + i] * dk[1 + j] + wk[1 + j] * dk[1 + i] +
                                wk[0] * ws.p[k].dot(gamma_dd[h]);
        }
    }
  }

  [[noreturn]] void singular(const Point& x, Index n, double rcond) const {
    detail::throw_error("MLSApproximant: the moment matrix at point ", format(x), " is singular or nearly so (",
                        n, " covering nodes, reciprocal condition estimate ", rcond, ", expected >= ",
                        options_.min_rcond, "); the nodes around it are too few or degenerate (e.g. collinear)");
  }

  Cloud cloud_;
  Weight weight_;
  MLSOptions options_;
};

}  // namespace efg
