// Left-ventricle motion from tagged MRI, end to end (efg/apps/lv_tracking.hpp, the seed's §3.2):
// with no arguments, 16 frames of the 128 x 128 tagged-MRI phantom at SNR 10; the end-diastolic
// wall segmented by the elastic annulus on the harmonic magnitude of frame 0 and refined on the
// blurred wall's profile (Dice 0.92; --true-contours: the phantom's exact contours instead); tag
// crossings and dense harmonic phases tracked; the EFG model, its modal state space and the
// Kalman filter + RTS smoother estimate the
// motion (--model fem: the P1 FEM baseline LVFemModel on the same wall instead of the EFG model);
// errors against the phantom's exact displacement and strain. Writes into --out:
//   fig5_frame0.png            frame 0 with the wall contours, the nodes and the crossings (tag-tag,
//                              tag-boundary), a legend
//   fig6_displacement_KK.png   displacement from frame KK to KK+1 (arrows x 4) for KK = 1, 5, 9, 13
//   fig6_radial_strain_KK.png  E_rr w.r.t. end diastole at frames 1, 5, 9, 13 (one symmetric
//                              blue-white-red scale, colour bar, axes in px)
//   frames.csv                 per frame: crossings, end-point error, strain errors, raw-crossing error
//   lv_series.h5, lv_series.xmf   (with the hdf5 component) the nodes moved to every frame with
//                              their displacement and E_rr, E_cc, E_rc w.r.t. end diastole: a
//                              temporal XDMF collection that ParaView plays and meshio reads
// The last line printed is
//   lv frames=16 nodes=... crossings=... epe_px=... strain_err_pp=... time_s=...
// (strain_err_pp: mean of the radial and circumferential errors, each also printed).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>

#include "program_options.hpp"

#include "efg/apps/lv_tracking.hpp"
#include "efg/apps/tagged_wall.hpp"
#include "efg/vision/image.hpp"
#include "efg/vision/tagged_mri.hpp"
#ifdef EFG_EXAMPLE_HAVE_SPECTRA
#include "efg/dynamics/sparse_modes.hpp"
#endif
#ifdef EFG_EXAMPLE_HAVE_HDF5
#include "efg/io/hdf5.hpp"
#endif

