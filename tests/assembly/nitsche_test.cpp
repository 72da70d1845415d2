// Nitsche's method for essential conditions (efg/assembly/nitsche.hpp): the consistency
// identity, symmetry and definiteness, the patch test against the penalty, the Timoshenko
// cantilever against the penalty, the beta sweep and bad input.
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "assembly/efg_problems.hpp"
#include "efg/assembly/nitsche.hpp"
#include "support/error_of.hpp"
#include "support/fpe_guard.hpp"

namespace {

using efg::Index;
using Linear = efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline>;
using Vec2 = Eigen::Vector2d;

using efg::test::error_of;

using efg::test::max_abs;

// A linear field on the unit square: u* = u0 + G x, constant strain and stress.
struct LinearField {
  efg::Elasticity2D material{efg::PlaneStrain{1000.0, 0.3}};
  Vec2 displacement(const Vec2& x) const {
    return {1e-3 * (1 + 2 * x.x() - 3 * x.y()), 1e-3 * (-2 + 0.5 * x.x() + 4 * x.y())};
  }
  Eigen::Vector3d strain() const { return {2e-3, 4e-3, (-3 + 0.5) * 1e-3}; }
  Eigen::Vector3d stress() const { return material.stress(strain()); }
  Vec2 traction(const Vec2& n) const {
    const Eigen::Vector3d s = stress();
    return {s[0] * n.x() + s[2] * n.y(), s[2] * n.x() + s[1] * n.y()};
  }
};

/// The unit square with the 11 x 11 patch-test cloud (interior nodes jittered by up to 0.35
/// spacings), cells of the given count with n x n Gauss points.
struct Patch {
  LinearField field;
  Eigen::Matrix2Xd nodes;
  Linear mls;
  efg::ElasticityAssembler<Linear> assembler;
  efg::SparseMatrix K;
  Eigen::VectorXd R;  // exact tractions on x = 1 and y = 1
  efg::WeightedPoints2D left, bottom;
  int cells;

