// bench/dynamics: error against run time of the state-space estimation of eqs. 30-34 on an EFG
// cantilever (plate [0, 4] x [0, 1], clamped by penalty at x = 0, plane stress, E = density = 1,
// Rayleigh damping), driven by an end traction of known shape and unknown amplitude.
//
// Truth: the full model's exact discretisation (all modes, dense eigen-decomposition) under the
// amplitude a_k = sin(2 pi k / 16), 16 frames over two periods of the first mode. Measurements:
// both displacement components at 50 random nodes, noise 1 % of the largest displacement. The
// filters do not know a_k: it is white force noise on the traction's shape (Q from Van Loan /
// the modal quadrature). Error: RMS over all unknowns and frames of the estimated displacement,
// relative to the largest displacement.
//
// Paths: dense (state_space.hpp), modal with all modes (modal.hpp, dense eigen), reduced with
// the m lowest modes (sparse_modes.hpp, Spectra); estimators: Kalman (filtered), RTS (smoothed),
// H-infinity. Times are wall seconds of one thread for modes + discretisation + noise + 16
// frames (+ the smoother), the truth excluded. Output: <out>/dynamics.csv and dynamics.png
// (error against time at the largest cloud) and dynamics_scaling.png (time against states).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench_common.hpp"

#include "efg/dynamics/modal.hpp"
#include "efg/dynamics/second_order.hpp"
#include "efg/dynamics/sparse_modes.hpp"
#include "efg/dynamics/state_space.hpp"
#include "efg/efg.hpp"
#include "efg/estimation/h_infinity.hpp"
#include "efg/estimation/kalman.hpp"
#include "efg/estimation/smoother.hpp"
#include "efg/geometry/domain.hpp"
#include "efg/problem/elasticity.hpp"

