#pragma once
/// @file
/// Left-ventricle motion from tagged MRI (Liu & Shi, ICCV 2003, §3.2, Figs. 5-6): tag crossings
/// followed through a cardiac cycle become displacement measurements of an EFG elastic model of
/// the myocardium, and the state-space form of its dynamics (eqs. 17, 30-34) with an optimal
/// filter and smoother estimates the motion of every material point. Eigen only.
///
/// Pipeline (track_lv):
/// ~~~
///   model      the wall between the end-diastolic (ED) endo- and epicardial contours as an
///              ElasticityProblem (plane strain, so nu -> 0.5 conserves the wall's area in-plane as
///              the myocardium does; free body), nodes at `spacing`; K and the
///              consistent M; Rayleigh damping; the lowest `modes` modes (dense decomposition,
///              or LVTrackingOptions::modes_of, e.g. Spectra's Lanczos for large models), with
///              the wall's thickening and twist added (LVRitzVectors, with_ritz_vectors).
///   crossings  TagTracker: frame 0 fixes each crossing's material point X_i (its ED position);
///              in frame k the crossing at x_i^k measures the displacement d_i^k = x_i^k - X_i.
///   measure    d_i^k = u(X_i) + e,  u(X) = sum_J phi_J(X) U_J: two rows of shape functions at the
///              ED point (Lagrangian description, so D is the same matrix in every frame), with
///              variance sigma^2 / confidence: the seed's penalty factor alpha of eq. 22 following
///              each crossing's reliability is this weight, alpha = 1 / variance.
///   phases     from the second pass of a frame on (LVPhaseOptions): at every ED wall pixel X_p,
///              the harmonic phases phi_j^0(X_p) laid at frame 0 are sought near the last
///              estimate x_p = X_p + u(X_p) by a fit whose carriers follow the estimated motion;
///              the residual r_j, over the phase gradient g_j = F^-T k_j, is one displacement
///              component: n_j . u(X_p) = n_j . u_p + r_j / |g_j|, n_j = g_j / |g_j|.
///   estimate   static:   per frame, (K + K^b) U = R^b with K^b = D^T W D, R^b = D^T W d (the
///                        seed's penalty constraints, no dynamics; W = R^-1);
///              kalman:   the modal state space (exact step of each mode) driven by white modal
///                        force noise, updated by each frame's crossings (eq. 31);
///              smoother: the Kalman run followed by the Rauch-Tung-Striebel smoother, so every
///                        frame uses the whole cycle's crossings;
///              h_infinity: the H-infinity filter (efg/estimation/h_infinity.hpp) on the modal
///                        displacements with bound h_infinity_gamma: a worst-case bound instead
///                        of the Gaussian noise model, for crossings whose errors are not white.
///   contours   frame k's wall (the tracker's window mask) is the ED wall moved by the predicted
///              displacement (kalman/smoother) or by frame k-1's estimate (static).
/// ~~~
/// Displacement and Lagrangian strain E = (F^T F - I) / 2, F = I + grad u, with respect to ED at
/// any point follow from the nodal parameters (displacement, strain, polar_strain).
///
///
/// Two models of the same wall go through the same pipeline:
/// ~~~
///   LVModel<Basis, Weight>  EFG: MLS shape functions on nodes at `spacing` in the wall (the
///                           seed's model). Template requirements: those of
///                           ElasticityModel<Basis, Weight>.
///   LVFemModel              the FEM baseline of issue 11: a P1 ring mesh of the same wall
///                           (fem::ring_mesh about the endocardium's vertex mean, cells about
///                           `spacing` across), the same material, consistent M, K, damping, modes,
///                           measurements and estimators; u and grad u from the P1 element holding X.
/// ~~~
///
/// Model requirements (of track_lv, lv_measurement and lv_errors; both models meet them):
/// ~~~
///   Index unknowns() const                 the size of U (2 per node, DOF 2 node + component)
///   SecondOrderSystem system()             M, C, K of eq. 17 (kalman, smoother, h_infinity)
///   const SparseMatrix& stiffness()        K alone, unknowns() square (static)
///   SparseMatrix displacement_rows(const std::vector<Eigen::Vector2d>& X) const
///                                          D with u(X_i) = (D U)[2i, 2i + 1]
///   Eigen::Vector2d displacement(const Eigen::VectorXd& U, const Eigen::Vector2d& X) const
///   const Eigen::Matrix2Xd& nodes() const  node positions (ED), one per 2 unknowns
///                                          (LVRitzVectors::wall_kinematics)
///   vision::PolarStrain polar_strain(const Eigen::VectorXd& U, const Eigen::Vector2d& X) const
///                                          (lv_errors)
/// ~~~
/// Both also offer centre() and strain(U, X) (the example's figures).

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include "efg/dynamics/modal.hpp"
#include "efg/dynamics/second_order.hpp"
#include "efg/estimation/h_infinity.hpp"
#include "efg/estimation/kalman.hpp"
#include "efg/estimation/smoother.hpp"
#include "efg/fem/elasticity.hpp"
#include "efg/fem/locate.hpp"
#include "efg/problem/elasticity.hpp"
#include "efg/solve/linear.hpp"
#include "efg/vision/tag_detection.hpp"
#include "efg/vision/tagged_mri.hpp"

