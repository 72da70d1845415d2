// bench/convergence: error against run time for EFG and FEM (P1, Q4, P2) on the Timoshenko
// cantilever and the Kirsch plate with a hole (issue 4; the seed's Figure 1, with timings).
//
// Every run builds what a user would build — nodes, support sizes, background cells, matrices,
// CHOLMOD factorisation, solve — and is timed stage by stage; the errors are measured afterwards
// and are not timed. The EFG runs are stated through the problem layer (efg/problem/elasticity.hpp),
// whose per-phase times they report. Output: one line per run on stdout, <out>/convergence.csv
// (one row per run; --csv names another file) and convergence.png beside it, drawn by
// bench/plot_convergence.py (Debian's python3 + matplotlib), which also prints the times to
// reach given errors. <out> (default: the working directory) is created when missing.
//
// Timing columns (seconds of wall time):
//   t_shape     EFG: covering search and shape functions + gradients at the domain points (0 for FEM)
//   t_assemble  EFG: node-pair pattern, accumulation of K, boundary loads, penalty terms, K + K^b;
//               FEM: fem::assemble (pattern, element matrices, loads, elimination of prescribed DOFs)
//   t_solve     CHOLMOD (both methods): symbolic analysis + numeric factorisation + triangular solve
//   t_total     from the first node generated to the solution vector, so it also holds the setup
//               (node generation, support sizes and kd-tree, background cells; FEM: the mesh)
// peak_rss_mb is the peak resident set of the run: each run is a child process of its own
// (fork), so memory kept by an earlier run's allocator does not count.
//
// Usage: convergence [--quick | --large] [--depth N] [--max-dofs N] [--threads N] [--problems LIST]
//                    [--no-levers] [--no-plot] [--out DIR] [--csv FILE]

#include <dlfcn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "efg/efg.hpp"
#include "efg/fem/elasticity.hpp"
#include "efg/fem/mesh.hpp"
#include "efg/fem/p1.hpp"
#include "efg/fem/p2.hpp"
#include "efg/fem/problems.hpp"
#include "efg/fem/q4.hpp"
#include "efg/geometry/domain.hpp"
#include "efg/integration/quadtree.hpp"
#include "efg/post/exact_solutions.hpp"
#include "efg/post/fields.hpp"
#include "efg/problem/elasticity.hpp"
#include "efg/solve/cholmod.hpp"
#if EFG_BENCH_HAVE_HYPRE
#include "efg/solve/hypre.hpp"
#endif

#include "bench_common.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using efg::Index;
using efg::bench::load_average;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// User + system CPU time of the process (all threads): with the machine shared, cpu / wall
// shows how much of the 2 cores a run actually got.
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}


// ---- peak resident set ----------------------------------------------------------------------
// Every run happens in its own child process (see Bench::isolated), so the process's peak
// resident set is the run's own: getrusage's ru_maxrss (kB on Linux).

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

// ---- one row of the CSV ---------------------------------------------------------------------

struct Row {
  std::string problem, method, basis = "-", weight = "-", dmax = "-";
  Index nodes = 0, dofs = 0;
  double h = 0, err_l2 = 0, err_energy = 0;
  double t_shape = 0, t_assemble = 0, t_solve = 0, t_total = 0, peak_rss_mb = 0;
  // Not in the CSV: the solve split and setup, printed per run.
  double t_analyse = 0, t_factor = 0, t_backsolve = 0;
  // EFG: t_shape = t_covering + shape functions; t_assemble = t_pattern + t_accumulate + the rest
  // (boundary loads, penalty, K + K^b); t_setup = nodes, supports, kd-tree, background cells.
  double t_covering = 0, t_pattern = 0, t_accumulate = 0, t_setup = 0;
  Index nonzeros = 0, points = 0;
  double lnz = 0, flops = 0;  // factor entries and flops (fixed orderings only)
  double l_stored = 0;        // entries L's storage holds (with the relaxed supernodes' zeros)
  double cpu = 0;             // CPU seconds over t_total
  int iterations = 0;         // CG iterations (amg)
  double tip = std::numeric_limits<double>::quiet_NaN();
};

// The side file convergence_detail.csv: what the main CSV has no column for (the solve split,
// the factor's size, CPU time and the machine's load, which tells how far the wall times were
// stretched by other processes on the shared cores).
const char* detail_header =
    "problem,method,basis,weight,dmax,dofs,t_analyse_s,t_factor_s,t_backsolve_s,cpu_s,matrix_nnz,quadrature_points,"
    "factor_nnz,factor_gflop,tip_deflection,load_1min";

std::string detail_line(const Row& r) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "%s,%s,%s,%s,%s,%td,%.6f,%.6f,%.6f,%.4f,%td,%td,%.0f,%.4f,%.6e,%s", r.problem.c_str(),
                r.method.c_str(), r.basis.c_str(), r.weight.c_str(), r.dmax.c_str(), r.dofs, r.t_analyse, r.t_factor,
                r.t_backsolve, r.cpu, r.nonzeros, r.points, r.lnz, r.flops * 1e-9, r.tip,
                load_average().substr(0, load_average().find(' ')).c_str());
  return buf;
}

const char* csv_header =
    "problem,method,basis,weight,dmax,nodes,dofs,h,err_l2,err_energy,t_shape_s,t_assemble_s,t_solve_s,t_total_s,"
    "peak_rss_mb";

