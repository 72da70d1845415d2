// Variationally consistent integration (ElasticityAssembler::use_consistent_integration): the
// discrete divergence identity it enforces, the linear and quadratic patch tests at low Gauss
// orders, convergence on the cantilever (regular and jittered), determinism and bad input.

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "assembly/efg_problems.hpp"
#include "efg/assembly/nitsche.hpp"
#include "efg/solve/general.hpp"
#include "efg/solve/near_symmetric.hpp"
#include "support/error_of.hpp"

namespace {

using efg::Index;
using Linear = efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline>;
using Quadratic = efg::MLSApproximant<efg::QuadraticBasis<2>, efg::CubicSpline>;

// The identity itself, checked independently of the assembler's bookkeeping: with the corrected
// gradients, sum_q w_q grad~ phi_I(x_q) equals sum_b w_b phi_I(x_b) n_b for every node (order 1),
// to round-off; without the correction the two differ by the quadrature error (measured ~1e-3
// of the boundary term's scale on this cloud), which is what the patch test sees.
TEST(ConsistentIntegration, DivergenceIdentityHoldsNodeByNode) {
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 1, 0, 1, 9, 9, 0.35, 5);
  const Linear mls = efg::test::make_mls<efg::LinearBasis<2>>(nodes, 2.0);
  const auto domain = efg::test::rectangle_rule(0, 1, 0, 1, 8, 8, 3);
  const auto boundary = efg::test::rectangle_boundary(0, 1, 0, 1, 8, 8, 3);
  efg::ElasticityAssembler<Linear> a(mls, efg::Elasticity2D{efg::PlaneStress{1.0, 0.3}}, domain);
  a.use_consistent_integration(boundary, 1);
  const std::vector<double>& xi = a.consistency_corrections();
  ASSERT_EQ(xi.size(), static_cast<std::size_t>(2 * nodes.cols()));
  Eigen::Matrix2Xd plain = Eigen::Matrix2Xd::Zero(2, nodes.cols()), corrected = plain, surface = plain;
  for (Index q = 0; q < domain.size(); ++q) {
    const auto s = mls.evaluate(domain.points.col(q), 1);
    for (Index k = 0; k < s.size(); ++k) {
      const Index I = s.node(k);
      const Eigen::Vector2d g(s.gradient(k, 0), s.gradient(k, 1));
      plain.col(I) += domain.weights[q] * g;
      corrected.col(I) += domain.weights[q] * (g + Eigen::Vector2d(xi[2 * I], xi[2 * I + 1]));
    }
  }
  for (Index b = 0; b < boundary.size(); ++b) {
    const auto s = mls.evaluate(boundary.points.col(b), 0);
    for (Index k = 0; k < s.size(); ++k) surface.col(s.node(k)) += boundary.weights[b] * s.value(k) * boundary.normals.col(b);
  }
  const double scale = surface.cwiseAbs().maxCoeff();
  const double before = (plain - surface).cwiseAbs().maxCoeff() / scale;
  const double after = (corrected - surface).cwiseAbs().maxCoeff() / scale;
  std::printf("  divergence identity: max relative defect %.2e plain Gauss, %.2e corrected\n", before, after);
  EXPECT_GT(before, 1e-4);
  EXPECT_LT(after, 1e-13);
}

// A polynomial field of degree `degree` on a jittered 11 x 11 cloud of the unit square: the
// exact displacement prescribed on the left and bottom edges by the penalty (f = 1e8, whose
// O(1/f) consistency error stays below 1e-6 here), exact tractions on the right and top edges,
// the body force -div sigma. Returns the relative energy error.
struct PatchSetting {
  int gauss = 4;
  int cells = 10;
  int consistency = 0;
  int degree = 1;
  double jitter = 0.35;
  double penalty = 1e8;
  bool nitsche = false;  ///< Nitsche's method (default beta) instead of the penalty
  double scale = 1;      ///< every length multiplied by this (u scaled alike: strains unchanged)
};

