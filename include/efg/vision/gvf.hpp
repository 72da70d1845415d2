#pragma once
/// @file
/// Edge maps and the gradient vector flow (GVF) of Xu & Prince (1998), Eigen only.
///
/// Image convention (all of efg::vision): an image is an Eigen::ArrayXXd with rows = y and
/// cols = x; pixel (r, c) has its centre at x = c, y = r, unit spacing.
///
/// GVF solves  mu * Laplacian(v) - |grad f|^2 (v - grad f) = 0  for v = (u, v) with zero normal
/// derivative on the image border. Discretised with the 5-point Laplacian (Neumann: a missing
/// neighbour is dropped), each component is the SPD linear system
/// ~~~
///     (G + mu * L) x = G * b,   G = diag(|grad f|^2),  L = -Laplacian >= 0,  b = f_x or f_y,
/// ~~~
/// solved here by conjugate gradients preconditioned with one geometric multigrid V-cycle
/// (cell-centred, bilinear prolongation, red-black Gauss-Seidel, rediscretised coarse levels).
/// Unlike the explicit iteration of the original code (stable only for mu * dt <= 1/4) this is
/// stable for every mu > 0, and its cost per digit of accuracy does not grow with the image size.

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/error.hpp"

namespace efg::vision {

/// A 2D vector field on the pixel grid: u = x component, v = y component.
struct VectorField {
  Eigen::ArrayXXd u, v;
  Index rows() const { return u.rows(); }
  Index cols() const { return u.cols(); }
};

struct GVFOptions {
  double mu = 0.2;            ///< regularisation (smoothness) weight, > 0
  double tolerance = 1e-6;    ///< relative residual ||G b - A x|| / ||G b|| per component
  int max_iterations = 200;   ///< preconditioned CG iterations per component
};

struct GVFResult {
  VectorField field;
  double residual = 0;  ///< the larger of the two components' relative residuals (recomputed, not recursive)
  int iterations = 0;   ///< the larger of the two components' CG iteration counts (one V-cycle each)
  bool converged = false;  ///< both residuals <= tolerance
};

namespace detail {

inline void require_image(const Eigen::ArrayXXd& img, const char* who) {
  EFG_REQUIRE(img.size() > 0, who, ": image is empty (", img.rows(), " x ", img.cols(),
              "), expected at least one pixel");
  for (Index c = 0; c < img.cols(); ++c)
    for (Index r = 0; r < img.rows(); ++r)
      EFG_REQUIRE(std::isfinite(img(r, c)), who, ": pixel (row ", r, ", col ", c, ") = ", img(r, c),
                  ", expected a finite value");
}

// Index reflected into [0, n): ... 1 0 | 0 1 ... n-1 | n-1 n-2 ... (edge pixel repeated), any distance.
inline Index reflect_index(Index i, Index n) {
  if (n == 1) return 0;
  const Index period = 2 * n;
  i %= period;
  if (i < 0) i += period;
  return i < n ? i : period - 1 - i;
}

// Separable Gaussian blur, kernel truncated at 4 sigma and renormalised, reflected borders.
inline Eigen::ArrayXXd gaussian_blur(const Eigen::ArrayXXd& img, double sigma) {
  if (sigma == 0) return img;
  const Index radius = static_cast<Index>(std::ceil(4.0 * sigma));
  std::vector<double> kernel(static_cast<std::size_t>(2 * radius + 1));
  double sum = 0;
  for (Index k = -radius; k <= radius; ++k) {
    const double w = std::exp(-0.5 * static_cast<double>(k * k) / (sigma * sigma));
    kernel[static_cast<std::size_t>(k + radius)] = w;
    sum += w;
  }
  for (double& w : kernel) w /= sum;
  const Index rows = img.rows(), cols = img.cols();
  // Along y (contiguous columns): copy each column into a reflected, padded buffer first.
  Eigen::ArrayXXd along_y(rows, cols);
  Eigen::ArrayXd padded(rows + 2 * radius);
  for (Index c = 0; c < cols; ++c) {
    for (Index i = 0; i < padded.size(); ++i) padded(i) = img(reflect_index(i - radius, rows), c);
    for (Index r = 0; r < rows; ++r) {
      double acc = 0;
      for (Index k = 0; k <= 2 * radius; ++k) acc += kernel[static_cast<std::size_t>(k)] * padded(r + k);
      along_y(r, c) = acc;
    }
  }
  // Along x: whole columns weighted and summed.
  Eigen::ArrayXXd out = Eigen::ArrayXXd::Zero(rows, cols);
  for (Index c = 0; c < cols; ++c)
    for (Index k = -radius; k <= radius; ++k)
      out.col(c) += kernel[static_cast<std::size_t>(k + radius)] * along_y.col(reflect_index(c + k, cols));
  return out;
}

// One level of the multigrid hierarchy for (G + mu L) on a grid of spacing hx, hy (fine = 1).
struct GVFLevel {
  Index rows = 0, cols = 0;
  double wx = 0, wy = 0;          // mu / hx^2, mu / hy^2: coupling to x and y neighbours
  Eigen::ArrayXXd g, diag;        // reaction coefficient and operator diagonal
  bool coarsen_x = false, coarsen_y = false;  // how the next coarser level was made
  Eigen::ArrayXXd x, b, r;        // work arrays of this level's V-cycle
  Eigen::ArrayXd transfer;        // one column of the next coarser level, for the grid transfers
};

// y = A x on one level.
inline void apply_operator(const GVFLevel& L, const Eigen::ArrayXXd& x, Eigen::ArrayXXd& y) {
  const Index rows = L.rows, cols = L.cols;
  for (Index c = 0; c < cols; ++c) {
    const double* xc = &x(0, c);
    const double* xl = c > 0 ? &x(0, c - 1) : nullptr;
    const double* xr = c + 1 < cols ? &x(0, c + 1) : nullptr;
    const double* diag = &L.diag(0, c);
    double* yc = &y(0, c);
    for (Index r = 0; r < rows; ++r) {
      double off = 0;
      if (r > 0) off += L.wy * xc[r - 1];
      if (r + 1 < rows) off += L.wy * xc[r + 1];
      if (xl) off += L.wx * xl[r];
      if (xr) off += L.wx * xr[r];
      yc[r] = diag[r] * xc[r] - off;
    }
  }
}

// One red-black Gauss-Seidel half sweep over cells with (r + c) % 2 == colour.
inline void gauss_seidel_colour(GVFLevel& L, int colour) {
  const Index rows = L.rows, cols = L.cols;
  Eigen::ArrayXXd& x = L.x;
  for (Index c = 0; c < cols; ++c) {
    double* xc = &x(0, c);
    const double* xl = c > 0 ? &x(0, c - 1) : nullptr;
    const double* xr = c + 1 < cols ? &x(0, c + 1) : nullptr;
    const double* diag = &L.diag(0, c);
    const double* b = &L.b(0, c);
    for (Index r = (c + colour) % 2; r < rows; r += 2) {
      double off = 0;
      if (r > 0) off += L.wy * xc[r - 1];
      if (r + 1 < rows) off += L.wy * xc[r + 1];
      if (xl) off += L.wx * xl[r];
      if (xr) off += L.wx * xr[r];
      xc[r] = (b[r] + off) / diag[r];
    }
  }
}

// Cell-centred bilinear prolongation weights along one axis: fine index i takes
// 3/4 of its parent i/2 and 1/4 of the parent's neighbour on i's side (clamped = Neumann).
struct AxisTransfer {
  std::vector<Index> p0, p1;
  std::vector<double> w0, w1;
  // The transpose (restriction) as compressed rows: coarse index I gathers fine[k] * weight[k]
  // for k in [offsets[I], offsets[I + 1]).
  std::vector<Index> offsets, fine;
  std::vector<double> weight;
};

inline AxisTransfer axis_transfer(Index fine, Index coarse, bool coarsened) {
  AxisTransfer t;
  const auto n = static_cast<std::size_t>(fine);
  t.p0.resize(n); t.p1.resize(n); t.w0.resize(n); t.w1.resize(n);
  for (Index i = 0; i < fine; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!coarsened) {
      t.p0[k] = t.p1[k] = i; t.w0[k] = 1.0; t.w1[k] = 0.0;
      continue;
    }
    const Index parent = i / 2;
    const Index side = (i % 2 == 0) ? parent - 1 : parent + 1;
    t.p0[k] = parent;
    t.p1[k] = std::clamp<Index>(side, 0, coarse - 1);
    t.w0[k] = 0.75; t.w1[k] = 0.25;
  }
  std::vector<std::vector<std::pair<Index, double>>> rows(static_cast<std::size_t>(coarse));
  for (std::size_t k = 0; k < n; ++k) {
    rows[static_cast<std::size_t>(t.p0[k])].emplace_back(static_cast<Index>(k), t.w0[k]);
    if (t.w1[k] != 0) rows[static_cast<std::size_t>(t.p1[k])].emplace_back(static_cast<Index>(k), t.w1[k]);
  }
  t.offsets.push_back(0);
  for (const auto& row : rows) {
    for (const auto& [index, w] : row) {
      t.fine.push_back(index);
      t.weight.push_back(w);
    }
    t.offsets.push_back(static_cast<Index>(t.fine.size()));
  }
  return t;
}

/// `CoarseSolver`: a dense Eigen factorisation of the coarsest level (compute, info, solve); a
/// template also so that including this header instantiates none.
template <class CoarseSolver = Eigen::LLT<Eigen::MatrixXd>>
class GVFMultigrid {
public:
  GVFMultigrid(const Eigen::ArrayXXd& g, double mu) {
    GVFLevel fine;
    fine.rows = g.rows(); fine.cols = g.cols();
    fine.wx = fine.wy = mu;
    fine.g = g;
    levels_.push_back(std::move(fine));
    // Coarsen until the level is small enough for a dense Cholesky factorisation.
    while (levels_.back().rows * levels_.back().cols > kCoarsestSize) {
      GVFLevel& f = levels_.back();
      f.coarsen_y = f.rows > 1;
      f.coarsen_x = f.cols > 1;
      GVFLevel c;
      c.rows = f.coarsen_y ? (f.rows + 1) / 2 : f.rows;
      c.cols = f.coarsen_x ? (f.cols + 1) / 2 : f.cols;
      c.wy = f.coarsen_y ? f.wy / 4 : f.wy;
      c.wx = f.coarsen_x ? f.wx / 4 : f.wx;
      // Reaction coefficient: average over the fine cells each coarse cell covers.
      c.g = Eigen::ArrayXXd::Zero(c.rows, c.cols);
      Eigen::ArrayXXd count = Eigen::ArrayXXd::Zero(c.rows, c.cols);
      for (Index j = 0; j < f.cols; ++j)
        for (Index i = 0; i < f.rows; ++i) {
          const Index ci = f.coarsen_y ? i / 2 : i, cj = f.coarsen_x ? j / 2 : j;
          c.g(ci, cj) += f.g(i, j);
          count(ci, cj) += 1;
        }
      c.g /= count;
      ytransfer_.push_back(axis_transfer(f.rows, c.rows, f.coarsen_y));
      xtransfer_.push_back(axis_transfer(f.cols, c.cols, f.coarsen_x));
      levels_.push_back(std::move(c));
    }
    for (GVFLevel& L : levels_) {
      L.diag = L.g;
      for (Index c = 0; c < L.cols; ++c)
        for (Index r = 0; r < L.rows; ++r)
          L.diag(r, c) += L.wy * ((r > 0) + (r + 1 < L.rows)) + L.wx * ((c > 0) + (c + 1 < L.cols));
      L.x.resize(L.rows, L.cols); L.b.resize(L.rows, L.cols); L.r.resize(L.rows, L.cols);
    }
    for (std::size_t k = 0; k + 1 < levels_.size(); ++k) levels_[k].transfer.resize(levels_[k + 1].rows);
    const GVFLevel& last = levels_.back();
    const Index n = last.rows * last.cols;
    Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(n, n);
    Eigen::ArrayXXd unit = Eigen::ArrayXXd::Zero(last.rows, last.cols), column(last.rows, last.cols);
    for (Index k = 0; k < n; ++k) {
      unit(k) = 1.0;
      apply_operator(last, unit, column);
      dense.col(k) = Eigen::Map<const Eigen::VectorXd>(column.data(), n);
      unit(k) = 0.0;
    }
    coarse_solver_.compute(dense);
    if (coarse_solver_.info() == Eigen::Success) return;
    // G + mu L is singular to rounding when mu L swamps G (L alone has the constant null space).
    const double g_max = g.maxCoeff();
    EFG_REQUIRE(!(mu > 1e12 * g_max), "gradient_vector_flow: mu = ", mu, " against max |grad f|^2 = ", g_max,
                ": the data term is lost to rounding (coarsest multigrid level of ", n,
                " unknowns not positive definite); expected mu within 1e12 of the edge map's |grad f|^2 (a mu "
                "of 0.01 to 1 for an edge map in [0, 1])");
    ::efg::detail::throw_error("gradient_vector_flow: coarsest multigrid level is not positive definite (", n,
                               " unknowns); the edge map may be too close to constant");
  }