namespace efg::apps {

/// How track_lv turns the crossings into motion (see the file comment): per-frame penalty
/// constraints on K, the Kalman filter, the RTS smoother after it, or the H-infinity filter.
enum class LVEstimator { static_penalty, kalman, smoother, h_infinity };

/// @param e the estimator to name.
/// @return "static", "kalman", "smoother" or "h_infinity" (the example's option values).
inline const char* to_string(LVEstimator e) {
  switch (e) {
    case LVEstimator::static_penalty: return "static";
    case LVEstimator::kalman: return "kalman";
    case LVEstimator::smoother: return "smoother";
    case LVEstimator::h_infinity: return "h_infinity";
  }
  return "unknown";
}

/// The elastic model of the wall; lengths in px, time in frames.
struct LVModelOptions {
  double spacing = 2.0;   ///< node spacing in the wall, px
  double dmax = 2.0;      ///< support scaling of eq. 14
  double E = 1.0;         ///< Young's modulus (plane strain); with density 1 it sets the modes' frequencies
  double nu = 0.45;       ///< near-incompressible myocardium (the phantom conserves wall area)
  double density = 1.0;   ///< mass per px^2 (> 0): scales the modes' frequencies with E
  RayleighDamping damping{0.5, 0.0};  ///< lambda_1 per frame, lambda_2 in frames
  Index modes = 12;       ///< lowest modes of the reduced model (clamped to the unknowns), before the Ritz vectors; see docs/lv_tracking.md
};

/// Vectors added to the lowest modes (track_lv), measured in docs/lv_tracking.md. The lowest
/// modes of a free ring are rigid motions and bending; a contracting wall thickens and twists,
/// motions beyond the 160 lowest modes, so a reduced model of the lowest modes alone
/// misses them (on the phantom: 11 pp of radial strain at end systole with the best fit
/// of 20 or even 160 modes).
///   none             the lowest modes alone;
///   wall_loads       the static responses to pressure and to tangential traction on the
///                    endocardium and on the epicardium (with_static_corrections): the model's
///                    own answer to cavity pressure and twist;
///   wall_kinematics  the kinematics of a thick-walled incompressible cylinder about the
///                    endocardium's centre, u_r of a contraction to f R_endo (thickening at
///                    constant area; f = LVTrackingOptions::radial_field_endo_fraction, and
///                    R_endo / R at f = 1) and u_theta = R_endo / R (twist falling off across
///                    the wall), fitted by least
///                    squares into the model's shape functions (with_ritz_vectors): the static
///                    responses of a circular wall to pressure and torque, without the discrete
///                    loads' boundary layer. They fit a wall that is nearly circular, as a
///                    short-axis ventricle is (the phantom is exactly). Measured and left out:
///                    a dilation u_r = R (the near-incompressible model resists it and the
///                    estimate got noisier), and the next terms (R_endo / R)^3 of the large
///                    contraction, which halve the best fit's E_rr error at end systole but
///                    are nearly collinear with the first over the wall, so that the estimate's
///                    E_rr error rose (1.7 -> 2.6 pp at SNR 10, 1.3 -> 1.9 without noise).
enum class LVRitzVectors { none, wall_loads, wall_kinematics };

/// @param r the choice to name.
/// @return "none", "wall_loads" or "wall_kinematics" (the example's option values).
inline const char* to_string(LVRitzVectors r) {
  switch (r) {
    case LVRitzVectors::none: return "none";
    case LVRitzVectors::wall_loads: return "wall_loads";
    case LVRitzVectors::wall_kinematics: return "wall_kinematics";
  }
  return "unknown";
}

/// Dense harmonic-phase measurements (docs/lv_tracking.md): at material points on a grid over
/// the ED wall, the phases each point carries from frame 0 (TagTracker::reference_phase) are
/// matched in every later frame. Each point and tag set gives one displacement component, along
/// the tag's local normal, linearised at the previous pass's estimate: so they enter from the
/// second pass of a frame on, after the crossings have put the estimate within a fraction of a
/// tag period (a phase wraps every period).
struct LVPhaseOptions {
  bool enabled = true;      ///< false: the crossings alone (the seed's measurements)
  double stride_px = 1;     ///< pitch of the grid of material points, px (1: every pixel centre)
  double inset_px = 0.5;    ///< points at least this far inside both ED contours, px
  /// Error of one point's displacement along a tag normal at confidence 1, px. Neighbouring
  /// points share most of their fit window, so this is larger than one fit's error (mean
  /// absolute 0.08-0.13 px at SNR 10). 0.2 was chosen over six noise realisations of the 128^2 phantom at
  /// SNR 10 (true contours, radial_field_endo_fraction 1: mean E_rr error 1.91 pp, 0.35 gave
  /// 2.12); it weighs the phases more than the crossings and the prior, which costs at SNR 5
  /// (3.1 pp against 2.5 with 0.35).
  double sigma_px = 0.2;
  double max_residual_rad = 1.5;  ///< larger phase residuals are left out (a slip to the next tag)
  /// true: each fit's carriers follow the estimated motion over the window
  /// (HarmonicPhase::at with CarrierPhases), so only the motion the estimate misses is averaged;
  /// false: the affine fit with the estimate's local waves F^-T k_j.
  bool follow_motion = true;
  /// Gaussian window of the phase fits, in tag periods (the crossings keep the detector's).
  double window_periods = 0.4;
};

/// What track_lv does with the model: estimator, noise model, passes and the tag detector.
struct LVTrackingOptions {
  LVModelOptions model;   ///< track_lv reads `modes`; build the model with the same options
  LVEstimator estimator = LVEstimator::smoother;  ///< smoother: uses every frame for each one
  double measurement_sigma_px = 0.25;  ///< crossing localisation error at confidence 1
  double min_confidence = 0.05;        ///< confidences below are raised to this (variance bounded)
  double force_noise = 10;             ///< spectral density of the white modal force (mass-normalised modes)
  double initial_velocity_sigma = 0.5; ///< px per frame, of every mode at ED
  int passes = 4;                      ///< tracking passes per frame (each with the wall and phases of the last estimate)
  /// h_infinity: the bound gamma on the worst-case error of the modal displacements (mass-
  /// normalised, px sqrt(density px^2)); gamma -> infinity is the Kalman filter.
  double h_infinity_gamma = 10;
  vision::TagDetectorOptions detector;  ///< tag-crossing detection and tracking
  LVPhaseOptions phase;                 ///< dense harmonic-phase measurements besides the crossings
  /// What joins the lowest modes in the reduced basis: the contraction's thickening and twist,
  /// which the lowest modes of a free ring do not hold (see LVRitzVectors).
  LVRitzVectors ritz = LVRitzVectors::wall_kinematics;
  /// wall_kinematics: r_endo / R_endo of the contraction whose shape the radial field takes, in
  /// (0.3, 1]: a prior on how far the ventricle contracts. f < 1 is the incompressible
  /// cylinder's displacement when its endocardium contracts to f R_endo,
  /// u_r ∝ R - sqrt(R^2 - (1 - f^2) R_endo^2), whose large-contraction part (the terms in
  /// 1 / R^3, ...) a non-circular wall's lowest modes do not supply; 1 is the small-contraction
  /// field u_r = R_endo / R. Measured in docs/lv_tracking.md: on the segmented wall 0.75 gives
  /// 1.75 pp of E_rr where 1 gives 2.99, and on the exact contours 0.1 pp more than 1.
  double radial_field_endo_fraction = 0.75;
  /// The lowest `count` modes of the model's system (count < unknowns): empty is dense_modes
  /// (Eigen only, O(n^3)); efg::lowest_modes (efg/dynamics/sparse_modes.hpp, component spectra)
  /// finds them by shift-invert Lanczos at a fraction of the cost for hundreds of nodes. All
  /// modes (count = unknowns) always come from dense_modes.
  std::function<Modes(const SecondOrderSystem& system, Index count)> modes_of;
};

namespace detail {

inline void check_model_options(const LVModelOptions& o, const char* who) {
  EFG_REQUIRE(std::isfinite(o.spacing) && o.spacing >= 0.5 && o.spacing <= 50, who, ": spacing = ", o.spacing,
              " px; expected 0.5..50");
  EFG_REQUIRE(std::isfinite(o.E) && o.E > 0, who, ": E = ", o.E, "; expected a finite positive modulus");
  EFG_REQUIRE(std::isfinite(o.nu) && o.nu >= 0 && o.nu < 0.5, who, ": nu = ", o.nu, "; expected 0 <= nu < 0.5");
  EFG_REQUIRE(std::isfinite(o.density) && o.density > 0, who, ": density = ", o.density, "; expected > 0");
  EFG_REQUIRE(o.modes >= 1, who, ": modes = ", o.modes, "; expected at least 1");
  o.damping.check();
}

/// The mean of the contour's vertices: the pole of the radial / circumferential directions.
inline Eigen::Vector2d vertex_mean(const vision::Contour& c) {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& p : c) centre += p;
  return centre / static_cast<double>(c.size());
}

/// The Green-Lagrange strain E = (F^T F - I) / 2, F = I + grad u (grad(i, j) = d u_i / d X_j).
inline Eigen::Matrix2d green_lagrange(const Eigen::Matrix2d& grad) {
  const Eigen::Matrix2d F = Eigen::Matrix2d::Identity() + grad;
  return 0.5 * (F.transpose() * F - Eigen::Matrix2d::Identity());
}

/// E_rr, E_cc, E_rc of the strain E at X in the polar basis about `centre`.
inline vision::PolarStrain polar_components(const Eigen::Matrix2d& E, const Eigen::Vector2d& X,
                                            const Eigen::Vector2d& centre) {
  const Eigen::Vector2d er = (X - centre).normalized(), ec(-er.y(), er.x());
  return {er.dot(E * er), ec.dot(E * ec), er.dot(E * ec)};
}

inline void require_off_centre(const Eigen::Vector2d& X, const Eigen::Vector2d& centre, const char* who) {
  EFG_REQUIRE((X - centre).norm() > 0, who, ": X = (", X.x(), ", ", X.y(),
              ") is the centre; expected a point in the wall");
}

}  // namespace detail

/// The EFG model of the ED wall and the maps from nodal parameters to fields.
template <class Basis = LinearBasis<2>, class Weight = CubicSpline>
class LVModel {
public:
  using Elastic = ElasticityModel<Basis, Weight>;
  using MLS = typename Elastic::MLS;