template <class MLS, class Basis>
double patch_error(const PatchSetting& p) {
  const double L = p.scale;
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, L, 0, L, 11, 11, p.jitter, 3);
  const MLS mls = efg::test::make_mls<Basis>(nodes, Basis::order == 1 ? 2.0 : 2.6);
  const efg::Elasticity2D material{efg::PlaneStrain{1000.0, 0.3}};
  const double e = 1e-3;
  const bool quad = p.degree == 2;
  auto exact_u = [&](const Eigen::Vector2d& y) -> Eigen::Vector2d {
    const Eigen::Vector2d x = y / L;
    Eigen::Vector2d u(e * (1 + 2 * x.x() - 3 * x.y()), e * (-2 + 0.5 * x.x() + 4 * x.y()));
    if (quad) u += e * Eigen::Vector2d(x.x() * x.x() - 2 * x.x() * x.y(), 0.5 * x.y() * x.y() + x.x() * x.y());
    return L * u;
  };
  auto strain = [&](const Eigen::Vector2d& y) -> Eigen::Vector3d {
    const Eigen::Vector2d x = y / L;
    Eigen::Vector3d s(2 * e, 4 * e, (-3 + 0.5) * e);
    if (quad) s += e * Eigen::Vector3d(2 * x.x() - 2 * x.y(), x.y() + x.x(), -2 * x.x() + x.y());
    return s;
  };
  auto exact_s = [&](const Eigen::Vector2d& x) -> Eigen::Vector3d { return material.stress(strain(x)); };
  // sigma is linear for the quadratic field: b = -div sigma is constant, from D and the strain gradients.
  const Eigen::Matrix3d D = material.D();
  const Eigen::Vector3d dsdx = quad ? Eigen::Vector3d(D * Eigen::Vector3d(2, 1, -2) * e) : Eigen::Vector3d::Zero();
  const Eigen::Vector3d dsdy = quad ? Eigen::Vector3d(D * Eigen::Vector3d(-2, 1, 1) * e) : Eigen::Vector3d::Zero();
  const Eigen::Vector2d body = Eigen::Vector2d(-(dsdx[0] + dsdy[2]), -(dsdx[2] + dsdy[1])) / L;
  auto traction = [&](const Eigen::Vector2d& x, const Eigen::Vector2d& n) -> Eigen::Vector2d {
    const Eigen::Vector3d s = exact_s(x);
    return {s[0] * n.x() + s[2] * n.y(), s[2] * n.x() + s[1] * n.y()};
  };
  const int c = p.cells, g = p.gauss;
  efg::ElasticityAssembler<MLS> a(mls, material, efg::test::rectangle_rule(0, L, 0, L, c, c, g));
  if (p.consistency > 0) a.use_consistent_integration(efg::test::rectangle_boundary(0, L, 0, L, c, c, g), p.consistency);
  const efg::SparseMatrix K = a.stiffness();
  Eigen::VectorXd R = a.traction(efg::test::segment_rule({L, 0}, {L, L}, c, g, {1, 0}), traction) +
                      a.traction(efg::test::segment_rule({0, L}, {L, L}, c, g, {0, 1}), traction);
  if (quad) R += a.body_force([&](const Eigen::Vector2d&) { return body; });
  const auto left = efg::test::segment_rule({0, 0}, {0, L}, c, g, {-1, 0});
  const auto bottom = efg::test::segment_rule({0, 0}, {L, 0}, c, g, {0, -1});
  efg::PenaltyTerms bc;
  if (p.nitsche) {
    std::vector<efg::NitscheCondition> conditions(2);
    conditions[0].boundary = left;
    conditions[1].boundary = bottom;
    conditions[0].value = conditions[1].value = exact_u;
    bc = efg::nitsche_terms(a, conditions, efg::NitscheParameter{}, K);
  } else {
    std::vector<efg::DisplacementCondition> conditions(2);
    conditions[0] = {left.points, left.weights, exact_u};
    conditions[1] = {bottom.points, bottom.weights, exact_u};
    bc = a.penalty(conditions, {}, efg::Penalty::relative(p.penalty), K);
  }
  const efg::SparseMatrix A = K + bc.K;
  Eigen::VectorXd U;
  if (p.consistency > 0 && p.nitsche) {  // symmetric but for the correction: the near-symmetric solver
    efg::NearSymmetricSolver<> solver(A);
    EXPECT_EQ(solver.info(), Eigen::Success) << solver.report().message;
    U = solver.solve(R + bc.R);
  } else if (p.consistency > 0) {
    efg::SparseLUSolver lu(A);
    EXPECT_EQ(lu.info(), Eigen::Success) << lu.report().message;
    U = lu.solve(R + bc.R);
  } else {
    efg::SparseSPDSolver solver(A);
    EXPECT_EQ(solver.info(), Eigen::Success) << solver.report().message;
    U = solver.solve(R + bc.R);
  }
  const efg::ElasticField<MLS> field(mls, material, U);
  const auto q = efg::test::rectangle_rule(0, L, 0, L, 30, 30, 6);
  return efg::error_norms(field, q.points, q.weights, exact_u, exact_s).relative_energy();
}

