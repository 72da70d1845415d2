// bench/snake: the EFG snake against the finite-difference baseline: segmentation error against
// run time on the synthetic phantoms.
//
// Input: disk, ellipse and U-shape phantoms (vision/phantoms.hpp) at 256^2 with noise at 20, 10,
// 5 and 0 dB SNR (fixed seed), edge map sigma = 2, GVF mu = 0.2 (tolerance 1e-6). Initial
// contour: the circle of radius 0.45 * 256 around the image centre. Both snakes run with the
// default SnakeOptions (alpha = beta = 0.1, gamma = 0.5, kappa = 3, tolerance 0.01 px) at
// particle spacings 1.5, 3 and 6 px (adaptivity bounds spacing / 2 and 2 * spacing).
// Timed: the snake alone (the GVF is computed once per image, timed separately), best of 3.
//
// Output: one line per run,
//   snake image=u snr_db=5 method=efg spacing=3 particles=259 iterations=1287 converged=1 dice=0.993
//         hausdorff_px=1.52 mean_dist_px=0.25 time_s=0.21 cpu_s=0.20
// (time_s wall clock, cpu_s this thread's CPU time: they differ when other processes share the
// core), the same in <out>/snake.csv (--out, default: the working directory; snake_5db.csv: the
// 5 dB rows), and snake.png there: at 5 dB, mean contour distance against CPU time per method and image, one
// point per spacing (bench/plot.py). Target: the EFG snake on a
// 256^2 image converges in under 50 ms after the GVF.

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench_common.hpp"

#include "efg/apps/snake.hpp"
#include "efg/vision/gvf.hpp"
#include "efg/vision/metrics.hpp"
#include "efg/vision/phantoms.hpp"