  /// @param ed_wall the end-diastolic endocardium and epicardium (closed, px); the domain.
  /// @param options spacing, supports, material and damping (checked: efg::Error when invalid).
  LVModel(const vision::WallContours& ed_wall, const LVModelOptions& options) : options_(options) {
    detail::check_model_options(options, "LVModel");
    vision::detail::require_wall(ed_wall, "LVModel");
    const Domain2D domain(ClosedPolyline(decimated(ed_wall.epicardium, options.spacing), boundary_tag::outer),
                          {ClosedPolyline(decimated(ed_wall.endocardium, options.spacing), boundary_tag::inner)});
    ElasticityProblem problem(domain, Elasticity2D{PlaneStrain{options.E, options.nu}, options.density});
    problem.spacing = options.spacing;
    problem.support.dmax = options.dmax;
    model_ = std::make_unique<Elastic>(std::move(problem));
    centre_ = detail::vertex_mean(ed_wall.endocardium);
  }

  /// @return the MLS shape functions of the wall.
  const MLS& approximant() const { return model_->approximant(); }
  /// @return the node positions (ED), px.
  const Eigen::Matrix2Xd& nodes() const { return model_->nodes(); }
  /// @return the size of U: 2 per node, DOF 2 node + component.
  Index unknowns() const { return 2 * nodes().cols(); }
  /// @return the centroid of the ED endocardium: the pole of the radial / circumferential directions.
  const Eigen::Vector2d& centre() const { return centre_; }
  /// @return the underlying elasticity model (its assembler, matrices, solver choices).
  Elastic& elastic() { return *model_; }

  /// M first: K comes from the same domain pass.
  /// @return M, C, K of eq. 17 (free body: no K^b).
  SecondOrderSystem system() {
    const SparseMatrix& M = model_->mass();
    return make_second_order_system(M, model_->stiffness(), SparseMatrix(), options_.damping);
  }
  /// @return K alone (the static estimator), assembled on first use.
  const SparseMatrix& stiffness() { return model_->stiffness(); }

  /// @param points material points in the ED wall (px); each must be covered by the nodes.
  /// @return D, 2 rows (x, y) per point and unknowns() columns: u(X_i) = (D U)[2i, 2i + 1].
  /// @throws efg::Error naming a point the nodes do not cover.
  SparseMatrix displacement_rows(const std::vector<Eigen::Vector2d>& points) const {
    std::vector<Eigen::Triplet<double>> t;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const auto s = evaluate(points[i], 0, "LVModel::displacement_rows");
      for (Index k = 0; k < s.size(); ++k) {
        t.emplace_back(static_cast<Index>(2 * i), 2 * s.node(k), s.value(k));
        t.emplace_back(static_cast<Index>(2 * i + 1), 2 * s.node(k) + 1, s.value(k));
      }
    }
    SparseMatrix D(static_cast<Index>(2 * points.size()), unknowns());
    D.setFromTriplets(t.begin(), t.end());
    return D;
  }

  /// @param U nodal parameters, unknowns() of them (a frame of LVTrackingResult::displacement).
  /// @param X material point in the ED wall, px.
  /// @return u(X) w.r.t. ED, px.
  Eigen::Vector2d displacement(const Eigen::VectorXd& U, const Eigen::Vector2d& X) const {
    check_parameters(U, "LVModel::displacement");
    const auto s = evaluate(X, 0, "LVModel::displacement");
    Eigen::Vector2d u = Eigen::Vector2d::Zero();
    for (Index k = 0; k < s.size(); ++k) u += s.value(k) * U.segment<2>(2 * s.node(k));
    return u;
  }

  /// @param U nodal parameters, unknowns() of them.
  /// @param X material point in the ED wall, px.
  /// @return the Lagrangian (Green) strain E = (F^T F - I) / 2 with respect to ED at X.
  Eigen::Matrix2d strain(const Eigen::VectorXd& U, const Eigen::Vector2d& X) const {
    check_parameters(U, "LVModel::strain");
    const auto s = evaluate(X, 1, "LVModel::strain");
    Eigen::Matrix2d grad = Eigen::Matrix2d::Zero();  // grad(i, j) = d u_i / d X_j
    for (Index k = 0; k < s.size(); ++k) grad += U.segment<2>(2 * s.node(k)) * s.gradients().col(k).transpose();
    return detail::green_lagrange(grad);
  }

  /// @param U nodal parameters, unknowns() of them.
  /// @param X material point in the ED wall, away from centre() (else efg::Error).
  /// @return E_rr, E_cc, E_rc in the polar basis about centre() at X.
  vision::PolarStrain polar_strain(const Eigen::VectorXd& U, const Eigen::Vector2d& X) const {
    detail::require_off_centre(X, centre_, "LVModel::polar_strain");
    return detail::polar_components(strain(U, X), X, centre_);
  }

private:

  // The contour's vertices thinned to about `spacing` apart: the domain polygon needs no more.
  static Eigen::Matrix2Xd decimated(const vision::Contour& c, double spacing) {
    double length = 0;
    for (std::size_t i = 0; i < c.size(); ++i) length += (c[(i + 1) % c.size()] - c[i]).norm();
    const std::size_t keep = std::clamp<std::size_t>(static_cast<std::size_t>(length / spacing), 8, c.size());
    Eigen::Matrix2Xd v(2, static_cast<Index>(keep));
    for (std::size_t k = 0; k < keep; ++k) v.col(static_cast<Index>(k)) = c[k * c.size() / keep];
    return v;
  }

  typename MLS::Shape evaluate(const Eigen::Vector2d& X, int order, const char* who) const {
    try {
      return approximant().evaluate(X, order);
    } catch (const Error& e) {
      throw Error(efg::detail::concat("efg: ", who, ": X = (", X.x(), ", ", X.y(), ") is not covered by the model's nodes (",
                                 e.what(), "); expected a point of the end-diastolic wall"));
    }
  }

  void check_parameters(const Eigen::VectorXd& U, const char* who) const {
    EFG_REQUIRE(U.size() == unknowns(), who, ": ", U.size(), " nodal parameters; expected ", unknowns());
  }

  LVModelOptions options_;
  std::unique_ptr<Elastic> model_;
  Eigen::Vector2d centre_;
};

/// The FEM baseline (issue 11): a P1 mesh of the same ED wall with the same material, M, K and
/// damping, so track_lv's measurements, modes and estimators are those of LVModel and only the
/// shape functions differ. The mesh is fem::ring_mesh<P1> between the ED endo- and epicardium
/// (star-shaped about the endocardium's vertex mean, centre()) with n_angular = epicardial
/// perimeter / spacing and n_radial = mean wall thickness / spacing (cells about `spacing`
/// across, node counts comparable to LVModel's at the same spacing; dmax does not apply). The
/// mesh's sides are chords of the contours, so a point of the contours or of the wall's pixels
/// can lie just outside it: points within spacing / 2 of an element take that element's linear
/// field extended; further out is an efg::Error naming the point. Use the alias LVFemModel (a
/// template only to defer instantiation: EFG_DEFERRED_DOUBLE).
template <typename Number = double>
class BasicLVFemModel {
  EFG_DEFERRED_DOUBLE(Number);

public:
  /// @param ed_wall the end-diastolic wall; both contours star-shaped about the endocardium's vertex mean.
  /// @param options as for LVModel (dmax does not apply).
  BasicLVFemModel(const vision::WallContours& ed_wall, const LVModelOptions& options) : options_(options) {
    detail::check_model_options(options, "LVFemModel");
    vision::detail::require_wall(ed_wall, "LVFemModel");
    centre_ = detail::vertex_mean(ed_wall.endocardium);
    const Eigen::Matrix2Xd inner = to_matrix(ed_wall.endocardium), outer = to_matrix(ed_wall.epicardium);
    const auto [n_radial, n_angular] = fem::ring_cells(inner, outer, options.spacing);
    mesh_ = fem::ring_mesh<fem::P1>(inner, outer, centre_, n_radial, n_angular);
    locator_ = std::make_unique<fem::ElementLocator<fem::P1>>(mesh_);
    const Elasticity2D material{PlaneStrain{options.E, options.nu}, options.density};
    K_ = fem::assemble(mesh_, material, fem::ElasticityProblem{}).K;  // no DOF prescribed: all 2 n
  }