std::string csv_line(const Row& r) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "%s,%s,%s,%s,%s,%td,%td,%.6g,%.6e,%.6e,%.6f,%.6f,%.6f,%.6f,%.1f", r.problem.c_str(),
                r.method.c_str(), r.basis.c_str(), r.weight.c_str(), r.dmax.c_str(), r.nodes, r.dofs, r.h, r.err_l2,
                r.err_energy, r.t_shape, r.t_assemble, r.t_solve, r.t_total, r.peak_rss_mb);
  return buf;
}

void print_row(const Row& r) {
  std::printf("%-10s %-12s %-9s %-7s %-4s dofs %7td h %.4f | L2 %.3e  energy %.3e | shape %7.3f asm %7.3f "
              "solve %7.3f (analyse %.3f factor %.3f backsolve %.3f) total %7.3f s cpu %.2f s | nnz %.1fM points %td rss %.0f MB",
              r.problem.c_str(), r.method.c_str(), r.basis.c_str(), r.weight.c_str(), r.dmax.c_str(), r.dofs, r.h,
              r.err_l2, r.err_energy, r.t_shape, r.t_assemble, r.t_solve, r.t_analyse, r.t_factor, r.t_backsolve,
              r.t_total, r.cpu, static_cast<double>(r.nonzeros) * 1e-6, r.points, r.peak_rss_mb);
  if (r.t_pattern > 0)
    std::printf(" | setup %.3f covering %.3f pattern %.3f accumulate %.3f", r.t_setup, r.t_covering, r.t_pattern,
                r.t_accumulate);
  if (std::isfinite(r.tip)) std::printf(" | tip %.5e", r.tip);
  if (r.lnz > 0) std::printf(" | L %.1fM entries, %.2f Gflop", r.lnz * 1e-6, r.flops * 1e-9);
  if (r.l_stored > 0) std::printf(", %.1fM stored", r.l_stored * 1e-6);
  if (r.iterations > 0) std::printf(" | CG + AMG %d iterations", r.iterations);
  std::printf("\n");
  std::fflush(stdout);
}

enum class Ordering { library, amd, metis, amg };

// "library" is efg::CholmodSolver's default ordering (METIS on the node graph); amd / metis
// choose one through CholmodOptions (the ordering lever, methods EFG-amd / EFG-metis). amg is
// not an ordering but the other solver: CG + BoomerAMG (efg::HypreSolver, component hypre; its
// defaults, tolerance 1e-8), method EFG-amg; "analyse" is then nothing, "factor" the hierarchy's
// setup and "backsolve" the iterations.
// Supernode relaxation (CholmodOptions::relax_columns / relax_zeros): CHOLMOD's default, none
// (fundamental supernodes only, no relaxed zeros) or wide (4x the columns, 2x the zero fractions).
enum class Supernodes { standard, tight, wide };

efg::CholmodOptions cholmod_options(Ordering ordering, Supernodes supernodes = Supernodes::standard) {
  efg::CholmodOptions options;
  if (ordering == Ordering::amd) options.ordering = efg::CholmodOrdering::amd;
  if (ordering == Ordering::metis) options.ordering = efg::CholmodOrdering::metis;
  const efg::CholmodOptions defaults;
  for (int k = 0; k < 3 && supernodes != Supernodes::standard; ++k) {
    const bool wide = supernodes == Supernodes::wide;
    options.relax_columns[k] = wide ? 4 * defaults.relax_columns[k] : 0;
    options.relax_zeros[k] = wide ? std::min(1.0, 2 * defaults.relax_zeros[k]) : 0.0;
  }
  return options;
}

// Analysis, factorisation and solve of a direct solver, timed apart; a failed factorisation throws.
template <class Solver>
Eigen::VectorXd timed_direct_solve(Solver& solver, const efg::SparseMatrix& A, const Eigen::VectorXd& b, Row& row) {
  auto t0 = Clock::now();
  solver.analyze(A);
  row.t_analyse = seconds_since(t0);
  auto t1 = Clock::now();
  solver.factorize(A);
  row.t_factor = seconds_since(t1);
  EFG_REQUIRE(solver.info() == Eigen::Success, solver.report().message);
  auto t2 = Clock::now();
  Eigen::VectorXd x = solver.solve(b);
  row.t_backsolve = seconds_since(t2);
  row.t_solve = row.t_analyse + row.t_factor + row.t_backsolve;
  row.nonzeros = A.nonZeros();
  return x;
}

Eigen::VectorXd cholmod_solve(const efg::SparseMatrix& A, const Eigen::VectorXd& b, Row& row, Ordering ordering) {
  efg::CholmodSolver solver(cholmod_options(ordering));
  Eigen::VectorXd x = timed_direct_solve(solver, A, b, row);
  row.lnz = solver.factor_nonzeros();
  row.flops = solver.factor_flops();
  return x;
}

// Petrov-Galerkin systems (consistent integration) are symmetric up to the size of the
// quadrature error: CHOLMOD on the symmetric part preconditions BiCGSTAB (NearSymmetricSolver);
// --lu takes Eigen's SparseLU instead, for comparison.
bool use_sparse_lu = false;

// ---- the two problems -----------------------------------------------------------------------

const efg::TimoshenkoCantilever beam{};  // L = 48, D = 12, E = 3e7, nu = 0.3, P = 1000, plane stress
const efg::KirschPlate plate{};          // a = 1, sigma = 1, E = 1e3, nu = 0.3, plane stress
constexpr double plate_side = 5.0;       // quarter model [0, 5]^2 minus the unit disc

