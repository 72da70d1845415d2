// bench/gvf: gradient vector flow solve time, iterations and residual on one thread.
//
// Input: the U-shape phantom (deep concavity, as in Xu & Prince) at 5 dB SNR, edge map with
// sigma = 1.5, at 256^2, 512^2 and 1024^2; mu = 0.2 at every size and mu = 0.01, 1, 10 at 512^2;
// tolerance 1e-6 (relative residual per component). Timed: gradient_vector_flow alone (the edge
// map is built once, outside the loop). For comparison, the same linear systems solved with
// Eigen's ConjugateGradient on the assembled 5-point matrix (Jacobi and incomplete Cholesky
// preconditioners) at 256^2 and 512^2 - the alternatives the multigrid preconditioner was
// chosen over. Google Benchmark flags apply (e.g. --benchmark_filter=multigrid).
//
// Output: the Google Benchmark table, then one line per case (median of 3 repetitions)
//   gvf size=512 mu=0.2 solver=multigrid iterations=8 residual=6.7e-07 converged=1 time_s=0.062 cpu_s=0.060
// (time_s wall clock, cpu_s this thread's CPU time: they differ when other processes share the
// core) and the same figures in <out>/gvf.csv (--out, default: the working directory). Target:
// 512^2 in under 0.2 s.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <CLI/CLI.hpp>
#include <benchmark/benchmark.h>
#include <unistd.h>

#include "bench_common.hpp"

#include "efg/vision/gvf.hpp"
#include "efg/vision/phantoms.hpp"

namespace {

constexpr double snr_db = 5.0;
constexpr double sigma = 1.5;
constexpr double tolerance = 1e-6;
constexpr std::uint64_t seed = 20261214;

struct Case {
  std::string solver;
  efg::Index size = 0;
  double mu = 0;
  int iterations = 0;
  double residual = 0;
  bool converged = false;
};

std::map<std::string, Case>& cases() {
  static std::map<std::string, Case> registry;
  return registry;
}

const Eigen::ArrayXXd& edge_map_of_size(efg::Index size) {
  static std::map<efg::Index, Eigen::ArrayXXd> maps;
  auto it = maps.find(size);
  if (it == maps.end()) {
    const auto u = efg::vision::u_shape_phantom(size, size, efg::vision::UShape::centred(size, size));
    const Eigen::ArrayXXd noisy = efg::vision::add_gaussian_noise(u.image, snr_db, seed);
    it = maps.emplace(size, efg::vision::edge_map(noisy, sigma)).first;
  }
  return it->second;
}

void run_multigrid(benchmark::State& state, const std::string& name, efg::Index size, double mu) {
  const Eigen::ArrayXXd& f = edge_map_of_size(size);
  efg::vision::GVFOptions options;
  options.mu = mu;
  options.tolerance = tolerance;
  efg::vision::GVFResult result;
  for (auto _ : state) {
    result = efg::vision::gradient_vector_flow(f, options);
    benchmark::DoNotOptimize(result.field.u.data());
  }
  Case& c = cases()[name];
  c.iterations = result.iterations;
  c.residual = result.residual;
  c.converged = result.converged;
}

// The 5-point system (G + mu L) assembled as a sparse matrix, for Eigen's iterative solvers.
Eigen::SparseMatrix<double> assemble(const Eigen::ArrayXXd& g, double mu) {
  const efg::Index rows = g.rows(), cols = g.cols();
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<std::size_t>(5 * g.size()));
  auto id = [rows](efg::Index r, efg::Index c) { return r + rows * c; };
  for (efg::Index c = 0; c < cols; ++c)
    for (efg::Index r = 0; r < rows; ++r) {
      double diag = g(r, c);
      auto couple = [&](efg::Index rn, efg::Index cn) {
        triplets.emplace_back(id(r, c), id(rn, cn), -mu);
        diag += mu;
      };
      if (r > 0) couple(r - 1, c);
      if (r + 1 < rows) couple(r + 1, c);
      if (c > 0) couple(r, c - 1);
      if (c + 1 < cols) couple(r, c + 1);
      triplets.emplace_back(id(r, c), id(r, c), diag);
    }
  Eigen::SparseMatrix<double> A(g.size(), g.size());
  A.setFromTriplets(triplets.begin(), triplets.end());
  return A;
}