  /// @return the P1 ring mesh of the ED wall.
  const fem::Mesh<fem::P1>& mesh() const { return mesh_; }
  /// @return the mesh nodes (ED), px.
  const Eigen::Matrix2Xd& nodes() const { return mesh_.nodes; }
  /// @return the size of U: 2 per node.
  Index unknowns() const { return mesh_.num_dofs(); }
  /// @return the pole of the polar strains, as LVModel's.
  const Eigen::Vector2d& centre() const { return centre_; }
  /// @return how far outside the mesh (px) points still take the nearest element's field.
  double tolerance() const { return 0.5 * options_.spacing; }

  /// @return M (consistent P1), C, K of eq. 17 (free body: no K^b).
  SecondOrderSystem system() const {
    return make_second_order_system(fem::mass_matrix(mesh_, options_.density), K_, SparseMatrix(), options_.damping);
  }
  /// @return K, built by the constructor.
  const SparseMatrix& stiffness() const { return K_; }

  /// Two rows (x, y) of the P1 shape functions at each point: u(X_i) = D U.
  /// @param points material points within tolerance() of the mesh, px.
  /// @return D, 2 rows per point and unknowns() columns.
  /// @throws efg::Error naming a point further outside.
  SparseMatrix displacement_rows(const std::vector<Eigen::Vector2d>& points) const {
    std::vector<Eigen::Triplet<double>> t;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const fem::ElementPoint p = locate(points[i], "LVFemModel::displacement_rows");
      const fem::P1::Values N = fem::P1::shape(p.xi);
      for (int a = 0; a < fem::P1::num_nodes; ++a)
        for (int c = 0; c < 2; ++c)
          t.emplace_back(static_cast<Index>(2 * i) + c, 2 * mesh_.elements(a, p.element) + c, N[a]);
    }
    SparseMatrix D(static_cast<Index>(2 * points.size()), unknowns());
    D.setFromTriplets(t.begin(), t.end());
    return D;
  }

  /// @param U nodal displacements, unknowns() of them.
  /// @param X material point within tolerance() of the mesh, px.
  /// @return u(X) w.r.t. ED, px.
  Eigen::Vector2d displacement(const Eigen::VectorXd& U, const Eigen::Vector2d& X) const {
    check_parameters(U, "LVFemModel::displacement");
    const fem::ElementPoint p = locate(X, "LVFemModel::displacement");
    return element_values(U, p.element) * fem::P1::shape(p.xi);
  }

  /// Lagrangian (Green) strain with respect to ED at X, from the gradient of the P1 element
  /// holding X (constant per element).
  /// @param U nodal displacements, unknowns() of them.
  /// @param X material point within tolerance() of the mesh, px.
  /// @return E = (F^T F - I) / 2.
  Eigen::Matrix2d strain(const Eigen::VectorXd& U, const Eigen::Vector2d& X) const {
    check_parameters(U, "LVFemModel::strain");
    const fem::ElementPoint p = locate(X, "LVFemModel::strain");
    const auto geometry =
        fem::detail::map_gradients<fem::P1>(mesh_.element_nodes(p.element), fem::P1::shape_gradients(p.xi));
    return detail::green_lagrange(element_values(U, p.element) * geometry.gradients.transpose());
  }

  /// @param U nodal displacements, unknowns() of them.
  /// @param X material point, away from centre().
  /// @return E_rr, E_cc, E_rc in the polar basis about centre() at X.
  vision::PolarStrain polar_strain(const Eigen::VectorXd& U, const Eigen::Vector2d& X) const {
    detail::require_off_centre(X, centre_, "LVFemModel::polar_strain");
    return detail::polar_components(strain(U, X), X, centre_);
  }

private:
  static Eigen::Matrix2Xd to_matrix(const vision::Contour& c) {
    Eigen::Matrix2Xd m(2, static_cast<Index>(c.size()));
    for (std::size_t k = 0; k < c.size(); ++k) m.col(static_cast<Index>(k)) = c[k];
    return m;
  }

  fem::ElementPoint locate(const Eigen::Vector2d& X, const char* who) const {
    try {
      return locator_->locate(X, tolerance());
    } catch (const Error& e) {
      throw Error(efg::detail::concat("efg: ", who, ": X = (", X.x(), ", ", X.y(), ") is not in the model's mesh (",
                                      e.what(), "); expected a point of the end-diastolic wall"));
    }
  }

  // The nodal displacements of element e, one column per node.
  Eigen::Matrix<double, 2, 3> element_values(const Eigen::VectorXd& U, Index e) const {
    Eigen::Matrix<double, 2, 3> u;
    for (int a = 0; a < 3; ++a) u.col(a) = U.segment<2>(2 * mesh_.elements(a, e));
    return u;
  }

  void check_parameters(const Eigen::VectorXd& U, const char* who) const {
    EFG_REQUIRE(U.size() == unknowns(), who, ": ", U.size(), " nodal parameters; expected ", unknowns());
  }

  LVModelOptions options_;
  fem::Mesh<fem::P1> mesh_;
  std::unique_ptr<fem::ElementLocator<fem::P1>> locator_;
  SparseMatrix K_;
  Eigen::Vector2d centre_;
};

/// The P1 FEM baseline (see BasicLVFemModel).
using LVFemModel = BasicLVFemModel<>;

/// Wall time per phase, seconds (image synthesis is the caller's).
struct LVTimes {
  double model = 0;       ///< nodes, K, M, modes, discretisation
  double detection = 0;   ///< tag tracking over all frames
  double estimation = 0;  ///< measurements, filter, smoother / static solves
  double total = 0;       ///< the whole call
};

/// What track_lv returns: the motion per frame and what it was estimated from.
struct LVTrackingResult {
  std::vector<Eigen::VectorXd> displacement;           ///< nodal parameters of u(X, frame) w.r.t. ED, per frame
  std::vector<std::vector<vision::TagCrossing>> crossings;  ///< detections per frame (ids of frame 0)
  std::vector<Eigen::Vector2d> reference;              ///< ED position X_i of crossing id i
  std::vector<vision::WallContours> walls;             ///< the contours each frame was tracked with
  int frames_without_crossings = 0;                    ///< frames in which no crossing was found
  Index phase_points = 0;                              ///< material points of the dense phase measurements
  std::vector<Index> phase_rows;                       ///< phase measurements used per frame (last pass)
  Index modes = 0;                                     ///< modes of the reduced model (0 for static)
  LVTimes times;                                       ///< wall time per phase
};

