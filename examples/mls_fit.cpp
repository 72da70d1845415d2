// mls_fit: the MLS approximation of a known smooth function on scattered nodes, at increasing
// node counts: error against run time.
//
// Nodes: a jittered n x n grid in the unit square (fixed seed), supports by the seed's eq. 14.
// Nodal values are samples of Franke's function f, and u^h(x) = sum_I phi_I(x) f(x_I) is
// evaluated by batch at fixed random test points and compared with f. A linear basis converges
// like h^2, a quadratic basis like h^3. Times: shape_s (batch shape functions, covering search
// included) and total_s (cloud, supports, shape functions, u^h and errors) are wall-clock;
// cpu_s is the processor time of total_s. Run without arguments for the default study; --csv
// also writes the table to <out>/mls_fit.csv for bench/plot.py (--out, default: the working
// directory).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "program_options.hpp"

#include "efg/efg.hpp"

namespace {

/// Franke's test function on [0, 1]^2 (smooth, with two bumps and a dip).
double franke(double x, double y) {
  const double a = 0.75 * std::exp(-(std::pow(9 * x - 2, 2) + std::pow(9 * y - 2, 2)) / 4);
  const double b = 0.75 * std::exp(-std::pow(9 * x + 1, 2) / 49 - (9 * y + 1) / 10);
  const double c = 0.5 * std::exp(-(std::pow(9 * x - 7, 2) + std::pow(9 * y - 3, 2)) / 4);
  const double d = 0.2 * std::exp(-std::pow(9 * x - 4, 2) - std::pow(9 * y - 7, 2));
  return a + b + c - d;
}

struct Settings {
  std::string basis = "both";
  std::string weight = "cubic";
  long max_nodes = 320 * 320;
  int threads = efg::programs::default_threads;
  int test_points = 100000;
  std::uint32_t seed = 2003;
  bool csv = false;
  std::string out = ".";
};

struct Row {
  std::string basis, weight;
  long nodes = 0;
  double h = 0, max_err = 0, rms_err = 0, rate = 0, shape_s = 0, total_s = 0, cpu_s = 0;
  bool has_rate = false;
};

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// A jittered side x side grid on [0, 1]^2: interior nodes move by up to 0.3 h per axis.
efg::NodeCloud<2>::Points jittered_grid(int side, std::mt19937& rng) {
  const double h = 1.0 / (side - 1);
  std::uniform_real_distribution<double> jitter(-0.3 * h, 0.3 * h);
  efg::NodeCloud<2>::Points nodes(2, static_cast<efg::Index>(side) * side);
  for (int j = 0; j < side; ++j)
    for (int i = 0; i < side; ++i) {
      const efg::Index c = static_cast<efg::Index>(j) * side + i;
      nodes(0, c) = i * h + (i > 0 && i < side - 1 ? jitter(rng) : 0.0);
      nodes(1, c) = j * h + (j > 0 && j < side - 1 ? jitter(rng) : 0.0);
    }
  return nodes;
}

/// One fit: build the cloud, evaluate shape functions at the test points, compare u^h with f.
template <class Basis, class Weight>
Row fit(int side, const Weight& weight, const std::string& weight_name, const efg::NodeCloud<2>::Points& test,
        const Settings& settings) {
  using MLS = efg::MLSApproximant<Basis, Weight>;
  std::mt19937 rng(settings.seed + static_cast<std::uint32_t>(side));
  const auto t0 = Clock::now();
  const std::clock_t cpu0 = std::clock();
  efg::SupportRule rule;
  // About 12 (linear) and 27 (quadratic) covering nodes, enough at the corners too.
  rule.dmax = Basis::order == 1 ? 1.83 : 2.09;
  rule.neighbours = Basis::size;
  auto positions = jittered_grid(side, rng);
  Eigen::VectorXd u(positions.cols());
  for (efg::Index I = 0; I < positions.cols(); ++I) u[I] = franke(positions(0, I), positions(1, I));
  const MLS mls(efg::make_node_cloud<2>(std::move(positions), rule), weight);

  const auto t_shape = Clock::now();
  const efg::ShapeTable<2> table = mls.evaluate_batch(test, 0, settings.threads);
  const double shape_s = seconds_since(t_shape);

  double max_err = 0, sum_sq = 0;
  for (efg::Index p = 0; p < table.point_count(); ++p) {
    double uh = 0;
    for (efg::Index e = table.begin(p); e < table.end(p); ++e) uh += table.value(e) * u[table.node(e)];
    const double err = std::abs(uh - franke(test(0, p), test(1, p)));
    max_err = std::max(max_err, err);
    sum_sq += err * err;
  }
  Row row;
  row.basis = Basis::order == 1 ? "linear" : "quadratic";
  row.weight = weight_name;
  row.nodes = static_cast<long>(side) * side;
  row.h = 1.0 / (side - 1);
  row.max_err = max_err;
  row.rms_err = std::sqrt(sum_sq / static_cast<double>(table.point_count()));
  row.shape_s = shape_s;
  row.total_s = seconds_since(t0);
  // Processor time of all threads: unlike wall time, not inflated when other jobs share the cores.
  row.cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  return row;
}

template <class Basis, class Weight>
void study(const Weight& weight, const std::string& weight_name, const efg::NodeCloud<2>::Points& test,
           const Settings& settings, std::vector<Row>& rows) {
  const Row* previous = nullptr;
  for (int side = 10; static_cast<long>(side) * side <= settings.max_nodes; side *= 2) {
    rows.push_back(fit<Basis>(side, weight, weight_name, test, settings));
    Row& row = rows.back();
    if (previous) {
      row.rate = std::log(previous->rms_err / row.rms_err) / std::log(previous->h / row.h);
      row.has_rate = true;
    }
    std::printf("%9ld  %-9s  %-8s  %10.3e  %10.3e  %5s  %9.4f  %9.4f  %9.4f\n", row.nodes, row.basis.c_str(),
                row.weight.c_str(), row.max_err, row.rms_err,
                row.has_rate ? std::to_string(row.rate).substr(0, 4).c_str() : "-", row.shape_s, row.total_s,
                row.cpu_s);
    std::fflush(stdout);
    previous = &rows.back();
  }
}

template <class Weight>
void run_weight(const Weight& weight, const std::string& name, const efg::NodeCloud<2>::Points& test,
                const Settings& settings, std::vector<Row>& rows) {
  rows.reserve(32);
  if (settings.basis == "linear" || settings.basis == "both")
    study<efg::LinearBasis<2>>(weight, name, test, settings, rows);
  if (settings.basis == "quadratic" || settings.basis == "both")
    study<efg::QuadraticBasis<2>>(weight, name, test, settings, rows);
}

}  // namespace