  Patch(int cells_, int gauss, double jitter = 0.35, double dmax = 2.0)
      : nodes(efg::test::grid_cloud(0, 1, 0, 1, 11, 11, jitter, 3)),
        mls(efg::test::make_mls<efg::LinearBasis<2>>(nodes, dmax)),
        assembler(mls, field.material, efg::test::rectangle_rule(0, 1, 0, 1, cells_, cells_, gauss)),
        K(assembler.stiffness()),
        left(efg::test::segment_rule({0, 0}, {0, 1}, cells_, gauss, {-1, 0})),
        bottom(efg::test::segment_rule({0, 0}, {1, 0}, cells_, gauss, {0, -1})),
        cells(cells_) {
    auto t = [&](const Vec2&, const Vec2& n) { return field.traction(n); };
    R = assembler.traction(efg::test::segment_rule({1, 0}, {1, 1}, cells, gauss, {1, 0}), t) +
        assembler.traction(efg::test::segment_rule({0, 1}, {1, 1}, cells, gauss, {0, 1}), t);
  }
  efg::PrescribedValue exact() const {
    return [f = field](const Vec2& x) { return f.displacement(x); };
  }
  std::vector<efg::NitscheCondition> nitsche_conditions() const {
    return {efg::NitscheCondition{left, exact()}, efg::NitscheCondition{bottom, exact()}};
  }
  Eigen::VectorXd exact_parameters() const {
    Eigen::VectorXd U(2 * nodes.cols());
    for (Index I = 0; I < nodes.cols(); ++I) U.segment<2>(2 * I) = field.displacement(nodes.col(I));
    return U;
  }
  // Relative energy error of the solution of (K + T.K) U = R + T.R (< 0: not factorised).
  double energy_error(const efg::PenaltyTerms& T, efg::FactorReport* report = nullptr) const {
    efg::SparseSPDSolver solver(efg::SparseMatrix(K + T.K));
    if (report) *report = solver.report();
    if (solver.info() != Eigen::Success) return -1;
    const efg::ElasticField<Linear> u(mls, field.material, solver.solve(R + T.R));
    const auto q = efg::test::rectangle_rule(0, 1, 0, 1, 30, 30, 6);
    const Eigen::Vector3d s = field.stress();
    return efg::error_norms(
               u, q.points, q.weights, [&](const Vec2& x) { return field.displacement(x); },
               [&](const Vec2&) { return s; })
        .relative_energy();
  }
};

// 1. Consistency identity. The linear basis reproduces u* and its gradients exactly, so with
// g = u* the symmetric term (sigma(Phi_I) n)^T P (u^h - g) and the beta term vanish and
//   K^N U* - R^N = - sum_b w_b Phi_I(b) P sigma* n_b
// exactly in exact arithmetic, for any beta. Round-off of the sums (and of the reproduced
// values, ~1e-15): 1e-12 relative to the beta-term magnitude |R^N| (which is much larger than
// the right-hand side at the default beta, so this checks that it cancels).
TEST(Nitsche, ConsistencyIdentityForLinearField) {
  Patch patch(10, 4);
  for (const efg::ComponentMask mask : {efg::ComponentMask::both(), efg::ComponentMask::only_x(), efg::ComponentMask::only_y()}) {
    std::vector<efg::NitscheCondition> conditions = patch.nitsche_conditions();
    for (auto& c : conditions) c.components = mask;
    for (double f : {efg::default_nitsche_factor, 1e4}) {
      const efg::PenaltyTerms T = efg::nitsche_terms(patch.assembler, conditions, efg::NitscheParameter::relative(f), patch.K);
      Eigen::VectorXd expected = Eigen::VectorXd::Zero(patch.assembler.dof_count());
      for (const auto& c : conditions) {
        for (Index b = 0; b < c.boundary.size(); ++b) {
          const auto shape = patch.mls.evaluate(c.boundary.points.col(b), 0);
          const Vec2 t = patch.field.traction(c.boundary.normals.col(b));
          for (Index k = 0; k < shape.size(); ++k)
            for (int r = 0; r < 2; ++r)
              if (mask[r]) expected[2 * shape.node(k) + r] -= c.boundary.weights[b] * shape.value(k) * t[r];
        }
      }
      const Eigen::VectorXd got = T.K * patch.exact_parameters() - T.R;
      EXPECT_LT((got - expected).norm(), 1e-12 * T.R.norm()) << "mask " << mask.x << mask.y << " f " << f;
      EXPECT_GT(expected.norm(), 1e-6 * T.R.norm());  // the identity is not 0 = 0 within the tolerance
    }
  }
}

// 2. K^N is symmetric (the two consistency products are summed in swapped order: bitwise
// symmetric, asserted to round-off 1e-15 relative), independent of the thread count (bitwise),
// and K + K^N is positive definite at the default beta on the jittered cloud: the factorisation
// succeeds with a relative pivot far above the singular tolerance (measured 7.9e-2; 1e-8
// asserted, a near-singular system would sit at ~1e-14).
TEST(Nitsche, SymmetricDeterministicAndPositiveDefinite) {
  Patch patch(10, 4);
  const auto conditions = patch.nitsche_conditions();
  const efg::PenaltyTerms T = efg::nitsche_terms(patch.assembler, conditions, efg::NitscheParameter{}, patch.K);
  const efg::SparseMatrix Tt = T.K.transpose();
  EXPECT_LE(max_abs(T.K - Tt), 1e-15 * max_abs(T.K));
  const efg::PenaltyTerms T2 = efg::nitsche_terms(patch.assembler, conditions, efg::NitscheParameter{}, patch.K, 2);
  ASSERT_EQ(T2.K.nonZeros(), T.K.nonZeros());
  EXPECT_TRUE(std::equal(T.K.valuePtr(), T.K.valuePtr() + T.K.nonZeros(), T2.K.valuePtr()));
  EXPECT_TRUE(T.R == T2.R);
  efg::SparseSPDSolver solver(efg::SparseMatrix(patch.K + T.K));
  ASSERT_EQ(solver.info(), Eigen::Success) << solver.report().message;
  std::printf("  default beta, jittered patch: smallest relative pivot %.2e\n", solver.report().relative_pivot);
  EXPECT_GT(solver.report().relative_pivot, 1e-8);
}


/// The Timoshenko cantilever (as efg::test::solve_cantilever: plane stress, L = 48, D = 12,
/// 4x4 Gauss on cells of one spacing, dmax 2, linear basis), stated with the problem layer and
/// its rules passed in; one stiffness shared by the penalty and Nitsche solutions, whose
/// parameters the tests sweep (so the essential terms come from the model's assembler).
template <class Basis>
struct BeamOf {
  using Model = efg::ElasticityModel<Basis>;
  using MLS = typename Model::MLS;
  efg::TimoshenkoCantilever beam;
  efg::Elasticity2D material{efg::PlaneStress{3e7, 0.3}};
  efg::WeightedPoints2D fixed;
  efg::WeightedPoints2D error_rule;
  Model model;
  const MLS& mls;
  efg::ElasticityAssembler<MLS>& assembler;
  efg::SparseMatrix K;
  Eigen::VectorXd R;