namespace detail {

inline double lv_seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

inline void check_tracking_options(const LVTrackingOptions& o) {
  EFG_REQUIRE(std::isfinite(o.measurement_sigma_px) && o.measurement_sigma_px > 0, "track_lv: measurement_sigma_px = ",
              o.measurement_sigma_px, "; expected a finite positive length");
  EFG_REQUIRE(std::isfinite(o.min_confidence) && o.min_confidence > 0 && o.min_confidence <= 1,
              "track_lv: min_confidence = ", o.min_confidence, "; expected 0 < min_confidence <= 1");
  EFG_REQUIRE(std::isfinite(o.force_noise) && o.force_noise > 0, "track_lv: force_noise = ", o.force_noise,
              "; expected a finite positive spectral density");
  EFG_REQUIRE(o.passes >= 1 && o.passes <= 10, "track_lv: passes = ", o.passes, "; expected 1..10");
  EFG_REQUIRE(std::isfinite(o.initial_velocity_sigma) && o.initial_velocity_sigma > 0,
              "track_lv: initial_velocity_sigma = ", o.initial_velocity_sigma, "; expected a finite positive value");
  EFG_REQUIRE(std::isfinite(o.radial_field_endo_fraction) && o.radial_field_endo_fraction > 0.3 &&
                  o.radial_field_endo_fraction <= 1,
              "track_lv: radial_field_endo_fraction = ", o.radial_field_endo_fraction,
              "; expected 0.3 < fraction <= 1 (1: the small-contraction field R_endo / R)");
  EFG_REQUIRE(o.h_infinity_gamma > 0, "track_lv: h_infinity_gamma = ", o.h_infinity_gamma,
              "; expected a positive bound (inf: the Kalman filter)");
}

/// Nodal loads (columns) of unit pressure and unit tangential traction on the ED endocardium and
/// on the epicardium, radial and tangential about the endocardium's vertex mean, each applied at the segments'
/// midpoints a quarter pixel inside the wall (where every model covers): the shapes of the
/// cavity pressure and twist whose static responses track_lv adds to the modes.
template <class Model>
Eigen::MatrixXd wall_loads(const Model& model, const vision::WallContours& wall) {
  const Eigen::Vector2d centre = vertex_mean(wall.endocardium);
  Eigen::MatrixXd loads(model.unknowns(), 4);
  int column = 0;
  for (const auto& [contour, inward] : {std::pair{&wall.endocardium, 1.0}, std::pair{&wall.epicardium, -1.0}}) {
    const std::size_t count = contour->size();
    std::vector<Eigen::Vector2d> points(count);
    Eigen::VectorXd normal(static_cast<Index>(2 * count)), tangential(static_cast<Index>(2 * count));
    for (std::size_t i = 0; i < count; ++i) {
      const Eigen::Vector2d a = (*contour)[i], b = (*contour)[(i + 1) % count], mid = 0.5 * (a + b);
      const Eigen::Vector2d radial = (mid - centre).normalized();
      const double length = (b - a).norm();
      points[i] = mid + 0.25 * inward * radial;
      normal.segment<2>(static_cast<Index>(2 * i)) = length * radial;
      tangential.segment<2>(static_cast<Index>(2 * i)) = length * Eigen::Vector2d(-radial.y(), radial.x());
    }
    const SparseMatrix D = model.displacement_rows(points);
    loads.col(column++) = D.transpose() * normal;
    loads.col(column++) = D.transpose() * tangential;
  }
  return loads;
}

/// The points of the grid of pitch `step` (multiples of step in x and y) inside the wall and at
/// least `inset` from both contours: the dense phases' material points and the samples of the
/// wall fields' fit.
inline std::vector<Eigen::Vector2d> wall_grid(const vision::WallContours& wall, double step, double inset) {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const auto& q : wall.epicardium) {
    x0 = std::min(x0, q.x()), x1 = std::max(x1, q.x());
    y0 = std::min(y0, q.y()), y1 = std::max(y1, q.y());
  }
  std::vector<Eigen::Vector2d> points;
  for (double y = step * std::ceil(y0 / step); y <= y1; y += step)
    for (double x = step * std::ceil(x0 / step); x <= x1; x += step) {
      const Eigen::Vector2d X(x, y);
      if (!vision::detail::inside_polygon(X, wall.epicardium) || vision::detail::inside_polygon(X, wall.endocardium))
        continue;
      if (inset > 0 && (vision::distance_to_contour(X, wall.endocardium) < inset ||
                        vision::distance_to_contour(X, wall.epicardium) < inset))
        continue;
      points.push_back(X);
    }
  return points;
}

/// LVRitzVectors::wall_kinematics: the two fields, radial and tangential about the
/// endocardium's vertex mean with R_endo its mean radius, as nodal parameters. An MLS model does
/// not interpolate, so nodal values alone would represent a field only approximately (measured:
/// the best fit of the phantom's end-systolic motion then leaves 2.0 pp of E_rr instead of
/// 0.98 pp): the parameters are the least-squares fit of the field at sample points every
/// 0.5 px in the ED wall, D^T D U = D^T f, with a small pull (1e-6 of D^T D's largest diagonal)
/// toward the nodal values for the nodes no sample sees. For a P1 model the two agree.
/// `endo_fraction` is LVTrackingOptions::radial_field_endo_fraction (the radial field's shape).
template <class Model>
Eigen::MatrixXd wall_kinematics(const Model& model, const vision::WallContours& ed_wall, double endo_fraction) {
  const Eigen::Vector2d centre = vertex_mean(ed_wall.endocardium);
  double r_endo = 0;
  for (const auto& p : ed_wall.endocardium) r_endo += (p - centre).norm();
  r_endo /= static_cast<double>(ed_wall.endocardium.size());
  // The radial field's shape: (R - sqrt(R^2 - c)) 2 R_endo / c, which tends to R_endo / R as
  // c -> 0 (f = 1); the wall lies outside sqrt(c).
  const double c = (1 - endo_fraction * endo_fraction) * r_endo * r_endo;
  // The two fields at x: columns radial and tangential, R_endo / R times the unit vectors.
  const auto fields_at = [&](const Eigen::Vector2d& x, const char* what, Index which) {
    const Eigen::Vector2d d = x - centre;
    const double R = d.norm();
    EFG_REQUIRE(R > 0, "track_lv: ", what, " ", which, " is the wall's centre; expected the wall around it");
    const Eigen::Vector2d radial = d / R, tangential(-radial.y(), radial.x());
    Eigen::Matrix2d f;
    const double shape = c > 0 ? (R - std::sqrt(std::max(0.0, R * R - c))) * 2 * r_endo / c : r_endo / R;
    f.col(0) = shape * radial;
    f.col(1) = (r_endo / R) * tangential;
    return f;
  };
  const Eigen::Matrix2Xd& X = model.nodes();
  Eigen::MatrixXd nodal(model.unknowns(), 2);
  for (Index i = 0; i < X.cols(); ++i) nodal.middleRows<2>(2 * i) = fields_at(X.col(i), "node", i);

  const std::vector<Eigen::Vector2d> samples = wall_grid(ed_wall, 0.5, 0.0);
  if (samples.empty()) return nodal;
  const SparseMatrix D = model.displacement_rows(samples);
  Eigen::MatrixXd f(D.rows(), 2);
  for (std::size_t q = 0; q < samples.size(); ++q)
    f.middleRows<2>(static_cast<Index>(2 * q)) = fields_at(samples[q], "sample point", static_cast<Index>(q));
  SparseMatrix normal = SparseMatrix(D.transpose() * D);
  const double pull = 1e-6 * normal.diagonal().maxCoeff();
  SparseMatrix identity(normal.rows(), normal.cols());
  identity.setIdentity();
  normal += pull * identity;
  SparseSPDSolver solver;
  solver.compute(normal);
  EFG_REQUIRE(solver.info() == Eigen::Success, "track_lv: the wall kinematics' least-squares fit failed (",
              solver.report().message, ")");
  Eigen::MatrixXd fitted(model.unknowns(), 2);
  for (Index j = 0; j < 2; ++j)
    fitted.col(j) = solver.solve(Eigen::VectorXd(D.transpose() * f.col(j) + pull * nodal.col(j)));
  return fitted;
}

