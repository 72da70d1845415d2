#pragma once
/// @file
/// ElasticField<MLS>: displacement, strain and stress anywhere in the domain from the nodal
/// parameters U of an EFG solution (interleaved u_0x, u_0y, u_1x, ...), and the relative L2 and
/// energy-norm errors against an exact solution.
///
/// The MLS fields are smooth (C^1 for the cubic spline weight), so strains and stresses come
/// straight from the exact shape-function gradients: no smoothing or recovery step.
/// Note that U holds nodal parameters, not nodal displacements: MLS shape functions do not
/// interpolate, so u^h(x_I) differs from (U_2I, U_2I+1); evaluate the field instead.

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "efg/approx/mls.hpp"
#include "efg/assembly/material.hpp"
#include "efg/assembly/parallel.hpp"
#include "efg/config.hpp"
#include "efg/error.hpp"

namespace efg {

/// u, eps (Voigt xx, yy, engineering xy) and sigma at one point.
struct FieldSample {
  Eigen::Vector2d displacement;  ///< u^h(x)
  Eigen::Vector3d strain;        ///< eps_xx, eps_yy, gamma_xy = 2 eps_xy
  Eigen::Vector3d stress;        ///< sigma_xx, sigma_yy, sigma_xy = D eps
};

/// The fields of a solved EFG elasticity problem anywhere in the domain (see the file comment).
/// MLS as for ElasticityAssembler.
template <class MLS>
class ElasticField {
  static_assert(MLS::dim == 2, "ElasticField: the MLS approximant must be two-dimensional");

public:
  using Workspace = typename MLS::Workspace;
  using Shape = typename MLS::Shape;

  /// @param mls the approximant the problem was solved with (copied: cheap, it shares its cloud).
  /// @param material the material of the problem.
  /// @param U nodal parameters, 2 per node, finite (else efg::Error).
  ElasticField(const MLS& mls, Elasticity2D material, Eigen::VectorXd U)
      : mls_(mls), material_(material), U_(std::move(U)) {
    EFG_REQUIRE(U_.size() == 2 * mls_.cloud().size(), "ElasticField: ", U_.size(), " nodal parameters for ",
                mls_.cloud().size(), " nodes; expected 2 per node (", 2 * mls_.cloud().size(), ")");
    EFG_REQUIRE(U_.allFinite(), "ElasticField: the nodal parameters contain non-finite values");
  }

  /// @return the nodal parameters U (not nodal displacements: MLS does not interpolate).
  const Eigen::VectorXd& parameters() const { return U_; }
  /// @return the material.
  const Elasticity2D& material() const { return material_; }

  /// @param x a point covered by the nodes (else efg::Error, as MLSApproximant::evaluate).
  /// @return u^h(x).
  Eigen::Vector2d displacement(const Eigen::Vector2d& x) const {
    Shape s;
    Workspace ws;
    mls_.evaluate(x, 0, s, ws);
    Eigen::Vector2d u = Eigen::Vector2d::Zero();
    for (Index k = 0; k < s.size(); ++k) u += s.value(k) * U_.segment<2>(2 * s.node(k));
    return u;
  }

  /// Displacement, strain and stress at x, with caller-owned scratch space (thread-safe).
  /// @param x a point covered by the nodes.
  /// @param s shape-function buffer, reused across calls.
  /// @param ws the calling thread's MLS scratch space.
  /// @return the three fields at x.
  FieldSample sample(const Eigen::Vector2d& x, Shape& s, Workspace& ws) const {
    mls_.evaluate(x, 1, s, ws);
    return fields(s.size(), s.nodes().data(), s.value_data(), s.gradient_data());
  }

  /// @param x a point covered by the nodes.
  /// @return the three fields at x (allocating its own buffers).
  FieldSample sample(const Eigen::Vector2d& x) const {
    Shape s;
    Workspace ws;
    return sample(x, s, ws);
  }
  /// @param x a point covered by the nodes.
  /// @return the Voigt strain at x (engineering shear).
  Eigen::Vector3d strain(const Eigen::Vector2d& x) const { return sample(x).strain; }
  /// @param x a point covered by the nodes.
  /// @return the Voigt stress at x.
  Eigen::Vector3d stress(const Eigen::Vector2d& x) const { return sample(x).stress; }