namespace {

namespace vision = efg::vision;
namespace apps = efg::apps;
using efg::Index;

vision::Contour circle(const Eigen::Vector2d& c, double radius, int points) {
  vision::Contour out;
  for (int k = 0; k < points; ++k) {
    const double a = 2 * efg::pi * k / points;
    out.emplace_back(c + radius * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  return out;
}

#ifdef EFG_EXAMPLE_HAVE_HDF5
// Frame k of the series: the model's nodes at X + u_k(X), u_k and the polar Green strain there.
template <class Model>
void write_series(const std::string& path, const Model& model, const apps::LVTrackingResult& r, double snr) {
  efg::io::TimeSeries series;
  series.name = "lv";
  series.attributes["phantom"] = "tagged-MRI phantom, 16 frames, SNR " + std::to_string(snr);
  series.attributes["frame_time"] = "one cardiac cycle in 16 frames; time = frame index";
  series.units["points"] = series.units["displacement"] = "px";
  for (const char* e : {"E_rr", "E_cc", "E_rc"}) series.units[e] = "1 (Green-Lagrange strain w.r.t. end diastole)";
  const Index n = model.nodes().cols();
  for (std::size_t k = 0; k < r.displacement.size(); ++k) {
    Eigen::MatrixXd x(2, n), u(2, n), err(1, n), ecc(1, n), erc(1, n);
    for (Index i = 0; i < n; ++i) {
      const Eigen::Vector2d X = model.nodes().col(i);
      u.col(i) = model.displacement(r.displacement[k], X);
      x.col(i) = X + u.col(i);
      const vision::PolarStrain e = model.polar_strain(r.displacement[k], X);
      err(0, i) = e.radial;
      ecc(0, i) = e.circumferential;
      erc(0, i) = e.shear;
    }
    series.times.push_back(static_cast<double>(k));
    series.points.push_back(x);
    series.fields.push_back({{"displacement", u}, {"E_rr", err}, {"E_cc", ecc}, {"E_rc", erc}});
  }
  efg::io::write_time_series(path, series);
}
#endif

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Left-ventricle motion from a tagged-MRI phantom (Liu & Shi, section 3.2)"};
  efg::programs::show_defaults(app);
  int threads = 0;
  std::string out = ".", estimator = "smoother", model_name = "efg";
#ifdef EFG_EXAMPLE_HAVE_SPECTRA
  std::string modes_by = "lanczos";
#else
  std::string modes_by = "dense";
#endif
  double snr = 10;
  std::uint64_t noise_seed = 1;
  double hypokinesis = 0, hypokinesis_direction_deg = 90;
  Index size = 128;
  bool true_contours = false, full_frame = false;
  double init_inner = -0.25, init_outer = 0.25, magnitude_window = 0.4;
  apps::LVTrackingOptions options;
  efg::programs::add_output_option(app, out, "the figures, frames.csv and the series");
  efg::programs::add_single_thread_option(app, threads, "LV tracking runs on one thread");
  app.add_option("--snr", snr, "signal-to-noise ratio (linear, per channel; inf: none)")->capture_default_str();
  app.add_option("--seed", noise_seed, "seed of the phantom's noise")->capture_default_str();
  app.add_option("--hypokinesis", hypokinesis,
                 "regional dysfunction of the phantom: the weakest sector shortens 1 - this as much (0: axisymmetric)")
      ->capture_default_str();
  app.add_option("--hypokinesis-direction", hypokinesis_direction_deg, "the weakest sector's direction, deg")
      ->capture_default_str();
  app.add_option("--size", size, "image side, px")->capture_default_str();
  app.add_option("--estimator", estimator, "static | kalman | smoother | h_infinity")
      ->check(CLI::IsMember({"static", "kalman", "smoother", "h_infinity"}))
      ->capture_default_str();
  app.add_option("--model", model_name, "efg (the EFG model) | fem (the P1 baseline on the same wall)")
      ->check(CLI::IsMember({"efg", "fem"}))
      ->capture_default_str();
  app.add_option("--gamma", options.h_infinity_gamma, "H-infinity bound (--estimator h_infinity)")->capture_default_str();
  app.add_option("--spacing", options.model.spacing, "node spacing, px")->capture_default_str();
  app.add_option("--modes", options.model.modes, "modes of the reduced model")->capture_default_str();
  app.add_option("--modes-by", modes_by,
                 "dense (Eigen's generalized eigensolver, O(n^3)) | lanczos (Spectra's shift-invert Lanczos; "
                 "needs the spectra component)")
      ->check(CLI::IsMember({"dense", "lanczos"}))
      ->capture_default_str();
  app.add_option("--force-noise", options.force_noise, "modal force noise density")->capture_default_str();
  std::string ritz = apps::to_string(options.ritz);
  app.add_option("--ritz", ritz,
                 "added to the lowest modes: none | wall_loads (static responses to wall pressure and traction) | "
                 "wall_kinematics (thick-walled cylinder fields)")
      ->check(CLI::IsMember({"none", "wall_loads", "wall_kinematics"}))
      ->capture_default_str();
  bool no_phase = false, affine_phase = false;
  app.add_flag("--no-phase", no_phase, "the tag crossings alone (no dense harmonic-phase measurements)");
  app.add_flag("--affine-phase", affine_phase, "fit the phases with affine carriers instead of the estimated motion");
  app.add_option("--phase-sigma", options.phase.sigma_px, "error of one phase measurement at confidence 1, px")
      ->capture_default_str();
  app.add_option("--phase-inset", options.phase.inset_px, "phase points at least this far inside both ED contours, px")
      ->capture_default_str();
  app.add_option("--radial-field-fraction", options.radial_field_endo_fraction,
                 "r_endo / R_endo of the contraction whose shape the radial wall field takes (1: R_endo / R)")
      ->capture_default_str();
  app.add_option("--passes", options.passes, "tracking passes per frame")->capture_default_str();
  app.add_option("--init-inner", init_inner, "initial inner radius: true one + this x wall")->capture_default_str();
  app.add_option("--init-outer", init_outer, "initial outer radius: true one + this x wall")->capture_default_str();
  app.add_option("--magnitude-window", magnitude_window,
                 "segmentation: window of the harmonic magnitude, tag periods (0.2..2)")
      ->capture_default_str();
  app.add_flag("--full-frame", full_frame, "draw the figures on the whole frame (default: cropped to the heart)");
  app.add_flag("--true-contours", true_contours,
               "take the phantom's exact ED contours instead of segmenting the wall with the elastic annulus on frame "
               "0's harmonic magnitude (docs/lv_tracking.md)");
  CLI11_PARSE(app, argc, argv);
  const bool segment = !true_contours;
  options.estimator = estimator == "static"       ? apps::LVEstimator::static_penalty
                      : estimator == "kalman"     ? apps::LVEstimator::kalman
                      : estimator == "h_infinity" ? apps::LVEstimator::h_infinity
                                                  : apps::LVEstimator::smoother;
  options.ritz = ritz == "none" ? apps::LVRitzVectors::none
                 : ritz == "wall_loads" ? apps::LVRitzVectors::wall_loads
                                        : apps::LVRitzVectors::wall_kinematics;
  options.phase.enabled = !no_phase;
  options.phase.follow_motion = !affine_phase;
  if (modes_by == "lanczos") {
#ifdef EFG_EXAMPLE_HAVE_SPECTRA
    options.modes_of = [](const efg::SecondOrderSystem& system, Index count) { return efg::lowest_modes(system, count); };
#else
    std::fprintf(stderr, "lv_tracking: --modes-by lanczos needs the spectra component (Debian: libspectra-dev), "
                         "which this build lacks; use --modes-by dense\n");
    return 2;
#endif
  }
  try {
    vision::TaggedMriParams params;
    params.rows = params.cols = size;
    params.snr = snr;
    params.seed = noise_seed;
    params.hypokinesis = hypokinesis;
    params.hypokinesis_direction_deg = hypokinesis_direction_deg;
    params.tag_offset_mm = 1.7;
    const vision::TaggedMriPhantom phantom(params);
    std::vector<Eigen::ArrayXXd> frames;
    for (int k = 0; k < phantom.frames(); ++k) frames.push_back(phantom.image(k));
    const auto t_start = std::chrono::steady_clock::now();

    // End diastole: the elastic annulus on frame 0's harmonic magnitude (the tags' contrast:
    // bright in the tagged wall, dark in the untagged blood and the background; the mean
    // intensity has no inner edge, fresh tags average the wall down to the blood's level), from
    // circles a quarter of the wall outside the true wall (in the blood pool and the
    // background), as a user would place them.
    vision::WallContours ed{phantom.endocardium(0), phantom.epicardium(0)};
    double dice = 1;
    if (segment) {
      const double r_in = phantom.endo_radius_px(0), r_out = phantom.epi_radius_px(0), wall = r_out - r_in;
      apps::TaggedWallOptions seg_options;
      seg_options.magnitude_window_periods = magnitude_window;
      const apps::TaggedWallSegmentation seg = apps::segment_tagged_wall(
          frames[0], phantom.tag_grid(), circle(phantom.centre(), r_in + init_inner * wall, 48),
          circle(phantom.centre(), r_out + init_outer * wall, 64), seg_options);
      ed = seg.wall;
      const double annulus_dice = vision::dice(seg.annulus.mask(size, size), phantom.mask(0));
      dice = vision::dice(vision::rasterize({ed.epicardium, ed.endocardium}, size, size), phantom.mask(0));
      std::printf("segmentation: %s after %d iterations, dice %.4f (annulus %.4f, then refined on the blurred wall)\n",
                  apps::to_string(seg.annulus.stop), seg.annulus.iterations, dice, annulus_dice);
    }

    // Tracking, errors and figures: the same code for either model.
    auto track = [&](auto& model) {
      const apps::LVTrackingResult r = apps::track_lv(model, frames, ed, phantom.tag_grid(), options);
      const double time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

      // Errors at the ED pixel centres of the true wall that the model covers.
      const vision::Mask truth_mask = phantom.mask(0);
      const vision::Mask model_mask = vision::rasterize({ed.epicardium, ed.endocardium}, size, size);
      std::vector<Eigen::Vector2d> wall;
      for (Index y = 0; y < size; ++y)
        for (Index x = 0; x < size; ++x)
          if (truth_mask(y, x) && model_mask(y, x)) wall.emplace_back(static_cast<double>(x), static_cast<double>(y));
      const apps::LVErrorReport errors = apps::lv_errors(phantom, model, r, wall);
      std::ofstream csv(out + "/frames.csv");
      EFG_REQUIRE(csv.good(), "lv_tracking: cannot write '", out, "/frames.csv'");
      csv << "frame,crossings,phase_rows,epe_px,radial_strain_err_pp,circumferential_strain_err_pp,raw_crossings_epe_px\n";
      std::size_t crossings = 0;
      for (int k = 1; k < phantom.frames(); ++k) {
        const apps::LVErrors& f = errors.frames[static_cast<std::size_t>(k)];
        crossings += r.crossings[static_cast<std::size_t>(k)].size();
        csv << k << ',' << r.crossings[static_cast<std::size_t>(k)].size() << ','
            << r.phase_rows[static_cast<std::size_t>(k)] << ',' << f.epe_px << ',' << f.radial_pp << ','
            << f.circumferential_pp << ',' << f.raw_epe_px << '\n';
      }
      const apps::LVErrors& total = errors.mean;

      // The panels show the heart: the box around every frame's true epicardium and the model's,
      // plus a margin, enlarged 6 times (the whole frame at 4 with --full-frame). Axes and
      // arrows stay in the frame's pixel coordinates.
      Index c0 = 0, r0 = 0, width = size, height = size;
      if (!full_frame) {
        Eigen::AlignedBox2d box;
        for (int k = 0; k < phantom.frames(); ++k)
          for (const Eigen::Vector2d& p : phantom.epicardium(k)) box.extend(p);
        for (const Eigen::Vector2d& p : ed.epicardium) box.extend(p);
        constexpr double margin = 6;
        const auto clamp_to_frame = [&](double v) { return std::clamp<Index>(static_cast<Index>(v), 0, size); };
        c0 = clamp_to_frame(std::floor(box.min().x() - margin));
        r0 = clamp_to_frame(std::floor(box.min().y() - margin));
        width = std::max<Index>(1, clamp_to_frame(std::ceil(box.max().x() + margin)) + 1 - c0);
        height = std::max<Index>(1, clamp_to_frame(std::ceil(box.max().y() + margin)) + 1 - r0);
        width = std::min(width, size - c0);
        height = std::min(height, size - r0);
      }
      const int panel_scale = full_frame ? 4 : 6;
      const auto panel = [&](const Eigen::ArrayXXd& frame) {
        return Eigen::ArrayXXd(frame.block(r0, c0, height, width).cwiseMax(0.0).cwiseMin(1.0));
      };
      const auto in_panel = [&](std::vector<vision::OverlayCurve> curves) {
        for (vision::OverlayCurve& c : curves)
          for (Eigen::Vector2d& p : c.points) p -= Eigen::Vector2d(static_cast<double>(c0), static_cast<double>(r0));
        return curves;
      };

      // Fig. 5: frame 0, nodes (small yellow dots) under the model's wall contours (green) and the
      // true wall (blue, thin), the crossings on top (tag-tag red, tag-boundary magenta: these lie
      // on the contours), with a legend.
      std::vector<vision::OverlayCurve> fig5;
      vision::Contour node_points;
      for (Index i = 0; i < model.nodes().cols(); ++i) node_points.push_back(model.nodes().col(i));
      fig5.push_back({node_points, false, {250, 220, 0}, 0, 1, model_name == "fem" ? "FEM nodes" : "EFG nodes"});
      const std::string wall_label = segment ? "segmented wall" : "wall (true ED contours)";
      fig5.push_back({ed.endocardium, true, {40, 220, 40}, 2, 0, wall_label});
      fig5.push_back({ed.epicardium, true, {40, 220, 40}, 2, 0, wall_label});
      if (segment)
        for (const vision::Contour& c : {phantom.endocardium(0), phantom.epicardium(0)})
          fig5.push_back({c, true, {0, 170, 255}, 1, 0, "true wall"});
      for (const auto& c : r.crossings[0])
        fig5.push_back(c.kind == vision::CrossingKind::tag_tag
                           ? vision::OverlayCurve{{c.position}, false, {255, 40, 40}, 0, 2, "tag-tag crossings"}
                           : vision::OverlayCurve{{c.position}, false, {230, 60, 230}, 0, 2, "tag-boundary crossings"});
      vision::save_overlay(out + "/fig5_frame0.png", panel(frames[0]), in_panel(fig5), panel_scale);
      // Fig. 6: frame-to-frame displacement (arrows at the nodes, x 4) and radial strain maps
      // (signed, so blue-white-red with white at zero; one range for the four frames, from the
      // largest |E_rr| among them, so that they compare).
      const std::array<int, 4> shown{1, 5, 9, 13};
      std::vector<Eigen::ArrayXXd> radial_maps;
      double largest_strain = 0;
      for (int k : shown) {
        Eigen::ArrayXXd radial = Eigen::ArrayXXd::Constant(size, size, std::nan(""));
        for (const Eigen::Vector2d& X : wall) {
          const double e = model.polar_strain(r.displacement[static_cast<std::size_t>(k)], X).radial;
          radial(static_cast<Index>(X.y()), static_cast<Index>(X.x())) = e;
          if (std::isfinite(e)) largest_strain = std::max(largest_strain, std::abs(e));
        }
        radial_maps.push_back(std::move(radial));
      }
      const double strain_bound = std::max(0.01, std::ceil(largest_strain / 0.05) * 0.05);  // a round bound
      for (std::size_t m = 0; m < shown.size(); ++m) {
        const int k = shown[m];
        std::vector<vision::OverlayCurve> arrows;
        const Eigen::VectorXd step = r.displacement[static_cast<std::size_t>(k + 1)] - r.displacement[static_cast<std::size_t>(k)];
        for (Index i = 0; i < model.nodes().cols(); ++i) {
          const Eigen::Vector2d X = model.nodes().col(i);
          const Eigen::Vector2d at = X + model.displacement(r.displacement[static_cast<std::size_t>(k)], X);
          arrows.push_back({{at, at + 4 * model.displacement(step, X)}, false, {255, 60, 60}, 1, 0,
                            "displacement to the next frame (x 4)", true});
        }
        char name[64];
        std::snprintf(name, sizeof name, "/fig6_displacement_%02d.png", k);
        vision::save_overlay(out + name, panel(frames[static_cast<std::size_t>(k)]), in_panel(arrows), panel_scale);
        std::snprintf(name, sizeof name, "/fig6_radial_strain_%02d.png", k);
        vision::ColourMapOptions strain_map;
        strain_map.title = "radial strain E_rr [-], frame " + std::to_string(k) + " (on the ED wall)";
        strain_map.axes = vision::FieldAxes{};  // pixels of the ED frame
        strain_map.axes->origin = Eigen::Vector2d(static_cast<double>(c0), static_cast<double>(r0));
        strain_map.scale = panel_scale;
        const vision::Mask shown_wall = (truth_mask && model_mask).block(r0, c0, height, width);
        vision::save_colour_map(out + name, Eigen::ArrayXXd(radial_maps[m].block(r0, c0, height, width)), shown_wall,
                                -strain_bound, strain_bound, strain_map);
      }
#ifdef EFG_EXAMPLE_HAVE_HDF5
      write_series(out + "/lv_series.h5", model, r, snr);
#endif
      std::printf("model %s, estimator %s, %td modes; times_s: model %.3f detection %.3f estimation %.3f (tracking total %.3f)\n",
                  model_name.c_str(), apps::to_string(options.estimator), r.modes, r.times.model, r.times.detection, r.times.estimation,
                  r.times.total);
      std::printf("model radial_err_pp=%.2f circumferential_err_pp=%.2f; raw crossings (no model) epe_px=%.3f; dice=%.4f\n",
                  total.radial_pp, total.circumferential_pp, total.raw_epe_px, dice);
      std::printf("lv frames=%d nodes=%td crossings=%zu epe_px=%.3f strain_err_pp=%.2f time_s=%.3f\n", phantom.frames(),
                  model.nodes().cols(), crossings, total.epe_px, 0.5 * (total.radial_pp + total.circumferential_pp),
                  time_s);
    };
    if (model_name == "fem") {
      apps::LVFemModel model(ed, options.model);
      track(model);
    } else {
      apps::LVModel<> model(ed, options.model);
      track(model);
    }
  } catch (const std::exception& e) {
    std::cerr << e.what() << '\n';
    return 1;
  }
  return 0;
}
