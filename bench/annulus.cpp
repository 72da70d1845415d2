// bench/annulus: error against run time of the elastic annulus (apps/annulus.hpp) on ring
// phantoms, over node spacings, for EFG with and without refinement and the FEM baseline.
//
// Per case the polarity-split GVF forces are computed once (timed apart: "after GVF" as the
// issue's 50 ms target says); each run is then timed as the CPU time of this process (one
// thread), best of --repeats. Cases: the circular ring (256 px: inner radius 52, wall 24) started
// 15 % inside / outside the true contours, and the 1.6x start, at the SNRs asked for. Errors
// against the phantom's exact contours and mask: mean contour distance of each boundary, their
// mean, Hausdorff, Dice.
// Output: <out>/annulus.csv and annulus.png (mean contour distance against CPU seconds, one line
// per method over the spacings, one panel per case).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench_common.hpp"

#include "efg/apps/annulus.hpp"
#include "efg/vision/ring_phantoms.hpp"

namespace {

using efg::Index;
using efg::bench::load_average;
namespace apps = efg::apps;
namespace vision = efg::vision;

struct Row {
  std::string scenario, method;
  double snr = 0, spacing = 0, rebuild_after = 0;
  Index nodes = 0;
  int iterations = 0, rebuilds = 0, refinements = 0;
  std::string stop;
  double cpu_s = 0, gvf_s = 0;
  apps::AnnulusMetrics metrics;
};

double cpu_seconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

int run_main(int argc, char** argv) {
  CLI::App app{"Error against run time of the elastic annulus on ring phantoms"};
  efg::programs::show_defaults(app);
  std::string out;
  int threads = 0;
  Index size = 256;
  std::vector<double> snrs{5};
  std::vector<double> spacings{4, 6, 8, 12};
  std::vector<std::string> methods{"efg", "efg_no_refine", "efg_every_step", "fem"};
  int repeats = 3;
  bool no_plot = false;
  efg::programs::add_output_option(app, out, "annulus.csv and annulus.png");
  efg::programs::add_single_thread_option(app, threads, "the annulus runs on one thread (CPU-time timings)");
  app.add_option("--size", size, "image side, px (the ring scales with it)")->capture_default_str();
  app.add_option("--snr", snrs, "SNRs, dB")->delimiter(',')->capture_default_str();
  app.add_option("--spacings", spacings, "node spacings, px")->delimiter(',')->capture_default_str();
  app.add_option("--methods", methods, "efg, efg_no_refine, efg_every_step (rebuild_after = 0), fem")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--repeats", repeats, "runs per point; the fastest is kept")->check(CLI::Range(1, 100))->capture_default_str();
  app.add_flag("--no-plot", no_plot, "do not draw annulus.png");
  CLI11_PARSE(app, argc, argv);
  for (const std::string& m : methods)
    EFG_REQUIRE(m == "efg" || m == "efg_no_refine" || m == "efg_every_step" || m == "fem", "bench/annulus: method '", m,
                "'; expected efg, efg_no_refine, efg_every_step or fem");
  EFG_REQUIRE(size >= 64, "bench/annulus: size = ", size, "; expected >= 64");
  std::printf("annulus: %td x %td px, load average %s, one thread\n", size, size, load_average().c_str());

  const double scale = static_cast<double>(size) / 128;
  vision::RingShape shape;
  shape.centre = Eigen::Vector2d::Constant(static_cast<double>(size) / 2);
  shape.inner_x = shape.inner_y = 26 * scale;
  shape.wall = 12 * scale;
  const vision::Phantom phantom = vision::ring_shape_phantom(size, size, shape);
  const std::vector<vision::Contour> truth = vision::ring_contours(shape);
  auto initial = [&](const vision::Contour& c, double s) {
    vision::Contour o;
    for (std::size_t k = 0; k < c.size(); k += 8) o.push_back(shape.centre + s * (c[k] - shape.centre));
    return o;
  };
  const struct {
    const char* name;
    double inner, outer;
  } scenarios[] = {{"x0.85/x1.15", 0.85, 1.15}, {"x1.6", 1.6, 1.6}};

  std::vector<Row> rows;
  efg::programs::Progress progress("annulus", std::size(scenarios) * snrs.size() * spacings.size() * methods.size());
  for (const auto& scenario : scenarios)
    for (double snr : snrs) {
      const Eigen::ArrayXXd image = std::isfinite(snr) ? vision::add_gaussian_noise(phantom.image, snr, 11) : phantom.image;
      const vision::Contour inner = initial(truth[0], scenario.inner), outer = initial(truth[1], scenario.outer);
      const double g0 = cpu_seconds();
      const apps::AnnulusForces forces = apps::annulus_forces(image, apps::detail::centroid(inner));
      const double gvf_s = cpu_seconds() - g0;
      for (double spacing : spacings)
        for (const std::string& method : methods) {
          const auto item = progress.item();
          apps::AnnulusOptions options;
          options.spacing = spacing;
          options.refine = method != "efg_no_refine";
          if (method == "efg_every_step") options.rebuild_after = 0;
          options.image_rows = options.image_cols = size;
          Row row;
          row.scenario = scenario.name;
          row.method = method;
          row.snr = snr;
          row.spacing = spacing;
          row.rebuild_after = options.rebuild_after;
          row.cpu_s = std::numeric_limits<double>::infinity();
          row.gvf_s = gvf_s;
          apps::AnnulusResult r;
          try {
            for (int k = 0; k < repeats; ++k) {
              const double t0 = cpu_seconds();
              r = method == "fem" ? apps::segment_annulus_fem(forces, inner, outer, options)
                                  : apps::segment_annulus(forces, inner, outer, options);
              row.cpu_s = std::min(row.cpu_s, cpu_seconds() - t0);
            }
          } catch (const efg::Error& e) {  // e.g. too few particles for the basis at a coarse spacing
            std::printf("  %s snr %g spacing %g %s: %s\n", scenario.name, snr, spacing, method.c_str(), e.what());
            continue;
          }
          row.nodes = r.nodes.cols();
          row.iterations = r.iterations;
          row.rebuilds = r.rebuilds;
          row.refinements = r.refinements;
          row.stop = apps::to_string(r.stop);
          row.metrics = apps::annulus_metrics(r, truth[0], truth[1], phantom.mask);
          rows.push_back(row);
          std::printf("  %s snr %g spacing %g %s: %td nodes, %d iterations, %d rebuilds, %s, %.4f s, mcd %.3f / %.3f px\n",
                      scenario.name, snr, spacing, method.c_str(), row.nodes, row.iterations, row.rebuilds,
                      row.stop.c_str(), row.cpu_s, row.metrics.mcd_inner, row.metrics.mcd_outer);
          std::fflush(stdout);
        }
    }

  const std::string csv = out + "/annulus.csv";
  std::ofstream f(csv);
  EFG_REQUIRE(f.good(), "bench/annulus: cannot write '", csv, "'");
  f << "scenario,snr,method,spacing_px,rebuild_after,nodes,iterations,rebuilds,refinements,stop,cpu_s,gvf_cpu_s,dice,"
       "mcd_inner_px,mcd_outer_px,mcd_px,hausdorff_px\n";
  for (const Row& r : rows) {
    const double mcd = (r.metrics.mcd_inner + r.metrics.mcd_outer) / 2;
    f << r.scenario << ',' << r.snr << ',' << r.method << ',' << r.spacing << ',' << r.rebuild_after << ',' << r.nodes << ','
      << r.iterations << ',' << r.rebuilds << ',' << r.refinements << ',' << r.stop << ',' << r.cpu_s << ',' << r.gvf_s
      << ',' << r.metrics.dice << ',' << r.metrics.mcd_inner << ',' << r.metrics.mcd_outer << ',' << mcd << ','
      << r.metrics.hausdorff() << '\n';
    std::printf("annulus scenario=%s snr=%g method=%s spacing_px=%g nodes=%td iterations=%d rebuilds=%d stop=%s "
                "cpu_s=%.4f dice=%.4f mcd_px=%.3f hausdorff_px=%.3f\n",
                r.scenario.c_str(), r.snr, r.method.c_str(), r.spacing, r.nodes, r.iterations, r.rebuilds, r.stop.c_str(),
                r.cpu_s, r.metrics.dice, mcd, r.metrics.hausdorff());
  }
  f.close();
  std::printf("wrote %s; load average at the end: %s\n", csv.c_str(), load_average().c_str());
  if (!no_plot) efg::bench::run_plot("plot_annulus.py", "'" + csv + "' '" + out + "'");
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return efg::bench::guarded_main("annulus", run_main, argc, argv); }