namespace {

using efg::Index;
using efg::bench::load_average;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct Model {
  efg::SecondOrderSystem system;
  VectorXd traction_shape;  // nodal forces of a unit downward traction on x = 4
  Index nodes = 0;
};

const efg::RayleighDamping damping{0.005, 0.002};

// The EFG cantilever stated through the problem layer; its model gives M and K (one pass), the
// clamp's penalty terms and the traction's nodal forces.
Model build_model(double spacing) {
  efg::ElasticityProblem p(efg::Domain2D::rectangle({0, 0}, {4, 1}), efg::Elasticity2D{efg::PlaneStress{1.0, 0.3}, 1.0});
  p.spacing = spacing;  // grid nodes, one 4 x 4 Gauss cell per spacing
  p.displacements.push_back({efg::boundary_tag::left, efg::zero_displacement()});
  p.penalty = efg::Penalty::relative(1e3);
  p.tractions.push_back(
      {efg::boundary_tag::right, [](const Eigen::Vector2d&, const Eigen::Vector2d&) { return Eigen::Vector2d(0, -1e-3); }});
  efg::ElasticityModel<efg::LinearBasis<2>> model(std::move(p));
  const efg::SparseMatrix& M = model.mass();  // before stiffness(): K comes from the same pass
  Model m;
  m.traction_shape = model.load();
  m.system = efg::make_second_order_system(M, model.stiffness(), model.essential_terms().K, damping);
  m.nodes = model.nodes().cols();
  return m;
}

// The truth and the measurements of one model.
struct Scene {
  double dt = 0;
  std::vector<VectorXd> forces;      // f_k, held over step k
  std::vector<VectorXd> truth;       // U_k
  MatrixXd D_U;                      // measured unknowns
  std::vector<VectorXd> measured;    // y_k
  double noise = 0, scale = 0;       // measurement sigma, max |U|
  double force_density = 0;          // white-noise density of the amplitude
  double reference_seconds = 0;
};

constexpr int frames = 16;

Scene make_scene(const Model& model, unsigned seed) {
  Scene s;
  const auto t0 = Clock::now();
  const efg::Modes all = efg::dense_modes(model.system);
  const double omega_1 = std::sqrt(all.omega_squared[0]);
  s.dt = 2 * (2 * M_PI / omega_1) / frames;
  const efg::ModalStateSpace exact(all, damping, s.dt);
  s.reference_seconds = seconds_since(t0);
  VectorXd x = VectorXd::Zero(exact.state_size());
  for (int k = 0; k < frames; ++k) {
    s.truth.push_back(exact.displacement(x));
    s.forces.push_back(std::sin(2 * M_PI * k / frames) * model.traction_shape);
    x = exact.propagate(x, s.forces.back());
  }
  for (const VectorXd& U : s.truth) s.scale = std::max(s.scale, U.cwiseAbs().maxCoeff());
  s.noise = 0.01 * s.scale;
  s.force_density = 0.5 * s.dt;  // E[a^2] = 1/2 held over dt
  std::mt19937 rng(seed);
  std::vector<Index> chosen(static_cast<std::size_t>(model.nodes));
  for (Index i = 0; i < model.nodes; ++i) chosen[static_cast<std::size_t>(i)] = i;
  std::shuffle(chosen.begin(), chosen.end(), rng);
  const Index p = std::min<Index>(50, model.nodes);
  s.D_U = MatrixXd::Zero(2 * p, model.system.size());
  for (Index j = 0; j < p; ++j) {
    s.D_U(2 * j, 2 * chosen[static_cast<std::size_t>(j)]) = 1;
    s.D_U(2 * j + 1, 2 * chosen[static_cast<std::size_t>(j)] + 1) = 1;
  }
  std::normal_distribution<double> e(0, s.noise);
  for (const VectorXd& U : s.truth) {
    VectorXd y = s.D_U * U;
    for (Index i = 0; i < y.size(); ++i) y[i] += e(rng);
    s.measured.push_back(y);
  }
  return s;
}

double rms_error(const Scene& s, const std::vector<VectorXd>& estimate) {
  double sum = 0;
  Index count = 0;
  for (std::size_t k = 0; k < s.truth.size(); ++k) {
    sum += (estimate[k] - s.truth[k]).squaredNorm();
    count += s.truth[k].size();
  }
  return std::sqrt(sum / static_cast<double>(count)) / s.scale;
}

struct Row {
  std::string path, estimator;
  Index nodes = 0, model_states = 0, states = 0, modes = 0;  // model_states: 2 x unknowns
  double seconds = 0, error = 0;
};

std::vector<efg::Measurement> measurements(const Scene& s, const MatrixXd& D) {
  std::vector<efg::Measurement> out;
  for (const VectorXd& y : s.measured) out.push_back({D, y, VectorXd::Constant(y.size(), s.noise * s.noise), {}});
  return out;
}

// Kalman, RTS and H-infinity through `model`; `setup` seconds are added to each; `to_U` maps a
// state to displacements.
template <class StateModel>
void estimate(const std::string& path, const Model& m, const Scene& s, const StateModel& model, const MatrixXd& D,
              double setup, Index modes, const std::function<VectorXd(const VectorXd&)>& to_U, double gamma,
              std::vector<Row>& rows) {
  const std::vector<efg::Measurement> z = measurements(s, D);
  const efg::GaussianEstimate prior{VectorXd::Zero(model.state_size()),
                                    1e-6 * s.scale * s.scale * MatrixXd::Identity(model.state_size(), model.state_size())};
  auto displacements = [&](const std::vector<efg::GaussianEstimate>& e) {
    std::vector<VectorXd> U;
    for (const auto& g : e) U.push_back(to_U(g.mean));
    return U;
  };
  auto t0 = Clock::now();
  const efg::FilterHistory h = efg::run_kalman(model, prior, z);
  const double t_filter = seconds_since(t0);
  const Index states = model.state_size();
  rows.push_back({path, "kalman", m.nodes, 2 * m.system.size(), states, modes, setup + t_filter, rms_error(s, displacements(h.filtered))});
  t0 = Clock::now();
  try {
    const std::vector<efg::GaussianEstimate> smooth = efg::rts_smooth(model, h);
    rows.push_back({path, "smoother", m.nodes, 2 * m.system.size(), states, modes, setup + t_filter + seconds_since(t0),
                    rms_error(s, displacements(smooth))});
  } catch (const efg::Error& e) {
    std::printf("  %s, %td states: the smoother refused: %s\n", path.c_str(), states, e.what());
  }
  if (gamma > 0) {
    efg::HInfinityOptions options;
    options.gamma = gamma;
    t0 = Clock::now();
    try {
      const efg::FilterHistory hi = efg::run_h_infinity(model, prior, z, options);
      rows.push_back({path, "hinf", m.nodes, 2 * m.system.size(), states, modes, setup + seconds_since(t0), rms_error(s, displacements(hi.filtered))});
    } catch (const efg::Error& e) {
      std::printf("  %s: H-infinity at gamma = %g: %s\n", path.c_str(), gamma, e.what());
    }
  }
}

MatrixXd traction_noise(const VectorXd& shape, double density) { return density * shape * shape.transpose(); }

void reduced_path(const Model& m, const Scene& s, Index count, bool hinf, std::vector<Row>& rows) {
  const auto t0 = Clock::now();
  const efg::Modes modes = efg::lowest_modes(m.system, count);
  efg::ModalStateSpace model(modes, damping, s.dt);
  const VectorXd g = modes.shapes.transpose() * m.traction_shape;
  model.set_modal_force_noise(s.force_density * g * g.transpose());
  const MatrixXd D = model.measurement_of_displacement(s.D_U);
  const double setup = seconds_since(t0);
  // The smallest feasible H-infinity bound, by bisection in log gamma; the filter runs at 2 gamma*.
  const std::vector<efg::Measurement> z = measurements(s, D);
  const efg::GaussianEstimate prior{VectorXd::Zero(model.state_size()),
                                    1e-6 * s.scale * s.scale * MatrixXd::Identity(model.state_size(), model.state_size())};
  auto feasible = [&](double g) {
    efg::HInfinityOptions o;
    o.gamma = g;
    try {
      efg::run_h_infinity(model, prior, z, o);
      return true;
    } catch (const efg::Error&) {
      return false;
    }
  };
  double lo = 1e-6 * s.scale, hi = 1e3 * s.scale;
  if (!hinf) {
    hi = 0;
  } else if (!feasible(hi) || feasible(lo)) {
    std::printf("  reduced m = %td: no H-infinity bound bracketed in [%g, %g]\n", count, lo, hi);
    hi = 0;
  } else {
    for (int i = 0; i < 20; ++i) {
      const double mid = std::sqrt(lo * hi);
      (feasible(mid) ? hi : lo) = mid;
    }
    std::printf("  reduced m = %td: smallest feasible gamma = %.3g x the largest displacement\n", count, hi / s.scale);
  }
  estimate("reduced", m, s, model, D, setup, count, [&](const VectorXd& x) { return model.displacement(x); },
           2 * hi, rows);
  // The model error alone: the reduced model driven by the true force, no measurements.
  VectorXd x = VectorXd::Zero(model.state_size());
  std::vector<VectorXd> U;
  for (int k = 0; k < frames; ++k) {
    U.push_back(model.displacement(x));
    x = model.propagate(x, s.forces[static_cast<std::size_t>(k)]);
  }
  rows.push_back({"reduced", "known-force", m.nodes, 2 * m.system.size(), model.state_size(), count, setup, rms_error(s, U)});
}

// H-infinity runs on the reduced path only: the full models' P is singular to working
// precision in the penalty modes, and the information form needs P^-1.
void modal_path(const Model& m, const Scene& s, std::vector<Row>& rows) {
  const auto t0 = Clock::now();
  efg::ModalStateSpace model = efg::ModalStateSpace::of(m.system, s.dt);
  const VectorXd g = model.modal_force(m.traction_shape);
  model.set_modal_force_noise(s.force_density * g * g.transpose());
  const MatrixXd D = model.measurement_of_displacement(s.D_U);
  const double setup = seconds_since(t0);
  estimate("modal", m, s, model, D, setup, model.mode_count(), [&](const VectorXd& x) { return model.displacement(x); },
           0, rows);
}

void dense_path(const Model& m, const Scene& s, std::vector<Row>& rows) {
  const auto t0 = Clock::now();
  const efg::ContinuousStateSpace cs = efg::continuous_state_space(m.system);
  const efg::DiscreteStateSpace model = efg::discretize(cs, s.dt, traction_noise(m.traction_shape, s.force_density));
  const Index n = m.system.size();
  MatrixXd D = MatrixXd::Zero(s.D_U.rows(), 2 * n);
  D.leftCols(n) = s.D_U;
  const double setup = seconds_since(t0);
  estimate("dense", m, s, model, D, setup, 0, [&](const VectorXd& x) { return VectorXd(x.head(n)); }, 0, rows);
}

int run_main(int argc, char** argv) {
  CLI::App app{"Error against run time of the state-space estimation (eqs. 30-34) on an EFG cantilever"};
  efg::programs::show_defaults(app);
  std::string out;
  int threads = 0;
  std::vector<double> spacings{1.0 / 3, 1.0 / 5, 1.0 / 7, 1.0 / 10, 1.0 / 15};
  std::vector<Index> mode_counts{5, 10, 20, 40, 80, 160};
  Index dense_max_states = 520, modal_max_states = 1000;
  bool no_hinf = false;
  bool no_plot = false;
  efg::programs::add_output_option(app, out, "dynamics.csv and the plots");
  efg::programs::add_single_thread_option(app, threads, "the times are of one thread");
  app.add_option("--spacings", spacings, "node spacings of the clouds (the last one is the accuracy study)")
      ->delimiter(',')->capture_default_str();
  app.add_option("--modes", mode_counts, "mode counts of the reduced path")->delimiter(',')->capture_default_str();
  app.add_option("--dense-max-states", dense_max_states, "largest state count run on the dense path")->capture_default_str();
  app.add_option("--modal-max-states", modal_max_states, "largest state count filtered on the full modal path")
      ->capture_default_str();
  app.add_flag("--no-hinf", no_hinf, "skip the H-infinity filter (run at twice its smallest feasible bound)");
  app.add_flag("--no-plot", no_plot, "do not draw the PNGs");
  CLI11_PARSE(app, argc, argv);
  std::printf("dynamics: load average %s, one thread\n", load_average().c_str());

  std::vector<Row> rows;
  efg::programs::Progress progress("dynamics", spacings.size());
  for (std::size_t i = 0; i < spacings.size(); ++i) {
    const auto item = progress.item();
    const bool last = i + 1 == spacings.size();
    const Model m = build_model(spacings[i]);
    const Scene s = make_scene(m, 42);
    const Index states = 2 * m.system.size();
    std::printf("%td nodes, %td states: truth (all modes) in %.2f s, dt = %.3g\n", m.nodes, states, s.reference_seconds, s.dt);
    if (states <= dense_max_states) dense_path(m, s, rows);
    if (states <= modal_max_states) modal_path(m, s, rows);
    for (Index count : mode_counts)
      if (2 * count < states && (last || count == 40)) reduced_path(m, s, count, !no_hinf, rows);
    std::fflush(stdout);
  }

  const std::string csv = out + "/dynamics.csv";
  std::ofstream f(csv);
  f << "path,estimator,nodes,model_states,states,modes,time_s,error\n";
  for (const Row& r : rows) {
    f << r.path << ',' << r.estimator << ',' << r.nodes << ',' << r.model_states << ',' << r.states << ',' << r.modes << ',' << r.seconds << ','
      << r.error << '\n';
    std::printf("dynamics path=%s estimator=%s nodes=%td model_states=%td states=%td modes=%td time_s=%.4g error=%.3g\n",
                r.path.c_str(), r.estimator.c_str(), r.nodes, r.model_states, r.states, r.modes, r.seconds, r.error);
  }
  f.close();
  std::printf("wrote %s; load average at the end: %s\n", csv.c_str(), load_average().c_str());
  if (!no_plot) efg::bench::run_plot("plot_dynamics.py", "'" + csv + "' '" + out + "'");
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return efg::bench::guarded_main("dynamics", run_main, argc, argv); }