  BeamOf(int nx, int ny, double jitter = 0, double dmax = 2.0)
      : fixed(efg::test::segment_rule({0, -6}, {0, 6}, ny - 1, 4, {-1, 0})),
        error_rule(efg::test::rectangle_rule(0, 48, -6, 6, nx - 1, ny - 1, 5)),
        model(statement(nx, ny, jitter, dmax)),
        mls(model.approximant()),
        assembler(model.assembler()),
        K(model.stiffness()),
        R(model.load()) {}
  efg::ElasticityProblem statement(int nx, int ny, double jitter, double dmax) const {
    efg::ElasticityProblem p(efg::Domain2D::rectangle({0, -6}, {48, 6}), material);
    p.nodes = efg::test::grid_cloud(0, 48, -6, 6, nx, ny, jitter);
    p.spacing = 48.0 / (nx - 1);
    p.support.dmax = dmax;
    p.domain_points = efg::test::rectangle_rule(0, 48, -6, 6, nx - 1, ny - 1, 4);
    p.tractions.push_back({efg::boundary_tag::right, [b = beam](const Vec2& x, const Vec2& n) { return b.traction(x, n); },
                           efg::test::segment_rule({48, -6}, {48, 6}, ny - 1, 4, {1, 0})});
    p.displacements.push_back({efg::boundary_tag::left, exact(), efg::ComponentMask::both(), fixed});
    return p;
  }
  efg::PrescribedValue exact() const {
    return [b = beam](const Vec2& x) { return b.displacement(x); };
  }
  efg::PenaltyTerms nitsche(const efg::NitscheParameter& beta) const {
    return efg::nitsche_terms(assembler, {efg::NitscheCondition{fixed, exact()}}, beta, K);
  }
  efg::PenaltyTerms penalty(double f) {
    return assembler.penalty({efg::DisplacementCondition{fixed.points, fixed.weights, exact()}}, {},
                             efg::Penalty::relative(f), K);
  }
  struct Run {
    efg::FactorReport factor;
    bool solved = false;
    efg::ErrorNorms errors;
    Eigen::VectorXd U;
  };
  Run solve(const efg::PenaltyTerms& T) const {
    Run run;
    efg::SparseSPDSolver solver(efg::SparseMatrix(K + T.K));
    run.factor = solver.report();
    if (solver.info() != Eigen::Success) return run;
    run.solved = true;
    run.U = solver.solve(R + T.R);
    const efg::ElasticField<MLS> u(mls, material, run.U);
    run.errors = efg::error_norms(
        u, error_rule.points, error_rule.weights, [&](const Vec2& x) { return beam.displacement(x); },
        [&](const Vec2& x) { return beam.stress(x); });
    return run;
  }
};
using Beam = BeamOf<efg::LinearBasis<2>>;

// The smallest relative factor f in [lo, hi] for which K + K^N factorises (ok(f) true), by
// bisection in log f to 0.1%; ok(hi) must hold.
double stable_bound(const std::function<bool(double)>& ok, double lo, double hi) {
  for (int k = 0; k < 14; ++k) {
    const double mid = std::sqrt(lo * hi);
    (ok(mid) ? hi : lo) = mid;
  }
  return hi;
}

double relative_difference(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).norm() / b.norm(); }