template <class Preconditioner>
void run_eigen_cg(benchmark::State& state, const std::string& name, efg::Index size, double mu) {
  const Eigen::ArrayXXd& f = edge_map_of_size(size);
  int iterations = 0;
  double residual = 0;
  for (auto _ : state) {
    // Same work as gradient_vector_flow: gradient, assembly, preconditioner set-up, two solves.
    const efg::vision::VectorField grad = efg::vision::gradient(f);
    const Eigen::ArrayXXd g = grad.u.square() + grad.v.square();
    const Eigen::SparseMatrix<double> A = assemble(g, mu);
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper, Preconditioner> cg;
    cg.setTolerance(tolerance);
    cg.setMaxIterations(100000);
    cg.compute(A);
    iterations = 0;
    residual = 0;
    for (const Eigen::ArrayXXd* component : {&grad.u, &grad.v}) {
      const Eigen::ArrayXXd rhs_array = g * *component;
      const Eigen::VectorXd rhs = Eigen::Map<const Eigen::VectorXd>(rhs_array.data(), rhs_array.size());
      const Eigen::VectorXd x = cg.solve(rhs);
      benchmark::DoNotOptimize(x.data());
      iterations = std::max(iterations, static_cast<int>(cg.iterations()));
      residual = std::max(residual, (rhs - A * x).norm() / rhs.norm());
    }
  }
  Case& c = cases()[name];
  c.iterations = iterations;
  c.residual = residual;
  c.converged = residual <= tolerance;
}

void register_case(const std::string& solver, efg::Index size, double mu) {
  char name[128];
  std::snprintf(name, sizeof name, "gvf/%s/size:%ld/mu:%g", solver.c_str(), static_cast<long>(size), mu);
  Case& c = cases()[name];
  c.solver = solver;
  c.size = size;
  c.mu = mu;
  const std::string key = name;
  benchmark::internal::Benchmark* b = nullptr;
  if (solver == "multigrid")
    b = benchmark::RegisterBenchmark(name, [key, size, mu](benchmark::State& s) { run_multigrid(s, key, size, mu); });
  else if (solver == "eigen_cg_jacobi")
    b = benchmark::RegisterBenchmark(name, [key, size, mu](benchmark::State& s) {
      run_eigen_cg<Eigen::DiagonalPreconditioner<double>>(s, key, size, mu);
    });
  else
    b = benchmark::RegisterBenchmark(name, [key, size, mu](benchmark::State& s) {
      run_eigen_cg<Eigen::IncompleteCholesky<double>>(s, key, size, mu);
    });
  b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.3)->Repetitions(3)->DisplayAggregatesOnly(true);
}

class CollectingReporter : public benchmark::ConsoleReporter {
public:
  struct Result {
    Case what;
    double time_s, cpu_s;
  };
  std::vector<Result> results;

  explicit CollectingReporter(OutputOptions options) : ConsoleReporter(options) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      const bool single = run.run_type == Run::RT_Iteration && run.repetitions <= 1;
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      if (run.error_occurred || !(single || median)) continue;
      const auto it = cases().find(run.run_name.function_name);
      if (it == cases().end()) continue;
      // Unit is milliseconds. CPU time is what one core spends; wall time also counts waiting
      // for the core on a shared machine.
      results.push_back({it->second, run.GetAdjustedRealTime() / 1e3, run.GetAdjustedCPUTime() / 1e3});
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Gradient vector flow solve time on one thread (Google Benchmark): writes gvf.csv"};
  std::string out;
  if (const std::optional<int> status =
          efg::bench::parse_benchmark_command_line(app, out, "the GVF solves are timed on one thread", argc, argv))
    return *status;

  for (efg::Index size : {256, 512, 1024}) register_case("multigrid", size, 0.2);
  for (double mu : {0.01, 1.0, 10.0}) register_case("multigrid", 512, mu);
  for (efg::Index size : {256, 512}) {
    register_case("eigen_cg_jacobi", size, 0.2);
    register_case("eigen_cg_ichol", size, 0.2);
  }

  CollectingReporter reporter(isatty(STDOUT_FILENO) ? benchmark::ConsoleReporter::OO_ColorTabular
                                                    : benchmark::ConsoleReporter::OO_Tabular);
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  const std::filesystem::path csv_path = std::filesystem::path(out) / "gvf.csv";
  std::ofstream csv(csv_path);
  csv << "solver,phantom,size,snr_db,sigma,mu,tolerance,iterations,residual,converged,time_s,cpu_s\n";
  for (const auto& r : reporter.results) {
    char line[320];
    std::snprintf(line, sizeof line, "gvf size=%ld mu=%g solver=%s iterations=%d residual=%.2g converged=%d time_s=%.3g cpu_s=%.3g",
                  static_cast<long>(r.what.size), r.what.mu, r.what.solver.c_str(), r.what.iterations, r.what.residual,
                  r.what.converged ? 1 : 0, r.time_s, r.cpu_s);
    std::cout << line << '\n';
    std::snprintf(line, sizeof line, "%s,u_shape,%ld,%g,%g,%g,%g,%d,%.3g,%d,%.4g,%.4g", r.what.solver.c_str(),
                  static_cast<long>(r.what.size), snr_db, sigma, r.what.mu, tolerance, r.what.iterations,
                  r.what.residual, r.what.converged ? 1 : 0, r.time_s, r.cpu_s);
    csv << line << '\n';
  }
  if (!csv) {
    std::cerr << "bench/gvf: could not write " << csv_path << '\n';
    return 1;
  }
  std::cout << "wrote " << csv_path.string() << '\n';
  return 0;
}