// Refinement parameter k: cantilever k = cells across the depth (4k along the length); plate
// k = cells along one side of the square (EFG) or radial cells (FEM, 2k angular).
// 354 is the 1M-DOF cantilever (EFG: 1417 x 355 nodes, 1,006,070 DOFs), reached with --max-dofs.
const std::vector<int> ladder = {4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128, 160, 200, 256, 320, 354};

// ---- EFG ------------------------------------------------------------------------------------

struct EfgConfig {
  int basis_order = 1;  // 1 linear, 2 quadratic
  bool quartic = false;
  double dmax = 2.0;
  int gauss = 4;        // n_Q x n_Q per background cell
  int cell_factor = 1;  // background cell = cell_factor node spacings
  Ordering ordering = Ordering::library;
  int consistency = 0;  // 0 plain Gauss; 1, 2 variationally consistent integration (LU solve)
  Supernodes supernodes = Supernodes::standard;
  std::string method() const {
    std::string m = "EFG";
    if (supernodes == Supernodes::tight) m += "-tight";
    if (supernodes == Supernodes::wide) m += "-wide";
    if (consistency > 0) m += "-vci" + std::to_string(consistency);
    if (ordering == Ordering::amd) m += "-amd";
    if (ordering == Ordering::metis) m += "-metis";
    if (ordering == Ordering::amg) m += "-amg";
    if (gauss != 4) m += "-g" + std::to_string(gauss);
    if (cell_factor != 1) m += "-c" + std::to_string(cell_factor);
    return m;
  }
};

std::string format_dmax(double d) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", d);
  return buf;
}

/// The nodes' mean spacing sqrt(area / nodes): one measure of h for every method.
double mean_spacing(double area, Index nodes) { return std::sqrt(area / static_cast<double>(nodes)); }

// The model's solve by CHOLMOD with the configuration's ordering (NearSymmetricSolver on it
// after consistent integration; SparseLU with --lu); a failure throws, ending the run.
template <class Model>
Eigen::VectorXd efg_solve(Model& model, const EfgConfig& c, Row& row) {
  efg::ElasticitySolution s;
  if (c.ordering == Ordering::amg) {
#if EFG_BENCH_HAVE_HYPRE
    efg::HypreSolver solver;
    s = model.solve_with(solver);
    row.iterations = solver.iterations();
#else
    EFG_REQUIRE(false, "convergence: the solver amg needs efg's hypre component, which this build lacks (Debian: libhypre-dev)");
#endif
  } else if (c.consistency == 0) {
    efg::CholmodSolver solver(cholmod_options(c.ordering, c.supernodes));
    s = model.solve_with(solver);
    row.lnz = solver.factor_nonzeros();
    row.flops = solver.factor_flops();
    row.l_stored = solver.factor_stored_entries();
  } else if (use_sparse_lu) {
    efg::SparseLUSolver solver;
    s = model.solve_with(solver);
  } else {
    efg::NearSymmetricSolver<efg::CholmodSolver> solver(efg::NearSymmetricOptions{}, cholmod_options(c.ordering));
    s = model.solve_with(solver);
    row.lnz = solver.symmetric_part_solver().factor_nonzeros();
    row.flops = solver.symmetric_part_solver().factor_flops();
  }
  EFG_REQUIRE(s.solved, s.factor.message);
  // NearSymmetricSolver: factor is the symmetric part's analysis and factorisation, backsolve the
  // BiCGSTAB iterations.
  row.t_analyse = s.times.analyse;
  row.t_factor = s.times.factor;
  row.t_backsolve = s.times.backsolve;
  row.t_solve = row.t_analyse + row.t_factor + row.t_backsolve;
  row.nonzeros = s.nonzeros;
  return s.U;
}