  const GVFLevel& finest() const { return levels_.front(); }

  /// z = B r, one symmetric V-cycle (B is SPD, so it is a valid CG preconditioner).
  void precondition(const Eigen::ArrayXXd& r, Eigen::ArrayXXd& z) {
    levels_.front().b = r;
    vcycle(0);
    z = levels_.front().x;
  }

private:
  static constexpr Index kCoarsestSize = 64;

  void vcycle(std::size_t k) {
    GVFLevel& L = levels_[k];
    if (k + 1 == levels_.size()) {
      const Index n = L.rows * L.cols;
      Eigen::Map<Eigen::VectorXd>(L.x.data(), n) = coarse_solver_.solve(Eigen::Map<const Eigen::VectorXd>(L.b.data(), n));
      return;
    }
    L.x.setZero();
    gauss_seidel_colour(L, 0);
    gauss_seidel_colour(L, 1);
    apply_operator(L, L.x, L.r);
    L.r = L.b - L.r;
    GVFLevel& C = levels_[k + 1];
    const AxisTransfer& ty = ytransfer_[k];
    const AxisTransfer& tx = xtransfer_[k];
    // Restriction = (prolongation)^T scaled by the coarse/fine cell-count ratio, done per fine
    // column: gather along y, then add the column into its (at most two) coarse columns.
    const double scale = 1.0 / ((L.coarsen_x ? 2.0 : 1.0) * (L.coarsen_y ? 2.0 : 1.0));
    C.b.setZero();
    Eigen::ArrayXd& column = L.transfer;
    for (Index j = 0; j < L.cols; ++j) {
      const auto sj = static_cast<std::size_t>(j);
      const double* r = &L.r(0, j);
      for (Index I = 0; I < C.rows; ++I) {
        double acc = 0;
        for (Index e = ty.offsets[static_cast<std::size_t>(I)]; e < ty.offsets[static_cast<std::size_t>(I) + 1]; ++e)
          acc += ty.weight[static_cast<std::size_t>(e)] * r[ty.fine[static_cast<std::size_t>(e)]];
        column(I) = scale * acc;
      }
      C.b.col(tx.p0[sj]) += tx.w0[sj] * column;
      if (tx.w1[sj] != 0) C.b.col(tx.p1[sj]) += tx.w1[sj] * column;
    }
    vcycle(k + 1);
    // Prolongation per fine column: blend its two coarse columns, then interpolate along y.
    for (Index j = 0; j < L.cols; ++j) {
      const auto sj = static_cast<std::size_t>(j);
      column = tx.w0[sj] * C.x.col(tx.p0[sj]);
      if (tx.w1[sj] != 0) column += tx.w1[sj] * C.x.col(tx.p1[sj]);
      double* x = &L.x(0, j);
      for (Index i = 0; i < L.rows; ++i) {
        const auto si = static_cast<std::size_t>(i);
        x[i] += ty.w0[si] * column(ty.p0[si]) + ty.w1[si] * column(ty.p1[si]);
      }
    }
    // Post-smoothing in the reverse colour order keeps the V-cycle symmetric.
    gauss_seidel_colour(L, 1);
    gauss_seidel_colour(L, 0);
  }

