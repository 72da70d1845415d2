#pragma once
/// @file
/// The Kalman filter (the seed's H2 filter, §3.2) for x_{k+1} = A x_k + B u_k + v_k, y_k = D_k x_k + e_k
/// (eqs. 30-31), cov(v) = Q, cov(e_k) = R_k.
///
/// Model concept (LinearGaussianModel), met by DiscreteStateSpace (efg/dynamics/state_space.hpp)
/// and ModalStateSpace (efg/dynamics/modal.hpp):
/// ~~~
///   Index state_size() const;
///   Eigen::VectorXd propagate(const Eigen::VectorXd& x) const;                        // A x
///   Eigen::VectorXd propagate(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const;  // A x + B u
///   Eigen::MatrixXd propagate_covariance(const Eigen::MatrixXd& P) const;             // A P A^T + Q
///   Eigen::MatrixXd times_transition_transpose(const Eigen::MatrixXd& P) const;       // P A^T
/// ~~~
///
/// Measurement updates, all with the covariance symmetrised after each update:
/// ~~~
///   sequential   diagonal R: one scalar update per row in Joseph form, O(n^2) per row;
///   joseph       any R: S = D P D^T + R by Cholesky, P = (I - K D) P (I - K D)^T + K R K^T;
///   information  P+ = (P^-1 + D^T R^-1 D)^-1: O(n^3 + p n^2), the cheapest when p > n rows;
///   automatic    sequential (diagonal R) or joseph (full R) when p <= n, information otherwise.
/// ~~~
/// A frame may carry any number of rows, including none (a frame without detections): missing
/// measurements are rows left out, never NaN entries (those are refused).

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/error.hpp"

namespace efg {

/// A mean and its covariance.
struct GaussianEstimate {
  Eigen::VectorXd mean;        ///< n
  Eigen::MatrixXd covariance;  ///< n x n, symmetric positive semidefinite
};

/// y = D x + e. Give R as `variance` (diagonal) or `covariance` (full), not both.
struct Measurement {
  Eigen::MatrixXd D;            ///< p x n
  Eigen::VectorXd y;            ///< p
  Eigen::VectorXd variance;     ///< p, diagonal of R (> 0)
  Eigen::MatrixXd covariance;   ///< p x p, full R (symmetric positive definite)

  /// @return p, the number of measured quantities (0: a frame without measurements).
  Index rows() const { return y.size(); }
  /// @return whether R is given as `variance`.
  bool diagonal() const { return covariance.size() == 0; }
  /// @return R as a dense matrix.
  Eigen::MatrixXd noise() const { return diagonal() ? Eigen::MatrixXd(variance.asDiagonal()) : covariance; }

  void check(Index states, const std::string& who) const {
    const Index p = y.size();
    EFG_REQUIRE(D.rows() == p && (p == 0 || D.cols() == states), who, ": D is ", D.rows(), " x ", D.cols(), " and y has ",
                p, " entries; expected D of ", p, " x ", states);
    EFG_REQUIRE(y.allFinite() && D.allFinite(), who, ": y or D has non-finite entries; leave a missing measurement "
                "out of the frame instead");
    if (p == 0) return;
    EFG_REQUIRE((variance.size() == p) != (covariance.rows() == p && covariance.cols() == p), who, ": give R as ", p,
                " variances or as a ", p, " x ", p, " covariance (exactly one); got ", variance.size(),
                " variances and a ", covariance.rows(), " x ", covariance.cols(), " covariance");
    if (diagonal()) {
      for (Index i = 0; i < p; ++i)
        EFG_REQUIRE(std::isfinite(variance[i]) && variance[i] > 0, who, ": measurement variance ", i, " = ",
                    variance[i], "; expected a finite positive value");
    } else {
      EFG_REQUIRE(covariance.allFinite() && (covariance - covariance.transpose()).norm() <= 1e-12 * covariance.norm(),
                  who, ": R is not a finite symmetric matrix");
    }
  }
};

/// How a measurement update is computed (see the file comment): all give the same estimate in
/// exact arithmetic and differ in cost and robustness.
enum class UpdateForm { automatic, sequential, joseph, information };

namespace detail {

inline void check_estimate(const GaussianEstimate& e, Index states, const std::string& who) {
  EFG_REQUIRE(e.mean.size() == states && e.covariance.rows() == states && e.covariance.cols() == states, who,
              ": the estimate has a mean of ", e.mean.size(), " and a ", e.covariance.rows(), " x ",
              e.covariance.cols(), " covariance; expected ", states, " states");
  EFG_REQUIRE(e.mean.allFinite() && e.covariance.allFinite(), who, ": the estimate has non-finite entries");
}

inline void symmetrize(Eigen::MatrixXd& P) { P = 0.5 * (P + P.transpose()).eval(); }

/// LDL^T (with pivoting) of the Jacobi-scaled diag(A)^-1/2 A diag(A)^-1/2 of a symmetric A:
/// covariances of models with stiff modes span 20+ orders of magnitude on their diagonal,
/// which the scaling removes. Pivots at or below `relative_tolerance` times the largest count
/// as zero. `Factorisation` is Eigen's pivoted LDLT of a dense matrix (a template parameter
/// also so that including this header instantiates none).
template <class Factorisation = Eigen::LDLT<Eigen::MatrixXd>>
class ScaledLDLT {
public:
  explicit ScaledLDLT(const Eigen::MatrixXd& A, double relative_tolerance = 1e-13) {
    scale_ = A.diagonal().cwiseMax(0).cwiseSqrt();
    for (Index i = 0; i < scale_.size(); ++i)
      if (!(scale_[i] > 0)) scale_[i] = 1;
    ldlt_.compute(scale_.cwiseInverse().asDiagonal() * A * scale_.cwiseInverse().asDiagonal());
    const Eigen::VectorXd& d = ldlt_.vectorD();
    const double largest = d.size() ? d.cwiseAbs().maxCoeff() : 0;
    threshold_ = relative_tolerance * largest;
    smallest_pivot_ = d.size() ? d.minCoeff() : 0;
    rank_ = (d.array() > threshold_).count();
  }
  /// Every pivot above the threshold: positive definite to working precision.
  bool positive_definite() const { return ldlt_.info() == Eigen::Success && rank_ == scale_.size(); }
  double smallest_pivot() const { return smallest_pivot_; }
  Index rank() const { return rank_; }