template <class Basis, class Weight>
Row run_efg(const std::string& problem, int k, const EfgConfig& c, int threads) {
  const efg::Elasticity2D material =
      problem == "cantilever" ? efg::fem::material_of(beam) : efg::fem::material_of(plate);
  Row row;
  row.problem = problem;
  row.method = c.method();
  row.basis = c.basis_order == 1 ? "linear" : "quadratic";
  row.weight = Weight::name;
  row.dmax = format_dmax(c.dmax);
  const double cpu0 = cpu_seconds();
  const auto t0 = Clock::now();

  const bool cantilever = problem == "cantilever";
  const double spacing = cantilever ? beam.D / k : plate_side / k;
  // The quarter arc in chords no longer than a quarter spacing (polygon error well below the
  // discretisation error).
  const int arc_segments = std::max(8, static_cast<int>(std::ceil(std::acos(-1.0) / 2 * plate.a / (0.25 * spacing))));
  efg::ElasticityProblem p(cantilever ? efg::Domain2D::rectangle({0, -beam.D / 2}, {beam.L, beam.D / 2})
                                      : efg::Domain2D::quarter_plate_with_hole(plate_side, plate.a, arc_segments),
                           material);
  p.spacing = spacing;  // grid nodes, and boundary pieces of one spacing
  p.support.dmax = c.dmax;
  const int cells_per_side = std::max(1, k / c.cell_factor);
  p.cells.cells_y = cells_per_side;
  p.cells.cells_x = cantilever ? 4 * cells_per_side : cells_per_side;
  p.cells.gauss_order = c.gauss;
  p.cells.boundary_subdivision_levels = 1;  // cut cells are clipped exactly: no need to go deeper
  p.cells.cut_cells = efg::CutCellRule::clip;
  p.boundary_gauss = std::max(4, c.gauss);
  p.consistency = c.consistency;
  p.assembly.threads = threads;
  if (cantilever) {
    p.tractions.push_back(
        {efg::boundary_tag::right, [](const Eigen::Vector2d& x, const Eigen::Vector2d& n) { return beam.traction(x, n); }});
    p.displacements.push_back({efg::boundary_tag::left, [](const Eigen::Vector2d& x) { return beam.displacement(x); }});
  } else {
    auto exact = [](const Eigen::Vector2d& x, const Eigen::Vector2d& n) { return plate.traction(x, n); };
    p.tractions.push_back({efg::boundary_tag::right, exact});
    p.tractions.push_back({efg::boundary_tag::top, exact});
    p.displacements.push_back({efg::boundary_tag::left, efg::zero_displacement(), efg::ComponentMask::only_x()});
    p.displacements.push_back({efg::boundary_tag::bottom, efg::zero_displacement(), efg::ComponentMask::only_y()});
  }
  efg::ElasticityModel<Basis, Weight> model(std::move(p));
  row.points = model.assembler().domain().size();
  Eigen::VectorXd U = efg_solve(model, c, row);
  const efg::AssemblyReport& report = model.assembler().report();
  // The consistency correction's own gradient pass counts as shape-function time.
  row.t_shape = report.covering_seconds + report.shape_seconds + report.correction_seconds;
  row.t_assemble =
      report.pattern_seconds + (model.times().assembly - report.shape_seconds - report.correction_seconds);
  row.t_covering = report.covering_seconds;
  row.t_pattern = report.pattern_seconds;
  row.t_accumulate = report.accumulate_seconds;
  row.t_setup = model.times().setup - report.covering_seconds - report.pattern_seconds;
  row.t_total = seconds_since(t0);
  row.cpu = cpu_seconds() - cpu0;
  row.peak_rss_mb = peak_rss_mb();

  // Errors (untimed): 5 x 5 Gauss points per background cell (6 x 6 for the quadratic basis).
  const efg::ElasticityProblem& stated = model.problem();
  efg::BackgroundCellOptions error_cells = stated.cells;
  error_cells.gauss_order = std::max(5, c.gauss + 1);
  const efg::QuadraturePoints2D eq = efg::domain_quadrature(stated.domain, model.nodes(), error_cells);
  const efg::ElasticField<typename efg::ElasticityModel<Basis, Weight>::MLS> field(model.approximant(), material,
                                                                                   std::move(U));
  const efg::ErrorNorms e =
      cantilever
          ? efg::error_norms(field, eq.points, eq.weights, [](const Eigen::Vector2d& x) { return beam.displacement(x); },
                             [](const Eigen::Vector2d& x) { return beam.stress(x); }, threads)
          : efg::error_norms(field, eq.points, eq.weights, [](const Eigen::Vector2d& x) { return plate.displacement(x); },
                             [](const Eigen::Vector2d& x) { return plate.stress(x); }, threads);
  const Index nodes = model.nodes().cols();
  row.nodes = nodes;
  row.dofs = 2 * nodes;
  row.h = mean_spacing(stated.domain.area(), nodes);
  row.err_l2 = e.relative_l2();
  row.err_energy = e.relative_energy();
  if (cantilever) row.tip = field.displacement({beam.L, 0}).y();
  return row;
}

Row run_efg(const std::string& problem, int k, const EfgConfig& c, int threads) {
  if (c.basis_order == 1)
    return c.quartic ? run_efg<efg::LinearBasis<2>, efg::QuarticSpline>(problem, k, c, threads)
                     : run_efg<efg::LinearBasis<2>, efg::CubicSpline>(problem, k, c, threads);
  return c.quartic ? run_efg<efg::QuadraticBasis<2>, efg::QuarticSpline>(problem, k, c, threads)
                   : run_efg<efg::QuadraticBasis<2>, efg::CubicSpline>(problem, k, c, threads);
}

Index efg_dofs_estimate(const std::string& problem, int k) {
  if (problem == "cantilever") return 2 * static_cast<Index>(4 * k + 1) * (k + 1);
  const double h = plate_side / k;
  return 2 * static_cast<Index>((plate_side * plate_side - std::acos(-1.0) / 4) / (h * h) + 4 * k);
}

// ---- FEM ------------------------------------------------------------------------------------

template <class Element>
efg::fem::Mesh<Element> fem_mesh(const std::string& problem, int k) {
  if (problem == "cantilever")
    return efg::fem::rectangle_mesh<Element>({0, -beam.D / 2}, {beam.L, beam.D / 2}, 4 * k, k);
  return efg::fem::quarter_plate_with_hole_mesh<Element>(plate_side, plate.a, k, 2 * k);
}

template <class Element>
Index fem_dofs_estimate(const std::string& problem, int k) {
  const Index s = Element::order;  // nodes per cell side
  const Index nx = problem == "cantilever" ? 4 * k : k, ny = problem == "cantilever" ? k : 2 * k;
  return 2 * (s * nx + 1) * (s * ny + 1);
}

Ordering parse_ordering(const std::string& name) {
  return name == "amd" ? Ordering::amd : name == "metis" ? Ordering::metis : Ordering::library;
}

// P2, P2-amd, P2-metis: the element and the FEM system's CHOLMOD ordering.
template <class Element>
std::string fem_method(Ordering ordering) {
  return std::string(Element::name) + (ordering == Ordering::amd ? "-amd" : ordering == Ordering::metis ? "-metis" : "");
}

