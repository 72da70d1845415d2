// The elastic annulus (efg/apps/annulus.hpp) on a ring phantom: with no arguments a 128 x 128
// circular ring (inner radius 26 px, wall 12 px) at 5 dB, initial contours 15 % inside / outside
// the true ones; --method fem runs the P1 baseline. Writes into --out (default: the working
// directory) annulus.png (image; the true contours blue, the initial ones red, the final inner
// green and outer orange, the nodes as yellow dots; a legend) and annulus.csv (boundary, x, y of
// the final particles); the last line printed is
//   annulus method=efg nodes=... iterations=... dice=... mcd_inner_px=... mcd_outer_px=... hausdorff_px=... time_s=...
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "program_options.hpp"

#include "efg/apps/annulus.hpp"
#include "efg/vision/image.hpp"
#include "efg/vision/ring_phantoms.hpp"

namespace {

namespace vision = efg::vision;
namespace apps = efg::apps;

vision::Contour scaled(const vision::Contour& c, const Eigen::Vector2d& centre, double s, const Eigen::Vector2d& offset) {
  vision::Contour out;
  for (std::size_t k = 0; k < c.size(); k += 8) out.push_back(centre + offset + s * (c[k] - centre));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Elastic annulus segmentation of a ring phantom (Liu & Shi, eq. 29)"};
  efg::programs::show_defaults(app);
  int threads = 0;
  std::string method = "efg", out = ".";
  double snr = 5, inner_scale = 0.85, outer_scale = 1.15, offset_x = 0;
  vision::RingShape shape;
  shape.centre = {64, 64};
  shape.inner_x = shape.inner_y = 26;
  shape.wall = 12;
  Eigen::Index size = 128;
  apps::AnnulusOptions options;
  apps::AnnulusForceOptions forces;
  app.add_option("--method", method, "efg, or fem (the P1 baseline on the initial mesh, never remeshed)")
      ->check(CLI::IsMember({"efg", "fem"}))
      ->capture_default_str();
  efg::programs::add_output_option(app, out, "annulus.png and annulus.csv");
  efg::programs::add_single_thread_option(app, threads, "the annulus runs on one thread");
  app.add_option("--snr", snr, "SNR of the added noise, dB (inf: none)")->capture_default_str();
  app.add_option("--size", size, "image side, px")->capture_default_str();
  app.add_option("--inner-x", shape.inner_x, "inner semi-axis along x, px")->capture_default_str();
  app.add_option("--inner-y", shape.inner_y, "inner semi-axis along y, px")->capture_default_str();
  app.add_option("--wall", shape.wall, "mean wall thickness, px")->capture_default_str();
  app.add_option("--wall-variation", shape.wall_variation, "relative variation of the thickness")->capture_default_str();
  app.add_option("--inner-scale", inner_scale, "initial inner contour / true one")->capture_default_str();
  app.add_option("--outer-scale", outer_scale, "initial outer contour / true one")->capture_default_str();
  app.add_option("--offset-x", offset_x, "shift of both initial contours along x, px")->capture_default_str();
  app.add_option("--E", options.E, "Young's modulus (regulariser)")->capture_default_str();
  app.add_option("--gamma", options.gamma, "boundary viscosity")->capture_default_str();
  app.add_option("--kappa", options.kappa, "image-force weight")->capture_default_str();
  app.add_option("--spacing", options.spacing, "node spacing, px")->capture_default_str();
  app.add_option("--tolerance", options.tolerance, "convergence tolerance, px")->capture_default_str();
  app.add_option("--max-iterations", options.max_iterations, "iteration limit")->capture_default_str();
  app.add_flag("!--no-refine", options.refine, "keep the initial cloud (no node refinement)");
  app.add_option("--rebuild-after", options.rebuild_after, "node movement (in spacings) that triggers a new K (0: every step)")
      ->capture_default_str();
  app.add_option("--sigma", forces.sigma, "edge-map smoothing, px")->capture_default_str();
  app.add_option("--mu", forces.gvf.mu, "GVF regularisation")->capture_default_str();
  app.add_option("--saturation", forces.saturation, "force saturation")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    shape.centre = Eigen::Vector2d::Constant(static_cast<double>(size) / 2);
    const vision::Phantom ph = vision::ring_shape_phantom(size, size, shape);
    const Eigen::ArrayXXd image = std::isfinite(snr) ? vision::add_gaussian_noise(ph.image, snr, 11) : ph.image;
    const std::vector<vision::Contour> truth = vision::ring_contours(shape);
    const vision::Contour inner = scaled(truth[0], shape.centre, inner_scale, {offset_x, 0});
    const vision::Contour outer = scaled(truth[1], shape.centre, outer_scale, {offset_x, 0});
    const apps::AnnulusResult r = method == "fem" ? apps::segment_annulus_fem(image, inner, outer, options, forces)
                                                  : apps::segment_annulus(image, inner, outer, options, forces);
    const apps::AnnulusMetrics m = apps::annulus_metrics(r, truth[0], truth[1], ph.mask);

    const vision::Rgb truth_colour{0, 170, 255}, initial_colour{255, 40, 40}, inner_colour{40, 220, 40},
        outer_colour{255, 140, 0}, node_colour{255, 230, 0};
    // Drawn in this order: nodes under the wide result lines, the truth thin on top.
    vision::Contour nodes;
    for (Eigen::Index i = 0; i < r.nodes.cols(); ++i) nodes.push_back(r.nodes.col(i));
    const std::vector<vision::OverlayCurve> curves{{inner, true, initial_colour, 1, 0, "initial contours"},
                                                   {outer, true, initial_colour, 1, 0, "initial contours"},
                                                   {nodes, false, node_colour, 0, 2, "nodes"},
                                                   {r.inner, true, inner_colour, 3, 0, "inner result"},
                                                   {r.outer, true, outer_colour, 3, 0, "outer result"},
                                                   {truth[0], true, truth_colour, 1, 0, "ground truth"},
                                                   {truth[1], true, truth_colour, 1, 0, "ground truth"}};
    std::filesystem::create_directories(out);
    const std::string prefix = (std::filesystem::path(out) / "annulus").string();
    vision::save_overlay(prefix + ".png", image.cwiseMax(0.0).cwiseMin(1.0), curves, 4);
    std::ofstream csv(prefix + ".csv");
    EFG_REQUIRE(csv.good(), "annulus: cannot write '", prefix, ".csv'");
    csv << "boundary,x,y\n";
    for (const auto& p : r.inner) csv << "inner," << p.x() << ',' << p.y() << '\n';
    for (const auto& p : r.outer) csv << "outer," << p.x() << ',' << p.y() << '\n';
    std::printf("stop=%s refinements=%d rebuilds=%d last_movement_px=%.3g times_s: forces %.3f setup %.3f assembly %.3f solve %.3f "
                "update %.3f\n",
                apps::to_string(r.stop), r.refinements, r.rebuilds, r.movement, r.times.forces, r.times.setup, r.times.assembly,
                r.times.solve, r.times.update);
    std::printf("annulus method=%s nodes=%td iterations=%d dice=%.4f mcd_inner_px=%.3f mcd_outer_px=%.3f "
                "hausdorff_px=%.3f time_s=%.3f\n",
                method.c_str(), r.nodes.cols(), r.iterations, m.dice, m.mcd_inner, m.mcd_outer, m.hausdorff(),
                r.times.total);
  } catch (const efg::Error& e) {
    std::cerr << e.what() << '\n';
    return 1;
  }
  return 0;
}