// 3. Patch test (the set-up of tests/assembly/elasticity_test.cpp: jittered 11 x 11 cloud,
// u* prescribed on x = 0 and y = 0, exact tractions on x = 1 and y = 1). The linear basis
// reproduces u*, so the only errors are the quadrature error of the background cells and, for
// the penalty, its O(1/f) consistency error. Expected: the penalty needs f = 1e8 to reach the
// quadrature level (at f = 1e5 its error is several times larger), Nitsche reaches the same
// level with the default f, because it is consistent. Measured (relative energy error):
//   cells = spacing,   4x4: penalty 1e5 1.25e-3  penalty 1e8 1.14e-3  Nitsche 1.36e-3
//   cells = spacing/3, 4x4: penalty 1e5 5.24e-5  penalty 1e8 2.29e-5  Nitsche 2.69e-5
//   cells = spacing/3, 8x8: penalty 1e5 4.77e-5  penalty 1e8 2.00e-6  Nitsche 2.38e-6
// Asserted: Nitsche within a factor 1.5 of the penalty at 1e8 (measured 1.17-1.19: the
// quadrature error also enters Nitsche's boundary traction term, which the penalty does not
// have), and on the finer cells the penalty at 1e5 at least 2x worse than at 1e8 (so the
// comparison is not between two equal numbers; on the coarse cells the quadrature error hides
// the penalty's O(1/f)).
TEST(Nitsche, PatchTestAtDefaultBeta) {
  for (const auto& [cells, gauss] : {std::pair{10, 4}, std::pair{30, 4}, std::pair{30, 8}}) {
    Patch patch(cells, gauss);
    auto penalty = [&](double f) {
      return patch.assembler.penalty({efg::DisplacementCondition{patch.left.points, patch.left.weights, patch.exact()},
                                      efg::DisplacementCondition{patch.bottom.points, patch.bottom.weights, patch.exact()}},
                                     {}, efg::Penalty::relative(f), patch.K);
    };
    const double p5 = patch.energy_error(penalty(1e5)), p8 = patch.energy_error(penalty(1e8));
    const double nitsche = patch.energy_error(
        efg::nitsche_terms(patch.assembler, patch.nitsche_conditions(), efg::NitscheParameter{}, patch.K));
    std::printf("  patch test, %d x %d cells, %dx%d Gauss: energy error penalty f=1e5 %.3e, f=1e8 %.3e; Nitsche (default "
                "f=%g) %.3e\n", cells, cells, gauss, gauss, p5, p8, efg::default_nitsche_factor, nitsche);
    ASSERT_GT(nitsche, 0) << "not factorised";
    EXPECT_LE(nitsche, 1.5 * p8) << cells << " cells, " << gauss << " Gauss";
    if (cells == 30) {
      EXPECT_GE(p5, 2 * p8) << cells << " cells, " << gauss << " Gauss";
    }
  }
}

