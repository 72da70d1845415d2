// bench/mls: MLS shape-function throughput on one thread (points per second).
//
// 2D jittered grid of nodes in the unit square, supports by the seed's eq. 14 with dmax chosen
// so that an interior point is covered by about 12 nodes (linear basis) or 27 nodes (quadratic
// basis); the cubic spline weight. Each case evaluates phi (deriv=0), phi + grad (deriv=1) or
// phi + grad + Hessian (deriv=2) at interior points, either with the covering search
// (evaluate with a workspace, search=1) or from precomputed covering lists (evaluate_nodes,
// search=0). Google Benchmark flags apply (e.g. --benchmark_filter=linear).
//
// Output: the usual Google Benchmark table, then one line per case
//   mls dim=2 basis=linear deriv=1 neighbours=12.4 search=0 points_per_s=5.1e+06
// (the median over the repetitions) and the same figures in <out>/mls.csv (--out, default: the
// working directory).
//
// The batch comparison (cases mls2d_batch/..., the work): 101^2 jittered nodes, 160k
// interior points, phi + grad phi, linear and quadratic basis, exact and estimated rcond, one
// thread. Each iteration evaluates all points into a ShapeTable three times, back to back
// (thread CPU time each, 5 repetitions, medians): "scalar" as evaluate_batch did before the
// batch kernel (evaluate or evaluate_nodes per point, appended), "batch" by evaluate_batch
// (the lanes kernel, AVX2 when the CPU has it), "batch_baseline" by evaluate_batch held to the
// baseline two-double vectors (detail::mls_batch_allow_wide off; only where the AVX2 variant
// is built). search=1 includes the covering search, search=0
// takes precomputed covering lists. One line per pair with the ratio,
//   mls_batch basis=linear rcond=exact search=0 kernel=batch scalar_points_per_s=... batch_points_per_s=... ratio=...
// and the same in <out>/mls_batch.csv, with the load average.

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <benchmark/benchmark.h>
#include <unistd.h>

#include "bench_common.hpp"

#include "efg/efg.hpp"

namespace {

constexpr int grid_side = 100;   // nodes per side: 10^4 nodes
constexpr int point_count = 2048;  // distinct evaluation points, cycled through
constexpr std::uint32_t seed = 20260101;

// dmax for eq. 14 with k = basis size neighbours, measured to give about 12 (linear) and
// 27 (quadratic) covering nodes on this jittered grid; the bench prints the measured mean.
template <class Basis>
constexpr double bench_dmax() {
  return Basis::order == 1 ? 1.83 : 2.09;
}

struct Case {
  std::string basis;
  std::string weight;
  int deriv = 0;
  bool search = false;
  double neighbours = 0;
  std::string kernel;  // batch comparison only: "scalar", "batch" or "batch_baseline"
  std::string rcond;   // batch comparison only: "exact" or "estimate"
};

std::map<std::string, Case>& cases() {
  static std::map<std::string, Case> registry;
  return registry;
}

efg::NodeCloud<2>::Points jittered_grid(std::mt19937& rng, int side = grid_side) {
  const double h = 1.0 / (side - 1);
  std::uniform_real_distribution<double> jitter(-0.3 * h, 0.3 * h);
  efg::NodeCloud<2>::Points nodes(2, side * side);
  for (int j = 0; j < side; ++j)
    for (int i = 0; i < side; ++i) {
      const efg::Index c = j * side + i;
      nodes(0, c) = i * h + jitter(rng);
      nodes(1, c) = j * h + jitter(rng);
    }
  return nodes;
}

/// Everything one basis needs: the approximant, interior points and their covering lists
/// (a side x side jittered grid and `count` points).
template <class Basis>
struct Fixture {
  using MLS = efg::MLSApproximant<Basis, efg::CubicSpline>;
  MLS mls;
  efg::NodeCloud<2>::Points points;
  std::vector<std::vector<efg::Index>> covering;
  double mean_neighbours = 0;

  static MLS make(std::mt19937& rng, int side, efg::RcondMethod rcond) {
    efg::SupportRule rule;
    rule.dmax = bench_dmax<Basis>();
    rule.neighbours = Basis::size;
    efg::MLSOptions options;
    options.rcond = rcond;
    return MLS(efg::make_node_cloud<2>(jittered_grid(rng, side), rule), efg::CubicSpline{}, options);
  }