template <class Element>
Row run_fem(const std::string& problem, int k, Ordering ordering) {
  const bool cantilever = problem == "cantilever";
  const efg::Elasticity2D material = cantilever ? efg::fem::material_of(beam) : efg::fem::material_of(plate);
  Row row;
  row.problem = problem;
  row.method = fem_method<Element>(ordering);
  const double cpu0 = cpu_seconds();
  const auto t0 = Clock::now();
  const efg::fem::Mesh<Element> mesh = fem_mesh<Element>(problem, k);
  const efg::fem::ElasticityProblem bvp =
      cantilever ? efg::fem::cantilever_problem(beam) : efg::fem::plate_with_hole_problem(plate);
  const auto t1 = Clock::now();
  const efg::fem::FemSystem system = efg::fem::assemble(mesh, material, bvp);
  row.t_assemble = seconds_since(t1);
  const Eigen::VectorXd x = cholmod_solve(system.K, system.f, row, ordering);
  Eigen::VectorXd u = system.prescribed;
  for (Index g = 0; g < mesh.num_dofs(); ++g)
    if (system.free_index[static_cast<std::size_t>(g)] >= 0) u[g] = x[system.free_index[static_cast<std::size_t>(g)]];
  row.t_total = seconds_since(t0);
  row.cpu = cpu_seconds() - cpu0;
  row.peak_rss_mb = peak_rss_mb();
  const efg::fem::ErrorNorms e = cantilever ? efg::fem::error_norms(mesh, material, u, beam, 5)
                                            : efg::fem::error_norms(mesh, material, u, plate, 5);
  row.nodes = mesh.num_nodes();
  row.dofs = mesh.num_dofs();
  const double area =
      cantilever ? beam.L * beam.D : plate_side * plate_side - std::acos(-1.0) / 4 * plate.a * plate.a;
  row.h = mean_spacing(area, mesh.num_nodes());
  row.err_l2 = e.relative_l2();
  row.err_energy = e.relative_energy();
  if (cantilever) {
    // Tip deflection at the node nearest (L, 0) (a node of every structured mesh here).
    row.tip = u[2 * mesh.nearest_node(Eigen::Vector2d(beam.L, 0)) + 1];
  }
  return row;
}

// ---- driver ---------------------------------------------------------------------------------

/// basis:weight:dmax:gauss:cell_factor:ordering[:vci1|:vci2][:tight|:wide], e.g. "linear:cubic:1.5:2:1:amd";
/// ordering amg: CG + BoomerAMG (no vci, no supernode settings).
EfgConfig parse_config(const std::string& text) {
  std::vector<std::string> f;
  std::stringstream in(text);
  for (std::string part; std::getline(in, part, ':');) f.push_back(part);
  Supernodes supernodes = Supernodes::standard;
  if (f.size() >= 7 && (f.back() == "tight" || f.back() == "wide")) {
    supernodes = f.back() == "tight" ? Supernodes::tight : Supernodes::wide;
    f.pop_back();
  }
  EFG_REQUIRE((f.size() == 6 || (f.size() == 7 && (f[6] == "vci1" || f[6] == "vci2"))) && (f[0] == "linear" || f[0] == "quadratic") && (f[1] == "cubic" || f[1] == "quartic") &&
                  (f[5] == "library" || f[5] == "amd" || f[5] == "metis" || f[5] == "amg"),
              "convergence: --config '", text, "', expected basis:weight:dmax:gauss:cell_factor:ordering with basis "
              "linear|quadratic, weight cubic|quartic, ordering library|amd|metis (CHOLMOD) or amg (CG + BoomerAMG), optionally :vci1 or :vci2 "
              "(variationally consistent integration of order 1 or 2) and then :tight or :wide (CHOLMOD's "
              "supernodes without relaxation, or relaxed 2-4x more than its default)");
  EfgConfig c;
  c.supernodes = supernodes;
  c.basis_order = f[0] == "linear" ? 1 : 2;
  c.quartic = f[1] == "quartic";
  c.dmax = std::stod(f[2]);
  c.gauss = std::stoi(f[3]);
  c.cell_factor = std::stoi(f[4]);
  c.ordering = f[5] == "amd"     ? Ordering::amd
               : f[5] == "metis" ? Ordering::metis
               : f[5] == "amg"   ? Ordering::amg
                                 : Ordering::library;
  EFG_REQUIRE(c.ordering != Ordering::amg || (f.size() == 6 && supernodes == Supernodes::standard), "convergence: --config '",
              text, "': amg solves symmetric systems without supernodes (no :vci1, :vci2, :tight or :wide)");
  c.consistency = f.size() == 7 ? f[6][3] - '0' : 0;
  EFG_REQUIRE(c.consistency <= c.basis_order, "convergence: --config '", text, "': vci", c.consistency,
              " needs a basis of order >= ", c.consistency);
  EFG_REQUIRE(c.dmax >= 1 && c.gauss >= 1 && c.gauss <= 16 && c.cell_factor >= 1 && c.cell_factor <= 8,
              "convergence: --config '", text, "': dmax >= 1, 1 <= gauss <= 16, 1 <= cell_factor <= 8 expected");
  return c;
}

