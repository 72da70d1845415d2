#pragma once
// The Rauch-Tung-Striebel smoother: the optimal estimate of every frame given the whole
// finished sequence (the seed's multi-frame estimation, offline), from a Kalman run's history
// (efg/estimation/kalman.hpp). Backwards from the last frame, with G_k = P_k|k A^T P_k+1|k^+
// solved by a pivoted LDL^T of P_k+1|k (never inverted):
//   x_k|N = x_k|k + G_k (x_k+1|N - x_k+1|k),   P_k|N = P_k|k + G_k (P_k+1|N - P_k+1|k) G_k^T.
// On a linear Gaussian model its means equal the batch weighted-least-squares solution of the
// whole sequence (tested to 1e-9). P_k+1|k is often singular to working precision: a decayed
// stiff mode (A ~ 0) that the process noise barely reaches is known exactly. Its directions
// then get no gain (the pseudo-inverse, the usual generalisation of RTS to singular
// predictions); a prediction with no positive direction, or clearly indefinite, is an error,
// and so is a smoothed covariance larger than the filtered one (P_k|N <= P_k|k must hold):
// measured on the dense path of a penalty-clamped EFG model, whose A is accurate to ~1e-9 only
// in the stiff directions, where the modal path smooths fine (bench/dynamics).

#include <vector>

#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/estimation/kalman.hpp"

namespace efg {

/// Smoothed estimates of every frame of `history`, run with `model`.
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
    // Unscaled pivoted LDL^T, pivots below 1e-12 of the largest dropped: on full EFG models the
    // penalty modes' variances sit 20 orders below the others and carry only the round-off of
    // A P A^T; a Jacobi-scaled solve gave them gains that blew the smoothed means up to 1e12
    // (bench/dynamics). Dropping them keeps x_k|N = x_k|k there, wrong by at most their
    // negligible standard deviation. Indefinite beyond 1e-6 of max P_ii is an error.
    const detail::ScaledLDLT factor(p.covariance, 1e-12, /*jacobi_scaling=*/false);
    EFG_REQUIRE(factor.rank() > 0 && factor.most_negative_unscaled_pivot() > -1e-6,
                "rts_smooth: the predicted covariance of frame ", k + 1, " is not positive semidefinite (rank ",
                factor.rank(), ", most negative pivot ", factor.most_negative_unscaled_pivot(), " of max P_ii)");
    // G^T = P_p^+ (A P_f), and A P_f = (P_f A^T)^T.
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