namespace {

namespace vision = efg::vision;
namespace apps = efg::apps;

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Row {
  std::string image, method;
  double snr_db = 0, spacing = 0;
  long particles = 0;
  int iterations = 0, adaptations = 0;
  bool converged = false;
  double dice = 0, hausdorff = 0, mean = 0, time_s = 0, cpu_s = 0, gvf_s = 0;
};

int run_main(int argc, char** argv) {
  CLI::App app{"EFG snake against the finite-difference snake: error against run time on synthetic phantoms"};
  efg::programs::show_defaults(app);
  std::string out;
  int threads = 0;
  bool no_plot = false;
  efg::programs::add_output_option(app, out, "snake.csv, snake_5db.csv and snake.png");
  efg::programs::add_single_thread_option(app, threads, "the snakes are timed on one thread");
  app.add_flag("--no-plot", no_plot, "do not draw snake.png");
  CLI11_PARSE(app, argc, argv);

  const efg::Index n = 256;
  const Eigen::Vector2d centre((n - 1) / 2.0, (n - 1) / 2.0);
  const std::vector<std::pair<std::string, vision::Phantom>> phantoms{
      {"disk", vision::disk_phantom(n, n, centre, 0.3 * n)},
      {"ellipse", vision::ellipse_phantom(n, n, centre, 0.35 * n, 0.2 * n, 0.3)},
      {"u", vision::u_shape_phantom(n, n, vision::UShape::centred(n, n))}};
  const Eigen::Matrix2Xd initial = apps::circle_contour(centre, 0.45 * n, 100);
  const double snrs[] = {20.0, 10.0, 5.0, 0.0};
  std::vector<Row> rows;
  efg::programs::Progress progress("snake", phantoms.size() * std::size(snrs));
  for (const auto& [name, phantom] : phantoms) {
    for (double snr : snrs) {
      const auto item = progress.item();
      const Eigen::ArrayXXd noisy = vision::add_gaussian_noise(phantom.image, snr, 20031014);
      const auto g0 = std::chrono::steady_clock::now();
      const vision::GVFResult gvf =
          vision::gradient_vector_flow(vision::edge_map(noisy, 2.0), vision::GVFOptions{0.2, 1e-6, 200});
      const double gvf_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - g0).count();
      const apps::FieldForce force(gvf.field);
      for (double spacing : {1.5, 3.0, 6.0}) {
        apps::SnakeOptions o;
        o.spacing = spacing;
        o.min_spacing = spacing / 2;
        o.max_spacing = 2 * spacing;
        for (const std::string method : {"efg", "fd"}) {
          apps::SnakeResult best;
          double cpu = 1e300, wall = 1e300;
          for (int rep = 0; rep < 3; ++rep) {
            const double c0 = thread_cpu_seconds();
            apps::SnakeResult r = method == "efg" ? apps::efg_snake(initial, force, force.domain(), o)
                                                  : apps::fd_snake(initial, force, force.domain(), o);
            cpu = std::min(cpu, thread_cpu_seconds() - c0);
            wall = std::min(wall, r.time_s);
            best = std::move(r);
          }
          const vision::Contour c = apps::to_contour(best.contour);
          Row row;
          row.image = name;
          row.method = method;
          row.snr_db = snr;
          row.spacing = spacing;
          row.particles = static_cast<long>(best.particles.cols());
          row.iterations = best.iterations;
          row.adaptations = best.adaptations;
          row.converged = best.converged;
          row.dice = vision::dice(vision::rasterize(c, n, n), phantom.mask);
          row.hausdorff = vision::hausdorff_distance(c, phantom.contours[0]);
          row.mean = vision::mean_contour_distance(c, phantom.contours[0]);
          row.time_s = wall;
          row.cpu_s = cpu;
          row.gvf_s = gvf_s;
          std::printf("snake image=%s snr_db=%g method=%s spacing=%g particles=%ld iterations=%d adaptations=%d "
                      "converged=%d dice=%.4f hausdorff_px=%.2f mean_dist_px=%.3f time_s=%.4f cpu_s=%.4f "
                      "gvf_s=%.3f\n",
                      name.c_str(), snr, method.c_str(), spacing, row.particles, row.iterations, row.adaptations,
                      row.converged ? 1 : 0, row.dice, row.hausdorff, row.mean, row.time_s, row.cpu_s, gvf_s);
          std::fflush(stdout);
          rows.push_back(row);
        }
      }
    }
  }

  const std::filesystem::path dir(out);
  const std::filesystem::path csv = dir / "snake.csv", csv5 = dir / "snake_5db.csv";
  for (const auto& [path, only_5db] : {std::pair{csv, false}, std::pair{csv5, true}}) {
    std::ofstream file(path);
    file << "image,snr_db,method,spacing,particles,iterations,adaptations,converged,dice,hausdorff_px,mean_dist_px,"
            "time_s,cpu_s,gvf_s\n";
    for (const Row& r : rows) {
      if (only_5db && r.snr_db != 5.0) continue;
      file << r.image << ',' << r.snr_db << ',' << r.method << ',' << r.spacing << ',' << r.particles << ','
           << r.iterations << ',' << r.adaptations << ',' << (r.converged ? 1 : 0) << ',' << r.dice << ','
           << r.hausdorff << ',' << r.mean << ',' << r.time_s << ',' << r.cpu_s << ',' << r.gvf_s << '\n';
    }
    if (!file) {
      std::fprintf(stderr, "bench/snake: writing %s failed\n", path.c_str());
      return 1;
    }
  }
  std::printf("wrote %s and %s\n", csv.c_str(), csv5.c_str());
  if (no_plot) return 0;
  const std::filesystem::path png = dir / "snake.png";
  if (!efg::bench::run_plot("plot.py", "'" + csv5.string() + "' --x cpu_s --y mean_dist_px --group method,image --out '" +
                                           png.string() +
                                           "' --title 'snake 256^2, 5 dB: error vs CPU time (spacing 6, 3, 1.5 px)'"))
    return 1;
  std::printf("wrote %s\n", png.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return efg::bench::guarded_main("snake", run_main, argc, argv); }