inline void check_phase_options(const LVPhaseOptions& o) {
  EFG_REQUIRE(std::isfinite(o.stride_px) && o.stride_px >= 0.25 && o.stride_px <= 50, "track_lv: phase.stride_px = ",
              o.stride_px, "; expected 0.25..50 px");
  EFG_REQUIRE(std::isfinite(o.inset_px) && o.inset_px >= 0, "track_lv: phase.inset_px = ", o.inset_px,
              "; expected a finite length >= 0");
  EFG_REQUIRE(std::isfinite(o.sigma_px) && o.sigma_px > 0, "track_lv: phase.sigma_px = ", o.sigma_px,
              "; expected a finite positive length");
  EFG_REQUIRE(o.max_residual_rad > 0 && o.max_residual_rad <= efg::pi, "track_lv: phase.max_residual_rad = ",
              o.max_residual_rad, "; expected 0 < max_residual_rad <= pi");
  EFG_REQUIRE(std::isfinite(o.window_periods) && o.window_periods >= 0.2 && o.window_periods <= 2,
              "track_lv: phase.window_periods = ", o.window_periods, "; expected 0.2..2 (as the detector's)");
}

/// One frame's dense phase measurements (LVPhaseOptions): for each accepted point p and tag set,
/// normal . u(X_p) = y with the given variance, `normal` the tag's unit normal in that frame.
struct PhaseRows {
  std::vector<Index> point;
  std::vector<Eigen::Vector2d> normal;
  std::vector<double> y, variance;
};

/// The material points of the dense phase measurements and their fixed model rows: u(X_p) and,
/// by central differences (h = 1/4 px, so the model needs no gradient rows of its own), grad u.
template <class Model>
class PhasePoints {
public:
  PhasePoints(const Model& model, const vision::WallContours& ed_wall, const LVPhaseOptions& options)
      : options_(options), points_(wall_grid(ed_wall, options.stride_px, options.inset_px)) {
    rows_ = model.displacement_rows(points_);
    constexpr double step = 0.25;
    for (int axis = 0; axis < 2; ++axis) {
      std::vector<Eigen::Vector2d> plus = points_, minus = points_;
      for (std::size_t p = 0; p < points_.size(); ++p) {
        plus[p][axis] += step;
        minus[p][axis] -= step;
      }
      gradient_rows_[static_cast<std::size_t>(axis)] =
          (model.displacement_rows(plus) - model.displacement_rows(minus)) / (2 * step);
    }
  }

  /// @return the material points, px.
  const std::vector<Eigen::Vector2d>& points() const { return points_; }
  /// @return u(X_p) = rows() U: two rows per point.
  const SparseMatrix& rows() const { return rows_; }

  /// The phase of each point in `field` near X + u_lin(X), fitted with the waves the estimate's
  /// deformation gives (F^-T k_j), against its reference phase, linearised about u_lin.
  PhaseRows measure(const vision::HarmonicPhase& field, const vision::TagTracker& tracker,
                    const Eigen::VectorXd& U_lin, double min_confidence) const {
    const Eigen::VectorXd u = rows_ * U_lin, du_dx = gradient_rows_[0] * U_lin, du_dy = gradient_rows_[1] * U_lin;
    const vision::HarmonicPhase::Waves& k = tracker.reference_waves();
    const std::size_t count = points_.size();
    std::vector<Eigen::Vector2d> position(count);
    std::vector<Eigen::Matrix2d> F(count);  // F(i, j) = d x_i / d X_j
    for (std::size_t p = 0; p < count; ++p) {
      const Index r = static_cast<Index>(2 * p);
      position[p] = points_[p] + u.segment<2>(r);
      F[p] = Eigen::Matrix2d::Identity();
      F[p].col(0) += du_dx.segment<2>(r);
      F[p].col(1) += du_dy.segment<2>(r);
    }
    vision::CarrierPhases carriers;  // GCC 12 fails (internal error) on this as a conditional expression
    if (options_.follow_motion) carriers = carriers_of(field.rows(), field.cols(), position, F, tracker);
    PhaseRows out;
    for (std::size_t p = 0; p < count; ++p) {
      if (!(F[p].determinant() > 0.25)) continue;  // an estimate folding the wall here: no reliable waves
      const Eigen::Matrix2d F_inv_T = F[p].inverse().transpose();
      const vision::HarmonicPhase::Waves waves{F_inv_T * k[0], F_inv_T * k[1]};
      const std::array<double, 2> target = tracker.reference_phase(points_[p]);
      const vision::HarmonicPhase::Sample sample =
          options_.follow_motion ? field.at(position[p], carriers, target) : field.at(position[p], waves);
      if (!sample.valid) continue;
      for (std::size_t j = 0; j < 2; ++j) {
        const double residual = vision::detail::wrap_phase(target[j] - sample.phase[j]);
        if (std::abs(residual) > options_.max_residual_rad) continue;
        const double g = waves[j].norm();
        const Eigen::Vector2d normal = waves[j] / g;
        out.point.push_back(static_cast<Index>(p));
        out.normal.push_back(normal);
        out.y.push_back(normal.dot(position[p] - points_[p]) + residual / g);
        out.variance.push_back(options_.sigma_px * options_.sigma_px / std::max(sample.confidence, min_confidence));
      }
    }
    return out;
  }

private:
  // The reference phases of each pixel's estimated material point: from the nearest point's
  // position x_p (within 1.5 px or the stride), X = X_p + F_p^-1 (pixel - x_p), first order in
  // a distance under a pixel. Pixels with no point near stay unknown (outside the fits).
  vision::CarrierPhases carriers_of(Index rows, Index cols, const std::vector<Eigen::Vector2d>& position,
                                    const std::vector<Eigen::Matrix2d>& F, const vision::TagTracker& tracker) const {
    vision::CarrierPhases carriers = vision::CarrierPhases::unknown(rows, cols);
    std::vector<std::vector<std::size_t>> bucket(static_cast<std::size_t>(rows * cols));
    const auto cell = [&](double v, Index size) { return std::clamp<Index>(static_cast<Index>(std::floor(v)), 0, size - 1); };
    for (std::size_t p = 0; p < position.size(); ++p) {
      if (!position[p].allFinite()) continue;
      bucket[static_cast<std::size_t>(cell(position[p].x(), cols) * rows + cell(position[p].y(), rows))].push_back(p);
    }
    const double reach = std::max(1.5, options_.stride_px);
    const auto span = static_cast<Index>(std::ceil(reach));
    for (Index c = 0; c < cols; ++c)
      for (Index r = 0; r < rows; ++r) {
        const Eigen::Vector2d pixel(static_cast<double>(c), static_cast<double>(r));
        double best = reach * reach;
        std::size_t nearest = position.size();
        for (Index bc = std::max<Index>(0, c - span); bc <= std::min(cols - 1, c + span); ++bc)
          for (Index br = std::max<Index>(0, r - span); br <= std::min(rows - 1, r + span); ++br)
            for (const std::size_t p : bucket[static_cast<std::size_t>(bc * rows + br)]) {
              const double d = (position[p] - pixel).squaredNorm();
              if (d < best) best = d, nearest = p;
            }
        if (nearest == position.size() || !(F[nearest].determinant() > 0.25)) continue;
        const Eigen::Vector2d X = points_[nearest] + F[nearest].inverse() * (pixel - position[nearest]);
        carriers.set(r, c, tracker.reference_phase(X));
      }
    return carriers;
  }

  LVPhaseOptions options_;
  std::vector<Eigen::Vector2d> points_;
  SparseMatrix rows_;
  std::array<SparseMatrix, 2> gradient_rows_;
};

/// z with the phase rows appended: row = normal^T (the point's two rows of `point_rows`). (A
/// template only to defer its dense kernels to the translation units that call it.)
template <class PointRows>
void append_phase_rows(Measurement& z, const PhaseRows& rows, const PointRows& point_rows) {
  const Index old = z.rows(), added = static_cast<Index>(rows.y.size());
  if (added == 0) return;
  const Index cols = point_rows.cols();
  Eigen::MatrixXd D(old + added, cols);
  if (old > 0) D.topRows(old) = z.D;
  z.y.conservativeResize(old + added);
  z.variance.conservativeResize(old + added);
  for (Index i = 0; i < added; ++i) {
    const auto a = static_cast<std::size_t>(i);
    const Index p = rows.point[a];
    D.row(old + i) = rows.normal[a].x() * point_rows.row(2 * p) + rows.normal[a].y() * point_rows.row(2 * p + 1);
    z.y[old + i] = rows.y[a];
    z.variance[old + i] = rows.variance[a];
  }
  z.D = std::move(D);
}

