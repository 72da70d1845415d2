// Estimation: Kalman updates (sequential, Joseph, information), the RTS smoother against the
// batch weighted-least-squares solution, a 10^4-step stiff run, H-infinity against Kalman, and
// bad input. Small synthetic models only (no EFG assembly in this program).
#include <cmath>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "efg/dynamics/modal.hpp"
#include "efg/dynamics/state_space.hpp"
#include "efg/estimation/h_infinity.hpp"
#include "efg/estimation/kalman.hpp"
#include "efg/estimation/smoother.hpp"
#include "support/error_of.hpp"

namespace {

using efg::Index;
using efg::test::error_of;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using testing::HasSubstr;

double relative(const MatrixXd& a, const MatrixXd& b) { return (a - b).norm() / std::max(b.norm(), 1e-300); }

MatrixXd random_spd(Index n, std::mt19937& rng, double floor) {
  std::normal_distribution<double> g;
  MatrixXd X(n, n);
  for (Index i = 0; i < X.size(); ++i) X.data()[i] = g(rng);
  return X * X.transpose() / n + floor * MatrixXd::Identity(n, n);
}

MatrixXd random_matrix(Index r, Index c, std::mt19937& rng) {
  std::normal_distribution<double> g;
  MatrixXd X(r, c);
  for (Index i = 0; i < X.size(); ++i) X.data()[i] = g(rng);
  return X;
}

// A 4-state model with 2 inputs, frames of 0-3 measurement rows.
struct Scenario {
  efg::DiscreteStateSpace model;
  efg::GaussianEstimate prior;
  std::vector<efg::Measurement> frames;
  std::vector<VectorXd> inputs;
};

Scenario scenario(unsigned seed, bool full_noise = false) {
  std::mt19937 rng(seed);
  Scenario s;
  const Index n = 4;
  efg::ContinuousStateSpace cs;
  cs.A = random_matrix(n, n, rng) - 1.5 * MatrixXd::Identity(n, n);
  cs.B = random_matrix(n, 2, rng);
  s.model = efg::discretize(cs, 0.2);
  s.model.Q = random_spd(n, rng, 0.05);
  s.prior.mean = random_matrix(n, 1, rng);
  s.prior.covariance = random_spd(n, rng, 0.5);
  const int rows[] = {2, 3, 0, 1, 2, 3, 2, 0, 3, 1, 2, 2};
  for (int p : rows) {
    efg::Measurement z;
    z.D = random_matrix(p, n, rng);
    z.y = random_matrix(p, 1, rng);
    if (full_noise)
      z.covariance = random_spd(p, rng, 0.1);
    else
      z.variance = (random_matrix(p, 1, rng).array().square() + 0.05).matrix();
    s.frames.push_back(z);
    s.inputs.push_back(random_matrix(2, 1, rng));
  }
  return s;
}

// The whole sequence as one weighted least-squares problem over X = [x_0 .. x_{N-1}].
struct Batch {
  VectorXd X;
  MatrixXd covariance;  // inverse normal matrix
};

Batch batch_solution(const Scenario& s) {
  const Index n = s.model.state_size(), N = static_cast<Index>(s.frames.size());
  MatrixXd H = MatrixXd::Zero(n * N, n * N);
  VectorXd g = VectorXd::Zero(n * N);
  const MatrixXd P0inv = s.prior.covariance.inverse(), Qinv = s.model.Q.inverse();
  H.topLeftCorner(n, n) += P0inv;
  g.head(n) += P0inv * s.prior.mean;
  for (Index k = 0; k + 1 < N; ++k) {
    // r = x_{k+1} - A x_k - B u_k: J = [-A, I] on (x_k, x_{k+1}).
    MatrixXd J(n, 2 * n);
    J << -s.model.A, MatrixXd::Identity(n, n);
    H.block(k * n, k * n, 2 * n, 2 * n) += J.transpose() * Qinv * J;
    g.segment(k * n, 2 * n) += J.transpose() * Qinv * (s.model.B * s.inputs[static_cast<std::size_t>(k)]);
  }
  for (Index k = 0; k < N; ++k) {
    const efg::Measurement& z = s.frames[static_cast<std::size_t>(k)];
    if (z.rows() == 0) continue;
    const MatrixXd Rinv = z.noise().inverse();
    H.block(k * n, k * n, n, n) += z.D.transpose() * Rinv * z.D;
    g.segment(k * n, n) += z.D.transpose() * Rinv * z.y;
  }
  Batch b;
  Eigen::LLT<MatrixXd> llt(H);
  b.X = llt.solve(g);
  b.covariance = llt.solve(MatrixXd::Identity(n * N, n * N));
  return b;
}

TEST(KalmanSmoother, EqualsTheBatchLeastSquaresSolution) {
  for (bool full_noise : {false, true}) {
    const Scenario s = scenario(7, full_noise);
    const efg::FilterHistory h = efg::run_kalman(s.model, s.prior, s.frames, s.inputs);
    const std::vector<efg::GaussianEstimate> smooth = efg::rts_smooth(s.model, h);
    const Batch b = batch_solution(s);
    const Index n = 4;
    for (std::size_t k = 0; k < smooth.size(); ++k) {
      const Index i = static_cast<Index>(k);
      EXPECT_LT(relative(smooth[k].mean, b.X.segment(i * n, n)), 1e-9) << "frame " << k;
      EXPECT_LT(relative(smooth[k].covariance, b.covariance.block(i * n, i * n, n, n)), 1e-9) << "frame " << k;
    }
    // The filter alone is optimal only for the last frame.
    EXPECT_LT(relative(h.filtered.back().mean, b.X.tail(n)), 1e-9);
    EXPECT_GT(relative(h.filtered.front().mean, b.X.head(n)), 1e-3);
  }
}

TEST(KalmanUpdate, TheThreeFormsAgree) {
  std::mt19937 rng(3);
  efg::GaussianEstimate prior{random_matrix(6, 1, rng), random_spd(6, rng, 0.2)};
  for (Index p : {1, 4, 9}) {
    efg::Measurement z{random_matrix(p, 6, rng), random_matrix(p, 1, rng),
                       (random_matrix(p, 1, rng).array().square() + 0.1).matrix(), {}};
    const auto seq = efg::kalman_update(prior, z, efg::UpdateForm::sequential);
    const auto jos = efg::kalman_update(prior, z, efg::UpdateForm::joseph);
    const auto inf = efg::kalman_update(prior, z, efg::UpdateForm::information);
    EXPECT_LT(relative(seq.mean, jos.mean), 1e-12) << p;
    EXPECT_LT(relative(inf.mean, jos.mean), 1e-12) << p;
    EXPECT_LT(relative(seq.covariance, jos.covariance), 1e-12) << p;
    EXPECT_LT(relative(inf.covariance, jos.covariance), 1e-12) << p;
    EXPECT_EQ((seq.covariance - seq.covariance.transpose()).norm(), 0.0);
  }
}

TEST(KalmanUpdate, AFrameWithoutMeasurementsIsAPrediction) {
  const Scenario s = scenario(11);
  const efg::FilterHistory h = efg::run_kalman(s.model, s.prior, s.frames, s.inputs);
  // Frame 2 has no rows: its filtered estimate is its prediction.
  EXPECT_EQ(s.frames[2].rows(), 0);
  EXPECT_EQ(h.filtered[2].mean, h.predicted[2].mean);
  EXPECT_EQ(h.filtered[2].covariance, h.predicted[2].covariance);
  EXPECT_LT(relative(h.predicted[3].mean, s.model.propagate(h.filtered[2].mean, s.inputs[2])), 1e-15);
}

TEST(KalmanFilter, CovarianceStaysSymmetricPositiveDefiniteOverTenThousandStiffSteps) {
  // Modes from rigid to omega dt = 1e4 (damping ratio 0.5 at the top), displacement of two
  // modes measured at variance 1e-6 every step.
  efg::Modes modes;
  modes.omega_squared = (VectorXd(5) << 0, 1, 1e2, 1e6, 1e10).finished();
  modes.shapes = MatrixXd::Identity(5, 5);
  efg::ModalStateSpace model(modes, {0.05, 1e-5}, 0.01);
  model.set_modal_force_noise(MatrixXd::Identity(5, 5));
  efg::GaussianEstimate e{VectorXd::Zero(10), MatrixXd::Identity(10, 10)};
  efg::Measurement z;
  z.D = MatrixXd::Zero(2, 10);
  z.D(0, 0) = 1, z.D(1, 3) = 1;
  z.y = VectorXd::Zero(2);
  z.variance = VectorXd::Constant(2, 1e-6);
  double worst_pivot = 1, worst_asymmetry = 0;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 1e-3);
  for (int k = 0; k < 10000; ++k) {
    z.y << noise(rng), noise(rng);
    e = efg::kalman_update(efg::kalman_predict(model, e), z);
    Eigen::LDLT<MatrixXd> ldlt(e.covariance);
    worst_pivot = std::min(worst_pivot, ldlt.vectorD().minCoeff() / ldlt.vectorD().maxCoeff());
    worst_asymmetry = std::max(worst_asymmetry, (e.covariance - e.covariance.transpose()).norm());
    ASSERT_TRUE(e.mean.allFinite() && e.covariance.allFinite()) << k;
  }
  EXPECT_EQ(worst_asymmetry, 0.0);
  EXPECT_GT(worst_pivot, 0.0);
  // The measured rigid mode is known to about the measurement's accuracy.
  EXPECT_LT(e.covariance(0, 0), 1e-6);
}

