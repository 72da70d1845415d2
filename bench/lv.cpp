// bench/lv: error against run time of left-ventricle tracking (apps/lv_tracking.hpp) on the
// tagged-MRI phantom, over node spacings and estimators, at the SNRs asked for.
//
// Per run: 16 frames tracked end to end (model and modes, crossing detection and tracking,
// estimation, the smoother), the phantom's synthesis excluded; one thread. Errors against the
// phantom's exact motion at the pixel centres of the true ED wall: mean end-point error (px) and
// mean radial / circumferential strain errors (percentage points) over frames 1-15. Estimators:
// static (per-frame penalty solve, no dynamics), kalman, smoother, h_infinity (--gamma), and
// "crossings" (the raw crossings of the smoother's run interpolated without a model; its time is
// the detection's). Models (--models): efg (LVModel, the seed's) and fem (LVFemModel, the P1
// baseline of issue 11 on the same wall at the same spacing), each with every estimator.
// Measurements (--measurements): phase (the defaults: the crossings and the dense harmonic
// phases) and crossings (the crossings alone, LVPhaseOptions::enabled = false).
// Output: <out>/lv.csv (a row per SNR, spacing, model, estimator; a run that stopped with an
// efg::Error, e.g. an infeasible H-infinity bound, has NaN errors and the message in `failure`)
// and lv.png (end-point error against seconds, one line per model and estimator over the
// spacings, one panel per SNR). --modes-by: dense (Eigen) or lanczos (Spectra, the default when the
// spectra component exists) for the lowest modes.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench_common.hpp"

#include "efg/apps/lv_tracking.hpp"
#include "efg/vision/metrics.hpp"
#include "efg/vision/tagged_mri.hpp"
#ifdef EFG_BENCH_HAVE_SPECTRA
#include "efg/dynamics/sparse_modes.hpp"
#endif

