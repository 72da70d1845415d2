#pragma once
// The Rauch-Tung-Striebel smoother: the optimal estimate of every frame given the whole
// finished sequence (the seed's multi-frame estimation, offline), from a Kalman run's history
// (efg/estimation/kalman.hpp). Backwards from the last frame, with G_k = P_k|k A^T P_k+1|k^-1
// solved by Cholesky of P_k+1|k (never inverted):
//   x_k|N = x_k|k + G_k (x_k+1|N - x_k+1|k),   P_k|N = P_k|k + G_k (P_k+1|N - P_k+1|k) G_k^T.
// On a linear Gaussian model its means equal the batch weighted-least-squares solution of the
// whole sequence (tested to 1e-9).

#include <vector>

#include <Eigen/Cholesky>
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
    Eigen::LLT<Eigen::MatrixXd> llt(p.covariance);
    EFG_REQUIRE(llt.info() == Eigen::Success, "rts_smooth: the predicted covariance of frame ", k + 1,
                " is not positive definite; the smoother needs process noise (Q > 0) or a full-rank transition");
    // G^T = P_p^-1 (A P_f), and A P_f = (P_f A^T)^T.
    const Eigen::MatrixXd G = llt.solve(Eigen::MatrixXd(model.times_transition_transpose(f.covariance).transpose())).transpose();
    const GaussianEstimate& next = smoothed[i + 1];
    smoothed[i].mean = f.mean + G * (next.mean - p.mean);
    smoothed[i].covariance = f.covariance + G * (next.covariance - p.covariance) * G.transpose();
    detail::symmetrize(smoothed[i].covariance);
  }
  return smoothed;
}

}  // namespace efg