// The lever study on the cantilever: what changes EFG's cost at equal error.
//   quadrature   n_Q = 2, 3, 5 (linear), 3, 5, 6, 8 (quadratic) instead of 4; cells of 2 spacings
//   solver       one fixed ordering (AMD) instead of CHOLMOD's default AMD-then-METIS trial
//   combined     the cheapest settings found: linear, small support, 2 x 2 Gauss, AMD; quadratic
//                with the quadrature it needs (6 x 6) and AMD
const char* const lever_configs[] = {
    "linear:cubic:2:2:1:library",    "linear:cubic:2:3:1:library",    "linear:cubic:2:5:1:library",
    "quadratic:cubic:2:3:1:library", "quadratic:cubic:2:5:1:library", "quadratic:cubic:2:6:1:library",
    "quadratic:cubic:2:8:1:library", "linear:cubic:2:4:2:library",    "quadratic:cubic:2:4:2:library",
    "linear:cubic:2:4:1:amd",        "quadratic:cubic:2:4:1:amd",     "linear:cubic:1.5:2:1:amd",
    "linear:cubic:2:2:1:amd",        "quadratic:cubic:2:6:1:amd",     "quadratic:cubic:1.5:6:1:amd",
};

// Variationally consistent integration, on both problems: the quadratic basis with 3 x 3 Gauss
// (order-2 corrections restore the rate 6 x 6 plain Gauss needs) and the linear one with 2 x 2.
const char* const consistent_configs[] = {
    "quadratic:cubic:2:3:1:library:vci2",
    "quadratic:cubic:1.7:3:1:library:vci2",
    "linear:cubic:2:2:1:library:vci1",
};

// --large: the 1M-DOF cantilever (ladder point k = 354) in the standard linear configuration,
// the fastest one by CHOLMOD at d_max 2 (2 x 2 Gauss, AMD), CHOLMOD's one within 60 s and 6 GB
// at ten times the energy error (d_max 1.5), and with the hypre component CG + BoomerAMG at
// d_max 2 with 2 x 2 and 4 x 4 Gauss; docs/convergence.md, "The 1M-DOF cantilever".
constexpr int large_k = 354;
const char* const large_configs[] = {
    "linear:cubic:2:4:1:library",
    "linear:cubic:2:2:1:amd",
    "linear:cubic:1.5:2:1:amd",
#if EFG_BENCH_HAVE_HYPRE
    "linear:cubic:2:2:1:amg",  // CG + BoomerAMG: the standard error within 60 s and 6 GB
    "linear:cubic:2:4:1:amg",
#endif
};

struct Settings {
  bool quick = false;
  int depth = 0;  // ladder points per configuration; 0: all up to max_dofs
  Index max_dofs = 210000;
  int threads = efg::programs::default_threads;
  std::vector<std::string> problems = {"cantilever", "plate"};
  std::vector<std::string> only;  // run only configurations whose label contains every one of these
  int first_k = 0;                // skip ladder points below this refinement parameter
  double max_run_seconds = 25;    // stop a ladder after a run that took longer than this
  int repeat = 1;                 // runs per ladder point; the fastest is kept
  // CHOLMOD orderings of the FEM systems, one ladder each: EFG's configurations choose theirs,
  // so FEM gets the same choice (AMD alone is 1.5x faster than the default METIS for P2 at
  // 4k-45k DOFs, measured).
  std::vector<std::string> fem_orderings = {"library", "amd"};
  bool levers = true;
  bool plot = true;
  std::string out = ".";  // folder of the default CSV (and so of the plot)
  std::string csv;        // empty: <out>/convergence.csv
};

class Bench {
public:
  explicit Bench(const Settings& s) : s_(s), out_(s.csv), detail_(detail_path(s.csv)) {
    EFG_REQUIRE(out_.good(), "convergence: cannot write '", s.csv, "'");
    EFG_REQUIRE(detail_.good(), "convergence: cannot write '", detail_path(s.csv), "'");
    out_ << csv_header << "\n";
    detail_ << detail_header << "\n";
  }

  static std::string detail_path(const std::string& csv) {
    const bool ext = csv.size() > 4 && csv.substr(csv.size() - 4) == ".csv";
    return (ext ? csv.substr(0, csv.size() - 4) : csv) + "_detail.csv";
  }

  // Whether --only selects the configuration labelled `what`.
  bool selected(const std::string& what) const {
    for (const std::string& word : s_.only)
      if (what.find(word) == std::string::npos) return false;
    return true;
  }

  static std::string efg_label(const std::string& problem, const EfgConfig& c) {
    return problem + " " + c.method() + " " + (c.basis_order == 1 ? "linear" : "quadratic") + " " +
           (c.quartic ? "quartic" : "cubic") + " " + format_dmax(c.dmax);
  }

  template <class Element>
  static std::string fem_label(const std::string& problem, Ordering ordering) {
    return problem + " " + fem_method<Element>(ordering);
  }

  // Runs `run(k)` over the ladder while the estimated size stays within max_dofs.
  void ladder_run(const std::function<Index(int)>& dofs_of, const std::function<Row(int)>& run, const std::string& what,
                  Index max_dofs) {
    if (!selected(what)) return;
    int done = 0;
    const int depth = s_.depth > 0 ? s_.depth : std::numeric_limits<int>::max();
    for (int k : ladder) {
      if (done >= depth || dofs_of(k) > max_dofs) break;
      if (k < s_.first_k) continue;
      ++done;
      // Best of `repeat` runs (each in its own process): the shared cores stretch single runs.
      std::string best;
      double best_total = std::numeric_limits<double>::infinity();
      for (int r = 0; r < s_.repeat; ++r) {
        std::string message;
        double t_total = 0;
        if (!isolated([&] { return run(k); }, what + " k = " + std::to_string(k), message, t_total)) continue;
        if (t_total < best_total) {
          best_total = t_total;
          best = message;
        }
      }
      if (best.empty()) {
        ++failures_;
        continue;
      }
      const std::size_t first = best.find('\n'), second = best.find('\n', first + 1);
      out_ << best.substr(0, first + 1);
      out_.flush();
      detail_ << best.substr(first + 1, second - first);
      detail_.flush();
      if (best_total > s_.max_run_seconds) break;
    }
  }