// One-component conditions in a solve: uniaxial tension s of the jittered unit square held by
// symmetry conditions u_x = 0 on x = 0 and u_y = 0 on y = 0 (no other support; they remove all
// rigid modes), traction (s, 0) on x = 1. The exact field is linear, u = (eps_xx x, eps_yy y);
// only the masked components of traction and displacement enter the Nitsche terms, the free
// tangential ones keep their natural (zero-traction) condition. Expected: the quadrature level
// of the patch test, as reached by the penalty at f = 1e8 (measured: Nitsche 1.88e-5, penalty
// 1.78e-5 on 30 x 30 cells, 4x4 Gauss); asserted within 1.5x of the penalty and below 1e-4.
TEST(Nitsche, SymmetryConditionsInTension) {
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 1, 0, 1, 11, 11, 0.35, 3);
  const Linear mls = efg::test::make_mls<efg::LinearBasis<2>>(nodes, 2.0);
  const efg::Elasticity2D material{efg::PlaneStrain{1000.0, 0.3}};
  const double s = 2.0;
  const Eigen::Vector3d stress(s, 0, 0), strain = material.D().inverse() * stress;
  auto exact_u = [&](const Vec2& x) -> Vec2 { return {strain[0] * x.x(), strain[1] * x.y()}; };
  const int cells = 30, gauss = 4;
  efg::ElasticityAssembler<Linear> a(mls, material, efg::test::rectangle_rule(0, 1, 0, 1, cells, cells, gauss));
  const efg::SparseMatrix K = a.stiffness();
  const Eigen::VectorXd R = a.traction(efg::test::segment_rule({1, 0}, {1, 1}, cells, gauss, {1, 0}),
                                       [&](const Vec2&, const Vec2&) { return Vec2(s, 0); });
  const auto left = efg::test::segment_rule({0, 0}, {0, 1}, cells, gauss, {-1, 0});
  const auto bottom = efg::test::segment_rule({0, 0}, {1, 0}, cells, gauss, {0, -1});
  auto energy_error = [&](const efg::PenaltyTerms& T) {
    efg::SparseSPDSolver solver(efg::SparseMatrix(K + T.K));
    EXPECT_EQ(solver.info(), Eigen::Success) << solver.report().message;
    if (solver.info() != Eigen::Success) return 1.0;
    const efg::ElasticField<Linear> u(mls, material, solver.solve(R + T.R));
    const auto q = efg::test::rectangle_rule(0, 1, 0, 1, 30, 30, 6);
    return efg::error_norms(u, q.points, q.weights, exact_u, [&](const Vec2&) { return stress; }).relative_energy();
  };
  const double nitsche = energy_error(efg::nitsche_terms(
      a, {{left, efg::zero_displacement(), efg::ComponentMask::only_x()}, {bottom, efg::zero_displacement(), efg::ComponentMask::only_y()}},
      efg::NitscheParameter{}, K));
  const double penalty = energy_error(a.penalty(
      {efg::DisplacementCondition{left.points, left.weights, efg::zero_displacement(), efg::ComponentMask::only_x()},
       efg::DisplacementCondition{bottom.points, bottom.weights, efg::zero_displacement(), efg::ComponentMask::only_y()}},
      {}, efg::Penalty::relative(1e8), K));
  std::printf("  symmetry conditions, uniaxial tension: energy error Nitsche %.3e, penalty f=1e8 %.3e\n", nitsche, penalty);
  EXPECT_LE(nitsche, 1.5 * penalty);
  EXPECT_LT(nitsche, 1e-4);
}