  /// Samples at many points (one column each), split over `threads` threads: the same samples
  /// as sample() point by point, bit for bit, computed per block in chunks (the covering lists
  /// by NodeCloud::covering_each, where nearby points share a candidate query, then the shape
  /// functions by the MLS batch kernel).
  /// @param points one column per point, each covered by the nodes.
  /// @param threads 1..1024; the result does not depend on it.
  /// @return one sample per point, in column order.
  std::vector<FieldSample> samples(const Eigen::Matrix2Xd& points, int threads = 1) const {
    detail::require_threads(threads, "ElasticField::samples");
    std::vector<FieldSample> out(static_cast<std::size_t>(points.cols()));
    detail::parallel_blocks(points.cols(), threads, [&](Index first, Index last, Index) {
      constexpr Index chunk = 4096;
      std::vector<std::vector<Index>> lists;
      CoverQueryBuffer buffer;
      for (Index a = first; a < last; a += chunk) {
        const Index b = std::min(last, a + chunk);
        for (Index p = a; p < b; ++p)
          if (!points.col(p).allFinite()) static_cast<void>(sample(points.col(p)));  // raises evaluate's error
        lists.resize(static_cast<std::size_t>(b - a));
        mls_.cloud().covering_each(
            points, a, b,
            [&](Index p, const std::vector<Index>& nodes) { lists[static_cast<std::size_t>(p - a)] = nodes; }, buffer);
        const typename MLS::Table table = mls_.evaluate_batch(points.middleCols(a, b - a), lists, 1, 1);
        for (Index p = a; p < b; ++p) {
          const Index e = table.begin(p - a);
          out[static_cast<std::size_t>(p)] = fields(table.end(p - a) - e, table.nodes.data() + e,
                                                    table.values.data() + e, table.gradients.data() + 2 * e);
        }
      }
    });
    return out;
  }

private:
  // u, eps and sigma from n shape functions: values phi_k, gradients (dphi/dx, dphi/dy)_k.
  FieldSample fields(Index n, const Index* nodes, const double* values, const double* gradients) const {
    FieldSample f;
    f.displacement.setZero();
    f.strain.setZero();
    for (Index k = 0; k < n; ++k) {
      const Eigen::Vector2d u = U_.segment<2>(2 * nodes[k]);
      const double gx = gradients[2 * k], gy = gradients[2 * k + 1];
      f.displacement += values[k] * u;
      f.strain[0] += gx * u.x();
      f.strain[1] += gy * u.y();
      f.strain[2] += gy * u.x() + gx * u.y();
    }
    f.stress = material_.stress(f.strain);
    return f;
  }

  MLS mls_;
  Elasticity2D material_;
  Eigen::VectorXd U_;
};

/// Error norms over a quadrature: ||u - u_ex||_L2 and the energy norm
/// sqrt(int (eps - eps_ex)^T D (eps - eps_ex)), with the norms of the exact solution.
struct ErrorNorms {
  double l2 = 0, l2_exact = 0, energy = 0, energy_exact = 0;
  double relative_l2() const { return l2 / l2_exact; }
  double relative_energy() const { return energy / energy_exact; }
};

/// exact_u(x) -> Vector2d, exact_stress(x) -> Vector3d (Voigt); eps_ex = D^{-1} sigma_ex.
/// @param field the EFG solution.
/// @param points, weights a quadrature of the domain (e.g. domain_quadrature), one weight per point.
/// @param exact_u, exact_stress the exact solution (post/exact_solutions.hpp).
/// @param threads 1..1024.
/// @return absolute errors and the exact solution's norms.
template <class MLS>
ErrorNorms error_norms(const ElasticField<MLS>& field, const Eigen::Matrix2Xd& points, const Eigen::VectorXd& weights,
                       const std::function<Eigen::Vector2d(const Eigen::Vector2d&)>& exact_u,
                       const std::function<Eigen::Vector3d(const Eigen::Vector2d&)>& exact_stress, int threads = 1) {
  EFG_REQUIRE(weights.size() == points.cols(), "error_norms: ", points.cols(), " points but ", weights.size(),
              " weights; expected one weight per point");
  EFG_REQUIRE(static_cast<bool>(exact_u) && static_cast<bool>(exact_stress), "error_norms: empty exact solution");
  const std::vector<FieldSample> s = field.samples(points, threads);
  const Eigen::Matrix3d D = field.material().D();
  const Eigen::Matrix3d C = D.inverse();
  ErrorNorms e;
  for (Index p = 0; p < points.cols(); ++p) {
    const Eigen::Vector2d x = points.col(p);
    const Eigen::Vector2d ue = exact_u(x);
    const Eigen::Vector3d se = exact_stress(x);
    const Eigen::Vector3d ee = C * se;
    const Eigen::Vector3d de = s[static_cast<std::size_t>(p)].strain - ee;
    const double w = weights[p];
    e.l2 += w * (s[static_cast<std::size_t>(p)].displacement - ue).squaredNorm();
    e.l2_exact += w * ue.squaredNorm();
    e.energy += w * de.dot(D * de);
    e.energy_exact += w * ee.dot(se);
  }
  e.l2 = std::sqrt(e.l2);
  e.l2_exact = std::sqrt(e.l2_exact);
  e.energy = std::sqrt(e.energy);
  e.energy_exact = std::sqrt(e.energy_exact);
  return e;
}

}  // namespace efg