  std::vector<GVFLevel> levels_;
  std::vector<AxisTransfer> xtransfer_, ytransfer_;
  CoarseSolver coarse_solver_;
};

struct ComponentSolve {
  Eigen::ArrayXXd x;
  double residual = 0;
  int iterations = 0;
};

// Preconditioned CG for A x = rhs from x = 0; stops at ||rhs - A x|| <= tol ||rhs||. The
// preconditioner has finest() (the operator's level) and precondition(r, z).
template <class Preconditioner>
ComponentSolve solve_component(Preconditioner& mg, const Eigen::ArrayXXd& rhs, double tol, int max_iterations) {
  const GVFLevel& A = mg.finest();
  ComponentSolve out;
  out.x = Eigen::ArrayXXd::Zero(rhs.rows(), rhs.cols());
  const double rhs_norm = rhs.matrix().norm();
  if (rhs_norm == 0) return out;  // x = 0 is exact
  Eigen::ArrayXXd r = rhs, z(rhs.rows(), rhs.cols()), p, q(rhs.rows(), rhs.cols());
  mg.precondition(r, z);
  p = z;
  double rz = (r * z).sum();
  while (out.iterations < max_iterations) {
    apply_operator(A, p, q);
    const double alpha = rz / (p * q).sum();
    out.x += alpha * p;
    r -= alpha * q;
    ++out.iterations;
    if (r.matrix().norm() <= tol * rhs_norm) break;
    mg.precondition(r, z);
    const double rz_next = (r * z).sum();
    p = z + (rz_next / rz) * p;
    rz = rz_next;
  }
  apply_operator(A, out.x, q);
  out.residual = (rhs - q).matrix().norm() / rhs_norm;
  return out;
}

}  // namespace detail

