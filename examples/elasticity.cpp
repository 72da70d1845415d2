// examples/elasticity: the Timoshenko cantilever (plane stress, L = 48, D = 12, E = 3e7,
// nu = 0.3, P = 1000) solved by EFG end to end, with nothing but built-in settings, stated
// once through the problem layer (efg/problem/elasticity.hpp), which builds and solves it:
//
//   grid nodes -> MLS supports (eq. 14) -> background cells (4 x 4 Gauss) -> K, end traction,
//   penalty on x = 0 (the exact displacements) -> CHOLMOD -> errors, HDF5 + XDMF, sigma_xx PNG.
//
// --essential nitsche imposes x = 0 by Nitsche's method instead; --integration consistent
// corrects the quadrature (variationally consistent, order = basis order) and solves the
// resulting near-symmetric system by BiCGSTAB on CHOLMOD's factor of its symmetric part.
//
// It prints the relative L2 and energy-norm errors against the exact solution, the tip
// deflection against the exact -8.900e-3, and where the time went. Files written to --out:
//   cantilever.h5                    nodes, support radii, nodal parameters, displacement and
//                                    stress (sigma_xx, sigma_yy, sigma_xy) at the nodes, and a
//                                    raster of sample points with displacement, stress and the
//                                    exact sigma_xx; the run's statement as attributes
//   cantilever.xmf, cantilever_points.xmf   their XDMF grids (ParaView's Xdmf3 reader, meshio)
//   sigma_xx.png                     the sigma_xx field over the beam with a colour bar and axes (blue
//                                    compression, red tension, symmetric range), x to the right
//
// Run with no arguments; see --help for the options.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "program_options.hpp"

#include "efg/efg.hpp"
#include "efg/geometry/domain.hpp"
#include "efg/integration/quadtree.hpp"
#include "efg/io/hdf5.hpp"
#include "efg/post/exact_solutions.hpp"
#include "efg/post/fields.hpp"
#include "efg/problem/elasticity.hpp"
#include "efg/solve/cholmod.hpp"
#include "efg/vision/image.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using efg::Index;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct Settings {
  int nodes_x = 65;      // nodes along the length (spacing L / (nodes_x - 1))
  double spacing = 0;    // overrides nodes_x when > 0
  std::string basis = "linear";
  std::string weight = "cubic";
  double dmax = 2.0;
  double penalty = efg::default_penalty_factor;
  std::string essential = "penalty";   // or nitsche
  double nitsche = efg::default_nitsche_factor;
  std::string integration = "plain";   // or consistent
  int gauss = 4;
  int error_gauss = 8;   // Gauss points per cell and direction for the error norms
  int threads = efg::programs::default_threads;
  std::string out = ".";
  int image_width = 960;
};