// 4. Timoshenko cantilever, 33 x 9, 65 x 17, 129 x 33 nodes (regular, and jittered by 0.3
// spacings), Nitsche at the default f against the penalty at its default f = 1e5; on the
// regular clouds also against Lagrange multipliers (efg::test::solve_cantilever, collocated at
// the nodes of x = 0), the other consistent method. Measured (relative energy / L2 error):
//   regular    33 x 9    Nitsche 1.389e-2 / 2.97e-4   penalty 1.515e-2 / 7.99e-5   multipliers 1.397e-2 / 2.27e-4
//              65 x 17           5.200e-3 / 4.37e-5           5.493e-3 / 9.01e-6                5.243e-3 / 4.01e-5
//              129 x 33          1.982e-3 / 6.38e-6           2.034e-3 / 1.68e-6                2.008e-3 / 8.03e-6
//   jitter 0.3 33 x 9            4.057e-2 / 1.82e-3           6.792e-2 / 3.21e-3
//              65 x 17           1.941e-2 / 4.14e-4           2.984e-2 / 6.92e-4
//              129 x 33          9.983e-3 / 1.02e-4           1.295e-2 / 1.04e-4
// Expected and asserted: Nitsche's energy error is below the penalty's on every cloud (measured
// margin 2.6% .. 40%), and on the regular cloud its energy rate is within 0.1 of the penalty's
// (Nitsche 1.42, 1.39; penalty 1.46, 1.43: the penalty starts higher and closes in). The
// penalty's L2 error on the regular cloud is lower: f = 1e5 sits at a sweet spot where its
// O(1/f) boundary error cancels part of the discretisation error (its L2 curve over f has a
// sharp minimum there, efg/assembly/penalty.hpp, and the sweep below); Lagrange multipliers,
// consistent like Nitsche, land where Nitsche does, so the L2 check is against them: below 1.5x
// theirs (measured 1.31, 1.09, 0.79) with an L2 rate >= 2.5 (measured 2.76, 2.78). On the
// jittered clouds Nitsche's L2 error is also below the penalty's (measured margin 2% .. 43%);
// rates there are not asserted: a new random cloud per level and the h-independent relative
// quadrature error of cells of one spacing (the patch test's 1.4e-3) make them noisy (Nitsche
// 1.06, 0.96; penalty 1.19, 1.20).
TEST(Nitsche, CantileverAgainstPenaltyAndMultipliers) {
  struct Level {
    double nitsche_energy, nitsche_l2, penalty_energy, penalty_l2;
  };
  for (double jitter : {0.0, 0.3}) {
    std::vector<Level> levels;
    for (int n : {0, 1, 2}) {
      const int nx = 32 * (1 << n) + 1, ny = 8 * (1 << n) + 1;
      Beam b(nx, ny, jitter);
      const auto nit = b.solve(b.nitsche(efg::NitscheParameter{}));
      const auto pen = b.solve(b.penalty(efg::default_penalty_factor));
      ASSERT_TRUE(nit.solved && pen.solved) << nit.factor.message << pen.factor.message;
      levels.push_back({nit.errors.relative_energy(), nit.errors.relative_l2(), pen.errors.relative_energy(),
                        pen.errors.relative_l2()});
      const Level& l = levels.back();
      std::printf("  cantilever %3d x %2d jitter %.1f: Nitsche energy %.4e L2 %.4e | penalty energy %.4e L2 %.4e", nx, ny,
                  jitter, l.nitsche_energy, l.nitsche_l2, l.penalty_energy, l.penalty_l2);
      EXPECT_LT(l.nitsche_energy, l.penalty_energy) << nx << " x " << ny;
      if (jitter == 0) {
        efg::test::CantileverSettings s;
        s.nx = nx;
        s.ny = ny;
        s.lagrange = true;
        const auto lag = efg::test::solve_cantilever<efg::LinearBasis<2>>(s);
        ASSERT_TRUE(lag.solved);
        std::printf(" | multipliers energy %.4e L2 %.4e", lag.errors.relative_energy(), lag.errors.relative_l2());
        EXPECT_LT(l.nitsche_l2, 1.5 * lag.errors.relative_l2()) << nx << " x " << ny;
      } else {
        EXPECT_LT(l.nitsche_l2, l.penalty_l2) << nx << " x " << ny;
      }
      std::printf("\n");
    }
    for (std::size_t k = 1; k < levels.size(); ++k) {
      const double ne = std::log2(levels[k - 1].nitsche_energy / levels[k].nitsche_energy);
      const double pe = std::log2(levels[k - 1].penalty_energy / levels[k].penalty_energy);
      const double nl = std::log2(levels[k - 1].nitsche_l2 / levels[k].nitsche_l2);
      const double pl = std::log2(levels[k - 1].penalty_l2 / levels[k].penalty_l2);
      std::printf("  jitter %.1f, refinement %zu: energy rate Nitsche %.3f penalty %.3f; L2 rate Nitsche %.3f penalty %.3f\n",
                  jitter, k, ne, pe, nl, pl);
      if (jitter == 0) {
        EXPECT_GT(ne, pe - 0.1);
        EXPECT_GE(nl, 2.5);
      }
    }
  }
}