inline vision::Contour moved(const vision::Contour& c, const std::vector<Eigen::Vector2d>& u) {
  vision::Contour out(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) out[i] = c[i] + u[i];
  return out;
}

}  // namespace detail

/// The displacement measurements of one frame's crossings: d = x - X_i at the ED points.
/// @param model see the Model requirements in the file comment (displacement_rows).
/// @param found the frame's crossings, with the ids of frame 0.
/// @param reference ED position of each id (LVTrackingResult::reference).
/// @param options measurement_sigma_px and min_confidence set the variances.
/// @return y, diagonal R (sigma^2 / confidence) and D; no rows when nothing was found.
/// @throws efg::Error for an id outside reference.
template <class Model>
Measurement lv_measurement(const Model& model, const std::vector<vision::TagCrossing>& found,
                           const std::vector<Eigen::Vector2d>& reference, const LVTrackingOptions& options) {
  std::vector<Eigen::Vector2d> points;
  Measurement z;
  z.y.resize(static_cast<Index>(2 * found.size()));
  z.variance.resize(z.y.size());
  for (std::size_t i = 0; i < found.size(); ++i) {
    const auto& c = found[i];
    EFG_REQUIRE(c.id >= 0 && static_cast<std::size_t>(c.id) < reference.size(), "lv_measurement: crossing id ", c.id,
                "; expected 0..", reference.size(), " - 1 (the ids of frame 0)");
    const Eigen::Vector2d X = reference[static_cast<std::size_t>(c.id)];
    points.push_back(X);
    const Eigen::Index r = static_cast<Index>(2 * i);
    z.y.segment<2>(r) = c.position - X;
    const double sigma = options.measurement_sigma_px;
    z.variance.segment<2>(r).setConstant(sigma * sigma / std::max(c.confidence, options.min_confidence));
  }
  z.D = Eigen::MatrixXd(model.displacement_rows(points));
  return z;
}

/// Motion of the wall over `frames` (frame 0 = ED, whose contours are `ed_wall`) with `model`
/// (LVModel, LVFemModel: see the Model requirements in the file comment), built from the same
/// ED wall; one model serves several runs.
/// @param model the model of `ed_wall` (its matrices are assembled on first use).
/// @param frames the images, ED first; at least 2.
/// @param ed_wall the end-diastolic wall (the tracker's window in frame 0).
/// @param grid the tag pattern laid at frame 0.
/// @param options estimator, noise model and detector (checked: efg::Error when invalid).
/// @return the nodal parameters per frame, the crossings and walls used, and timings.
template <class Model>
LVTrackingResult track_lv(Model& model, const std::vector<Eigen::ArrayXXd>& frames,
                          const vision::WallContours& ed_wall, const vision::TagGrid& grid,
                          const LVTrackingOptions& options = {}) {
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  detail::check_tracking_options(options);
  detail::check_phase_options(options.phase);
  EFG_REQUIRE(frames.size() >= 2, "track_lv: ", frames.size(), " frames; expected at least 2 (ED and one more)");
  LVTrackingResult result;
  const Index n = model.unknowns();

  // The reduced modal model; the static estimator needs K alone (no mass matrix, no modes).
  auto t0 = clock::now();
  std::unique_ptr<ModalStateSpace> dynamics;
  if (options.estimator != LVEstimator::static_penalty) {
    const SecondOrderSystem system = model.system();
    const Index count = std::min(options.model.modes, n);
    Modes modes = options.modes_of && count < n ? options.modes_of(system, count) : dense_modes(system, count);
    EFG_REQUIRE(modes.count() == count && modes.unknowns() == n, "track_lv: modes_of gave ", modes.count(),
                " modes of ", modes.unknowns(), " unknowns; expected ", count, " of ", n);
    if (count < n && options.ritz == LVRitzVectors::wall_kinematics)
      modes = with_ritz_vectors(system, modes,
                                detail::wall_kinematics(model, ed_wall, options.radial_field_endo_fraction));
    else if (count < n && options.ritz == LVRitzVectors::wall_loads)
      modes = with_static_corrections(system, modes, detail::wall_loads(model, ed_wall));
    dynamics = std::make_unique<ModalStateSpace>(std::move(modes), system.damping, 1.0);
    const Index m = dynamics->mode_count();
    dynamics->set_modal_force_noise(options.force_noise * Eigen::MatrixXd::Identity(m, m));
    result.modes = m;
  }
  Eigen::MatrixXd h_infinity_penalty;  // theta L^T L, L = [I 0]: the modal displacements
  if (options.estimator == LVEstimator::h_infinity) {
    HInfinityOptions bound;
    bound.gamma = options.h_infinity_gamma;
    bound.L = Eigen::MatrixXd::Identity(result.modes, 2 * result.modes);
    h_infinity_penalty = std::isinf(bound.gamma) ? Eigen::MatrixXd::Zero(2 * result.modes, 2 * result.modes)
                                                 : bound.penalty(2 * result.modes);
  }

  // The dense phase points and their rows are fixed (Lagrangian): built once.
  std::unique_ptr<detail::PhasePoints<Model>> phase;
  Eigen::MatrixXd phase_point_rows;  // two rows per point, modal (dynamics) or nodal (static)
  if (options.phase.enabled) {
    phase = std::make_unique<detail::PhasePoints<Model>>(model, ed_wall, options.phase);
    result.phase_points = static_cast<Index>(phase->points().size());
    const Eigen::MatrixXd nodal(phase->rows());
    phase_point_rows = dynamics ? dynamics->measurement_of_displacement(nodal) : nodal;
  }
  result.times.model = detail::lv_seconds_since(t0);

  vision::TagTracker tracker(grid, options.detector);
  GaussianEstimate state, filtered;
  FilterHistory history;
  Eigen::VectorXd U_previous = Eigen::VectorXd::Zero(n);
  SparseSPDSolver solver;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    // This frame's wall: ED moved by the best displacement known before its crossings.
    Eigen::VectorXd U_guess = U_previous;
    if (dynamics) {
      if (k == 0) {
        const Index m = dynamics->mode_count();
        state.mean = Eigen::VectorXd::Zero(2 * m);
        state.covariance = Eigen::MatrixXd::Zero(2 * m, 2 * m);
        state.covariance.diagonal().head(m).setConstant(1e-6);
        state.covariance.diagonal().tail(m).setConstant(options.initial_velocity_sigma * options.initial_velocity_sigma);
      } else {
        state = kalman_predict(*dynamics, history.filtered.back());
      }
      U_guess = dynamics->displacement(state.mean);
    }
    // Tag-boundary crossings are located on the given contours and the phase fit is windowed by
    // them, so a wall off by a pixel moves the measurements by as much: the frame is tracked
    // again with the wall of its own estimate (`passes` times), from the same tracker state.
    vision::WallContours wall;
    std::vector<vision::TagCrossing> found;
    Index last_phase_rows = 0;
    const vision::TagTracker before = tracker;
    const int passes = k == 0 ? 1 : options.passes;
    for (int pass = 0; pass < passes; ++pass) {
      t0 = clock::now();
      wall = ed_wall;
      if (k > 0) {
        for (auto* contour : {&wall.endocardium, &wall.epicardium}) {
          std::vector<Eigen::Vector2d> u;
          for (const auto& X : *contour) u.push_back(model.displacement(U_guess, X));
          *contour = detail::moved(*contour, u);
        }
        tracker = before;
      }
      found = k == 0 ? tracker.start(frames[k], wall) : tracker.track(frames[k], wall);
      if (k == 0) {
        result.reference.resize(found.size());
        for (const auto& c : found) result.reference[static_cast<std::size_t>(c.id)] = c.position;
      }
      result.times.detection += detail::lv_seconds_since(t0);

      // From the second pass on, the dense phases, linearised at the last pass's estimate.
      detail::PhaseRows phase_rows;
      if (phase && k > 0 && pass > 0) {
        t0 = clock::now();
        vision::TagDetectorOptions fit = options.detector;
        fit.window_periods = options.phase.window_periods;
        const vision::HarmonicPhase field(frames[k], wall, grid, fit);
        phase_rows = phase->measure(field, tracker, U_guess, options.min_confidence);
        last_phase_rows = static_cast<Index>(phase_rows.y.size());
        result.times.detection += detail::lv_seconds_since(t0);
      }

      t0 = clock::now();
      Measurement z = lv_measurement(model, found, result.reference, options);
      if (dynamics) {
        Measurement modal = z;
        modal.D = dynamics->measurement_of_displacement(z.D);
        detail::append_phase_rows(modal, phase_rows, phase_point_rows);
        try {
          filtered = options.estimator == LVEstimator::h_infinity
                         ? h_infinity_update(state, modal, h_infinity_penalty, options.h_infinity_gamma,
                                             static_cast<Index>(k))
                         : kalman_update(state, modal);
        } catch (const Error& e) {
          throw Error(efg::detail::concat("efg: track_lv: frame ", k, ": ", e.what()));
        }
        U_guess = dynamics->displacement(filtered.mean);
      } else {
        detail::append_phase_rows(z, phase_rows, phase_point_rows);
        if (z.rows() > 0) {
          // (K + D^T W D) U = D^T W d: the crossings (and phases) as point penalty constraints.
          const SparseMatrix D = z.D.sparseView();
          const SparseMatrix W = SparseMatrix(z.variance.cwiseInverse().asDiagonal());
          const SparseMatrix A = model.stiffness() + SparseMatrix(D.transpose() * W * D);
          solver.compute(A);
          EFG_REQUIRE(solver.info() == Eigen::Success, "track_lv: frame ", k, ": K + K^b is singular with ",
                      found.size(), " crossings (", solver.report().message,
                      "); expected crossings that fix the rigid motion");
          U_guess = solver.solve(Eigen::VectorXd(D.transpose() * (W * z.y)));
        }
      }
      result.times.estimation += detail::lv_seconds_since(t0);
    }
    if (found.empty()) ++result.frames_without_crossings;
    result.phase_rows.push_back(last_phase_rows);
    if (dynamics) {
      history.predicted.push_back(state);
      history.filtered.push_back(filtered);
    }
    U_previous = U_guess;
    result.displacement.push_back(U_previous);
    result.crossings.push_back(std::move(found));
    result.walls.push_back(std::move(wall));
  }
  if (options.estimator == LVEstimator::smoother) {
    t0 = clock::now();
    const std::vector<GaussianEstimate> smoothed = rts_smooth(*dynamics, history);
    for (std::size_t k = 0; k < frames.size(); ++k) result.displacement[k] = dynamics->displacement(smoothed[k].mean);
    result.times.estimation += detail::lv_seconds_since(t0);
  }
  result.times.total = detail::lv_seconds_since(t_start);
  return result;
}