// The patch test: <= 1e-5 relative energy error with 4 x 4 Gauss on the irregular cloud.
// Plain Gauss misses it by the quadrature error (measured 4.8e-2, 4.8e-3, 1.1e-3, 9.3e-5 for
// 2x2 ... 8x8) and improves with the Gauss order; the corrected rule removes it at every
// order, leaving the penalty's O(1/f) and round-off (measured 2.1e-6, 1.2e-6, 6.3e-7, 7.5e-7).
TEST(ConsistentIntegration, LinearPatchTestAtLowGaussOrders) {
  double previous_plain = 1;
  for (int g : {2, 3, 4, 8}) {
    const double plain = patch_error<Linear, efg::LinearBasis<2>>({g, 10, 0, 1});
    const double vci = patch_error<Linear, efg::LinearBasis<2>>({g, 10, 1, 1});
    std::printf("  linear patch, %dx%d Gauss: relative energy error %.2e plain, %.2e consistent\n", g, g, plain, vci);
    EXPECT_LE(vci, 1e-5) << g << "x" << g;
    EXPECT_GT(plain, 50 * vci) << g << "x" << g;
    EXPECT_LT(plain, previous_plain / 2) << g << "x" << g;
    previous_plain = plain;
  }
}

// The penalty is what remains: f = 1e6 leaves ~10x the error of f = 1e8 (O(1/f) until the
// round-off of the stiffer system takes over).
TEST(ConsistentIntegration, PatchTestResidualIsThePenalty) {
  PatchSetting soft{4, 10, 1, 1}, stiff{4, 10, 1, 1};
  soft.penalty = 1e6;
  stiff.penalty = 1e8;
  const double e6 = patch_error<Linear, efg::LinearBasis<2>>(soft), e8 = patch_error<Linear, efg::LinearBasis<2>>(stiff);
  std::printf("  linear patch, 4x4, consistent: f = 1e6 %.2e, f = 1e8 %.2e\n", e6, e8);
  EXPECT_GT(e6, 5 * e8);
}

// Both halves consistent: Nitsche's method (default beta) supplies the reactions exactly and the
// corrected quadrature the divergence identity, so the linear patch test is passed to round-off
// at any Gauss order (measured 1.3e-12 at 2x2, 4.0e-10 at 4x4: round-off of the solve), where
// Nitsche alone keeps the quadrature error (1.4e-3 at 4x4) and the penalty its O(1/f).
TEST(ConsistentIntegration, WithNitschePatchTestIsRoundOff) {
  for (int g : {2, 4}) {
    PatchSetting both{g, 10, 1, 1}, alone{g, 10, 0, 1};
    both.nitsche = alone.nitsche = true;
    const double e = patch_error<Linear, efg::LinearBasis<2>>(both), n = patch_error<Linear, efg::LinearBasis<2>>(alone);
    std::printf("  linear patch, %dx%d Gauss, Nitsche: %.2e consistent, %.2e plain\n", g, g, e, n);
    EXPECT_LE(e, 1e-9) << g << "x" << g;
    EXPECT_GT(n, 1e-4) << g << "x" << g;
  }
}

// Extreme coordinates: every length scaled by 1e-6 and 1e6 (offsets kept at 0, the local
// coordinates of the correction are (x - x_I) / s_I): the corrections are scale-free, so the
// patch test errors match the unit-square ones to a few per cent (quadratic, order 2, 3x3: the
// measured 1.2e-6 at scale 1).
TEST(ConsistentIntegration, ScaleInvariantAtExtremeCoordinates) {
  PatchSetting base{3, 10, 2, 2};
  const double reference = patch_error<Quadratic, efg::QuadraticBasis<2>>(base);
  for (double scale : {1e-6, 1e6}) {
    PatchSetting scaled = base;
    scaled.scale = scale;
    const double e = patch_error<Quadratic, efg::QuadraticBasis<2>>(scaled);
    std::printf("  quadratic patch, 3x3, order 2, lengths x %.0e: %.3e (unit square %.3e)\n", scale, e, reference);
    EXPECT_LE(e, 1e-5);
    EXPECT_NEAR(e, reference, 0.1 * reference);
  }
}

