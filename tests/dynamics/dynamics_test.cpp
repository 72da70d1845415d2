// Dynamics of eq. 17: Rayleigh and lumped mass, the dense state space (eqs. 30-34, augmented
// exponential, Van Loan), the modal path (closed-form oscillator steps, dense and Spectra
// modes), Newmark, and a cantilever's frequencies against Euler-Bernoulli. One program: the
// EFG assembly kernels are instantiated here once.
#include <cmath>
#include <cstdio>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unsupported/Eigen/MatrixFunctions>

#include "efg/dynamics/modal.hpp"
#include "efg/dynamics/newmark.hpp"
#include "efg/dynamics/second_order.hpp"
#include "efg/dynamics/sparse_modes.hpp"
#include "efg/dynamics/state_space.hpp"
#include "efg/efg.hpp"
#include "efg/geometry/domain.hpp"
#include "efg/problem/elasticity.hpp"
#include "support/error_of.hpp"

namespace {

using efg::Index;
using efg::test::error_of;
using testing::HasSubstr;
using Eigen::MatrixXd;
using Eigen::VectorXd;

double relative(const MatrixXd& a, const MatrixXd& b) { return (a - b).norm() / std::max(b.norm(), 1e-300); }

// ---- a small EFG cantilever, clamped by penalty at x = 0 ---------------------------------

struct Beam {
  efg::SparseMatrix M, K, Kb;
  Index nodes = 0;
};

// Stated through the problem layer; the model's parts give M and K (one pass) and the clamp.
Beam efg_beam(double L, double D, double spacing, double E = 1.0, double nu = 0.3, double density = 1.0) {
  efg::ElasticityProblem p(efg::Domain2D::rectangle({0, -D / 2}, {L, D / 2}),
                           efg::Elasticity2D{efg::PlaneStress{E, nu}, density});
  p.spacing = spacing;  // grid nodes, one 4 x 4 Gauss cell per spacing
  p.displacements.push_back({efg::boundary_tag::left, efg::zero_displacement()});
  p.penalty = efg::Penalty::relative(1e3);
  efg::ElasticityModel<efg::LinearBasis<2>> model(std::move(p));
  Beam b;
  b.M = model.mass();  // before stiffness(): K comes from the same pass
  b.K = model.stiffness();
  b.Kb = model.essential_terms().K;
  b.nodes = model.nodes().cols();
  return b;
}

const Beam& small_beam() {
  static const Beam beam = efg_beam(4, 1, 0.5);  // 9 x 3 nodes, 54 unknowns
  return beam;
}

// ---- mass and damping ----------------------------------------------------------------------

TEST(Mass, LumpedRowSumsArePositiveAndKeepTheTotalMass) {
  const Beam& b = small_beam();
  const efg::SparseMatrix L = efg::lumped_mass(b.M);
  EXPECT_EQ(L.nonZeros(), L.rows());
  // Partition of unity: the x-unknowns' masses sum to density x area = 4.
  double total_x = 0;
  for (Index i = 0; i < L.rows(); i += 2) total_x += L.coeff(i, i);
  EXPECT_NEAR(total_x, 4.0, 1e-10);
  EXPECT_GT(L.diagonal().minCoeff(), 0);
}

TEST(Mass, LumpedMassNamesTheNodeOfANonPositiveRow) {
  efg::SparseMatrix M(4, 4);
  M.insert(0, 0) = 1, M.insert(1, 1) = 1, M.insert(2, 2) = 1, M.insert(3, 3) = -2, M.insert(3, 2) = 1,
  M.insert(2, 3) = 1;
  M.makeCompressed();
  EXPECT_THAT(error_of([&] { efg::lumped_mass(M); }), HasSubstr("lumped mass of node 1 (unknown 3) is -1"));
  EXPECT_THAT(error_of([&] { efg::lumped_mass(M, 3); }), HasSubstr("3 unknowns per node"));
}

TEST(Damping, RayleighOnOneOrTwoPatterns) {
  const Beam& b = small_beam();
  const efg::SparseMatrix C = efg::rayleigh_damping(b.M, b.K, {0.5, 0.01});
  EXPECT_LT(relative(MatrixXd(C), MatrixXd(0.5 * b.M + 0.01 * b.K)), 1e-15);
  const efg::SparseMatrix stiff = b.K + b.Kb;  // another pattern than M
  const efg::SparseMatrix C2 = efg::rayleigh_damping(b.M, stiff, {0.5, 0.01});
  EXPECT_LT(relative(MatrixXd(C2), MatrixXd(0.5 * b.M + 0.01 * stiff)), 1e-15);
  EXPECT_THAT(error_of([&] { efg::rayleigh_damping(b.M, b.K, {-1, 1}); }), HasSubstr("lambda_1 = -1"));
  EXPECT_THAT(error_of([&] { efg::rayleigh_damping(b.M, efg::SparseMatrix(3, 3), {1, 1}); }),
              HasSubstr("expected square matrices of one size"));
}

TEST(SecondOrder, RefusesAnAsymmetricStiffness) {
  efg::SparseMatrix M(2, 2), K(2, 2);
  M.setIdentity();
  K.insert(0, 0) = 2, K.insert(0, 1) = 1, K.insert(1, 1) = 2;
  K.makeCompressed();
  EXPECT_THAT(error_of([&] { efg::make_second_order_system(M, K, {}, {}); }), HasSubstr("K is not symmetric"));
  EXPECT_THAT(error_of([&] { efg::make_second_order_system(M, K, efg::SparseMatrix(3, 3), {}); }),
              HasSubstr("K^b is 3 x 3"));
}

// ---- the exact oscillator step ---------------------------------------------------------------

using Real = long double;

// The step's six numbers in long double from the textbook closed forms of each regime.
std::vector<Real> textbook_step(Real w2, Real c, Real t) {
  Real a00, a01, a11;
  if (w2 == 0) {
    a00 = 1;
    a01 = c == 0 ? t : -std::expm1(-c * t) / c;
    a11 = std::exp(-c * t);
    const Real b0 = c == 0 ? t * t / 2 : (t - a01) / c;
    return {a00, a01, Real(0), a11, b0, a01};
  }
  const Real w = std::sqrt(w2), zeta = c / (2 * w);
  if (zeta < 1) {
    const Real wd = w * std::sqrt(1 - zeta * zeta), e = std::exp(-zeta * w * t);
    a01 = e * std::sin(wd * t) / wd;
    a00 = e * (std::cos(wd * t) + zeta * w / wd * std::sin(wd * t));
    a11 = e * (std::cos(wd * t) - zeta * w / wd * std::sin(wd * t));
  } else if (zeta == 1) {
    const Real e = std::exp(-w * t);
    a01 = t * e, a00 = e * (1 + w * t), a11 = e * (1 - w * t);
  } else {
    const Real r = w * std::sqrt(zeta * zeta - 1), l1 = -zeta * w + r, l2 = -zeta * w - r;
    a01 = (std::exp(l1 * t) - std::exp(l2 * t)) / (l1 - l2);
    a00 = (l1 * std::exp(l2 * t) - l2 * std::exp(l1 * t)) / (l1 - l2);
    a11 = (l1 * std::exp(l1 * t) - l2 * std::exp(l2 * t)) / (l1 - l2);
  }
  return {a00, a01, -w2 * a01, a11, (1 - a00) / w2, a01};
}

void expect_step_near(const efg::OscillatorStep& s, const std::vector<Real>& r, double tol, const char* what) {
  const double got[6] = {s.a00, s.a01, s.a10, s.a11, s.b0, s.b1};
  const char* names[6] = {"a00", "a01", "a10", "a11", "b0", "b1"};
  for (int i = 0; i < 6; ++i)
    EXPECT_NEAR(got[i], static_cast<double>(r[i]), tol * std::max<double>(std::abs(static_cast<double>(r[i])), 1e-300))
        << what << ": " << names[i];
}

TEST(OscillatorStep, MatchesTheClosedFormOfEveryRegime) {
  struct Case {
    double w2, c, dt;
    const char* what;
  };
  const Case cases[] = {{4, 0.4, 0.3, "under-damped"},         {4, 0.4, 3, "under-damped, long step"},
                        {4, 4, 0.7, "critical"},               {4, 10, 0.7, "over-damped"},
                        {4, 10, 0.01, "over-damped, Taylor"},  {0, 0, 0.5, "free, undamped"},
                        {0, 3, 0.5, "free, damped"},           {0, 3, 5, "free, damped, long"},
                        {1e4, 1, 0.2, "fast, light damping"},  {1e-6, 0, 2, "soft"},
                        {4, 4.0001, 2, "nearly critical"},     {1, 1e3, 1, "heavily over-damped"}};
  for (const Case& k : cases) {
    const efg::OscillatorStep s = efg::exact_oscillator_step(k.w2, k.c, k.dt);
    expect_step_near(s, textbook_step(k.w2, k.c, k.dt), 1e-12, k.what);
  }
}

TEST(OscillatorStep, MatchesTheAugmentedExponentialAcrossTheBranchBoundaries) {
  // Every branch (Taylor, complex pair, real roots) near |z| = 1 and near critical damping.
  for (double w2 : {0.0, 0.01, 0.25, 0.9, 1.0, 1.1, 4.0, 25.0})
    for (double c : {0.0, 0.1, 0.99, 1.0, 1.01, 2.0, 2.0 * std::sqrt(w2), 6.0})
      for (double dt : {0.5, 1.0, 1.3}) {
        Eigen::Matrix3d Z = Eigen::Matrix3d::Zero();
        Z(0, 1) = 1, Z(1, 0) = -w2, Z(1, 1) = -c, Z(1, 2) = 1;
        const Eigen::Matrix3d E = (Z * dt).exp();
        const efg::OscillatorStep s = efg::exact_oscillator_step(w2, c, dt);
        const Eigen::Matrix3d got = (Eigen::Matrix3d() << s.a00, s.a01, s.b0, s.a10, s.a11, s.b1, 0, 0, 1).finished();
        EXPECT_LT((got - E).norm(), 2e-15 * 3 * E.norm()) << "w2 " << w2 << " c " << c << " dt " << dt;
      }
}

TEST(OscillatorStep, StiffModesDecayAndStayFinite) {
  // dt * omega = 1e6 at damping ratios 1e-3 and 10: the mode has fully decayed; only the
  // static response 1 / omega^2 of the held force is left.
  for (double zeta : {1e-3, 10.0}) {
    const double w = 1e6, c = 2 * zeta * w;
    const efg::OscillatorStep s = efg::exact_oscillator_step(w * w, c, 1.0);
    EXPECT_EQ(s.a00, 0.0);
    EXPECT_EQ(s.a11, 0.0);
    EXPECT_NEAR(s.b0, 1 / (w * w), 1e-15 / (w * w)) << zeta;
    EXPECT_LT(std::abs(s.b1), 1e-300);
  }
  // omega^2 dt^2 = 1e24 undamped: bounded (|a00| <= 1, |a01| <= 1 / omega).
  const efg::OscillatorStep s = efg::exact_oscillator_step(1e24, 0, 1.0);
  EXPECT_LE(std::abs(s.a00), 1.0);
  EXPECT_LE(std::abs(s.a01), 1e-12 * (1 + 1e-12));
}

TEST(OscillatorStep, BadInput) {
  EXPECT_THAT(error_of([] { efg::exact_oscillator_step(-1, 0, 1); }), HasSubstr("omega^2 = -1"));
  EXPECT_THAT(error_of([] { efg::exact_oscillator_step(1, -0.5, 1); }), HasSubstr("damping c = -0.5"));
  EXPECT_THAT(error_of([] { efg::exact_oscillator_step(1, 0, 0); }), HasSubstr("dt = 0"));
  EXPECT_THAT(error_of([] { efg::exact_oscillator_step(1e300, 1e300, 1e300); }), HasSubstr("overflows"));
}

// ---- the dense state space -------------------------------------------------------------------

TEST(Discretize, ScalarAndOscillatorAgainstClosedForm) {
  efg::ContinuousStateSpace scalar;
  scalar.A = MatrixXd::Constant(1, 1, -2.0);
  scalar.B = MatrixXd::Constant(1, 1, 3.0);
  const efg::DiscreteStateSpace d = efg::discretize(scalar, 0.4);
  EXPECT_NEAR(d.A(0, 0), std::exp(-0.8), 1e-12 * std::exp(-0.8));
  EXPECT_NEAR(d.B(0, 0), 1.5 * -std::expm1(-0.8), 1e-12 * 1.5 * -std::expm1(-0.8));

  efg::ContinuousStateSpace osc;
  osc.A = (MatrixXd(2, 2) << 0, 1, -4, -0.4).finished();
  osc.B = (MatrixXd(2, 1) << 0, 1).finished();
  const efg::DiscreteStateSpace o = efg::discretize(osc, 0.3);
  const std::vector<Real> r = textbook_step(4, 0.4, 0.3);
  const double expect[6] = {double(r[0]), double(r[1]), double(r[2]), double(r[3]), double(r[4]), double(r[5])};
  const double got[6] = {o.A(0, 0), o.A(0, 1), o.A(1, 0), o.A(1, 1), o.B(0, 0), o.B(1, 0)};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(got[i], expect[i], 1e-12 * std::abs(expect[i])) << i;
}

TEST(Discretize, FreeBodyHasASingularGeneratorAndGetsBExactly) {
  // M = 2, K = 0, C = 0: A_c = [0 1; 0 0] is singular; B = [dt^2 / 2; dt] / M.
  efg::SparseMatrix M(1, 1), Z(1, 1);
  M.insert(0, 0) = 2;
  M.makeCompressed();
  Z.makeCompressed();
  efg::SecondOrderSystem s;
  s.M = M, s.C = Z, s.K = Z;
  const efg::DiscreteStateSpace d = efg::discretize(efg::continuous_state_space(s), 0.3);
  EXPECT_DOUBLE_EQ(d.A(0, 1), 0.3);
  EXPECT_DOUBLE_EQ(d.B(0, 0), 0.5 * 0.09 / 2);
  EXPECT_DOUBLE_EQ(d.B(1, 0), 0.3 / 2);
}

efg::SecondOrderSystem diagonal_system(const std::vector<double>& w2, efg::RayleighDamping damping) {
  const Index n = static_cast<Index>(w2.size());
  efg::SparseMatrix M(n, n), K(n, n);
  for (Index i = 0; i < n; ++i) M.insert(i, i) = 1, K.insert(i, i) = w2[static_cast<std::size_t>(i)];
  M.makeCompressed(), K.makeCompressed();
  return efg::make_second_order_system(M, K, {}, damping);
}

TEST(Discretize, StiffDenseStepStaysFiniteAndMatchesTheModalClosedForm) {
  // Modes at omega = 1 and omega = 1e6 (dt = 1); stiffness-proportional damping sets the
  // stiff mode's damping ratio to 1e-3 or 10.
  for (double zeta : {1e-3, 10.0}) {
    const double lambda_2 = 2 * zeta / 1e6;
    const efg::SecondOrderSystem s = diagonal_system({1.0, 1e12}, {0, lambda_2});
    const efg::DiscreteStateSpace d = efg::discretize(efg::continuous_state_space(s), 1.0);
    ASSERT_TRUE(d.A.allFinite() && d.B.allFinite());
    const efg::ModalStateSpace modal = efg::ModalStateSpace::of(s, 1.0);
    // Modal state [q0 q1 q0' q1'] is the physical one here (Phi = I).
    EXPECT_LT((d.A - modal.transition_matrix()).cwiseAbs().maxCoeff(), 1e-9) << zeta;
    EXPECT_LT((d.B - modal.input_matrix()).cwiseAbs().maxCoeff(), 1e-9) << zeta;
    EXPECT_NEAR(d.B(1, 1), 1e-12, 1e-12 * 1e-6) << zeta;  // the stiff mode's static response
  }
}

TEST(VanLoan, DoubleIntegratorProcessNoise) {
  const MatrixXd A = (MatrixXd(2, 2) << 0, 1, 0, 0).finished();
  const MatrixXd Qc = (MatrixXd(2, 2) << 0, 0, 0, 2.5).finished();
  for (double dt : {0.1, 2.0, 50.0}) {
    const MatrixXd Q = efg::discrete_process_noise(A, Qc, dt);
    const MatrixXd exact = 2.5 * (MatrixXd(2, 2) << dt * dt * dt / 3, dt * dt / 2, dt * dt / 2, dt).finished();
    EXPECT_LT(relative(Q, exact), 1e-13) << dt;
  }
}

TEST(VanLoan, StiffStepDoublesInsteadOfOverflowing) {
  // omega = 1e3, zeta = 1, dt = 1: e^{-A_c dt} would be e^{1000}. Doubling keeps it finite and
  // equal to the modal quadrature; the stationary covariance S / (2 c omega^2), S / (2 c) is
  // reached (the mode forgets its start within the step).
  const efg::SecondOrderSystem s = diagonal_system({1e6}, {0, 2e-3});
  const efg::ContinuousStateSpace cs = efg::continuous_state_space(s);
  const MatrixXd S = MatrixXd::Constant(1, 1, 3.0);
  const MatrixXd Q = efg::discrete_process_noise(cs.A, cs.force_noise(S), 1.0);
  ASSERT_TRUE(Q.allFinite());
  const double c = 2e-3 * 1e6;
  EXPECT_NEAR(Q(0, 0), 3.0 / (2 * c * 1e6), 1e-10 * 3.0 / (2 * c * 1e6));
  EXPECT_NEAR(Q(1, 1), 3.0 / (2 * c), 1e-10 * 3.0 / (2 * c));
  efg::ModalStateSpace modal = efg::ModalStateSpace::of(s, 1.0);
  modal.set_modal_force_noise(S);
  EXPECT_LT(relative(modal.process_noise(), Q), 1e-10);
}

TEST(VanLoan, ModalNoiseMatchesDenseOnAGentleStep) {
  const efg::SecondOrderSystem s = diagonal_system({0.0, 0.5, 3.0}, {0.2, 0.05});
  const efg::ContinuousStateSpace cs = efg::continuous_state_space(s);
  const MatrixXd S = (MatrixXd(3, 3) << 2, 0.5, 0, 0.5, 1, 0.2, 0, 0.2, 3).finished();
  const MatrixXd Q = efg::discretize(cs, 0.7, S).Q;
  efg::ModalStateSpace modal = efg::ModalStateSpace::of(s, 0.7);
  modal.set_modal_force_noise(S);
  EXPECT_LT(relative(modal.process_noise(), Q), 1e-12);
}

TEST(DenseStateSpace, BadInput) {
  const efg::SecondOrderSystem s = diagonal_system({1.0, 2.0}, {});
  efg::DenseStateSpaceOptions small;
  small.max_states = 2;
  EXPECT_THAT(error_of([&] { efg::continuous_state_space(s, small); }), HasSubstr("4 states exceed max_states = 2"));
  EXPECT_THAT(error_of([&] { efg::discretize(efg::continuous_state_space(s), -1); }), HasSubstr("dt = -1"));
  const MatrixXd A = MatrixXd::Identity(2, 2);
  EXPECT_THAT(error_of([&] { efg::discrete_process_noise(A, MatrixXd::Identity(3, 3), 1); }), HasSubstr("Q_c 3 x 3"));
  const MatrixXd skew = (MatrixXd(2, 2) << 1, 1, 0, 1).finished();
  EXPECT_THAT(error_of([&] { efg::discrete_process_noise(A, skew, 1); }), HasSubstr("Q_c is not symmetric"));
  EXPECT_THAT(error_of([&] { efg::continuous_state_space(s).force_noise(MatrixXd::Identity(3, 3)); }),
              HasSubstr("S is 3 x 3"));
}

// ---- the modal path on an EFG model ------------------------------------------------------------

efg::SecondOrderSystem beam_system(const Beam& b, efg::RayleighDamping damping, bool lumped = false) {
  return efg::make_second_order_system(lumped ? efg::lumped_mass(b.M) : b.M, b.K, b.Kb, damping);
}

TEST(ModalPath, DenseAndModalAgreeOnASmallEfgModel) {
  const efg::SecondOrderSystem s = beam_system(small_beam(), {0.3, 1e-3});
  const double dt = 0.05;
  const efg::DiscreteStateSpace dense = efg::discretize(efg::continuous_state_space(s), dt);
  const efg::ModalStateSpace modal = efg::ModalStateSpace::of(s, dt);
  const Index n = s.size();
  // x_phys = T x_modal, T = diag(Phi, Phi), T^-1 = diag(Phi^T M, Phi^T M).
  const MatrixXd& Phi = modal.modes().shapes;
  MatrixXd T = MatrixXd::Zero(2 * n, 2 * n), Tinv = MatrixXd::Zero(2 * n, 2 * n);
  T.topLeftCorner(n, n) = T.bottomRightCorner(n, n) = Phi;
  Tinv.topLeftCorner(n, n) = Tinv.bottomRightCorner(n, n) = Phi.transpose() * MatrixXd(s.M);
  EXPECT_LT(relative(Phi.transpose() * MatrixXd(s.M) * Phi, MatrixXd::Identity(n, n)), 1e-12);
  EXPECT_LT(relative(T * modal.transition_matrix() * Tinv, dense.A), 1e-10);
  EXPECT_LT(relative(T * modal.input_matrix(), dense.B), 1e-10);
  // One step of a state and a force, through both.
  const VectorXd x = VectorXd::LinSpaced(2 * n, -1, 1), f = VectorXd::LinSpaced(n, 0, 2);
  EXPECT_LT(relative(T * modal.propagate(Tinv * x, f), dense.propagate(x, f)), 1e-10);
}

TEST(ModalPath, SpectraLowestModesEqualTheDenseOnes) {
  const efg::SecondOrderSystem s = beam_system(small_beam(), {});
  const efg::Modes all = efg::dense_modes(s);
  const efg::Modes low = efg::lowest_modes(s, 6);
  ASSERT_EQ(low.count(), 6);
  for (Index i = 0; i < 6; ++i) {
    EXPECT_NEAR(low.omega_squared[i], all.omega_squared[i], 1e-9 * all.omega_squared[i]) << i;
    // Shapes up to sign.
    const double sign = low.shapes.col(i).dot(MatrixXd(s.M) * all.shapes.col(i)) > 0 ? 1 : -1;
    EXPECT_LT((low.shapes.col(i) - sign * all.shapes.col(i)).norm(), 1e-7 * all.shapes.col(i).norm()) << i;
  }
}

TEST(ModalPath, FreeBodyModesAreRigid) {
  // No essential conditions: three rigid modes (two translations, one rotation) at omega = 0.
  const Beam& b = small_beam();
  const efg::SecondOrderSystem s = efg::make_second_order_system(b.M, b.K, {}, {});
  const efg::Modes low = efg::lowest_modes(s, 4);
  for (Index i = 0; i < 3; ++i) EXPECT_LT(low.omega_squared[i], 1e-9 * low.omega_squared[3]) << i;
  EXPECT_GT(low.omega_squared[3], 1e-4);
  const efg::ModalStateSpace modal(low, {}, 0.1);  // rigid modes discretise as double integrators
  EXPECT_DOUBLE_EQ(modal.step(0).b0, 0.005);
}

TEST(ModalPath, BadInput) {
  const Beam& b = small_beam();
  efg::SecondOrderSystem s = beam_system(b, {});
  EXPECT_THAT(error_of([&] { efg::lowest_modes(s, 0); }), HasSubstr("count = 0"));
  EXPECT_THAT(error_of([&] { efg::lowest_modes(s, s.size()); }), HasSubstr("use dense_modes"));
  EXPECT_THAT(error_of([&] { efg::dense_modes(s, s.size() + 1); }), HasSubstr("count = 55"));
  s.rayleigh = false;
  EXPECT_THAT(error_of([&] { efg::ModalStateSpace::of(s, 0.1); }), HasSubstr("not Rayleigh"));
  const efg::ModalStateSpace modal = efg::ModalStateSpace::of(beam_system(b, {}), 0.1, 4);
  EXPECT_THAT(error_of([&] { modal.propagate(VectorXd::Zero(3)); }), HasSubstr("expected 8 (2 x 4 modes)"));
  EXPECT_THAT(error_of([&] { modal.modal_force(VectorXd::Zero(3)); }), HasSubstr("expected 54"));
  efg::SparseMatrix negative = -b.K - b.Kb;
  efg::SecondOrderSystem indefinite = efg::make_second_order_system(b.M, negative, {}, {});
  EXPECT_THAT(error_of([&] { efg::dense_modes(indefinite); }), HasSubstr("positive semidefinite"));
  efg::LowestModesOptions bad;
  bad.shift = 0;
  EXPECT_THAT(error_of([&] { efg::lowest_modes(s, 2, bad); }), HasSubstr("shift = 0"));
}

// ---- Ritz vectors and static corrections of a truncated modal basis ---------------------------

// The M-orthogonal projector's residual: how much of v the shapes do not hold (M-norm ratio).
double outside_span(const efg::Modes& modes, const efg::SparseMatrix& M, const VectorXd& v) {
  const VectorXd rest = v - modes.shapes * (modes.shapes.transpose() * (M * v));
  return std::sqrt(rest.dot(M * rest) / v.dot(M * v));
}

// Added vectors join the span; the result is M-orthonormal and K-diagonal (so a ModalStateSpace
// steps each shape exactly), its omega^2 ascending and bracketed by the full spectrum (Ritz
// values are upper bounds of the eigenvalues), and a vector already in the span is dropped.
TEST(RitzVectors, AddedVectorsJoinAnOrthonormalDiagonalBasis) {
  const efg::SecondOrderSystem s = beam_system(small_beam(), {});
  const efg::Modes all = efg::dense_modes(s);
  const efg::Modes low = efg::dense_modes(s, 4);
  const Index n = s.size();
  MatrixXd added(n, 3);
  added.col(0) = VectorXd::LinSpaced(n, -1, 1).array().square();
  added.col(1) = VectorXd::LinSpaced(n, 0, 3).array().sin();
  added.col(2) = low.shapes.col(1) - 2 * low.shapes.col(3);  // in the span already
  const efg::Modes ritz = efg::with_ritz_vectors(s, low, added);
  ASSERT_EQ(ritz.count(), 6);
  const MatrixXd M(s.M), K(s.K);
  EXPECT_LT(relative(ritz.shapes.transpose() * M * ritz.shapes, MatrixXd::Identity(6, 6)), 1e-12);
  const MatrixXd reduced = ritz.shapes.transpose() * K * ritz.shapes;
  EXPECT_LT(relative(reduced, MatrixXd(ritz.omega_squared.asDiagonal())), 1e-10);
  for (Index i = 0; i + 1 < ritz.count(); ++i) EXPECT_LE(ritz.omega_squared[i], ritz.omega_squared[i + 1]);
  for (Index i = 0; i < ritz.count(); ++i) EXPECT_GE(ritz.omega_squared[i], all.omega_squared[i] * (1 - 1e-10)) << i;
  for (Index j = 0; j < 2; ++j) EXPECT_LT(outside_span(ritz, s.M, added.col(j)), 1e-10) << j;
  for (Index i = 0; i < 4; ++i) EXPECT_LT(outside_span(ritz, s.M, low.shapes.col(i)), 1e-10) << i;
}

// The static correction holds the exact static response of a free body to a self-equilibrated
// load (the dense pseudo-inverse of K on the flexible modes), which the lowest modes miss.
TEST(RitzVectors, StaticCorrectionHoldsTheStaticResponseOfAFreeBody) {
  const Beam& b = small_beam();
  const efg::SecondOrderSystem s = efg::make_second_order_system(b.M, b.K, {}, {});
  const efg::Modes all = efg::dense_modes(s);
  const efg::Modes low = efg::dense_modes(s, 5);  // 3 rigid + 2 bending modes
  const Index n = s.size();
  // A load with no work on the rigid modes: f = M (v - R R^T M v).
  const MatrixXd R = all.shapes.leftCols(3), M(s.M);
  VectorXd v = VectorXd::LinSpaced(n, -1, 1).array().cube();
  v -= R * (R.transpose() * (M * v));
  const VectorXd f = M * v;
  // The exact response on the flexible modes: u = sum_i phi_i (phi_i^T f) / omega_i^2.
  VectorXd u = VectorXd::Zero(n);
  for (Index i = 3; i < n; ++i) u += all.shapes.col(i) * (all.shapes.col(i).dot(f) / all.omega_squared[i]);
  EXPECT_GT(outside_span(low, s.M, u), 0.1) << "the lowest modes should miss it for the test to mean anything";
  const efg::Modes corrected = efg::with_static_corrections(s, low, f);
  ASSERT_EQ(corrected.count(), 6);
  EXPECT_LT(outside_span(corrected, s.M, u), 1e-5);  // the shift 1e-6 omega_max^2 leaves O(1e-6)
  for (Index i = 0; i < 3; ++i) EXPECT_LT(corrected.omega_squared[i], 1e-9 * corrected.omega_squared[5]) << i;
}

TEST(RitzVectors, BadInput) {
  const efg::SecondOrderSystem s = beam_system(small_beam(), {});
  const efg::Modes low = efg::dense_modes(s, 3);
  EXPECT_THAT(error_of([&] { efg::with_ritz_vectors(s, low, MatrixXd::Ones(5, 1)); }),
              testing::AllOf(HasSubstr("with_ritz_vectors: the vectors are 5 x 1"), HasSubstr("expected 54")));
  MatrixXd nan = MatrixXd::Ones(s.size(), 1);
  nan(3, 0) = std::nan("");
  EXPECT_THAT(error_of([&] { efg::with_ritz_vectors(s, low, nan); }), HasSubstr("non-finite"));
  EXPECT_THAT(error_of([&] { efg::with_static_corrections(s, low, nan); }),
              testing::AllOf(HasSubstr("with_static_corrections: loads are 54 x 1"), HasSubstr("non-finite")));
  efg::Modes wrong = low;
  wrong.shapes = MatrixXd::Zero(10, 3);
  EXPECT_THAT(error_of([&] { efg::with_ritz_vectors(s, wrong, MatrixXd::Ones(s.size(), 1)); }),
              HasSubstr("3 modes of 10 unknowns; expected at least one mode of the system's 54"));
}

// ---- Newmark ----------------------------------------------------------------------------------

TEST(Newmark, SecondOrderAgainstTheExactDiscretisation) {
  // Started in the two lowest modes: Newmark, like the exact map, keeps a Rayleigh-damped
  // system's modes apart, so the error is the O(dt^2) phase and amplitude error of those modes.
  // (From a general state the stiff penalty modes dominate the error: average acceleration
  // neither damps nor resolves a mode with omega dt >> 1, and measured rates fell to 0.8-1.2.)
  const efg::SecondOrderSystem s = beam_system(small_beam(), {0.1, 1e-3});
  const Index n = s.size();
  const efg::Modes modes = efg::dense_modes(s, 2);
  const VectorXd U0 = modes.shapes.col(0) + 0.5 * modes.shapes.col(1), zero = VectorXd::Zero(n);
  const double T = 20.0;
  const efg::DiscreteStateSpace exact = efg::discretize(efg::continuous_state_space(s), T / 40);
  VectorXd x(2 * n);
  x << U0, zero;
  for (int k = 0; k < 40; ++k) x = exact.propagate(x);
  std::vector<double> errors;
  for (int steps : {80, 160, 320}) {
    efg::NewmarkIntegrator newmark(s, T / steps);
    newmark.initialize(U0, zero, zero);
    for (int k = 0; k < steps; ++k) newmark.step(zero);
    EXPECT_NEAR(newmark.time(), T, 1e-12);
    errors.push_back((newmark.displacement() - x.head(n)).norm() / U0.norm());
  }
  EXPECT_LT(errors[0], 0.05);
  for (std::size_t i = 1; i < errors.size(); ++i) {
    const double rate = std::log2(errors[i - 1] / errors[i]);
    EXPECT_GT(rate, 1.8) << "errors " << errors[i - 1] << " -> " << errors[i];
    EXPECT_LT(rate, 2.2) << "errors " << errors[i - 1] << " -> " << errors[i];
  }
}

TEST(Newmark, AverageAccelerationKeepsTheEnergyOfFreeVibration) {
  const efg::SecondOrderSystem s = beam_system(small_beam(), {});
  const Index n = s.size();
  efg::NewmarkIntegrator newmark(s, 0.37);
  VectorXd U0 = VectorXd::Zero(n);
  for (Index i = 1; i < n; i += 2) U0[i] = 1e-2;
  newmark.initialize(U0, VectorXd::Zero(n), VectorXd::Zero(n));
  auto energy = [&] {
    const VectorXd& U = newmark.displacement();
    const VectorXd& V = newmark.velocity();
    return V.dot(s.M * V) + U.dot(s.K * U);
  };
  const double e0 = energy();
  for (int k = 0; k < 200; ++k) newmark.step(VectorXd::Zero(n));
  EXPECT_NEAR(energy(), e0, 1e-10 * e0);
}

TEST(Newmark, BadInput) {
  const efg::SecondOrderSystem s = beam_system(small_beam(), {});
  efg::NewmarkOptions explicit_scheme;
  explicit_scheme.beta = 0;
  EXPECT_THAT(error_of([&] { efg::NewmarkIntegrator(s, 0.1, explicit_scheme); }), HasSubstr("beta = 0"));
  EXPECT_THAT(error_of([&] { efg::NewmarkIntegrator(s, 0, {}); }), HasSubstr("dt = 0"));
  efg::NewmarkIntegrator newmark(s, 0.1);
  EXPECT_THAT(error_of([&] { newmark.step(VectorXd::Zero(s.size())); }), HasSubstr("call initialize() first"));
  EXPECT_THAT(error_of([&] { newmark.initialize(VectorXd::Zero(3), VectorXd::Zero(3), VectorXd::Zero(3)); }),
              HasSubstr("U has 3 entries; expected 54"));
}

// ---- a slender cantilever against Euler-Bernoulli ------------------------------------------------

TEST(CantileverModes, FirstThreeBendingFrequenciesWithinOnePercentOfEulerBernoulli) {
  // L / D = 40: the shear and rotary-inertia corrections Euler-Bernoulli leaves out are about
  // 0.04 / 0.24 / 0.66 % below the EB values for modes 1 / 2 / 3 (first-order Timoshenko,
  // nu = 0.3); measured 1.0001 / 0.9972 / 0.9927 (consistent M), 1.0000 / 0.9969 / 0.9918 (lumped).
  const double L = 20, D = 0.5;
  const Beam b = efg_beam(L, D, 0.125);
  const double EI_over_rhoA = D * D / 12.0;  // E = density = 1
  const double beta_L[3] = {1.8751040687, 4.6940911330, 7.8547574382};
  for (bool lumped : {false, true}) {
    const efg::SecondOrderSystem s = beam_system(b, {}, lumped);
    const efg::Modes modes = efg::lowest_modes(s, 3);
    for (int i = 0; i < 3; ++i) {
      const double eb = beta_L[i] * beta_L[i] / (L * L) * std::sqrt(EI_over_rhoA);
      const double omega = std::sqrt(modes.omega_squared[i]);
      std::printf("cantilever L/D = %g, %s mass: mode %d omega / omega_EB = %.5f\n", L / D,
                  lumped ? "lumped" : "consistent", i + 1, omega / eb);
      EXPECT_NEAR(omega / eb, 1.0, 0.01) << (lumped ? "lumped" : "consistent") << " mode " << i + 1;
    }
  }
}

}  // namespace