/// The raw crossings without a model: per frame, the Gaussian-weighted mean (width h px) of the
/// measured crossing displacements around X — the baseline the model has to beat.
/// @param found one frame's crossings, with the ids of frame 0.
/// @param reference ED position of each id.
/// @param X material point, px.
/// @param h the Gaussian's width, px, > 0.
/// @return the displacement estimate at X, px; zero when no crossing was found.
inline Eigen::Vector2d interpolate_crossings(const std::vector<vision::TagCrossing>& found,
                                             const std::vector<Eigen::Vector2d>& reference, const Eigen::Vector2d& X,
                                             double h) {
  EFG_REQUIRE(std::isfinite(h) && h > 0, "interpolate_crossings: h = ", h, "; expected a positive width");
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double weights = 0;
  for (const auto& c : found) {
    const Eigen::Vector2d& Xi = reference.at(static_cast<std::size_t>(c.id));
    const double w = std::exp(-0.5 * (X - Xi).squaredNorm() / (h * h));
    sum += w * (c.position - Xi);
    weights += w;
  }
  return weights > 0 ? Eigen::Vector2d(sum / weights) : Eigen::Vector2d::Zero();
}

/// Errors of an estimate against ground truth, averaged over material points.
struct LVErrors {
  double epe_px = 0;              ///< mean end-point error of the displacement
  double radial_pp = 0;           ///< mean |E_rr - exact| in percentage points
  double circumferential_pp = 0;  ///< mean |E_cc - exact|
  double raw_epe_px = 0;          ///< the same end-point error of interpolate_crossings (no model)
  long points = 0;                ///< material points averaged over
};

/// What lv_errors returns.
struct LVErrorReport {
  std::vector<LVErrors> frames;  ///< one per frame; frame 0, the reference, is zero
  LVErrors mean;                 ///< over frames 1..N-1
};

/// The errors of `result` against the phantom's exact motion and strain at the ED material
/// points `wall` (e.g. the pixel centres of the true ED wall that the model covers): one entry
/// per frame (frame 0, the reference, is zero) and the mean over frames 1..N-1. The crossing
/// baseline interpolates with a width of one tag period.
/// @param phantom the phantom the frames came from (its exact motion is the truth).
/// @param model the model track_lv ran with.
/// @param result track_lv's result, one displacement per phantom frame.
/// @param wall material points, not empty, each covered by the model.
/// @return per-frame and mean errors.
template <class Model>
LVErrorReport lv_errors(const vision::TaggedMriPhantom& phantom, const Model& model, const LVTrackingResult& result,
                        const std::vector<Eigen::Vector2d>& wall) {
  EFG_REQUIRE(result.displacement.size() == static_cast<std::size_t>(phantom.frames()), "lv_errors: ",
              result.displacement.size(), " estimated frames; expected the phantom's ", phantom.frames());
  EFG_REQUIRE(!wall.empty(), "lv_errors: no material points; expected the points to evaluate at");
  const auto divide_sums = [](LVErrors& e) {
    const double n = static_cast<double>(e.points);
    e.epe_px /= n;
    e.raw_epe_px /= n;
    e.radial_pp /= n;
    e.circumferential_pp /= n;
  };
  LVErrorReport report;
  report.frames.resize(result.displacement.size());
  const double h = phantom.tag_grid().period_px;
  for (std::size_t k = 1; k < result.displacement.size(); ++k) {
    LVErrors& f = report.frames[k];
    for (const Eigen::Vector2d& X : wall) {
      const Eigen::Vector2d truth = phantom.displacement(X, static_cast<int>(k));
      f.epe_px += (model.displacement(result.displacement[k], X) - truth).norm();
      f.raw_epe_px += (interpolate_crossings(result.crossings[k], result.reference, X, h) - truth).norm();
      const vision::PolarStrain estimate = model.polar_strain(result.displacement[k], X);
      const vision::PolarStrain exact = phantom.strain(X, static_cast<int>(k));
      f.radial_pp += 100 * std::abs(estimate.radial - exact.radial);
      f.circumferential_pp += 100 * std::abs(estimate.circumferential - exact.circumferential);
      ++f.points;
    }
    report.mean.epe_px += f.epe_px;
    report.mean.raw_epe_px += f.raw_epe_px;
    report.mean.radial_pp += f.radial_pp;
    report.mean.circumferential_pp += f.circumferential_pp;
    report.mean.points += f.points;
    divide_sums(f);
  }
  divide_sums(report.mean);
  return report;
}

}  // namespace efg::apps