int main(int argc, char** argv) {
  Settings settings;
  CLI::App app{"MLS fit of Franke's function on jittered nodes in the unit square: error against run time"};
  efg::programs::show_defaults(app);
  app.add_option("--basis", settings.basis, "linear, quadratic or both")
      ->check(CLI::IsMember({"linear", "quadratic", "both"}))
      ->capture_default_str();
  app.add_option("--weight", settings.weight, "cubic, quartic or gaussian")
      ->check(CLI::IsMember({"cubic", "quartic", "gaussian"}))
      ->capture_default_str();
  app.add_option("--max-nodes", settings.max_nodes, "largest node count (grids of 10^2, 20^2, 40^2, ...)")
      ->check(CLI::Range(100L, 10000000L))
      ->capture_default_str();
  efg::programs::add_threads_option(app, settings.threads, "threads for the batch evaluation");
  app.add_option("--test-points", settings.test_points, "random test points where the error is measured")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  app.add_option("--seed", settings.seed, "seed of the node jitter and of the test points")->capture_default_str();
  app.add_flag("--csv", settings.csv, "also write the table to mls_fit.csv in --out");
  efg::programs::add_output_option(app, settings.out, "mls_fit.csv (with --csv)");
  CLI11_PARSE(app, argc, argv);

  try {
    std::mt19937 rng(settings.seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    efg::NodeCloud<2>::Points test(2, settings.test_points);
    for (efg::Index p = 0; p < test.cols(); ++p) test.col(p) << unit(rng), unit(rng);

    std::printf("MLS fit of Franke's function on [0,1]^2, %d test points, %d thread(s)\n", settings.test_points,
                settings.threads);
    std::printf("%9s  %-9s  %-8s  %10s  %10s  %5s  %9s  %9s  %9s\n", "nodes", "basis", "weight", "max_err",
                "rms_err", "rate", "shape_s", "total_s", "cpu_s");
    std::vector<Row> rows;
    if (settings.weight == "cubic")
      run_weight(efg::CubicSpline{}, "cubic", test, settings, rows);
    else if (settings.weight == "quartic")
      run_weight(efg::QuarticSpline{}, "quartic", test, settings, rows);
    else
      run_weight(efg::TruncatedGaussian{}, "gaussian", test, settings, rows);
    if (rows.empty()) {
      std::cerr << "mls_fit: --max-nodes " << settings.max_nodes << " allows no grid; expected at least 100\n";
      return 1;
    }

    if (settings.csv) {
      const std::string path = (std::filesystem::path(settings.out) / "mls_fit.csv").string();
      std::ofstream csv(path);
      csv << "basis,weight,nodes,h,max_err,rms_err,rate,shape_s,total_s,cpu_s,test_points,threads\n";
      csv.precision(6);
      for (const Row& r : rows)
        csv << r.basis << ',' << r.weight << ',' << r.nodes << ',' << r.h << ',' << r.max_err << ',' << r.rms_err
            << ',' << (r.has_rate ? std::to_string(r.rate) : "") << ',' << r.shape_s << ',' << r.total_s << ','
            << r.cpu_s << ',' << settings.test_points << ',' << settings.threads << '\n';
      if (!csv) {
        std::cerr << "mls_fit: could not write " << path << '\n';
        return 1;
      }
      std::printf("wrote %s\n", path.c_str());
    }
    const Row& last = rows.back();
    std::printf("mls_fit basis=%s nodes=%ld rms_err=%.3e time_s=%.3f\n", last.basis.c_str(), last.nodes,
                last.rms_err, last.total_s);
  } catch (const std::exception& e) {
    std::cerr << "mls_fit: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
