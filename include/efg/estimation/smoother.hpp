#pragma once
/// @file
/// The Rauch-Tung-Striebel smoother: the optimal estimate of every frame given the whole
/// finished sequence (the seed's multi-frame estimation, offline), from a Kalman run's history
/// (efg/estimation/kalman.hpp). Backwards from the last frame, with G_k = P_k|k A^T P_k+1|k^-1
/// solved by Cholesky of P_k+1|k (never inverted; regularised, see below):
/// ~~~
///   x_k|N = x_k|k + G_k (x_k+1|N - x_k+1|k),   P_k|N = P_k|k + G_k (P_k+1|N - P_k+1|k) G_k^T.
/// ~~~
/// On a linear Gaussian model its means equal the batch weighted-least-squares solution of the
/// whole sequence (tested to 1e-9). P_k+1|k is often singular to working precision: a decayed
/// stiff mode (A ~ 0) that the process noise barely reaches is known exactly. A Tikhonov term
/// keeps its gain ~0; a prediction that is not positive semidefinite is an error, and so is a
/// smoothed covariance larger than the filtered one (P_k|N <= P_k|k must hold), which is how a
/// gain built from round-off shows (bench/dynamics: the dense path of a penalty-clamped EFG
/// model, whose A is accurate to ~1e-9 only in the stiff directions).

#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/estimation/kalman.hpp"

namespace efg {

/// Smoothed estimates of every frame of `history`, run with `model`.
/// @param model the LinearGaussianModel the filter ran with.
/// @param history run_kalman's result, at least one frame.
/// @return x_k|N and P_k|N for k = 0 .. N-1 (the last equals the filtered one).
/// @throws efg::Error for a prediction that is not positive semidefinite or a smoothed
///         covariance above the filtered one (see the file comment).
template <class Model>
std::vector<GaussianEstimate> rts_smooth(const Model& model, const FilterHistory& history) {
  const Index N = history.frames();
  EFG_REQUIRE(N >= 1 && history.predicted.size() == history.filtered.size(), "rts_smooth: the history has ",
              history.filtered.size(), " filtered and ", history.predicted.size(),
              " predicted estimates; expected one of each per frame (from run_kalman)");
  std::vector<GaussianEstimate> smoothed(history.filtered);
  for (Index k = N - 2; k >= 0; --k) {
    const std::size_t i = static_cast<std::size_t>(k);
    const GaussianEstimate& f = history.filtered[i];
    const GaussianEstimate& p = history.predicted[i + 1];
    detail::check_estimate(f, model.state_size(), "rts_smooth");
    // Cholesky of P_k+1|k + delta I, delta = 1e-11 max P_ii (Tikhonov): on full EFG models
    // the penalty modes' variances sit 20 orders below the others and carry only round-off;
    // unregularised (plain, Jacobi-scaled or pivoted pseudo-inverse solves were tried) their
    // gains blew the smoothed means up to 1e12 (bench/dynamics). A direction of variance
    // << delta gets a gain of about (A P_f) / delta, which is ~0 there since A ~ 0; directions
    // of larger variance are solved to ~1e-11 x cond.
    const double delta = 1e-11 * p.covariance.diagonal().cwiseAbs().maxCoeff();
    Eigen::MatrixXd regularised = p.covariance;
    regularised.diagonal().array() += delta;
    const Eigen::LLT<Eigen::MatrixXd> factor(regularised);
    EFG_REQUIRE(delta > 0 && factor.info() == Eigen::Success, "rts_smooth: the predicted covariance of frame ", k + 1,
                " is not positive semidefinite (max P_ii = ", delta * 1e11, ")");
    // G^T = P_p^-1 (A P_f), and A P_f = (P_f A^T)^T.
    const Eigen::MatrixXd G = factor.solve(Eigen::MatrixXd(model.times_transition_transpose(f.covariance).transpose())).transpose();
    const GaussianEstimate& next = smoothed[i + 1];
    smoothed[i].mean = f.mean + G * (next.mean - p.mean);
    smoothed[i].covariance = f.covariance + G * (next.covariance - p.covariance) * G.transpose();
    detail::symmetrize(smoothed[i].covariance);
    // P_k|N <= P_k|k in exact arithmetic; a larger trace means the gain was built from
    // round-off (a singular prediction the pivoting could not separate), and so are the means.
    const double filtered = f.covariance.trace(), smoothed_trace = smoothed[i].covariance.trace();
    EFG_REQUIRE(smoothed[i].mean.allFinite() && smoothed_trace <= filtered * (1 + 1e-6) + 1e-300,
                "rts_smooth: frame ", k, ": the smoothed covariance (trace ", smoothed_trace,
                ") exceeds the filtered one (trace ", filtered, "): the predicted covariance of frame ", k + 1,
                " is singular to working precision and the gain is unstable; smooth on the modal path "
                "(efg/dynamics/modal.hpp) or give the process noise full rank");
  }
  return smoothed;
}

}  // namespace efg