template <class Basis, class Weight>
int run(const Settings& s) {
  using Model = efg::ElasticityModel<Basis, Weight>;
  const efg::TimoshenkoCantilever beam;  // the defaults

  const auto t0 = Clock::now();
  efg::ElasticityProblem p(efg::Domain2D::rectangle({0, -beam.D / 2}, {beam.L, beam.D / 2}),
                           efg::Elasticity2D{efg::PlaneStress{beam.E, beam.nu}});
  p.spacing = s.spacing > 0 ? s.spacing : beam.L / (s.nodes_x - 1);  // one background cell per spacing
  p.support.dmax = s.dmax;
  p.cells.gauss_order = s.gauss;
  p.boundary_gauss = std::max(4, s.gauss);
  p.assembly.threads = s.threads;
  if (s.integration == "consistent") p.consistency = Basis::order;
  p.tractions.push_back(
      {efg::boundary_tag::right, [&](const Eigen::Vector2d& x, const Eigen::Vector2d& n) { return beam.traction(x, n); }});
  p.displacements.push_back({efg::boundary_tag::left, [&](const Eigen::Vector2d& x) { return beam.displacement(x); }});
  p.essential = s.essential == "nitsche" ? efg::EssentialMethod::nitsche : efg::EssentialMethod::penalty;
  p.penalty = efg::Penalty::relative(s.penalty);
  p.nitsche = efg::NitscheParameter::relative(s.nitsche);
  Model model(p);
  // CHOLMOD; after consistent integration, BiCGSTAB preconditioned by CHOLMOD's factor of the
  // symmetric part.
  const efg::ElasticitySolution solution = model.template solve<efg::CholmodSolver>();
  const double t_total = seconds_since(t0);
  if (!solution.solved) {
    std::fprintf(stderr, "elasticity: %s\n", solution.factor.message.c_str());
    return 1;
  }
  const Eigen::VectorXd& U = solution.U;
  const Eigen::Matrix2Xd& nodes = model.nodes();
  const efg::Elasticity2D& material = p.material;

  // Errors on the same cells with their own, finer rule: MLS shape functions are not
  // polynomials, so a rule as coarse as the stiffness one misjudges the error itself.
  const auto t3 = Clock::now();
  efg::BackgroundCellOptions error_options = model.problem().cells;
  error_options.gauss_order = s.error_gauss;
  const efg::QuadraturePoints2D eq = efg::domain_quadrature(p.domain, nodes, error_options);
  const efg::ElasticField<typename Model::MLS> field(model.approximant(), material, U);
  const efg::ErrorNorms e = efg::error_norms(
      field, eq.points, eq.weights, [&](const Eigen::Vector2d& x) { return beam.displacement(x); },
      [&](const Eigen::Vector2d& x) { return beam.stress(x); }, s.threads);
  const double tip = field.displacement({beam.L, 0}).y();
  const double t_errors = seconds_since(t3);

  const efg::AssemblyReport& report = model.assembler().report();
  const efg::ProblemTimes& times = solution.times;
  char essential[64];
  std::snprintf(essential, sizeof essential, "%s factor %g", s.essential == "nitsche" ? "Nitsche" : "penalty",
                s.essential == "nitsche" ? s.nitsche : s.penalty);
  std::printf("EFG cantilever: %s basis, %s weight, dmax %g, %td nodes (%d x %d cells, spacing %.4g), %td DOFs, "
              "%td Gauss points (%d x %d per cell, %s integration), %s, %d thread(s)\n",
              s.basis.c_str(), s.weight.c_str(), s.dmax, nodes.cols(), model.problem().cells.cells_x,
              model.problem().cells.cells_y, p.spacing, model.assembler().dof_count(),
              model.assembler().domain().size(), s.gauss, s.gauss, s.integration.c_str(), essential, s.threads);
  std::printf("  relative L2 error     %.3e\n", e.relative_l2());
  std::printf("  relative energy error %.3e\n", e.relative_energy());
  std::printf("  tip deflection        %.5e (exact %.5e, relative error %.2e)\n", tip, beam.tip_deflection(),
              std::abs(tip / beam.tip_deflection() - 1));
  std::printf("  time: setup %.3f s, assembly %.3f s (shape functions %.3f s, accumulation %.3f s), solve %.3f s, "
              "total %.3f s; errors %.3f s\n",
              times.setup, times.assembly, report.covering_seconds + report.shape_seconds, report.accumulate_seconds,
              times.solve, t_total, t_errors);

  // Raster of the beam for the image and the point fields (pixel centres; row 0 at the top).
  const int width = s.image_width;
  const int height = std::max(1, static_cast<int>(std::lround(width * beam.D / beam.L)));
  Eigen::Matrix2Xd raster(2, static_cast<Index>(width) * height);
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c)
      raster.col(static_cast<Index>(r) * width + c) =
          Eigen::Vector2d(beam.L * (c + 0.5) / width, beam.D / 2 - beam.D * (r + 0.5) / height);
  const std::vector<efg::FieldSample> samples = field.samples(raster, s.threads);
  const std::vector<efg::FieldSample> at_nodes = field.samples(nodes, s.threads);

  efg::io::NodeData data = efg::io::node_data_of(model.approximant().cloud());
  const Index n = nodes.cols(), m = raster.cols();
  // The file's sample points: every 4th pixel of the raster in each direction (keeps it small).
  constexpr int stride = 4;
  std::vector<Index> kept;
  Index kept_rows = 0;
  for (int r = stride / 2; r < height; r += stride, ++kept_rows)
    for (int c = stride / 2; c < width; c += stride) kept.push_back(static_cast<Index>(r) * width + c);
  const Index mk = static_cast<Index>(kept.size());
  Eigen::MatrixXd parameters = Eigen::Map<const Eigen::MatrixXd>(U.data(), 2, n);
  Eigen::MatrixXd u_nodes(2, n), s_nodes(3, n), points(2, mk), u_points(2, mk), s_points(3, mk), exact_sxx(1, mk);
  for (Index i = 0; i < n; ++i) {
    u_nodes.col(i) = at_nodes[static_cast<std::size_t>(i)].displacement;
    s_nodes.col(i) = at_nodes[static_cast<std::size_t>(i)].stress;
  }
  Eigen::ArrayXXd sxx(height, width);
  double smax = 0;
  for (Index p = 0; p < m; ++p) {
    const efg::FieldSample& f = samples[static_cast<std::size_t>(p)];
    sxx(p / width, p % width) = f.stress[0];
    smax = std::max(smax, std::abs(f.stress[0]));
  }
  for (Index k = 0; k < mk; ++k) {
    const Index p = kept[static_cast<std::size_t>(k)];
    const efg::FieldSample& f = samples[static_cast<std::size_t>(p)];
    points.col(k) = raster.col(p);
    u_points.col(k) = f.displacement;
    s_points.col(k) = f.stress;
    exact_sxx(0, k) = beam.stress(raster.col(p))[0];
  }
  data.fields["parameters"] = parameters;
  data.fields["displacement"] = u_nodes;
  const std::vector<std::string> voigt{"sigma_xx", "sigma_yy", "sigma_xy"};  // named scalars every reader shows
  efg::io::add_components(data.fields, s_nodes, voigt);
  data.points = points;
  data.point_fields["displacement"] = u_points;
  efg::io::add_components(data.point_fields, s_points, voigt);
  data.point_fields["exact_sigma_xx"] = exact_sxx;
  if (kept_rows >= 2 && mk / kept_rows >= 2) {  // a surface in ParaView and meshio, not loose points
    data.raster_rows = kept_rows;
    data.raster_columns = mk / kept_rows;
  }
  data.attributes["problem"] = "Timoshenko cantilever, L = 48, D = 12, P = 1000, plane stress E = 3e7, nu = 0.3";
  data.attributes["discretisation"] = essential + std::string(", ") + std::to_string(model.nodes().cols()) + " nodes";
  // No units: the beam is stated in consistent units of the user's choice.
  const std::filesystem::path h5 = std::filesystem::path(s.out) / "cantilever.h5";
  efg::io::write_node_data(h5, data);
  const std::string png = (std::filesystem::path(s.out) / "sigma_xx.png").string();
  // Symmetric range: white is zero stress (the neutral axis), blue compression, red tension.
  efg::vision::ColourMapOptions picture;
  picture.title = "sigma_xx [units of E]";  // the beam has no unit system of its own
  picture.colours = efg::vision::ColourScale::diverging;
  picture.scale = 1;
  picture.axes = efg::vision::FieldAxes{beam.L / width, {0.5 * beam.L / width, beam.D / 2 - 0.5 * beam.D / height}, true,
                                        "length units"};
  efg::vision::save_colour_map(png, sxx, efg::vision::Mask::Constant(height, width, true), -smax, smax, picture);
  std::printf("  wrote %s, %s, %s and %s (sigma_xx from %.4g to %.4g, colour range +-%.4g)\n", h5.string().c_str(),
              efg::io::xdmf_path_for(h5).string().c_str(), efg::io::xdmf_points_path_for(h5).string().c_str(), png.c_str(),
              sxx.minCoeff(), sxx.maxCoeff(), smax);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Settings s;
  CLI::App app{"EFG on the Timoshenko cantilever: errors, run time, HDF5 + XDMF and a sigma_xx image"};
  efg::programs::show_defaults(app);
  app.add_option("--nodes-x", s.nodes_x, "nodes along the length (spacing = 48 / (nodes-x - 1))")
      ->check(CLI::Range(3, 100000))
      ->capture_default_str();
  app.add_option("--spacing", s.spacing, "node spacing (overrides --nodes-x; 0: not given)")->check(CLI::PositiveNumber);
  app.add_option("--basis", s.basis, "MLS basis")->check(CLI::IsMember({"linear", "quadratic"}))->capture_default_str();
  app.add_option("--weight", s.weight, "weight function")->check(CLI::IsMember({"cubic", "quartic"}))->capture_default_str();
  app.add_option("--dmax", s.dmax, "support scale d_max of eq. 14")->check(CLI::Range(1.0, 10.0))->capture_default_str();
  app.add_option("--penalty", s.penalty, "relative penalty factor f (alpha = f max diag(K) / h)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--essential", s.essential, "how x = 0 is imposed")
      ->check(CLI::IsMember({"penalty", "nitsche"}))
      ->capture_default_str();
  app.add_option("--nitsche", s.nitsche, "relative Nitsche factor f (beta = f max diag(K) / h)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--integration", s.integration,
                 "plain Gauss, or variationally consistent (patch tests exact; near-symmetric solve)")
      ->check(CLI::IsMember({"plain", "consistent"}))
      ->capture_default_str();
  app.add_option("--gauss", s.gauss, "Gauss points per cell and direction")->check(CLI::Range(1, 16))->capture_default_str();
  app.add_option("--error-gauss", s.error_gauss, "Gauss points per cell and direction for the error norms")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  efg::programs::add_threads_option(app, s.threads, "threads for assembly, post-processing and OpenBLAS (CHOLMOD)");
  efg::programs::add_output_option(app, s.out, "cantilever.h5, its XDMF files and sigma_xx.png");
  app.add_option("--image-width", s.image_width, "width of the sigma_xx image in pixels")
      ->check(CLI::Range(16, 8192))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  efg::programs::set_blas_threads(s.threads);
  try {
    const bool quartic = s.weight == "quartic";
    if (s.basis == "linear")
      return quartic ? run<efg::LinearBasis<2>, efg::QuarticSpline>(s) : run<efg::LinearBasis<2>, efg::CubicSpline>(s);
    return quartic ? run<efg::QuadraticBasis<2>, efg::QuarticSpline>(s) : run<efg::QuadraticBasis<2>, efg::CubicSpline>(s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "elasticity: %s\n", e.what());
    return 1;
  }
}