TEST(HInfinity, TendsToKalmanAsTheBoundGrowsAndReportsAnInfeasibleBound) {
  const Scenario s = scenario(13);
  const efg::FilterHistory kalman = efg::run_kalman(s.model, s.prior, s.frames, s.inputs);
  double previous = 1e300;
  for (double gamma : {3.0, 30.0, 3e3, 3e6}) {
    efg::HInfinityOptions options;
    options.gamma = gamma;
    const efg::FilterHistory h = efg::run_h_infinity(s.model, s.prior, s.frames, options, s.inputs);
    double worst = 0;
    for (std::size_t k = 0; k < h.filtered.size(); ++k)
      worst = std::max(worst, relative(h.filtered[k].mean, kalman.filtered[k].mean));
    EXPECT_LT(worst, previous) << gamma;
    previous = worst;
    if (gamma == 3.0) {
      EXPECT_GT(worst, 1e-3);
    }
    if (gamma == 3e6) {
      EXPECT_LT(worst, 1e-9);
    }
  }
  efg::HInfinityOptions tight;
  tight.gamma = 0.1;
  EXPECT_THAT(error_of([&] { efg::run_h_infinity(s.model, s.prior, s.frames, tight, s.inputs); }),
              HasSubstr("step 0: the bound gamma = 0.10000000000000001 is infeasible"));
}