namespace {

using efg::Index;
using efg::bench::load_average;

struct Row {
  double snr = 0, spacing = 0;
  std::string model, estimator, measurements;
  Index nodes = 0;
  std::size_t crossings = 0;
  double seconds = 0, model_s = 0, detection_s = 0, estimation_s = 0;
  efg::apps::LVErrors errors;
  std::string failure;  ///< the efg::Error of a run that stopped (its errors are NaN), commas as ';'
};

efg::apps::LVEstimator estimator_of(const std::string& name) {
  if (name == "static") return efg::apps::LVEstimator::static_penalty;
  if (name == "kalman") return efg::apps::LVEstimator::kalman;
  if (name == "smoother") return efg::apps::LVEstimator::smoother;
  if (name == "h_infinity") return efg::apps::LVEstimator::h_infinity;
  throw efg::Error("bench/lv: estimator '" + name + "'; expected static, kalman, smoother or h_infinity");
}

int run_main(int argc, char** argv) {
  CLI::App app{"Error against run time of LV tracking on the tagged-MRI phantom"};
  efg::programs::show_defaults(app);
  std::string out;
  int threads = 0;
  int size = 128;
  std::vector<double> snrs{20, 10, 5};
  std::vector<double> spacings{1.5, 2, 3, 4};
  std::vector<std::string> estimators{"static", "kalman", "smoother", "h_infinity"};
  std::vector<std::string> models{"efg", "fem"};
  std::vector<std::string> measurements{"phase", "crossings"};
  double gamma = 10;
  bool no_plot = false;
  efg::programs::add_output_option(app, out, "lv.csv and lv.png");
  efg::programs::add_single_thread_option(app, threads, "LV tracking runs on one thread");
  app.add_option("--size", size, "image side, px")->capture_default_str();
  app.add_option("--snr", snrs, "SNRs (linear)")->delimiter(',')->capture_default_str();
  app.add_option("--spacings", spacings, "node spacings, px")->delimiter(',')->capture_default_str();
  app.add_option("--estimators", estimators, "static,kalman,smoother,h_infinity")->delimiter(',')->capture_default_str();
  app.add_option("--models", models, "efg,fem")
      ->delimiter(',')
      ->check(CLI::IsMember({"efg", "fem"}))
      ->capture_default_str();
  app.add_option("--gamma", gamma, "H-infinity bound")->capture_default_str();
  app.add_option("--measurements", measurements, "phase (crossings and dense phases), crossings (alone)")
      ->delimiter(',')
      ->check(CLI::IsMember({"phase", "crossings"}))
      ->capture_default_str();
  app.add_flag("--no-plot", no_plot, "do not draw lv.png");
#ifdef EFG_BENCH_HAVE_SPECTRA
  std::string modes_by = "lanczos";
#else
  std::string modes_by = "dense";
#endif
  app.add_option("--modes-by", modes_by, "dense (Eigen) | lanczos (Spectra; needs the spectra component)")
      ->check(CLI::IsMember({"dense", "lanczos"}))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
#ifndef EFG_BENCH_HAVE_SPECTRA
  EFG_REQUIRE(modes_by == "dense", "bench/lv: --modes-by lanczos needs the spectra component, which this build lacks");
#endif
  std::printf("lv: %dx%d px, modes by %s, load average %s, one thread\n", size, size, modes_by.c_str(),
              load_average().c_str());

  std::vector<Row> rows;
  const std::size_t total = snrs.size() * spacings.size() * models.size() * estimators.size() * measurements.size();
  efg::programs::Progress progress("lv", total);
  for (double snr : snrs) {
    efg::vision::TaggedMriParams params;
    params.rows = params.cols = size;
    params.snr = snr;
    params.tag_offset_mm = 1.7;
    const efg::vision::TaggedMriPhantom phantom(params);
    std::vector<Eigen::ArrayXXd> frames;
    for (int k = 0; k < phantom.frames(); ++k) frames.push_back(phantom.image(k));
    const efg::vision::WallContours ed{phantom.endocardium(0), phantom.epicardium(0)};
    const efg::vision::Mask truth = phantom.mask(0);
    const efg::vision::Mask covered = efg::vision::rasterize({ed.epicardium, ed.endocardium}, size, size);
    std::vector<Eigen::Vector2d> wall;
    for (Index y = 0; y < size; ++y)
      for (Index x = 0; x < size; ++x)
        if (truth(y, x) && covered(y, x)) wall.emplace_back(static_cast<double>(x), static_cast<double>(y));
    // One run: the model built and the 16 frames tracked, both timed.
    auto run = [&](auto make_model, const std::string& model_name, const std::string& name, double spacing,
                   const std::string& measured) {
      efg::apps::LVTrackingOptions options;
      options.model.spacing = spacing;
      options.phase.enabled = measured == "phase";
      options.estimator = estimator_of(name);
      options.h_infinity_gamma = gamma;
#ifdef EFG_BENCH_HAVE_SPECTRA
      if (modes_by == "lanczos")
        options.modes_of = [](const efg::SecondOrderSystem& system, Index count) { return efg::lowest_modes(system, count); };
#endif
      const auto t0 = std::chrono::steady_clock::now();
      auto model = make_model(options.model);
      const efg::apps::LVTrackingResult r = efg::apps::track_lv(model, frames, ed, phantom.tag_grid(), options);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      Row row{snr, spacing, model_name, name, measured, model.nodes().cols(), 0, seconds, r.times.model,
              r.times.detection, r.times.estimation, efg::apps::lv_errors(phantom, model, r, wall).mean, ""};
      for (const auto& c : r.crossings) row.crossings += c.size();
      return row;
    };
    for (double spacing : spacings)
      for (const std::string& model_name : models)
        for (const std::string& measured : measurements)
          for (const std::string& name : estimators) {
            const auto item = progress.item();
            Row row;
            try {
              row = model_name == "fem"
                        ? run([&](const efg::apps::LVModelOptions& o) { return efg::apps::LVFemModel(ed, o); }, model_name,
                              name, spacing, measured)
                        : run([&](const efg::apps::LVModelOptions& o) { return efg::apps::LVModel<>(ed, o); }, model_name,
                              name, spacing, measured);
            } catch (const efg::Error& e) {  // e.g. an H-infinity bound infeasible for this model: recorded, not fatal
              row = Row{snr, spacing, model_name, name, measured, 0, 0, std::nan(""), std::nan(""), std::nan(""), std::nan(""),
                        {}, e.what()};
              row.errors.epe_px = row.errors.raw_epe_px = row.errors.radial_pp = row.errors.circumferential_pp = std::nan("");
              std::replace(row.failure.begin(), row.failure.end(), ',', ';');
              std::printf("  failed: %s\n", e.what());
            }
            rows.push_back(row);
            // The model-free baseline on the crossings the default pipeline (the smoother's walls)
            // detected: the static estimator's walls lag and detect worse crossings.
            const bool baseline_run = measured == measurements.front() &&
                                      (name == "smoother" || (name == estimators.front() &&
                                                              std::find(estimators.begin(), estimators.end(), "smoother") ==
                                                                  estimators.end()));
            if (baseline_run) {
              Row raw = row;
              raw.estimator = "crossings";
              raw.seconds = row.detection_s;
              raw.errors.epe_px = row.errors.raw_epe_px;
              raw.errors.radial_pp = raw.errors.circumferential_pp = std::nan("");
              rows.push_back(raw);
            }
            std::printf("  snr %g spacing %g %s %s (%s): %td nodes, %.3f s, epe %.3f px\n", snr, spacing,
                        model_name.c_str(), name.c_str(), measured.c_str(), row.nodes, row.seconds, row.errors.epe_px);
            std::fflush(stdout);
          }
  }

  const std::string csv = out + "/lv.csv";
  std::ofstream f(csv);
  EFG_REQUIRE(f.good(), "bench/lv: cannot write '", csv, "'");
  f << "snr,spacing_px,model,estimator,measurements,nodes,crossings,time_s,model_s,detection_s,estimation_s,epe_px,"
       "radial_err_pp,circumferential_err_pp,failure\n";
  for (const Row& r : rows) {
    f << r.snr << ',' << r.spacing << ',' << r.model << ',' << r.estimator << ',' << r.measurements << ',' << r.nodes << ',' << r.crossings << ',' << r.seconds << ','
      << r.model_s << ',' << r.detection_s << ',' << r.estimation_s << ',' << r.errors.epe_px << ',' << r.errors.radial_pp
      << ',' << r.errors.circumferential_pp << ',' << r.failure << '\n';
    std::printf("lv snr=%g spacing_px=%g model=%s estimator=%s measurements=%s nodes=%td time_s=%.3f epe_px=%.3f "
                "radial_err_pp=%.2f circumferential_err_pp=%.2f\n",
                r.snr, r.spacing, r.model.c_str(), r.estimator.c_str(), r.measurements.c_str(), r.nodes, r.seconds, r.errors.epe_px, r.errors.radial_pp,
                r.errors.circumferential_pp);
  }
  f.close();
  const auto failed = std::count_if(rows.begin(), rows.end(), [](const Row& r) { return !r.failure.empty(); });
  if (failed > 0) std::printf("%td runs stopped with an efg::Error (column failure; their errors are NaN)\n", failed);
  std::printf("wrote %s; load average at the end: %s\n", csv.c_str(), load_average().c_str());
  if (!no_plot) efg::bench::run_plot("plot_lv.py", "'" + csv + "' '" + out + "'");
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return efg::bench::guarded_main("lv", run_main, argc, argv); }
