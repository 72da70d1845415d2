// bench/large_deformation: the Fig. 1 experiment of Liu & Shi (ICCV 2003) with an exact answer
// (apps/ring_compression.hpp): a thick ring whose inner radius is driven down by --compression
// in --increments small-strain increments, each compared with the Lamé solution of the body as
// it is. Methods: EFG with the nodes re-seeded at the spacing every increment (efg_refined), EFG
// on the first cloud moved by the increments (efg_moved), P1 FEM on the initial mesh moved by
// the increments (fem_initial), P1 FEM remeshed at the spacing every increment (fem_remeshed);
// plus the radii of the exact sequence (lame).
// Output: <out>/large_deformation.csv (increment, method, a_k, b_k, nodes, rel_l2_err_rr,
// max_err_rr, max_abs_rr, time_s), <out>/large_deformation_map.csv (eps_rr of the last increment,
// exact and computed, per method) and, through plot_large_deformation.py,
// large_deformation.png and large_deformation_map.png. --squeeze: the harder case of
// ring_compression.hpp (the body squeezed into an oval; no map).
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench_common.hpp"

#include "efg/apps/ring_compression.hpp"

namespace {

using efg::bench::load_average;

int run_main(int argc, char** argv) {
  CLI::App app{"EFG with refinement against FEM on the initial mesh under large deformation (a compressed ring)"};
  efg::programs::show_defaults(app);
  int threads = 0;
  std::string out = ".";
  efg::apps::RingCompressionOptions o;
  bool no_plot = false;
  efg::programs::add_output_option(app, out, "the CSVs and PNGs");
  efg::programs::add_single_thread_option(app, threads, "the ring compression runs on one thread");
  app.add_option("--inner", o.a, "initial inner radius")->capture_default_str();
  app.add_option("--outer", o.b, "initial outer radius")->capture_default_str();
  app.add_option("--compression", o.compression, "fraction of the inner radius removed")->capture_default_str();
  app.add_option("--increments", o.increments, "number of equal increments")->capture_default_str();
  app.add_option("--spacing", o.spacing, "EFG node spacing and initial FEM element size")->capture_default_str();
  app.add_option("--squeeze", o.squeeze, "harder case: total pure strain added to the increments (0: none)")
      ->capture_default_str();
  app.add_option("--nu", o.nu, "Poisson's ratio (plane strain)")->capture_default_str();
  bool drop = false, penalty = false;
  app.add_flag("--drop-outside-points", drop, "EFG cut cells: drop the points outside (default: clip the cells)");
  app.add_flag("--penalty", penalty, "EFG inner displacement by penalty (default: Nitsche)");
  app.add_option("--penalty-factor", o.penalty_factor, "relative penalty factor with --penalty")->capture_default_str();
  app.add_flag("--no-plot", no_plot, "do not draw the PNGs");
  CLI11_PARSE(app, argc, argv);
  if (drop) o.cut_cells = efg::CutCellRule::drop_outside_points;
  if (penalty) o.essential = efg::EssentialMethod::penalty;
  std::printf("large_deformation: ring %g..%g, %g %% in %d increments, squeeze %g, spacing %g, load average %s, one thread\n",
              o.a, o.b, 100 * o.compression, o.increments, o.squeeze, o.spacing, load_average().c_str());

  const std::string csv = out + "/large_deformation.csv", map_csv = out + "/large_deformation_map.csv";
  std::ofstream f(csv), m(map_csv);
  EFG_REQUIRE(f.good() && m.good(), "bench/large_deformation: cannot write '", csv, "' or '", map_csv, "'");
  f << "increment,method,a_k,b_k,nodes,rel_l2_err_rr,max_err_rr,max_abs_rr,time_s\n";
  m << "method,ir,it,x,y,eps_rr_exact,eps_rr\n";
  const std::vector<Eigen::Vector2d> radii = efg::apps::lame_radii(o);
  for (int k = 1; k <= o.increments; ++k)
    f << k << ",lame," << radii[static_cast<std::size_t>(k - 1)].x() << ',' << radii[static_cast<std::size_t>(k - 1)].y()
      << ",0,0,0,0,0\n";
  const efg::apps::RingMethod methods[] = {efg::apps::RingMethod::efg_refined, efg::apps::RingMethod::efg_moved,
                                           efg::apps::RingMethod::fem_initial, efg::apps::RingMethod::fem_remeshed};
  efg::programs::Progress progress("large_deformation", std::size(methods));
  for (efg::apps::RingMethod method : methods) {
    const auto item = progress.item();
    const efg::apps::RingCompressionResult r = efg::apps::compress_ring(method, o);
    const char* name = efg::apps::to_string(method);
    for (const efg::apps::RingIncrement& i : r.increments) {
      f << i.increment << ',' << name << ',' << i.a << ',' << i.b << ',' << i.nodes << ',' << i.rel_l2_err_rr << ','
        << i.max_err_rr << ',' << i.max_abs_rr << ',' << i.seconds << '\n';
      std::printf("large_deformation increment=%d method=%s a_k=%.3f b_k=%.3f nodes=%td rel_l2_err_rr=%.4e "
                  "max_err_rr=%.4e max_abs_rr=%.4e time_s=%.3f\n",
                  i.increment, name, i.a, i.b, i.nodes, i.rel_l2_err_rr, i.max_err_rr, i.max_abs_rr, i.seconds);
    }
    for (const efg::apps::RingMapSample& s : r.map)
      m << name << ',' << s.ir << ',' << s.it << ',' << s.x.x() << ',' << s.x.y() << ',' << s.exact << ',' << s.computed
        << '\n';
    std::fflush(stdout);
  }
  f.close();
  m.close();
  std::printf("wrote %s and %s; load average at the end: %s\n", csv.c_str(), map_csv.c_str(), load_average().c_str());
  if (!no_plot) efg::bench::run_plot("plot_large_deformation.py", "'" + csv + "' '" + map_csv + "' '" + out + "'");
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return efg::bench::guarded_main("large_deformation", run_main, argc, argv); }