TEST(Estimation, BadInput) {
  const Scenario s = scenario(17);
  efg::Measurement z = s.frames[0];
  z.y[0] = std::nan("");
  EXPECT_THAT(error_of([&] { efg::kalman_update(s.prior, z); }), HasSubstr("y or D has non-finite entries"));
  z = s.frames[0];
  z.D = MatrixXd::Zero(2, 3);
  EXPECT_THAT(error_of([&] { efg::kalman_update(s.prior, z); }), HasSubstr("expected D of 2 x 4"));
  z = s.frames[0];
  z.variance[1] = 0;
  EXPECT_THAT(error_of([&] { efg::kalman_update(s.prior, z); }), HasSubstr("measurement variance 1 = 0"));
  z = s.frames[0];
  z.covariance = MatrixXd::Identity(2, 2);
  EXPECT_THAT(error_of([&] { efg::kalman_update(s.prior, z); }), HasSubstr("(exactly one)"));
  z.variance.resize(0);
  EXPECT_THAT(error_of([&] { efg::kalman_update(s.prior, z, efg::UpdateForm::sequential); }),
              HasSubstr("sequential form needs a diagonal R"));
  efg::GaussianEstimate wrong{VectorXd::Zero(3), MatrixXd::Identity(3, 3)};
  EXPECT_THAT(error_of([&] { efg::run_kalman(s.model, wrong, s.frames); }), HasSubstr("expected 4 states"));
  EXPECT_THAT(error_of([&] { efg::run_kalman(s.model, s.prior, s.frames, {VectorXd::Zero(2)}); }),
              HasSubstr("1 inputs for 12 frames"));
  EXPECT_THAT(error_of([&] { efg::run_kalman(s.model, s.prior, {}); }), HasSubstr("no frames"));
  EXPECT_THAT(error_of([&] { efg::rts_smooth(s.model, efg::FilterHistory{}); }), HasSubstr("expected one of each"));
  efg::HInfinityOptions none;
  EXPECT_THAT(error_of([&] { efg::run_h_infinity(s.model, s.prior, s.frames, none); }), HasSubstr("gamma = 0"));
  // A frame's failure names the frame.
  std::vector<efg::Measurement> frames = s.frames;
  frames[4].covariance = -MatrixXd::Identity(frames[4].rows(), frames[4].rows());
  frames[4].variance.resize(0);
  EXPECT_THAT(error_of([&] { efg::run_kalman(s.model, s.prior, frames, s.inputs, efg::UpdateForm::joseph); }),
              HasSubstr("frame 4"));
  // A smoother without process noise on a singular transition.
  efg::DiscreteStateSpace singular = s.model;
  singular.A.setZero();
  singular.Q.setZero();
  const efg::FilterHistory h = efg::run_kalman(singular, s.prior, s.frames, s.inputs);
  EXPECT_THAT(error_of([&] { efg::rts_smooth(singular, h); }), HasSubstr("predicted covariance of frame"));
}

TEST(Smoother, RefusesAGainBuiltFromRoundOff) {
  // A prediction nearly singular in its second direction and a later smoothed covariance that
  // does not fit it (as round-off in a stiff direction leaves them): the gain 1e11 would give
  // a smoothed covariance far above the filtered one, which P_k|N <= P_k|k forbids.
  efg::DiscreteStateSpace model;
  model.A = MatrixXd::Identity(2, 2);
  model.B = MatrixXd::Zero(2, 1);
  model.Q = MatrixXd::Zero(2, 2);
  efg::FilterHistory h;
  const efg::GaussianEstimate unit{VectorXd::Zero(2), MatrixXd::Identity(2, 2)};
  h.filtered = {unit, unit};
  h.predicted = {unit, {VectorXd::Zero(2), (VectorXd(2) << 1, 1e-11).finished().asDiagonal()}};
  EXPECT_THAT(error_of([&] { efg::rts_smooth(model, h); }),
              HasSubstr("frame 0: the smoothed covariance (trace"));
  // The same history with a consistent prediction smooths.
  h.predicted[1].covariance = 2 * MatrixXd::Identity(2, 2);
  EXPECT_EQ(efg::rts_smooth(model, h).size(), 2u);
}

}  // namespace
