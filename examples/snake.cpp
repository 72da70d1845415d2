// snake: the EFG active contour of the seed's §3.1.1 (or the FD baseline) on an image.
//
// With no arguments it segments a built-in synthetic image (the U-shape of Xu & Prince at
// 5 dB SNR, 128 x 128) whose ground truth is known, so it also prints Dice, Hausdorff and mean
// contour distance. With --image it runs on a file (PNG, JPEG, PGM, TIFF). The external force
// is the gradient vector flow of the edge map |grad(G_sigma * I)|^2. The initial contour is a
// circle (--circle cx,cy,r; default: centred, radius 0.45 of the smaller side) or a CSV file of
// x,y points (--init). Writes into --out (default: the working directory) snake.png (image with
// the initial contour in red, the final one in green, its particles as yellow dots, the true
// contour of a phantom in blue, and a legend) and snake.csv
// (the final contour, x,y per line). The last line printed sums the run up, e.g.
//   snake method=efg particles=64 iterations=120 dice=0.97 hausdorff_px=1.8 mean_dist_px=0.6 time_s=0.03

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "program_options.hpp"

#include "efg/apps/snake.hpp"
#include "efg/vision/gvf.hpp"
#include "efg/vision/image.hpp"
#include "efg/vision/metrics.hpp"
#include "efg/vision/phantoms.hpp"

namespace {

namespace vision = efg::vision;
namespace apps = efg::apps;

/// x,y per line; blank lines and lines that do not start with a number (a header) are skipped.
Eigen::Matrix2Xd read_points(const std::string& path) {
  std::ifstream in(path);
  EFG_REQUIRE(in.good(), "snake: cannot open the initial contour file '", path, "'");
  std::vector<Eigen::Vector2d> points;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    for (char& c : line)
      if (c == ',' || c == ';' || c == '\t') c = ' ';
    std::istringstream fields(line);
    double x = 0, y = 0;
    if (!(fields >> x)) continue;  // header or blank
    EFG_REQUIRE(static_cast<bool>(fields >> y), "snake: line ", number, " of '", path,
                "' has one number, expected x,y");
    points.emplace_back(x, y);
  }
  EFG_REQUIRE(points.size() >= 2, "snake: '", path, "' holds ", points.size(), " point(s), expected at least 2");
  return apps::to_matrix(points);
}

void write_points(const std::string& path, const Eigen::Matrix2Xd& points) {
  std::ofstream out(path);
  EFG_REQUIRE(out.good(), "snake: cannot write '", path, "'");
  out << "x,y\n";
  out.precision(10);
  for (efg::Index j = 0; j < points.cols(); ++j) out << points(0, j) << ',' << points(1, j) << '\n';
  EFG_REQUIRE(out.good(), "snake: writing '", path, "' failed");
}

}  // namespace