// 5. beta sweep on the cantilever (65 x 17 nodes, regular): f = 1e-3 .. 1e6 and 1e8. Expected:
//  - below the stability bound (measured f* = 9.1 by bisection; mesh-independent: the same on
//    33 x 9 and 129 x 33) K + K^N is indefinite and the solver reports it (not positive
//    definite, with a message), never a silent wrong answer; asserted for f <= 1, and that f*
//    lies in (1, 1e-2 x default): the default keeps two decades of margin. Just above f* the
//    system is still positive definite but the error grows (f = 10: 5.90e-3 against the best
//    5.20e-3), hence the margin;
//  - from ~10 f* on the energy error is flat: f = 1e2 .. 1e4 within 2% of the best (measured
//    0.85%), the default within 1% (measured 0.04%);
//  - for large f Nitsche tends to the penalty with alpha = beta (the beta term dominates the
//    consistency terms) like 1/f: f |U_N - U_P| / |U_P| = 0.22, 0.21, 0.18, 0.27 at f = 1e4,
//    1e5, 1e6, 1e8; asserted in (0.1, 0.5). Both then over-constrain the boundary trace
//    (energy error 1.2e-2 at 1e6, 7.5e-2 at 1e8).
TEST(Nitsche, BetaSweepOnCantilever) {
  Beam b(65, 17);
  std::printf("   f      status                  rel.pivot  energy     L2         |U_N - U_P|/|U_P|\n");
  double best = 1e300, at_default = 0;
  std::vector<double> flat;
  std::vector<double> to_penalty;
  std::vector<int> exponents;
  for (int e = -3; e <= 6; ++e) exponents.push_back(e);
  exponents.push_back(8);
  for (int e : exponents) {
    const double f = std::pow(10.0, e);
    const auto r = b.solve(b.nitsche(efg::NitscheParameter::relative(f)));
    double difference = std::numeric_limits<double>::quiet_NaN();
    if (r.solved && e >= 4) {
      const auto p = b.solve(b.penalty(f));
      if (p.solved) difference = relative_difference(r.U, p.U);
    }
    std::printf("  1e%-3d  %-22s  %9.2e  %.3e  %.3e  %.2e\n", e, efg::to_string(r.factor.status), r.factor.relative_pivot,
                r.solved ? r.errors.relative_energy() : 0.0, r.solved ? r.errors.relative_l2() : 0.0, difference);
    if (e <= 0) {
      EXPECT_FALSE(r.solved) << "f = " << f;
      EXPECT_EQ(r.factor.status, efg::FactorStatus::not_positive_definite) << "f = " << f;
      EXPECT_NE(r.factor.message.find("not positive definite"), std::string::npos);
      continue;
    }
    if (e >= 2) {
      ASSERT_TRUE(r.solved) << r.factor.message;
      EXPECT_TRUE(std::isfinite(r.errors.relative_energy()));
      best = std::min(best, r.errors.relative_energy());
      if (e <= 4) flat.push_back(r.errors.relative_energy());
    }
    if (e >= 4) to_penalty.push_back(f * difference);
  }
  at_default = b.solve(b.nitsche(efg::NitscheParameter{})).errors.relative_energy();
  for (double v : flat) EXPECT_LE(v, 1.02 * best);
  EXPECT_LE(at_default, 1.01 * best);
  ASSERT_EQ(to_penalty.size(), 4u);
  for (double scaled : to_penalty) {
    EXPECT_GT(scaled, 0.1);
    EXPECT_LT(scaled, 0.5);
  }
  const double bound = stable_bound([&](double f) { return b.solve(b.nitsche(efg::NitscheParameter::relative(f))).solved; },
                                    1.0, 1e2);
  std::printf("  stability bound f* = %.3g (default f = %g)\n", bound, efg::default_nitsche_factor);
  EXPECT_GT(bound, 1.0);
  EXPECT_LT(bound, 1e-2 * efg::default_nitsche_factor);
}

// The absolute form is the relative one with beta = f max diag(K) / h spelled out: on a cloud
// whose supports all have one radius h, h(x) = h everywhere and the two give the same terms up
// to the round-off of f max diag(K) / h (1e-13 relative). Also covers a one-component condition.
TEST(Nitsche, AbsoluteBetaMatchesRelative) {
  LinearField field;
  const Eigen::Matrix2Xd nodes = efg::test::grid_cloud(0, 1, 0, 1, 11, 11);
  const double h = 0.25;
  const Linear mls(efg::NodeCloud<2>(nodes, Eigen::VectorXd::Constant(nodes.cols(), h)));
  efg::ElasticityAssembler<Linear> a(mls, field.material, efg::test::rectangle_rule(0, 1, 0, 1, 10, 10, 3));
  const efg::SparseMatrix K = a.stiffness();
  const double f = 50;
  const std::vector<efg::NitscheCondition> conditions{
      {efg::test::segment_rule({0, 0}, {0, 1}, 10, 3, {-1, 0}), efg::zero_displacement(), efg::ComponentMask::only_x()},
      {efg::test::segment_rule({0, 0}, {1, 0}, 10, 3, {0, -1}), [&](const Vec2& x) { return field.displacement(x); }}};
  const auto rel = efg::nitsche_terms(a, conditions, efg::NitscheParameter::relative(f), K);
  const auto abs = efg::nitsche_terms(a, conditions, efg::NitscheParameter::absolute(f * K.diagonal().maxCoeff() / h));
  EXPECT_LT(max_abs(rel.K - abs.K), 1e-13 * max_abs(rel.K));
  EXPECT_LT((rel.R - abs.R).norm(), 1e-13 * rel.R.norm());
}