// A quadratic field with the quadratic basis (body force -div sigma, exact tractions): order 2
// makes it exact at 2x2 ... 4x4 (measured 7.0e-8, 1.2e-6, 2.5e-6: the penalty's level), order 1
// only removes part of the quadrature error (7.1e-3, 3.0e-4, 1.4e-4) and plain Gauss none
// (7.0e-2, 4.2e-3, 9.7e-4).
TEST(ConsistentIntegration, QuadraticPatchTest) {
  for (int g : {2, 3, 4}) {
    const double plain = patch_error<Quadratic, efg::QuadraticBasis<2>>({g, 10, 0, 2});
    const double order1 = patch_error<Quadratic, efg::QuadraticBasis<2>>({g, 10, 1, 2});
    const double order2 = patch_error<Quadratic, efg::QuadraticBasis<2>>({g, 10, 2, 2});
    std::printf("  quadratic patch, %dx%d Gauss: %.2e plain, %.2e order 1, %.2e order 2\n", g, g, plain, order1, order2);
    EXPECT_LE(order2, 1e-5) << g << "x" << g;
    EXPECT_GT(order1, 20 * order2) << g << "x" << g;
    EXPECT_GT(plain, 100 * order2) << g << "x" << g;
  }
}

// The jittered cantilever with the quadratic basis and 3 x 3 Gauss: plain quadrature stalls
// (energy 9.3e-3, 5.4e-3, 5.6e-3 on 17x5, 33x9, 65x17 nodes); order-2 consistency restores the
// convergence (7.6e-3, 4.1e-3, 8.9e-4: rate 2.2 on the last step) and matches 6 x 6 plain Gauss
// (8.0e-3, 4.0e-3, 9.9e-4) with a quarter of the points.
TEST(ConsistentIntegration, RestoresQuadraticConvergenceAtThreeByThree) {
  auto run = [](int gauss, int consistency, int r) {
    efg::test::CantileverSettings s;
    s.nx = 16 * r + 1;
    s.ny = 4 * r + 1;
    s.jitter = 0.3;
    s.gauss = gauss;
    s.dmax = 2.6;
    s.consistency = consistency;
    const auto res = efg::test::solve_cantilever<efg::QuadraticBasis<2>>(s);
    EXPECT_TRUE(res.solved) << res.factor.message;
    return res.errors.relative_energy();
  };
  const double p2 = run(3, 0, 2), p4 = run(3, 0, 4), v2 = run(3, 2, 2), v4 = run(3, 2, 4), g6 = run(6, 0, 4);
  std::printf("  jittered quadratic cantilever: 3x3 plain %.3e -> %.3e, 3x3 consistent %.3e -> %.3e, 6x6 plain %.3e\n",
              p2, p4, v2, v4, g6);
  EXPECT_GE(std::log2(v2 / v4), 1.8);
  EXPECT_LE(std::log2(p2 / p4), 0.5);
  EXPECT_LT(v4, 1.2 * g6);
}

// The correction is computed once and reused; a mass matrix needs none; results do not depend
// on the thread count (bitwise); K is no longer symmetric, but only by the correction's size.
TEST(ConsistentIntegration, CachedDeterministicAndOnlyForStiffness) {
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 1, 0, 1, 9, 9, 0.3, 11);
  const Linear mls = efg::test::make_mls<efg::LinearBasis<2>>(nodes, 2.0);
  const efg::Elasticity2D material{efg::PlaneStress{1.0, 0.3}};
  auto build = [&](int threads) {
    efg::AssemblyOptions o;
    o.threads = threads;
    o.chunk = 37;  // several chunks
    efg::ElasticityAssembler<Linear> a(mls, material, efg::test::rectangle_rule(0, 1, 0, 1, 8, 8, 3), o);
    a.use_consistent_integration(efg::test::rectangle_boundary(0, 1, 0, 1, 8, 8, 3));
    return a;
  };
  auto a1 = build(1), a3 = build(3);
  EXPECT_FALSE(a1.symmetric_stiffness());
  EXPECT_EQ(a1.consistency_order(), 1);
  const efg::SparseMatrix M = a1.mass();
  EXPECT_EQ(a1.report().consistency_corrections, 0);
  const efg::SparseMatrix K1 = a1.stiffness(), K1b = a1.stiffness(), K3 = a3.stiffness();
  EXPECT_EQ(a1.report().consistency_corrections, 1);
  ASSERT_EQ(K1.nonZeros(), K3.nonZeros());
  for (Index k = 0; k < K1.nonZeros(); ++k) {
    ASSERT_EQ(K1.valuePtr()[k], K3.valuePtr()[k]);
    ASSERT_EQ(K1.valuePtr()[k], K1b.valuePtr()[k]);
  }
  const double asym = efg::SparseMatrix(K1 - efg::SparseMatrix(K1.transpose())).norm() / K1.norm();
  std::printf("  |K - K^T| / |K| = %.2e\n", asym);
  EXPECT_GT(asym, 1e-6);
  EXPECT_LT(asym, 0.1);
  EXPECT_LT(efg::SparseMatrix(M - efg::SparseMatrix(M.transpose())).norm(), 1e-15 * M.norm());
}