int main(int argc, char** argv) {
  std::string image_path, init_path, phantom = "u", method = "efg", ends = "closed", out = ".";
  std::vector<double> circle;
  int size = 128, scale = 4;
  double snr_db = 5, sigma = 2, mu = 0.2;
  std::uint64_t seed = 7;
  apps::SnakeOptions options;
  apps::EfgSnakeOptions efg_options;

  CLI::App app{"EFG (or finite-difference) active contour driven by gradient vector flow"};
  efg::programs::show_defaults(app);
  int threads = 0;
  app.add_option("--image", image_path, "image file (PNG, JPEG, PGM, TIFF); default: a synthetic phantom");
  app.add_option("--phantom", phantom, "built-in image when no --image: disk, ellipse or u")
      ->check(CLI::IsMember({"disk", "ellipse", "u"}))
      ->capture_default_str();
  app.add_option("--size", size, "phantom side in pixels")->check(CLI::Range(32, 4096))->capture_default_str();
  app.add_option("--snr", snr_db, "phantom noise, SNR in dB")->capture_default_str();
  app.add_option("--seed", seed, "phantom noise seed")->capture_default_str();
  app.add_option("--circle", circle, "initial circle cx,cy,r (pixels); default: centred, radius 0.45 of the smaller side")
      ->delimiter(',')
      ->expected(3)
      ->default_str("");
  app.add_option("--init", init_path, "initial contour as a CSV file of x,y points")->excludes("--circle");
  app.add_option("--method", method, "efg or fd")->check(CLI::IsMember({"efg", "fd"}))->capture_default_str();
  app.add_option("--ends", ends, "closed, fixed or free (open contours)")
      ->check(CLI::IsMember({"closed", "fixed", "free"}))
      ->capture_default_str();
  app.add_option("--alpha", options.alpha, "tension w1 per px of arc length")->capture_default_str();
  app.add_option("--beta", options.beta, "rigidity w2")->capture_default_str();
  app.add_option("--gamma", options.gamma, "viscosity (inverse time step)")->capture_default_str();
  app.add_option("--kappa", options.kappa, "external force weight")->capture_default_str();
  app.add_option("--spacing", options.spacing, "target particle spacing, px")->capture_default_str();
  app.add_option("--min-spacing", options.min_spacing, "particles closer are removed, px")->capture_default_str();
  app.add_option("--max-spacing", options.max_spacing, "particles are added beyond, px")->capture_default_str();
  app.add_option("--tolerance", options.tolerance, "stop when no point moves more (px per step)")
      ->capture_default_str();
  app.add_option("--max-iterations", options.max_iterations, "iteration limit")->capture_default_str();
  app.add_option("--dmax", efg_options.dmax, "EFG support scaling (eq. 14)")->capture_default_str();
  app.add_option("--sigma", sigma, "edge map blur, px")->capture_default_str();
  app.add_option("--mu", mu, "GVF regularisation")->capture_default_str();
  efg::programs::add_output_option(app, out, "snake.png and snake.csv");
  efg::programs::add_single_thread_option(app, threads, "the snake runs on one thread");
  app.add_option("--scale", scale, "overlay magnification")->check(CLI::Range(1, 16))->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    options.ends = ends == "closed" ? apps::ContourEnds::closed
                                    : (ends == "fixed" ? apps::ContourEnds::fixed : apps::ContourEnds::free);
    Eigen::ArrayXXd image;
    std::optional<vision::Phantom> truth;
    if (!image_path.empty()) {
      image = vision::load_image(image_path);
    } else {
      const efg::Index n = size;
      const Eigen::Vector2d c((n - 1) / 2.0, (n - 1) / 2.0);
      truth = phantom == "disk"      ? vision::disk_phantom(n, n, c, 0.3 * n)
              : phantom == "ellipse" ? vision::ellipse_phantom(n, n, c, 0.35 * n, 0.2 * n, 0.3)
                                     : vision::u_shape_phantom(n, n, vision::UShape::centred(n, n));
      image = vision::add_gaussian_noise(truth->image, snr_db, seed);
    }
    Eigen::Matrix2Xd initial;
    if (!init_path.empty()) {
      initial = read_points(init_path);
    } else {
      const double rows = static_cast<double>(image.rows()), cols = static_cast<double>(image.cols());
      const Eigen::Vector2d centre = circle.empty() ? Eigen::Vector2d((cols - 1) / 2, (rows - 1) / 2)
                                                    : Eigen::Vector2d(circle[0], circle[1]);
      const double radius = circle.empty() ? 0.45 * std::min(rows, cols) : circle[2];
      initial = apps::circle_contour(centre, radius, 100);
    }

    const auto t0 = std::chrono::steady_clock::now();
    const vision::GVFResult gvf = vision::gradient_vector_flow(vision::edge_map(image, sigma), vision::GVFOptions{mu});
    const double gvf_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("gvf: %ld x %ld, mu=%g, iterations=%d, residual=%.2e, converged=%d, time_s=%.3f\n",
                static_cast<long>(image.cols()), static_cast<long>(image.rows()), mu, gvf.iterations, gvf.residual,
                gvf.converged ? 1 : 0, gvf_s);
    const apps::FieldForce force(gvf.field);
    const apps::SnakeResult result = method == "efg"
                                         ? apps::efg_snake(initial, force, force.domain(), options, efg_options)
                                         : apps::fd_snake(initial, force, force.domain(), options);

    const bool closed = options.ends == apps::ContourEnds::closed;
    std::filesystem::create_directories(out);
    const std::string output = (std::filesystem::path(out) / "snake").string();
    // Drawn in this order: the truth (when known) last, as a thin line over the wider result.
    std::vector<vision::OverlayCurve> curves{
        {apps::to_contour(initial), closed, vision::Rgb{255, 40, 40}, 1, 0, "initial contour"},
        {apps::to_contour(result.contour), closed, vision::Rgb{40, 220, 40}, 3, 0, "final snake"},
        {apps::to_contour(result.particles), closed, vision::Rgb{255, 220, 0}, 0, std::clamp(scale / 2, 1, 4),
         "particles"}};
    if (truth)
      for (const vision::Contour& c : truth->contours)
        curves.push_back({c, true, vision::Rgb{0, 170, 255}, 1, 0, "ground truth"});
    vision::save_overlay(output + ".png", image.cwiseMax(0.0).cwiseMin(1.0), curves, scale);
    write_points(output + ".csv", result.contour);
    std::printf("wrote %s.png and %s.csv; stop=%s, adaptations=%d, last movement %.3g px\n", output.c_str(),
                output.c_str(), apps::to_string(result.stop), result.adaptations, result.movement);

    std::ostringstream line;
    line << "snake method=" << result.method << " particles=" << result.particles.cols()
         << " iterations=" << result.iterations;
    if (truth && closed) {
      const vision::Contour c = apps::to_contour(result.contour);
      char buf[160];
      std::snprintf(buf, sizeof buf, " dice=%.3f hausdorff_px=%.2f mean_dist_px=%.2f",
                    vision::dice(vision::rasterize(c, image.rows(), image.cols()), truth->mask),
                    vision::hausdorff_distance(c, truth->contours[0]),
                    vision::mean_contour_distance(c, truth->contours[0]));
      line << buf;
    }
    char t[48];
    std::snprintf(t, sizeof t, " time_s=%.4f", result.time_s);
    line << t;
    std::cout << line.str() << std::endl;
  } catch (const std::exception& e) {
    std::cerr << e.what() << '\n';
    return 1;
  }
  return 0;
}
