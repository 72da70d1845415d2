// Domain and boundary quadrature together on MLS shape functions: the divergence theorem
//   integral over the domain of d(phi_I)/dx_i  =  integral over the boundary of phi_I n_i
// holds for every node I in the continuum. How well the quadratures reproduce it is the
// integration error that keeps EFG from passing the patch test exactly, so it is measured here
// on the plate with a hole (jittered cloud, linear basis, cubic spline, d_max = 2).
#include <cmath>

#include <gtest/gtest.h>

#include "efg/efg.hpp"
#include "efg/geometry/node_generators.hpp"
#include "efg/integration/boundary.hpp"
#include "efg/integration/quadtree.hpp"

namespace {

using efg::BackgroundCellOptions;
using efg::CutCellRule;
using efg::Domain2D;
using efg::Index;
using MLS = efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline>;

struct PlateCloud {
  Domain2D plate = Domain2D::quarter_plate_with_hole(5, 1, 256);
  Eigen::Matrix2Xd nodes = efg::jittered_nodes(plate, 0.25, 0.3, 7);
  MLS mls{efg::make_node_cloud<2>(nodes, efg::SupportRule{2.0, 3, efg::SupportShape::circular})};
  // The boundary integral is made very accurate (6 points on pieces <= 0.05), so what is
  // measured is the domain quadrature's error.
  efg::BoundaryQuadrature boundary = efg::boundary_quadrature(plate, {}, 6, 0.05);
};

// max over nodes and axes of |domain integral - boundary integral| / (domain integral of |dphi|).
double worst_divergence_error(const PlateCloud& s, CutCellRule rule, int levels, int gauss_order) {
  BackgroundCellOptions o;
  o.cut_cells = rule;
  o.boundary_subdivision_levels = levels;
  o.gauss_order = gauss_order;
  const efg::BackgroundCells cells(s.plate, s.nodes, o);
  const auto& q = cells.quadrature();
  const auto domain_table = s.mls.evaluate_batch(q.points, 1);
  const auto boundary_table = s.mls.evaluate_batch(s.boundary.points, 0);
  Eigen::Matrix2Xd defect = Eigen::Matrix2Xd::Zero(2, s.nodes.cols());
  Eigen::Matrix2Xd scale = Eigen::Matrix2Xd::Zero(2, s.nodes.cols());
  for (Index p = 0; p < q.size(); ++p)
    for (Index e = domain_table.begin(p); e < domain_table.end(p); ++e)
      for (int i = 0; i < 2; ++i) {
        defect(i, domain_table.node(e)) += q.weights[p] * domain_table.gradient(e, i);
        scale(i, domain_table.node(e)) += q.weights[p] * std::abs(domain_table.gradient(e, i));
      }
  for (Index p = 0; p < s.boundary.size(); ++p)
    for (Index e = boundary_table.begin(p); e < boundary_table.end(p); ++e)
      for (int i = 0; i < 2; ++i)
        defect(i, boundary_table.node(e)) -= s.boundary.weights[p] * boundary_table.value(e) * s.boundary.normals(i, p);
  return (defect.array().abs() / scale.array()).maxCoeff();
}

TEST(MLSConsistency, DivergenceTheoremOnThePlateWithAHole) {
  const PlateCloud s;
  // Measured: clipped cut cells 1.8e-3 (4 x 4) and 1.9e-4 (8 x 8) at any subdivision depth
  // (the rest is the Gauss error on the piecewise-smooth MLS functions inside the cells);
  // dropping outside points 2.5e-2 without subdivision and 1.8e-3 after 4 levels. Bounds are
  // 1.5-2x the measured values; the ordering checks are what the options promise.
  const double clip4 = worst_divergence_error(s, CutCellRule::clip, 0, 4);
  const double clip8 = worst_divergence_error(s, CutCellRule::clip, 0, 8);
  const double drop0 = worst_divergence_error(s, CutCellRule::drop_outside_points, 0, 4);
  const double drop4 = worst_divergence_error(s, CutCellRule::drop_outside_points, 4, 4);
  EXPECT_LT(clip4, 3e-3);
  EXPECT_LT(clip8, 4e-4);
  EXPECT_LT(clip8, clip4 / 4);
  EXPECT_LT(drop0, 5e-2);
  EXPECT_GT(drop0, 5 * clip4);  // the visibility scheme's cut cells dominate without subdivision
  EXPECT_LT(drop4, 3e-3);
  EXPECT_LT(drop4, drop0 / 5);
}

}  // namespace