  // Runs `run` in a child process, which prints its line and sends back its CSV line and total
  // time through a pipe; false (after printing why) if the run threw or the child died.
  bool isolated(const std::function<Row()>& run, const std::string& what, std::string& message, double& t_total) {
    std::fflush(stdout);
    int fd[2];
    EFG_REQUIRE(pipe(fd) == 0, "convergence: pipe() failed");
    const pid_t pid = fork();
    EFG_REQUIRE(pid >= 0, "convergence: fork() failed");
    if (pid == 0) {
      close(fd[0]);
      int code = 0;
      std::string message;
      try {
        efg::programs::set_blas_threads(s_.threads);
        const Row row = run();
        print_row(row);
        char total[64];
        std::snprintf(total, sizeof total, "%.9g\n", row.t_total);
        message = csv_line(row) + "\n" + detail_line(row) + "\n" + total;
      } catch (const std::exception& e) {
        std::printf("%s FAILED: %s\n", what.c_str(), e.what());
        code = 2;
      }
      std::fflush(stdout);
      const char* p = message.data();
      std::size_t left = message.size();
      while (left > 0) {
        const ssize_t w = write(fd[1], p, left);
        if (w <= 0) break;
        p += w;
        left -= static_cast<std::size_t>(w);
      }
      close(fd[1]);
      _exit(code);
    }
    close(fd[1]);
    message.clear();
    char buf[4096];
    ssize_t r;
    while ((r = read(fd[0], buf, sizeof buf)) > 0) message.append(buf, static_cast<std::size_t>(r));
    close(fd[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      if (!WIFEXITED(status)) std::printf("%s: the run died (signal %d)\n", what.c_str(), WTERMSIG(status));
      return false;
    }
    const std::size_t second = message.find('\n', message.find('\n') + 1);
    t_total = std::strtod(message.c_str() + second + 1, nullptr);
    return true;
  }

  void efg(const std::string& problem, const EfgConfig& c, Index max_dofs) {
    ladder_run([&](int k) { return efg_dofs_estimate(problem, k); },
               [&](int k) { return run_efg(problem, k, c, s_.threads); }, efg_label(problem, c), max_dofs);
  }

  template <class Element>
  void fem(const std::string& problem, Ordering ordering) {
    ladder_run([&](int k) { return fem_dofs_estimate<Element>(problem, k); },
               [&](int k) { return run_fem<Element>(problem, k, ordering); }, fem_label<Element>(problem, ordering),
               s_.max_dofs);
  }

  int failures() const { return failures_; }

private:
  Settings s_;
  std::ofstream out_, detail_;
  int failures_ = 0;
};

}  // namespace