/// Central-difference gradient (one-sided at the border; 0 along an axis of length 1).
/// @param img not empty, finite.
/// @return d img / dx (along columns) in u and d img / dy (along rows) in v, per pixel.
inline VectorField gradient(const Eigen::ArrayXXd& img) {
  detail::require_image(img, "gradient");
  const Index rows = img.rows(), cols = img.cols();
  VectorField g{Eigen::ArrayXXd::Zero(rows, cols), Eigen::ArrayXXd::Zero(rows, cols)};
  for (Index c = 0; c < cols; ++c)
    for (Index r = 0; r < rows; ++r) {
      if (cols > 1) {
        const Index lo = std::max<Index>(c - 1, 0), hi = std::min<Index>(c + 1, cols - 1);
        g.u(r, c) = (img(r, hi) - img(r, lo)) / static_cast<double>(hi - lo);
      }
      if (rows > 1) {
        const Index lo = std::max<Index>(r - 1, 0), hi = std::min<Index>(r + 1, rows - 1);
        g.v(r, c) = (img(hi, c) - img(lo, c)) / static_cast<double>(hi - lo);
      }
    }
  return g;
}

/// G_sigma * I: Gaussian smoothing (standard deviation sigma px, truncated at 4 sigma, borders
/// reflected; sigma = 0 returns the image), e.g. to suppress a periodic pattern before segmenting.
/// @param img not empty, finite.
/// @param sigma >= 0, px.
/// @return the smoothed image, same size.
inline Eigen::ArrayXXd gaussian_blur(const Eigen::ArrayXXd& img, double sigma) {
  detail::require_image(img, "gaussian_blur");
  const auto longest = static_cast<double>(std::max(img.rows(), img.cols()));
  EFG_REQUIRE(std::isfinite(sigma) && sigma >= 0 && sigma <= longest, "gaussian_blur: sigma = ", sigma,
              ", expected 0 <= sigma <= ", longest, " pixels (the longer image side)");
  return detail::gaussian_blur(img, sigma);
}