// The correction pass's shape functions kept for the stiffness (AssemblyOptions::reuse_bytes):
// the same K bit for bit whether all, some leading chunks or none are kept, and each kept
// chunk is one evaluation fewer.
TEST(ConsistentIntegration, KeptShapeFunctionsGiveTheSameStiffness) {
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 1, 0, 1, 9, 9, 0.3, 13);
  const Quadratic mls = efg::test::make_mls<efg::QuadraticBasis<2>>(nodes, 2.6);
  const efg::Elasticity2D material{efg::PlaneStress{1.0, 0.3}};
  const auto domain = efg::test::rectangle_rule(0, 1, 0, 1, 8, 8, 3);
  const Index chunk = 37, points = domain.size();
  // Bytes of the first two chunks' values and gradients: 3 doubles per node-point entry.
  std::size_t two_chunks = 0;
  for (Index q = 0; q < 2 * chunk; ++q) two_chunks += 3 * sizeof(double) * mls.cloud().covering(domain.points.col(q)).size();
  struct Case {
    std::size_t budget;
    Index kept_points;
  };
  const Case cases[] = {{0, 0}, {two_chunks, 2 * chunk}, {two_chunks - 1, chunk}, {std::size_t{1} << 30, points}};
  efg::SparseMatrix reference;
  for (const Case& c : cases) {
    efg::AssemblyOptions o;
    o.threads = 2;
    o.chunk = chunk;
    o.reuse_bytes = c.budget;
    efg::ElasticityAssembler<Quadratic> a(mls, material, domain, o);
    a.use_consistent_integration(efg::test::rectangle_boundary(0, 1, 0, 1, 8, 8, 3), 2);
    const efg::SparseMatrix K = a.stiffness();
    EXPECT_EQ(a.report().gradient_evaluations, 2 * points - c.kept_points) << "budget " << c.budget;
    if (reference.size() == 0) {
      reference = K;
      continue;
    }
    ASSERT_EQ(K.nonZeros(), reference.nonZeros());
    for (Index k = 0; k < K.nonZeros(); ++k) ASSERT_EQ(K.valuePtr()[k], reference.valuePtr()[k]) << "budget " << c.budget;
  }
}

TEST(ConsistentIntegration, RejectsBadInput) {
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 1, 0, 1, 11, 11);
  const Linear lin = efg::test::make_mls<efg::LinearBasis<2>>(nodes, 2.0);
  const efg::Elasticity2D material{efg::PlaneStress{1.0, 0.3}};
  const auto domain = efg::test::rectangle_rule(0, 1, 0, 1, 10, 10, 2);
  const auto boundary = efg::test::rectangle_boundary(0, 1, 0, 1, 10, 10, 2);
  efg::ElasticityAssembler<Linear> a(lin, material, domain);
  using efg::test::error_of;
  EXPECT_NE(error_of([&] { a.consistency_corrections(); }).find("consistent integration is off"), std::string::npos);
  EXPECT_NE(error_of([&] { a.use_consistent_integration(boundary, 3); }).find("order = 3"), std::string::npos);
  EXPECT_NE(error_of([&] { a.use_consistent_integration(boundary, 2); }).find("this basis has order 1"),
            std::string::npos);
  efg::WeightedPoints2D no_normals{boundary.points, boundary.weights, {}};
  EXPECT_NE(error_of([&] { a.use_consistent_integration(no_normals); }).find("normals"), std::string::npos);
  efg::WeightedPoints2D skewed = boundary;
  skewed.normals.col(3) *= 2;
  EXPECT_NE(error_of([&] { a.use_consistent_integration(skewed); }).find("normal 3"), std::string::npos);
  EXPECT_NE(error_of([&] { a.use_consistent_integration(efg::WeightedPoints2D{}); }).find("empty"), std::string::npos);
  EXPECT_EQ(a.consistency_order(), 0);  // nothing changed by the rejected calls

  // Order 2 needs three non-collinear integration points in each support that has any: with
  // one Gauss point per cell of five node spacings most supports hold a single point.
  const Quadratic quad = efg::test::make_mls<efg::QuadraticBasis<2>>(nodes, 2.6);
  efg::ElasticityAssembler<Quadratic> q(quad, material, efg::test::rectangle_rule(0, 1, 0, 1, 2, 2, 1));
  q.use_consistent_integration(efg::test::rectangle_boundary(0, 1, 0, 1, 2, 2, 1), 2);
  const std::string m = error_of([&] { q.stiffness(); });
  EXPECT_NE(m.find("do not determine its correction"), std::string::npos) << m;
}

}  // namespace
