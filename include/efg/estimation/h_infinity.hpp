#pragma once
/// @file
/// The H-infinity filter in its game-theoretic form (e.g. Simon, Optimal State Estimation, 2006,
/// ch. 11): the estimate of z = L x whose worst-case error energy, over all noise and initial
/// errors, stays below gamma^2 times their weighted energy. With theta = 1 / gamma^2 and the
/// error weight S (default I), the measurement update is the Kalman update in information form
/// with one extra term,
/// ~~~
///   P+^-1 = P^-1 - theta L^T S L + D^T R^-1 D,   x+ = x + P+ D^T R^-1 (y - D x),
/// ~~~
/// and the prediction is the Kalman one. The filter exists only while P+^-1 stays positive
/// definite: that condition is checked at every step, and a bound that fails it is an
/// efg::Error naming the step and gamma (raise gamma). As gamma grows the filter tends to the
/// Kalman filter (theta -> 0). Models: the LinearGaussianModel concept of kalman.hpp.

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/estimation/kalman.hpp"

namespace efg {

/// The bound and the estimated combination of the H-infinity filter.
struct HInfinityOptions {
  double gamma = 0;           ///< the performance bound (> 0)
  Eigen::MatrixXd L;          ///< q x n, what is estimated (empty: the whole state)
  Eigen::MatrixXd weight;     ///< q x q error weight S (empty: identity)

  /// theta L^T S L for n states. (A template only to defer instantiation: EFG_DEFERRED_DOUBLE.)
  /// @param n the state size.
  /// @return theta L^T S L with theta = 1 / gamma^2.
  /// @throws efg::Error for gamma <= 0 or sizes that do not fit n.
  template <typename Number = double>
  Eigen::MatrixXd penalty(Index n) const {
    EFG_DEFERRED_DOUBLE(Number);
    EFG_REQUIRE(std::isfinite(gamma) && gamma > 0, "HInfinityOptions: gamma = ", gamma,
                "; expected a finite positive bound");
    const Eigen::MatrixXd Lm = L.size() == 0 ? Eigen::MatrixXd::Identity(n, n) : L;
    EFG_REQUIRE(Lm.cols() == n && Lm.allFinite(), "HInfinityOptions: L is ", L.rows(), " x ", L.cols(), "; expected ",
                n, " columns");
    const Index q = Lm.rows();
    const Eigen::MatrixXd S = weight.size() == 0 ? Eigen::MatrixXd::Identity(q, q) : weight;
    EFG_REQUIRE(S.rows() == q && S.cols() == q && S.allFinite(), "HInfinityOptions: the weight is ", weight.rows(),
                " x ", weight.cols(), "; expected ", q, " x ", q);
    return (Lm.transpose() * S * Lm) / (gamma * gamma);
  }
};

/// The H-infinity measurement update at `step` (named in errors); `penalty` = theta L^T S L.
/// (A template only to defer instantiation: EFG_DEFERRED_DOUBLE.)
/// @param prior the predicted estimate.
/// @param z the frame's measurements.
/// @param penalty HInfinityOptions::penalty(n).
/// @param gamma the bound, named in the error when it is too small for this step.
/// @param step the frame, for the error message.
/// @return the filtered estimate (its covariance is the filter's P, not an error covariance).
/// @throws efg::Error when P^-1 - penalty + D^T R^-1 D is not positive definite: gamma is
///         below what the data allow; raise it.
template <typename Number = double>
GaussianEstimate h_infinity_update(GaussianEstimate prior, const Measurement& z, const Eigen::MatrixXd& penalty,
                                   double gamma, Index step) {
  EFG_DEFERRED_DOUBLE(Number);
  const Index n = prior.mean.size();
  detail::check_estimate(prior, n, "h_infinity_update");
  z.check(n, "h_infinity_update");
  Eigen::MatrixXd Y = detail::spd_inverse<>(prior.covariance, "h_infinity_update", "the prior covariance") - penalty;
  Eigen::MatrixXd Rinv_D;
  if (z.rows() > 0) {
    Rinv_D = z.diagonal() ? Eigen::MatrixXd(z.variance.cwiseInverse().asDiagonal() * z.D)
                          : Eigen::MatrixXd(z.covariance.llt().solve(z.D));
    Y.noalias() += z.D.transpose() * Rinv_D;
  }
  const detail::ScaledLDLT<> factor(Y);
  EFG_REQUIRE(factor.positive_definite(), "h_infinity_update: step ", step, ": the bound gamma = ", gamma,
              " is infeasible (P^-1 - gamma^-2 L^T S L + D^T R^-1 D is not positive definite, smallest scaled pivot ",
              factor.smallest_pivot(), "); raise gamma");
  prior.covariance = factor.solve(Eigen::MatrixXd::Identity(n, n));
  detail::symmetrize(prior.covariance);
  if (z.rows() > 0) prior.mean += prior.covariance * (Rinv_D.transpose() * (z.y - z.D * prior.mean));
  return prior;
}

/// Runs the H-infinity filter over `frames` (conventions of run_kalman); the history's
/// `covariance` entries are the filter's P matrices (not error covariances).
/// @param model a LinearGaussianModel.
/// @param prior the predicted estimate of frame 0.
/// @param frames at least one.
/// @param options gamma > 0, L and S.
/// @param inputs none, or one per frame.
/// @return the predicted and filtered estimates of every frame.
template <class Model>
FilterHistory run_h_infinity(const Model& model, const GaussianEstimate& prior, const std::vector<Measurement>& frames,
                             const HInfinityOptions& options, const std::vector<Eigen::VectorXd>& inputs = {}) {
  EFG_REQUIRE(!frames.empty(), "run_h_infinity: no frames");
  EFG_REQUIRE(inputs.empty() || inputs.size() == frames.size(), "run_h_infinity: ", inputs.size(), " inputs for ",
              frames.size(), " frames; expected none or one per frame");
  detail::check_estimate(prior, model.state_size(), "run_h_infinity");
  const Eigen::MatrixXd penalty = options.penalty(model.state_size());
  FilterHistory h;
  GaussianEstimate current = prior;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (k > 0) current = kalman_predict(model, h.filtered.back(), inputs.empty() ? nullptr : &inputs[k - 1]);
    h.predicted.push_back(current);
    h.filtered.push_back(h_infinity_update(current, frames[k], penalty, options.gamma, static_cast<Index>(k)));
  }
  return h;
}

}  // namespace efg