/// Edge map f = |grad(G_sigma * I)|^2 divided by its maximum, so f is in [0, 1] (all zero for a
/// constant image). G_sigma: Gaussian of standard deviation sigma pixels, truncated at 4 sigma,
/// borders reflected; sigma = 0 means no smoothing. Cost O(pixels * sigma).
/// @param img not empty, finite; any range.
/// @param sigma >= 0, px: larger suppresses noise and texture but widens and merges edges.
/// @return f, same size, in [0, 1].
inline Eigen::ArrayXXd edge_map(const Eigen::ArrayXXd& img, double sigma) {
  detail::require_image(img, "edge_map");
  const auto longest = static_cast<double>(std::max(img.rows(), img.cols()));
  EFG_REQUIRE(std::isfinite(sigma) && sigma >= 0 && sigma <= longest, "edge_map: sigma = ", sigma,
              ", expected 0 <= sigma <= ", longest, " pixels (the longer image side)");
  const VectorField g = gradient(detail::gaussian_blur(img, sigma));
  Eigen::ArrayXXd f = g.u.square() + g.v.square();
  EFG_REQUIRE(f.allFinite(), "edge_map: squared gradients overflow (image values up to ", img.abs().maxCoeff(),
              "); rescale the image");
  const double peak = f.maxCoeff();
  if (peak > 0) f /= peak;
  return f;
}