  explicit Fixture(std::mt19937& rng, int side = grid_side, int count = point_count,
                   efg::RcondMethod rcond = efg::RcondMethod::exact)
      : mls(make(rng, side, rcond)), points(2, count) {
    std::uniform_real_distribution<double> inside(0.1, 0.9);  // away from the boundary
    covering.resize(static_cast<std::size_t>(count));
    for (int p = 0; p < count; ++p) {
      points(0, p) = inside(rng);
      points(1, p) = inside(rng);
      covering[static_cast<std::size_t>(p)] = mls.cloud().covering(points.col(p));
      mean_neighbours += static_cast<double>(covering[static_cast<std::size_t>(p)].size());
    }
    mean_neighbours /= count;
  }
};

template <class Basis>
void run_case(benchmark::State& state, const Fixture<Basis>& fx, int deriv, bool search) {
  typename Fixture<Basis>::MLS::Workspace ws;
  efg::ShapeFunctions<2> shape;
  std::size_t p = 0;
  for (auto _ : state) {
    if (search)
      fx.mls.evaluate(fx.points.col(static_cast<efg::Index>(p)), deriv, shape, ws);
    else
      fx.mls.evaluate_nodes(fx.points.col(static_cast<efg::Index>(p)), fx.covering[p], deriv, shape, ws);
    benchmark::DoNotOptimize(shape.value_data());
    benchmark::ClobberMemory();
    if (++p == fx.covering.size()) p = 0;
  }
  state.counters["points_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                      benchmark::Counter::kIsRate);
  state.counters["neighbours"] = fx.mean_neighbours;
}

template <class Basis>
void register_basis(const char* basis_name, const Fixture<Basis>& fx) {
  for (int search = 1; search >= 0; --search)
    for (int deriv = 0; deriv <= 2; ++deriv) {
      const std::string name = std::string("mls2d/") + basis_name + "/deriv:" + std::to_string(deriv) +
                               "/search:" + std::to_string(search);
      cases()[name] = Case{basis_name, efg::CubicSpline::name, deriv, search == 1, fx.mean_neighbours, "", ""};
      benchmark::RegisterBenchmark(name.c_str(),
                                   [&fx, deriv, search](benchmark::State& st) { run_case(st, fx, deriv, search == 1); })
          ->MinTime(0.15)
          ->Repetitions(3)
          ->DisplayAggregatesOnly(true);
    }
}

constexpr int batch_grid_side = 101;     // the 101^2 nodes
constexpr int batch_point_count = 160000;  // and 160k points

/// The batch comparison's Fixture, built on first use (160k covering lists), so that a run filtered to other
/// cases does not pay for it; every fixture draws the same cloud and points.
template <class Basis>
class LazyBatchFixture {
public:
  explicit LazyBatchFixture(efg::RcondMethod rcond) : rcond_(rcond) {}
  const Fixture<Basis>& get() const {
    if (!fixture_) {
      std::mt19937 rng(seed);
      fixture_.emplace(rng, batch_grid_side, batch_point_count, rcond_);
    }
    return *fixture_;
  }

private:
  efg::RcondMethod rcond_;
  mutable std::optional<Fixture<Basis>> fixture_;
};

// Thread CPU seconds of f().
template <class F>
double cpu_seconds(F&& f) {
  timespec start{}, stop{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &start);
  f();
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &stop);
  return static_cast<double>(stop.tv_sec - start.tv_sec) + 1e-9 * static_cast<double>(stop.tv_nsec - start.tv_nsec);
}

// All points, phi + grad phi, into one table: the scalar kernel point by point as
// evaluate_batch ran it before the batch kernel.
template <class Basis>
efg::ShapeTable<2> scalar_table(const Fixture<Basis>& fx, bool search) {
  efg::ShapeTable<2> table;
  table.order = 1;
  typename Fixture<Basis>::MLS::Workspace ws;
  efg::ShapeFunctions<2> shape;
  for (efg::Index p = 0; p < fx.points.cols(); ++p) {
    if (search)
      fx.mls.evaluate(fx.points.col(p), 1, shape, ws);
    else
      fx.mls.evaluate_nodes(fx.points.col(p), fx.covering[static_cast<std::size_t>(p)], 1, shape, ws);
    table.append(shape);
  }
  return table;
}

// The same table by evaluate_batch, with the AVX2 variant allowed (wide) or not.
template <class Basis>
efg::ShapeTable<2> batch_table(const Fixture<Basis>& fx, bool search, [[maybe_unused]] bool wide) {
#if EFG_MLS_AVX2
  efg::detail::mls_batch_allow_wide = wide;
#endif
  efg::ShapeTable<2> table =
      search ? fx.mls.evaluate_batch(fx.points, 1) : fx.mls.evaluate_batch(fx.points, fx.covering, 1);
#if EFG_MLS_AVX2
  efg::detail::mls_batch_allow_wide = true;
#endif
  return table;
}

// One iteration runs the scalar kernel, the batch kernel and (with AVX2 built) the baseline
// batch kernel back to back on all points, so that the ratios compare runs under the same load.
template <class Basis>
void run_batch_case(benchmark::State& state, const Fixture<Basis>& fx, bool search) {
  double scalar_s = 0, batch_s = 0, baseline_s = 0;
  for (auto _ : state) {
    const auto timed = [](auto make) {
      efg::ShapeTable<2> table;
      const double seconds = cpu_seconds([&] { table = make(); });
      benchmark::DoNotOptimize(table.values.data());
      return seconds;
    };
    scalar_s += timed([&] { return scalar_table(fx, search); });
    batch_s += timed([&] { return batch_table(fx, search, true); });
    if (EFG_MLS_AVX2) baseline_s += timed([&] { return batch_table(fx, search, false); });
  }
  const double points = static_cast<double>(state.iterations()) * batch_point_count;
  state.counters["neighbours"] = fx.mean_neighbours;
  state.counters["scalar_points_per_s"] = points / scalar_s;
  state.counters["batch_points_per_s"] = points / batch_s;
  state.counters["ratio"] = scalar_s / batch_s;
  if (EFG_MLS_AVX2) {
    state.counters["baseline_points_per_s"] = points / baseline_s;
    state.counters["baseline_ratio"] = scalar_s / baseline_s;
  }
}

template <class Basis>
void register_batch(const char* basis_name, const char* rcond_name, const LazyBatchFixture<Basis>& lazy) {
  for (int search = 1; search >= 0; --search) {
    const std::string name =
        std::string("mls2d_batch/") + basis_name + "/rcond:" + rcond_name + "/search:" + std::to_string(search);
    cases()[name] = Case{basis_name, efg::CubicSpline::name, 1, search == 1, 0.0, "batch", rcond_name};
    benchmark::RegisterBenchmark(name.c_str(),
                                 [&lazy, search](benchmark::State& st) { run_batch_case(st, lazy.get(), search == 1); })
        ->Iterations(1)
        ->Repetitions(5)
        ->Unit(benchmark::kMillisecond)
        ->DisplayAggregatesOnly(true);
  }
}

/// The console table as usual, and the median of each case kept for the summary.
class CollectingReporter : public benchmark::ConsoleReporter {
public:
  struct Result {
    Case what;
    double points_per_s;  // the scalar kernel's in a batch comparison
    double batch_points_per_s, baseline_points_per_s;  // batch comparison only
  };
  std::vector<Result> results;