  /// A^+ B with the pivots at or below the threshold left out (a pseudo-inverse on A's range).
  Eigen::MatrixXd solve(const Eigen::MatrixXd& B) const {
    Eigen::MatrixXd Y = scale_.cwiseInverse().asDiagonal() * B;
    Y = ldlt_.transpositionsP() * Y;
    ldlt_.matrixL().solveInPlace(Y);
    const Eigen::VectorXd& d = ldlt_.vectorD();
    for (Index i = 0; i < d.size(); ++i) Y.row(i) *= d[i] > threshold_ ? 1 / d[i] : 0.0;
    ldlt_.matrixU().solveInPlace(Y);
    Y = ldlt_.transpositionsP().transpose() * Y;
    return scale_.cwiseInverse().asDiagonal() * Y;
  }

private:
  Eigen::VectorXd scale_;
  Factorisation ldlt_;
  double threshold_ = 0, smallest_pivot_ = 0;
  Index rank_ = 0;
};

/// Inverse of a symmetric positive definite matrix; `what` names it in the error.
template <class Factorisation = Eigen::LDLT<Eigen::MatrixXd>>
Eigen::MatrixXd spd_inverse(const Eigen::MatrixXd& A, const std::string& who, const std::string& what) {
  const ScaledLDLT<Factorisation> f(A);
  EFG_REQUIRE(f.positive_definite(), who, ": ", what, " is not positive definite (rank ", f.rank(), " of ", A.rows(),
              " after Jacobi scaling)");
  return f.solve(Eigen::MatrixXd::Identity(A.rows(), A.cols()));
}

template <typename Number = double>
void sequential_update(GaussianEstimate& e, const Measurement& z) {
  Eigen::MatrixXd& P = e.covariance;
  for (Index i = 0; i < z.rows(); ++i) {
    const auto d = z.D.row(i).transpose();
    const Eigen::VectorXd w = P * d;
    const double s = d.dot(w) + z.variance[i];
    EFG_REQUIRE(s > 0 && std::isfinite(s), "kalman_update: the innovation variance of row ", i, " is ", s,
                "; expected a positive value");
    const Eigen::VectorXd k = w / s;
    e.mean += k * (z.y[i] - d.dot(e.mean));
    // Joseph form (I - k d^T) P (I - k d^T)^T + r k k^T, expanded to O(n^2).
    P.noalias() -= k * w.transpose();
    P.noalias() -= w * k.transpose();
    P.noalias() += s * k * k.transpose();
  }
}

template <typename Number = double>
void joseph_update(GaussianEstimate& e, const Measurement& z) {
  const Eigen::MatrixXd& P = e.covariance;
  const Eigen::MatrixXd R = z.noise();
  const Eigen::MatrixXd DP = z.D * P;
  Eigen::LLT<Eigen::MatrixXd> S(DP * z.D.transpose() + R);
  EFG_REQUIRE(S.info() == Eigen::Success, "kalman_update: the innovation covariance D P D^T + R is not positive "
              "definite");
  const Eigen::MatrixXd K = S.solve(DP).transpose();
  e.mean += K * (z.y - z.D * e.mean);
  Eigen::MatrixXd I_KD = -K * z.D;
  I_KD.diagonal().array() += 1;
  e.covariance = I_KD * P * I_KD.transpose() + K * R * K.transpose();
}

template <typename Number = double>
void information_update(GaussianEstimate& e, const Measurement& z) {
  const Eigen::MatrixXd Rinv_D =
      z.diagonal() ? Eigen::MatrixXd(z.variance.cwiseInverse().asDiagonal() * z.D) : Eigen::MatrixXd(z.covariance.llt().solve(z.D));
  Eigen::MatrixXd Y = spd_inverse<>(e.covariance, "kalman_update (information form)", "the prior covariance");
  Y.noalias() += z.D.transpose() * Rinv_D;
  e.covariance = spd_inverse<>(Y, "kalman_update (information form)", "the posterior information matrix");
  e.mean += e.covariance * (Rinv_D.transpose() * (z.y - z.D * e.mean));
}

}  // namespace detail

/// The measurement update of `prior` by `z`. (A template over Number = double only, so that
/// including this header instantiates none of its dense kernels: see EFG_DEFERRED_DOUBLE.)
/// @param prior the predicted estimate.
/// @param z the frame's measurements (any number of rows, none included).
/// @param form the update's algebra; sequential needs a diagonal R.
/// @return the filtered estimate, its covariance symmetrised.
/// @throws efg::Error for inconsistent sizes, non-finite values or an innovation covariance
///         that is not positive definite.
template <typename Number = double>
GaussianEstimate kalman_update(GaussianEstimate prior, const Measurement& z, UpdateForm form = UpdateForm::automatic) {
  EFG_DEFERRED_DOUBLE(Number);
  const Index n = prior.mean.size();
  detail::check_estimate(prior, n, "kalman_update");
  z.check(n, "kalman_update");
  if (z.rows() == 0) return prior;
  if (form == UpdateForm::automatic)
    form = z.rows() > n ? UpdateForm::information : z.diagonal() ? UpdateForm::sequential : UpdateForm::joseph;
  EFG_REQUIRE(form != UpdateForm::sequential || z.diagonal(), "kalman_update: the sequential form needs a diagonal R "
              "(give `variance`), got a full covariance");
  switch (form) {
    case UpdateForm::sequential: detail::sequential_update<Number>(prior, z); break;
    case UpdateForm::joseph: detail::joseph_update<Number>(prior, z); break;
    default: detail::information_update<Number>(prior, z); break;
  }
  detail::symmetrize(prior.covariance);
  EFG_REQUIRE(prior.mean.allFinite() && prior.covariance.allFinite(), "kalman_update: the update came out non-finite");
  return prior;
}

/// The prediction of `e` through `model` (with input u when given).
/// @param model a LinearGaussianModel (see the file comment).
/// @param e the filtered estimate of one frame.
/// @param u the input driving the step, or null.
/// @return A e.mean (+ B u) and A P A^T + Q.
template <class Model>
GaussianEstimate kalman_predict(const Model& model, const GaussianEstimate& e, const Eigen::VectorXd* u = nullptr) {
  detail::check_estimate(e, model.state_size(), "kalman_predict");
  GaussianEstimate next;
  next.mean = u ? model.propagate(e.mean, *u) : model.propagate(e.mean);
  next.covariance = model.propagate_covariance(e.covariance);
  detail::symmetrize(next.covariance);
  return next;
}

/// What a filter run keeps for the smoother: the predicted (before the update) and filtered
/// estimates of every frame.
struct FilterHistory {
  std::vector<GaussianEstimate> predicted, filtered;  ///< one each per frame
  /// @return the number of frames.
  Index frames() const { return static_cast<Index>(filtered.size()); }
};

/// Runs the filter over `frames` from `prior` (the predicted estimate of frame 0); `inputs`
/// empty, or one input u_k per frame (u_k drives frame k to k + 1; the last one is unused).
/// @param model a LinearGaussianModel.
/// @param prior the predicted estimate of frame 0, of the model's state size.
/// @param frames at least one; a frame may hold no rows (a prediction only).
/// @param inputs none, or one per frame.
/// @param form as for kalman_update.
/// @return the predicted and filtered estimates of every frame (rts_smooth's input).
template <class Model>
FilterHistory run_kalman(const Model& model, const GaussianEstimate& prior, const std::vector<Measurement>& frames,
                         const std::vector<Eigen::VectorXd>& inputs = {}, UpdateForm form = UpdateForm::automatic) {
  EFG_REQUIRE(!frames.empty(), "run_kalman: no frames");
  EFG_REQUIRE(inputs.empty() || inputs.size() == frames.size(), "run_kalman: ", inputs.size(), " inputs for ",
              frames.size(), " frames; expected none or one per frame");
  detail::check_estimate(prior, model.state_size(), "run_kalman");
  FilterHistory h;
  h.predicted.reserve(frames.size());
  h.filtered.reserve(frames.size());
  GaussianEstimate current = prior;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (k > 0) current = kalman_predict(model, h.filtered.back(), inputs.empty() ? nullptr : &inputs[k - 1]);
    h.predicted.push_back(current);
    try {
      h.filtered.push_back(kalman_update(current, frames[k], form));
    } catch (const Error& e) {
      throw Error(detail::concat("efg: run_kalman: frame ", k, ": ", e.what()));
    }
  }
  return h;
}

}  // namespace efg