int run_main(int argc, char** argv) {
  Settings s;
  CLI::App app{"EFG and FEM error against run time (Timoshenko cantilever, Kirsch plate with a hole)"};
  efg::programs::show_defaults(app);
  app.add_flag("--quick", s.quick, "smoke run: the three coarsest ladder points, no lever study");
  bool large = false;
  app.add_flag("--large", large,
               "the 1M-DOF cantilever (k = 354, 1,006,070 DOFs) only, no lever study, no plot: the --config "
               "configurations, by default linear:cubic:2:4:1:library (standard), linear:cubic:2:2:1:amd "
               "(CHOLMOD's fastest at d_max 2), linear:cubic:1.5:2:1:amd (CHOLMOD within 60 s and 6 GB, 10x "
               "the energy error) and, with the hypre component, linear:cubic:2:2:1:amg and "
               "linear:cubic:2:4:1:amg (CG + BoomerAMG); docs/convergence.md, 'The 1M-DOF cantilever'");
  app.add_option("--depth", s.depth, "ladder points per configuration (0: all up to --max-dofs)")->check(CLI::NonNegativeNumber);
  app.add_option("--max-dofs", s.max_dofs, "largest system size of the ladder")->check(CLI::PositiveNumber);
  efg::programs::add_threads_option(app, s.threads, "threads for EFG assembly, error evaluation and OpenBLAS (CHOLMOD)");
  app.add_option("--problems", s.problems, "cantilever and/or plate")->delimiter(',')->check(CLI::IsMember({"cantilever", "plate"}));
  bool no_levers = false, no_plot = false;
  app.add_flag("--no-levers", no_levers, "skip the lever study (quadrature order, cell size) on the cantilever");
  app.add_flag("--no-plot", no_plot, "do not run bench/plot_convergence.py at the end");
  efg::programs::add_output_option(app, s.out, "convergence.csv, convergence_detail.csv and the plot");
  app.add_option("--csv", s.csv, "output CSV file (default <out>/convergence.csv; its folder is created if missing)");
  app.add_option("--fem-ordering", s.fem_orderings,
                 "CHOLMOD ordering(s) of the FEM systems, one ladder each (methods P2, P2-amd, P2-metis): library "
                 "(CholmodSolver's default, METIS on the node graph), amd, metis")
      ->check(CLI::IsMember({"library", "amd", "metis"}));
  app.add_flag("--lu", use_sparse_lu, "solve consistent-integration (vci) systems by SparseLU instead of CHOLMOD-preconditioned BiCGSTAB");
  app.add_option("--only", s.only,
                 "run only configurations whose label ('problem method basis weight dmax', e.g. 'cantilever EFG "
                 "linear cubic 2') contains every given word")->delimiter(',');
  app.add_option("--first-k", s.first_k, "skip ladder points with a smaller refinement parameter k");
  app.add_option("--max-run-seconds", s.max_run_seconds,
                 "end a configuration's ladder after a run slower than this (the next is ~2-3x slower)")
      ->check(CLI::PositiveNumber);
  app.add_option("--repeat", s.repeat, "runs per ladder point, the fastest kept (the cores are shared)")
      ->check(CLI::Range(1, 20));
  std::vector<std::string> configs;
  app.add_option("--config", configs,
                 "run only these EFG configurations instead of the standard set: "
                 "basis:weight:dmax:gauss:cell_factor:ordering[:vci1|:vci2][:tight|:wide], e.g. linear:cubic:1.5:2:1:amd or quadratic:cubic:2:3:1:library:vci2; "
                 "ordering amg solves by CG + BoomerAMG instead of CHOLMOD (component hypre), e.g. linear:cubic:2:2:1:amg (repeatable)");
  CLI11_PARSE(app, argc, argv);
  if (large) {
    if (configs.empty()) configs.assign(std::begin(large_configs), std::end(large_configs));
    s.problems = {"cantilever"};
    s.first_k = large_k;
    s.depth = 1;
    s.max_dofs = std::max<Index>(s.max_dofs, efg_dofs_estimate("cantilever", large_k));
    no_levers = no_plot = true;
  }
  std::vector<EfgConfig> custom;
  for (const std::string& text : configs) custom.push_back(parse_config(text));
  s.levers = !no_levers && !s.quick;
  s.plot = !no_plot;
  if (s.quick && s.depth == 0) s.depth = 3;
  if (s.csv.empty()) s.csv = s.out + "/convergence.csv";
  // A fresh clone has no results folder: make the one written to.
  const std::filesystem::path folder = std::filesystem::path(s.csv).parent_path();
  if (!folder.empty()) std::filesystem::create_directories(folder);

  // Only looked up here: the BLAS threads are set in each run's child process (see Bench::isolated).
  const bool blas = dlsym(RTLD_DEFAULT, "openblas_set_num_threads") != nullptr;
  std::printf("convergence: %d thread(s) for assembly%s; CSV %s; load average %s\n", s.threads,
              blas ? " and OpenBLAS" : " (openblas_set_num_threads not found: BLAS threads unset)", s.csv.c_str(),
              load_average().c_str());

  Bench bench(s);
  // The configurations (each a ladder) listed first, so the progress lines know how many are left.
  struct Configuration {
    std::string label;
    std::function<void()> run;
  };
  std::vector<Configuration> configurations;
  auto add_efg = [&](const std::string& problem, const EfgConfig& c) {
    configurations.push_back({Bench::efg_label(problem, c), [&bench, &s, problem, c] { bench.efg(problem, c, s.max_dofs); }});
  };
  auto add_fem = [&](const std::string& problem, auto element) {
    using Element = decltype(element);
    for (const std::string& name : s.fem_orderings) {
      const Ordering ordering = parse_ordering(name);
      configurations.push_back({Bench::fem_label<Element>(problem, ordering),
                                [&bench, problem, ordering] { bench.fem<Element>(problem, ordering); }});
    }
  };
  for (const std::string& problem : s.problems) {
    if (!custom.empty()) {
      for (const EfgConfig& c : custom) add_efg(problem, c);
      continue;
    }
    add_fem(problem, efg::fem::P1{});
    add_fem(problem, efg::fem::Q4{});
    add_fem(problem, efg::fem::P2{});
    for (int order : {1, 2})
      for (bool quartic : {false, true})
        for (double dmax : {1.5, 2.0, 3.0}) {
          EfgConfig c;
          c.basis_order = order;
          c.quartic = quartic;
          c.dmax = dmax;
          add_efg(problem, c);
        }
    for (const char* text : consistent_configs) add_efg(problem, parse_config(text));
    if (s.levers && problem == "cantilever")
      for (const char* text : lever_configs) add_efg(problem, parse_config(text));
  }
  configurations.erase(std::remove_if(configurations.begin(), configurations.end(),
                                      [&](const Configuration& c) { return !bench.selected(c.label); }),
                       configurations.end());
  efg::programs::Progress progress("convergence", configurations.size());
  for (const Configuration& c : configurations) {
    const auto item = progress.item();
    c.run();
  }

  if (s.plot) {
    const std::string png = s.csv.substr(0, s.csv.size() - (s.csv.size() > 4 && s.csv.substr(s.csv.size() - 4) == ".csv" ? 4 : 0)) + ".png";
    efg::bench::run_plot("plot_convergence.py", "'" + s.csv + "' '" + png + "'");
  }
  std::printf("load average at the end: %s\n", load_average().c_str());
  if (bench.failures() > 0) std::printf("%d run(s) failed\n", bench.failures());
  return bench.failures() > 0 ? 1 : 0;
}

int main(int argc, char** argv) { return efg::bench::guarded_main("convergence", run_main, argc, argv); }