  explicit CollectingReporter(OutputOptions options) : ConsoleReporter(options) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      const bool single = run.run_type == Run::RT_Iteration && run.repetitions <= 1;
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      if (run.error_occurred || !(single || median)) continue;
      const auto it = cases().find(run.run_name.function_name);
      const auto counter = [&run](const char* key) {
        const auto found = run.counters.find(key);
        return found == run.counters.end() ? 0.0 : found->second.value;
      };
      if (it == cases().end()) continue;
      Case what = it->second;
      what.neighbours = counter("neighbours");
      if (what.kernel.empty())
        results.push_back({what, counter("points_per_s"), 0, 0});
      else
        results.push_back({what, counter("scalar_points_per_s"), counter("batch_points_per_s"),
                           counter("baseline_points_per_s")});
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"MLS shape-function throughput on one thread (Google Benchmark): writes mls.csv"};
  std::string out;
  if (const std::optional<int> status =
          efg::bench::parse_benchmark_command_line(app, out, "MLS throughput is measured on one thread", argc, argv))
    return *status;

  std::mt19937 rng(seed);
  const Fixture<efg::LinearBasis<2>> linear(rng);
  const Fixture<efg::QuadraticBasis<2>> quadratic(rng);
  register_basis("linear", linear);
  register_basis("quadratic", quadratic);
  const LazyBatchFixture<efg::LinearBasis<2>> linear_exact{efg::RcondMethod::exact},
      linear_estimate{efg::RcondMethod::estimate};
  const LazyBatchFixture<efg::QuadraticBasis<2>> quadratic_exact{efg::RcondMethod::exact},
      quadratic_estimate{efg::RcondMethod::estimate};
  register_batch("linear", "exact", linear_exact);
  register_batch("linear", "estimate", linear_estimate);
  register_batch("quadratic", "exact", quadratic_exact);
  register_batch("quadratic", "estimate", quadratic_estimate);