// 6. Bad input: each case throws efg::Error whose message names the value.
TEST(Nitsche, BadInputNamed) {
  efg::test::FpeTrapsOff guard;
  Patch patch(4, 2);
  const efg::NitscheCondition good{patch.left, patch.exact()};
  auto message = [&](const std::vector<efg::NitscheCondition>& c, const efg::NitscheParameter& beta,
                     const efg::SparseMatrix& K, int threads = 1) {
    return error_of([&] { efg::nitsche_terms(patch.assembler, c, beta, K, threads); });
  };
  const efg::NitscheParameter beta{};
  EXPECT_EQ(message({good}, beta, patch.K), "");  // the reference case is accepted

  efg::NitscheCondition c = good;
  c.value = nullptr;
  EXPECT_NE(message({good, c}, beta, patch.K).find("condition 1 has no value function"), std::string::npos);
  c = good;
  c.components = {false, false};
  EXPECT_NE(message({c}, beta, patch.K).find("condition 0 prescribes no component"), std::string::npos);
  c = good;
  c.boundary.weights.conservativeResize(c.boundary.weights.size() - 1);
  EXPECT_NE(message({c}, beta, patch.K).find("weights; expected one weight per point"), std::string::npos);
  c = good;
  c.boundary.normals.resize(2, 0);
  EXPECT_NE(message({c}, beta, patch.K).find("but 0 normals"), std::string::npos);
  c = good;
  c.boundary.normals.col(3) = Vec2(-2, 0);
  EXPECT_NE(message({c}, beta, patch.K).find("normal 3 = (-2, 0); expected a unit vector"), std::string::npos);
  c = good;
  c.boundary.normals(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message({c}, beta, patch.K).find("normal 2 = (-1, nan)"), std::string::npos);
  c = good;
  c.boundary.weights[1] = -0.5;
  EXPECT_NE(message({c}, beta, patch.K).find("weight 1 = -0.5"), std::string::npos);
  c = good;
  c.boundary.points(0, 4) = std::numeric_limits<double>::infinity();
  EXPECT_NE(message({c}, beta, patch.K).find("point 4 is not finite"), std::string::npos);
  c = good;
  c.boundary.points.col(0) = Vec2(7, 7);
  EXPECT_NE(message({c}, beta, patch.K).find("point 0 (7, 7) is covered by 0 node(s)"), std::string::npos);
  c = good;
  c.value = [](const Vec2&) { return Vec2(std::numeric_limits<double>::quiet_NaN(), 0); };
  EXPECT_NE(message({c}, beta, patch.K).find("prescribed displacement at (0, "), std::string::npos);

  EXPECT_NE(message({good}, efg::NitscheParameter::relative(0), patch.K).find("relative factor f = 0"), std::string::npos);
  EXPECT_NE(message({good}, efg::NitscheParameter::relative(-2), patch.K).find("relative factor f = -2"), std::string::npos);
  EXPECT_NE(message({good}, efg::NitscheParameter::absolute(std::numeric_limits<double>::quiet_NaN()), patch.K)
                .find("absolute beta = nan"),
            std::string::npos);
  EXPECT_NE(message({good}, efg::NitscheParameter::absolute(std::numeric_limits<double>::infinity()), patch.K)
                .find("absolute beta = inf"),
            std::string::npos);
  EXPECT_NE(message({good}, beta, efg::SparseMatrix()).find("relative beta needs the stiffness matrix (242 x 242), got 0 x 0"),
            std::string::npos);
  efg::SparseMatrix small(10, 10);
  EXPECT_NE(message({good}, beta, small).find("got 10 x 10"), std::string::npos);
  efg::SparseMatrix negative = -patch.K;
  EXPECT_NE(message({good}, beta, negative).find("max diag(K) = "), std::string::npos);
  EXPECT_EQ(message({good}, efg::NitscheParameter::absolute(1.0), efg::SparseMatrix()), "");  // absolute needs no K
  EXPECT_NE(message({good}, beta, patch.K, 0).find("threads = 0"), std::string::npos);
}

}  // namespace