/// Gradient vector flow of the edge map f (see the file comment), from v = 0. A constant f gives
/// v = 0 without iterating. Throws efg::Error for an empty or non-finite f or invalid options; a
/// solve that hits max_iterations returns converged = false.
/// @param edges the edge map (edge_map), not empty, finite: any 2D Eigen array expression
///              (evaluated once).
/// @param options mu > 0 (larger: smoother field reaching further from the edges), tolerance,
///                max_iterations.
/// @return the field, its residual, iterations and whether both components converged.
template <class EdgeMap>
GVFResult gradient_vector_flow(const Eigen::ArrayBase<EdgeMap>& edges, const GVFOptions& options = {}) {
  const auto& f = edges.eval();  // the array itself, or the expression's value: no copy of an array
  detail::require_image(f, "gradient_vector_flow");
  EFG_REQUIRE(std::isfinite(options.mu) && options.mu > 0, "gradient_vector_flow: mu = ", options.mu,
              ", expected a finite value > 0");
  EFG_REQUIRE(std::isfinite(options.tolerance) && options.tolerance > 0 && options.tolerance < 1,
              "gradient_vector_flow: tolerance = ", options.tolerance, ", expected 0 < tolerance < 1");
  EFG_REQUIRE(options.max_iterations >= 1, "gradient_vector_flow: max_iterations = ", options.max_iterations,
              ", expected >= 1");
  const VectorField grad = gradient(f);
  const Eigen::ArrayXXd g = grad.u.square() + grad.v.square();
  EFG_REQUIRE((g * g).allFinite(), "gradient_vector_flow: |grad f|^2 overflows (edge map values up to ",
              f.abs().maxCoeff(), "); use a normalised edge map such as edge_map()");
  GVFResult result;
  // A constant edge map (up to rounding: gradients below ~1e-14 of f's magnitude) has the field
  // v = 0; the operator would be singular or hopelessly ill-conditioned there.
  const double rounding = 64 * std::numeric_limits<double>::epsilon() * f.abs().maxCoeff();
  if (g.maxCoeff() <= rounding * rounding) {
    result.field = {Eigen::ArrayXXd::Zero(f.rows(), f.cols()), Eigen::ArrayXXd::Zero(f.rows(), f.cols())};
    result.converged = true;
    return result;
  }
  detail::GVFMultigrid<> mg(g, options.mu);
  detail::ComponentSolve su = detail::solve_component(mg, g * grad.u, options.tolerance, options.max_iterations);
  detail::ComponentSolve sv = detail::solve_component(mg, g * grad.v, options.tolerance, options.max_iterations);
  result.residual = std::max(su.residual, sv.residual);
  result.iterations = std::max(su.iterations, sv.iterations);
  result.converged = su.residual <= options.tolerance && sv.residual <= options.tolerance;
  result.field = {std::move(su.x), std::move(sv.x)};
  return result;
}

/// Bilinear interpolation of img at (x, y); points outside the pixel-centre grid are clamped
/// to its border.
/// @param img not empty.
/// @param xy point, x = column, y = row (pixel centres at integers).
/// @return the interpolated value.
inline double sample(const Eigen::ArrayXXd& img, const Eigen::Vector2d& xy) {
  EFG_REQUIRE(img.size() > 0, "sample: image is empty, expected at least one pixel");
  EFG_REQUIRE(std::isfinite(xy.x()) && std::isfinite(xy.y()), "sample: point (", xy.x(), ", ", xy.y(),
              ") is not finite");
  const double x = std::clamp(xy.x(), 0.0, static_cast<double>(img.cols() - 1));
  const double y = std::clamp(xy.y(), 0.0, static_cast<double>(img.rows() - 1));
  const Index c0 = std::min<Index>(static_cast<Index>(x), std::max<Index>(img.cols() - 2, 0));
  const Index r0 = std::min<Index>(static_cast<Index>(y), std::max<Index>(img.rows() - 2, 0));
  const Index c1 = std::min<Index>(c0 + 1, img.cols() - 1), r1 = std::min<Index>(r0 + 1, img.rows() - 1);
  const double tx = x - static_cast<double>(c0), ty = y - static_cast<double>(r0);
  return (1 - ty) * ((1 - tx) * img(r0, c0) + tx * img(r0, c1)) + ty * ((1 - tx) * img(r1, c0) + tx * img(r1, c1));
}

/// Bilinear interpolation of both components at (x, y), clamped at the border.
/// @param field not empty.
/// @param xy point, x = column, y = row.
/// @return (u, v) at xy.
inline Eigen::Vector2d sample(const VectorField& field, const Eigen::Vector2d& xy) {
  EFG_REQUIRE(field.u.rows() == field.v.rows() && field.u.cols() == field.v.cols(),
              "sample: field components differ in size (u ", field.u.rows(), " x ", field.u.cols(), ", v ",
              field.v.rows(), " x ", field.v.cols(), ")");
  return {sample(field.u, xy), sample(field.v, xy)};
}

}  // namespace efg::vision