  // Colours only on a terminal, so that a log file stays plain text.
  CollectingReporter reporter(isatty(STDOUT_FILENO) ? benchmark::ConsoleReporter::OO_ColorTabular
                                                    : benchmark::ConsoleReporter::OO_Tabular);
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  const std::filesystem::path csv_path = std::filesystem::path(out) / "mls.csv";
  std::ofstream csv(csv_path);
  csv << "dim,basis,weight,deriv,search,neighbours,points_per_s\n";
  // Batch comparison: one line per case and kernel, with the ratio to the scalar kernel.
  const std::string load = efg::bench::load_average();
  const std::filesystem::path batch_path = std::filesystem::path(out) / "mls_batch.csv";
  std::ofstream batch_csv;
  for (const auto& r : reporter.results) {
    if (r.what.kernel.empty()) continue;
    if (!batch_csv.is_open()) {
      batch_csv.open(batch_path);
      batch_csv << "basis,rcond,search,kernel,neighbours,scalar_points_per_s,batch_points_per_s,ratio,load\n";
    }
    for (const bool baseline : {false, true}) {
      const double rate = baseline ? r.baseline_points_per_s : r.batch_points_per_s;
      if (!(rate > 0)) continue;
      const char* kernel = baseline ? "batch_baseline" : "batch";
      char line[320];
      std::snprintf(line, sizeof line,
                    "mls_batch basis=%s rcond=%s search=%d kernel=%s neighbours=%.1f scalar_points_per_s=%.3g "
                    "batch_points_per_s=%.3g ratio=%.2f",
                    r.what.basis.c_str(), r.what.rcond.c_str(), r.what.search ? 1 : 0, kernel, r.what.neighbours,
                    r.points_per_s, rate, rate / r.points_per_s);
      std::cout << line << '\n';
      std::snprintf(line, sizeof line, "%s,%s,%d,%s,%.2f,%.4g,%.4g,%.3f,%s", r.what.basis.c_str(),
                    r.what.rcond.c_str(), r.what.search ? 1 : 0, kernel, r.what.neighbours, r.points_per_s, rate,
                    rate / r.points_per_s, load.c_str());
      batch_csv << line << '\n';
    }
  }
  if (batch_csv.is_open()) std::cout << "load average " << load << "; wrote " << batch_path.string() << '\n';
  for (const auto& r : reporter.results) {
    if (!r.what.kernel.empty()) continue;
    char line[256];
    std::snprintf(line, sizeof line, "mls dim=2 basis=%s deriv=%d neighbours=%.1f search=%d points_per_s=%.3g",
                  r.what.basis.c_str(), r.what.deriv, r.what.neighbours, r.what.search ? 1 : 0, r.points_per_s);
    std::cout << line << '\n';
    std::snprintf(line, sizeof line, "2,%s,%s,%d,%d,%.2f,%.4g", r.what.basis.c_str(), r.what.weight.c_str(),
                  r.what.deriv, r.what.search ? 1 : 0, r.what.neighbours, r.points_per_s);
    csv << line << '\n';
  }
  if (!csv) {
    std::cerr << "bench/mls: could not write " << csv_path << '\n';
    return 1;
  }
  std::cout << "wrote " << csv_path.string() << '\n';
  return 0;
}
