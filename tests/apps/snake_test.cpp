// The EFG snake and the finite-difference baseline (efg/apps/snake.hpp): analytic equilibria,
// the energy matrices, adaptivity, open contours, the synthetic phantoms of issue 3 at 5 dB,
// stiff settings and bad input.
#include <cmath>
#include <cstdio>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "efg/apps/snake.hpp"
#include "efg/vision/gvf.hpp"
#include "efg/vision/metrics.hpp"
#include "efg/vision/phantoms.hpp"
#include "support/error_of.hpp"
#include "support/fpe_guard.hpp"

namespace {

using efg::Index;
using efg::apps::ContourEnds;
using efg::apps::SnakeOptions;
using efg::apps::SnakeResult;
using testing::HasSubstr;
namespace vision = efg::vision;

using efg::pi;
const efg::apps::ImageDomain kDomain{128, 128};
const Eigen::Vector2d kCentre(64, 64);

// t(p) = g (R0 - r) r_hat: pulls every point radially toward the circle of radius R0.
struct RadialForce {
  double R0, g;
  Eigen::Vector2d operator()(const Eigen::Vector2d& p) const {
    const Eigen::Vector2d d = p - kCentre;
    const double r = d.norm();
    return r > 0 ? Eigen::Vector2d(g * (R0 - r) * d / r) : Eigen::Vector2d::Zero();
  }
};

double mean_radius(const Eigen::Matrix2Xd& points) {
  double sum = 0;
  for (Index j = 0; j < points.cols(); ++j) sum += (points.col(j) - kCentre).norm();
  return sum / static_cast<double>(points.cols());
}

double radius_spread(const Eigen::Matrix2Xd& points) {
  double lo = 1e300, hi = 0;
  for (Index j = 0; j < points.cols(); ++j) {
    const double r = (points.col(j) - kCentre).norm();
    lo = std::min(lo, r);
    hi = std::max(hi, r);
  }
  return hi - lo;
}

// For v(s) = r (cos(s / r0), sin(s / r0)) (a circle of radius r parametrised with speed r / r0),
// -alpha v'' + beta v'''' = kappa t  reads  alpha r / r0^2 + beta r / r0^4 = kappa g (R0 - r).
double equilibrium_radius(const SnakeOptions& o, const RadialForce& f, double r0) {
  return o.kappa * f.g * f.R0 / (o.kappa * f.g + o.alpha / (r0 * r0) + o.beta / std::pow(r0, 4));
}

SnakeOptions analytic_options() {
  SnakeOptions o;
  o.alpha = 5.0;  // strong enough that the tension visibly moves the equilibrium inward
  o.beta = 50.0;
  o.gamma = 1.0;
  o.kappa = 1.0;
  o.tolerance = 1e-6;
  o.max_iterations = 5000;
  return o;
}

// Both snakes settle on the analytic equilibrium radius of a radial force (tension and bending
// pull it inside R0 = 30 by about 0.14 px here). The EFG snake's error is its MLS/quadrature
// error (measured ~1e-4 px); FD's is the O(h^2) error of its difference quotients on a curve of
// radius ~30 with h ~ 3 (~3e-3 px). Tolerances are a few times the measured errors.
TEST(Snake, ClosedContourReachesTheAnalyticEquilibrium) {
  const RadialForce force{30.0, 0.5};
  const SnakeOptions o = analytic_options();
  const Eigen::Matrix2Xd initial = efg::apps::circle_contour(kCentre, 45, 60);
  const SnakeResult efg = efg::apps::efg_snake(initial, force, kDomain, o);
  const SnakeResult fd = efg::apps::fd_snake(initial, force, kDomain, o);
  for (const SnakeResult* r : {&efg, &fd}) {
    SCOPED_TRACE(r->method);
    EXPECT_TRUE(r->converged);
    const double r0 = r->parameter_length / (2 * pi);
    const double expected = equilibrium_radius(o, force, r0);
    EXPECT_LT(expected, 30.0 - 0.1);  // the test is sensitive to the internal forces
    EXPECT_NEAR(mean_radius(r->contour), expected, r->method == "efg" ? 1e-3 : 2e-2);
    EXPECT_LT(radius_spread(r->contour), r->method == "efg" ? 2e-3 : 1e-2);
  }
}

// Doubling alpha through a constant profile of 2 is the same snake as doubling alpha.
TEST(Snake, ConstantProfileEqualsScaledParameter) {
  const RadialForce force{30.0, 0.5};
  SnakeOptions a = analytic_options();
  a.tolerance = 1e-4;
  SnakeOptions b = a;
  a.alpha *= 2;
  b.alpha_profile = [](double) { return 2.0; };
  const Eigen::Matrix2Xd initial = efg::apps::circle_contour(kCentre, 40, 60);
  const SnakeResult ra = efg::apps::efg_snake(initial, force, kDomain, a);
  const SnakeResult rb = efg::apps::efg_snake(initial, force, kDomain, b);
  ASSERT_EQ(ra.contour.cols(), rb.contour.cols());
  EXPECT_LT((ra.contour - rb.contour).cwiseAbs().maxCoeff(), 1e-9);
}

// K_alpha and K_beta of eq. 28 give the energies of a fitted circle of radius R parametrised by
// arc length: int |v'|^2 ds = 2 pi R and int |v''|^2 ds = 2 pi / R. The tension energy is as
// accurate as the fit (measured relative error ~1e-6 at spacing 3); the bending energy rests
// on MLS second derivatives (measured 1.5e-3 at spacing 3, 3.7e-4 at 1.5: O(h^2) on equally
// spaced particles): we require 5e-3 and a decrease of at least 2x when h halves.
TEST(EfgContour, EnergiesOfACircle) {
  const double R = 20, L = 2 * pi * R;
  double previous = 0;
  for (Index n : {42, 84}) {
    Eigen::VectorXd s(n);
    for (Index i = 0; i < n; ++i) s[i] = L * static_cast<double>(i) / static_cast<double>(n);
    const efg::apps::EfgContour<> contour(s, L, true, 2, efg::apps::EfgSnakeOptions{});
    const Eigen::MatrixX2d U =
        contour.fit([&](double t) { return Eigen::Vector2d(R * std::cos(t / R), R * std::sin(t / R)); });
    SnakeOptions tension, bending;
    tension.alpha = 1, tension.beta = 0;
    bending.alpha = 0, bending.beta = 1;
    const auto Ka = contour.stiffness(tension), Kb = contour.stiffness(bending);
    const double Ea = (U.col(0).dot(Ka * U.col(0)) + U.col(1).dot(Ka * U.col(1)));
    const double Eb = (U.col(0).dot(Kb * U.col(0)) + U.col(1).dot(Kb * U.col(1)));
    std::printf("n=%ld tension error %.2e bending error %.2e\n", static_cast<long>(n), Ea / (2 * pi * R) - 1,
                Eb / (2 * pi / R) - 1);
    EXPECT_NEAR(Ea / (2 * pi * R), 1.0, 1e-4);
    EXPECT_NEAR(Eb / (2 * pi / R), 1.0, 5e-3);
    const double error = std::abs(Eb / (2 * pi / R) - 1);
    if (previous > 0) {
      EXPECT_LT(error, previous / 2);
    }
    previous = error;
    // The lumped mass of equally spaced particles is their spacing.
    EXPECT_NEAR(contour.lumped_mass().mean(), L / static_cast<double>(n), 1e-9 * L);
    // K annihilates translations (rows sum to zero).
    EXPECT_LT((Ka * Eigen::VectorXd::Ones(n)).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((Kb * Eigen::VectorXd::Ones(n)).cwiseAbs().maxCoeff(), 1e-9);
  }
}

// The Gauss table of equally spaced particles is built from one interval by shifting node
// indices; it must equal a direct evaluation at every Gauss point.
TEST(EfgContour, ShiftedQuadratureEqualsDirectEvaluation) {
  const double L = 50;
  const Index n = 17;
  Eigen::VectorXd s(n);
  for (Index i = 0; i < n; ++i) s[i] = L * static_cast<double>(i) / static_cast<double>(n);
  const efg::apps::EfgContour<> contour(s, L, true, 2, efg::apps::EfgSnakeOptions{});
  const auto& q = contour.quadrature();
  for (Index g = 0; g < q.size(); ++g) {
    const auto sh = contour.shape(q.points[static_cast<std::size_t>(g)], 2);
    const Index e0 = q.offsets[static_cast<std::size_t>(g)];
    ASSERT_EQ(q.offsets[static_cast<std::size_t>(g + 1)] - e0, sh.size());
    // Same entries, possibly in another order (shifted indices wrap around n).
    for (Index k = 0; k < sh.size(); ++k) {
      Index match = -1;
      for (Index j = 0; j < sh.size(); ++j)
        if (q.nodes[static_cast<std::size_t>(e0 + j)] == sh.node(k)) match = e0 + j;
      ASSERT_GE(match, 0) << "node " << sh.node(k) << " missing at Gauss point " << g;
      const auto e = static_cast<std::size_t>(match);
      EXPECT_NEAR(q.values[e], sh.value(k), 1e-12);
      EXPECT_NEAR(q.d1[e], sh.gradient(k, 0), 1e-10);
      EXPECT_NEAR(q.d2[e], sh.hessian(k, 0, 0), 1e-8);
    }
  }
}

// For equally spaced particles the matrices are assembled as circulants from one interval; a
// constant profile forces the general Gauss-point assembly. Both must give the same K.
TEST(EfgContour, CirculantAssemblyEqualsGeneralAssembly) {
  const double L = 60;
  const Index n = 23;
  Eigen::VectorXd s(n);
  for (Index i = 0; i < n; ++i) s[i] = L * static_cast<double>(i) / static_cast<double>(n);
  const efg::apps::EfgContour<> contour(s, L, true, 2, efg::apps::EfgSnakeOptions{});
  SnakeOptions plain;
  plain.alpha = 0.7;
  plain.beta = 0.3;
  SnakeOptions profiled = plain;
  profiled.alpha_profile = [](double) { return 1.0; };
  profiled.beta_profile = [](double) { return 1.0; };
  const Eigen::MatrixXd a = Eigen::MatrixXd(contour.stiffness(plain)), b = Eigen::MatrixXd(contour.stiffness(profiled));
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-12 * a.cwiseAbs().maxCoeff());
  EXPECT_LT((a - a.transpose()).cwiseAbs().maxCoeff(), 1e-12 * a.cwiseAbs().maxCoeff());
}

// A contour pushed outward from radius 15 to 45 triples in length: particles are added (the
// seed's adaptivity) and the final spacing stays within the bounds; shrinking removes them.
TEST(Snake, AddsAndRemovesParticles) {
  SnakeOptions o;
  o.tolerance = 1e-3;
  for (double start : {15.0, 55.0}) {
    const RadialForce force{start < 30 ? 45.0 : 20.0, 0.05};  // kappa g / gamma = 0.3: a stable explicit step
    const Eigen::Matrix2Xd initial = efg::apps::circle_contour(kCentre, start, 40);
    const Index n0 = std::lround(2 * pi * start / o.spacing);
    for (const SnakeResult& r : {efg::apps::efg_snake(initial, force, kDomain, o),
                                 efg::apps::fd_snake(initial, force, kDomain, o)}) {
      SCOPED_TRACE(r.method + " from radius " + std::to_string(start));
      EXPECT_TRUE(r.converged);
      EXPECT_GT(r.adaptations, 0);
      const double ratio = static_cast<double>(r.particles.cols()) / static_cast<double>(n0);
      // Hysteresis: the count is renewed (to length / spacing) only when a spacing leaves
      // [min_spacing, max_spacing], so after tripling the length the count has at least doubled,
      // after a length ratio of 0.36 it has at least halved.
      if (start < 30) {
        EXPECT_GT(ratio, 1.9);
      } else {
        EXPECT_LT(ratio, 0.55);
      }
      for (Index i = 0; i < r.particles.cols(); ++i) {
        const double gap = (r.particles.col((i + 1) % r.particles.cols()) - r.particles.col(i)).norm();
        EXPECT_GT(gap, o.min_spacing * 0.9);  // chords are a little shorter than arcs
        EXPECT_LT(gap, o.max_spacing);
      }
    }
  }
}

// Open contours. Force (0, g (y0 - y)) pulls toward the line y = y0 = 60 from y = 40.
// Free ends with bending only (no tension to shrink the line lengthwise): the contour becomes
// the line y = y0. Fixed ends with tension: the end points stay exactly where they were
// (Lagrange multipliers, to rounding), the curve sags symmetrically toward y0 with boundary
// layers of width sqrt(alpha / (kappa g)) = 13 px at the ends (y(mid) ~ 60 - 20 / cosh(40 / 13)
// = 58.2 for small slopes), and EFG and FD agree on it to a fraction of a pixel.
TEST(Snake, OpenContours) {
  double g = 0.2;
  const double y0 = 60;
  auto force = [&](const Eigen::Vector2d& p) { return Eigen::Vector2d(0, g * (y0 - p.y())); };
  Eigen::Matrix2Xd initial(2, 2);
  initial << 20, 100, 40, 40;
  SnakeOptions o;
  o.tolerance = 1e-4;
  o.ends = ContourEnds::free;
  o.alpha = 0;
  o.beta = 1;
  for (const SnakeResult& r : {efg::apps::efg_snake(initial, force, kDomain, o),
                               efg::apps::fd_snake(initial, force, kDomain, o)}) {
    SCOPED_TRACE(r.method + " free ends");
    EXPECT_TRUE(r.converged);
    EXPECT_LT((r.contour.row(1).array() - y0).abs().maxCoeff(), 0.01);
    EXPECT_NEAR(r.contour(0, 0), 20, 0.5);
    EXPECT_NEAR(r.contour(0, r.contour.cols() - 1), 100, 0.5);
  }
  o.ends = ContourEnds::fixed;
  o.alpha = 5;
  o.beta = 0.5;
  g = 0.01;
  double sag[2];
  int k = 0;
  for (const SnakeResult& r : {efg::apps::efg_snake(initial, force, kDomain, o),
                               efg::apps::fd_snake(initial, force, kDomain, o)}) {
    SCOPED_TRACE(r.method + " fixed ends");
    EXPECT_TRUE(r.converged);
    const Index last = r.contour.cols() - 1;
    EXPECT_LT((r.contour.col(0) - initial.col(0)).norm(), 1e-9);
    EXPECT_LT((r.contour.col(last) - initial.col(1)).norm(), 1e-9);
    // Deepest point: below y0, well below the start, near x = 60, and the curve is symmetric.
    Index deepest = 0;
    r.contour.row(1).maxCoeff(&deepest);
    sag[k++] = r.contour(1, deepest);
    std::printf("open fixed ends: method=%s iterations=%d deepest=(%.3f, %.3f)\n", r.method.c_str(), r.iterations,
                r.contour(0, deepest), r.contour(1, deepest));
    EXPECT_GT(r.contour(1, deepest), 56);
    EXPECT_LT(r.contour(1, deepest), 59.5);
    EXPECT_NEAR(r.contour(0, deepest), 60, 2);
    for (Index j = 0; j <= last; ++j) {
      const double x = r.contour(0, j), y = r.contour(1, j);
      const double mirror_x = 120 - x;
      // Height of the curve at the mirrored abscissa, by linear interpolation on the polyline.
      for (Index i = 0; i < last; ++i)
        if ((r.contour(0, i) - mirror_x) * (r.contour(0, i + 1) - mirror_x) <= 0 && r.contour(0, i + 1) != r.contour(0, i)) {
          const double f = (mirror_x - r.contour(0, i)) / (r.contour(0, i + 1) - r.contour(0, i));
          EXPECT_NEAR(y, r.contour(1, i) + f * (r.contour(1, i + 1) - r.contour(1, i)), 0.05) << x;
          break;
        }
    }
  }
  EXPECT_NEAR(sag[0], sag[1], 0.3);
}

struct PhantomCase {
  const char* name;
  vision::Phantom phantom;
};

// GVF of the phantom at the given SNR (seeded noise), as in the seed's Figure 3 setting.
vision::GVFResult gvf_of(const vision::Phantom& p, double snr_db, std::uint64_t seed) {
  const Eigen::ArrayXXd noisy = vision::add_gaussian_noise(p.image, snr_db, seed);
  return vision::gradient_vector_flow(vision::edge_map(noisy, 2.0), vision::GVFOptions{0.2, 1e-6, 200});
}

struct Scores {
  double dice, hausdorff, mean;
};

Scores score(const SnakeResult& r, const vision::Phantom& p) {
  const vision::Contour c = efg::apps::to_contour(r.contour);
  return {vision::dice(vision::rasterize(c, p.mask.rows(), p.mask.cols()), p.mask),
          vision::hausdorff_distance(c, p.contours[0]), vision::mean_contour_distance(c, p.contours[0])};
}

// Issue 3: at 5 dB the EFG snake reaches Dice >= 0.95 and mean contour distance <= 1 px on the
// disk, ellipse and U-shape, and enters the U's concavity (Hausdorff <= 3 px; a snake that
// bridges the slot is ~26 px away from its bottom). Measured (128^2, seed 7): EFG Dice
// 0.996 / 0.993 / 0.984, mean 0.18 / 0.24 / 0.28 px, Hausdorff 0.6 / 0.7 / 1.8 px. The FD
// baseline on the same force reaches nearly the same (Dice 0.996 / 0.992 / 0.985, Hausdorff
// up to 1.9 px), so it is held to the same bounds. Initial contour: a circle of radius 0.45 N
// around everything.
TEST(Snake, SegmentsThePhantomsAt5dB) {
  const Index N = 128;
  const Eigen::Vector2d c((N - 1) / 2.0, (N - 1) / 2.0);
  const PhantomCase cases[] = {
      {"disk", vision::disk_phantom(N, N, c, 0.3 * N)},
      {"ellipse", vision::ellipse_phantom(N, N, c, 0.35 * N, 0.2 * N, 0.3)},
      {"u-shape", vision::u_shape_phantom(N, N, vision::UShape::centred(N, N))},
  };
  const Eigen::Matrix2Xd initial = efg::apps::circle_contour(c, 0.45 * N, 100);
  for (const PhantomCase& pc : cases) {
    const vision::GVFResult gvf = gvf_of(pc.phantom, 5.0, 7);
    ASSERT_TRUE(gvf.converged);
    const efg::apps::FieldForce force(gvf.field);
    for (const SnakeResult& r : {efg::apps::efg_snake(initial, force, force.domain(), SnakeOptions{}),
                                 efg::apps::fd_snake(initial, force, force.domain(), SnakeOptions{})}) {
      const Scores s = score(r, pc.phantom);
      std::printf("snake method=%s image=%s particles=%ld iterations=%d converged=%d dice=%.4f hausdorff_px=%.2f "
                  "mean_dist_px=%.3f\n",
                  r.method.c_str(), pc.name, static_cast<long>(r.particles.cols()), r.iterations, r.converged ? 1 : 0,
                  s.dice, s.hausdorff, s.mean);
      SCOPED_TRACE(r.method + " " + pc.name);
      EXPECT_TRUE(r.converged);
      EXPECT_GE(s.dice, 0.95);
      EXPECT_LE(s.mean, 1.0);
      EXPECT_LE(s.hausdorff, 3.0);
    }
  }
}

bool inside(const Eigen::Matrix2Xd& p, const efg::apps::ImageDomain& d) {
  return p.allFinite() && (p.row(0).array() >= -1e-9).all() && (p.row(0).array() <= d.width - 1 + 1e-9).all() &&
         (p.row(1).array() >= -1e-9).all() && (p.row(1).array() <= d.height - 1 + 1e-9).all();
}

// A 64 x 64 disk phantom at 5 dB, its GVF force and a start circle of radius 0.45 N.
struct DiskAt5dB {
  static constexpr Index N = 64;
  Eigen::Vector2d centre{(N - 1) / 2.0, (N - 1) / 2.0};
  vision::GVFResult gvf = gvf_of(vision::disk_phantom(N, N, centre, 0.3 * N), 5.0, 3);
  efg::apps::FieldForce force{gvf.field};
  Eigen::Matrix2Xd initial = efg::apps::circle_contour(centre, 0.45 * N, 40);
};

// Stiff settings: alpha and beta a thousand times the defaults, and a tiny gamma (a huge explicit
// force step). The semi-implicit scheme and the clamping to the image keep both snakes finite
// and inside the image, and they stop (converged, collapsed or at max_iterations). Measured:
// the stiff snake shrinks below the length of its minimum particle count: collapsed; with
// gamma = 1e-6 the first step (translations are free in K, so they move by kappa R / gamma)
// throws the contour against the image border, where the clamp collapses it: stop = collapsed.
TEST(Snake, StiffSettingsStayBounded) {
  const DiskAt5dB disk;
  const efg::apps::FieldForce& force = disk.force;
  const Eigen::Matrix2Xd& initial = disk.initial;
  SnakeOptions stiff;
  stiff.alpha *= 1000;
  stiff.beta *= 1000;
  stiff.max_iterations = 300;
  SnakeOptions jumpy;
  jumpy.gamma = 1e-6;
  jumpy.max_iterations = 300;
  for (const SnakeOptions& o : {stiff, jumpy}) {
    for (const SnakeResult& r : {efg::apps::efg_snake(initial, force, force.domain(), o),
                                 efg::apps::fd_snake(initial, force, force.domain(), o)}) {
      SCOPED_TRACE(r.method + " gamma " + std::to_string(o.gamma) + " alpha " + std::to_string(o.alpha));
      EXPECT_LE(r.iterations, o.max_iterations);
      EXPECT_TRUE(inside(r.contour, force.domain()));
      EXPECT_TRUE(inside(r.particles, force.domain()));
      EXPECT_TRUE(std::isfinite(r.movement));
      std::printf("stiff: method=%s gamma=%g alpha=%g stop=%s iterations=%d particles=%ld\n", r.method.c_str(),
                  o.gamma, o.alpha, efg::apps::to_string(r.stop), r.iterations, static_cast<long>(r.particles.cols()));
    }
  }
}

// A force step far beyond what the semi-implicit scheme can take (kappa = 100, gamma = 0.5: the
// contour jumps up to ~200 |f| px a step) makes the contour zig-zag; re-spacing used to grow the
// particle count without bound (45 -> 8,676 in 10 iterations, then std::bad_alloc). The
// particle limit stops both snakes with an error naming the limit and the force step.
TEST(Snake, RunawayForceStepStopsAtTheParticleLimit) {
  const DiskAt5dB disk;
  const efg::apps::FieldForce& force = disk.force;
  const Eigen::Matrix2Xd& initial = disk.initial;
  SnakeOptions o;
  o.kappa = 100;
  o.max_iterations = 200;
  // Default limit: 8 image perimeters at 3 px spacing = ceil(8 * 256 / 3) = 683 particles.
  const std::string default_limit = efg::test::error_of([&] { efg::apps::efg_snake(initial, force, force.domain(), o); });
  EXPECT_THAT(default_limit, HasSubstr("beyond max_particles = 683"));
  EXPECT_THAT(default_limit, HasSubstr("the explicit force step kappa / gamma * |force| reached"));
  EXPECT_THAT(efg::test::error_of([&] { efg::apps::fd_snake(initial, force, force.domain(), o); }),
              HasSubstr("beyond max_particles = 683"));
  o.max_particles = 100;
  EXPECT_THAT(efg::test::error_of([&] { efg::apps::efg_snake(initial, force, force.domain(), o); }),
              HasSubstr("beyond max_particles = 100; the explicit force step"));
  EXPECT_THAT(efg::test::error_of([&] { efg::apps::fd_snake(initial, force, force.domain(), o); }),
              HasSubstr("beyond max_particles = 100; the explicit force step"));
  o.max_particles = -1;
  EXPECT_THAT(efg::test::error_of([&] { efg::apps::efg_snake(initial, force, force.domain(), o); }),
              HasSubstr("max_particles = -1, expected >= 0"));
}

// "converged" used to be reported for results that say nothing about the image. Each now has
// its stop reason: a contour pulled to a point is collapsed; a zero force (a blank image)
// leaves the start contour settled at iteration 1: no_force; from a figure-eight start on the
// disk phantom the FD snake settles with a loop left where the start crossed itself
// (measured: ~15 px of its 128 px, around (13, 27); Dice 0.986 all the same): self_intersecting.
TEST(Snake, SettledResultsThatAreNotSegmentationsSayWhy) {
  const RadialForce to_centre{0.0, 0.05};  // kappa g / gamma = 0.3: a stable explicit step
  const Eigen::Matrix2Xd circle = efg::apps::circle_contour(kCentre, 40, 80);
  const auto zero_force = [](const Eigen::Vector2d&) { return Eigen::Vector2d(0, 0); };
  SnakeOptions o;
  o.max_iterations = 500;
  for (const SnakeResult& r : {efg::apps::efg_snake(circle, to_centre, kDomain, o),
                               efg::apps::fd_snake(circle, to_centre, kDomain, o)}) {
    EXPECT_EQ(r.stop, efg::apps::SnakeStop::collapsed) << r.method << ": " << efg::apps::to_string(r.stop);
    EXPECT_FALSE(r.converged) << r.method;
  }
  for (const SnakeResult& r : {efg::apps::efg_snake(circle, zero_force, kDomain, o),
                               efg::apps::fd_snake(circle, zero_force, kDomain, o)}) {
    EXPECT_EQ(r.stop, efg::apps::SnakeStop::no_force) << r.method << ": " << efg::apps::to_string(r.stop);
    EXPECT_EQ(r.iterations, 1) << r.method;
    EXPECT_FALSE(r.converged) << r.method;
  }
  const DiskAt5dB disk;
  Eigen::Matrix2Xd eight(2, 80);
  for (Index i = 0; i < eight.cols(); ++i) {
    const double t = 2 * pi * static_cast<double>(i) / static_cast<double>(eight.cols());
    eight.col(i) = disk.centre + Eigen::Vector2d(26 * std::sin(t), 25 * std::sin(2 * t));
  }
  const SnakeResult fd = efg::apps::fd_snake(eight, disk.force, disk.force.domain(), SnakeOptions{});
  EXPECT_EQ(fd.stop, efg::apps::SnakeStop::self_intersecting) << efg::apps::to_string(fd.stop);
  EXPECT_FALSE(fd.converged);
}

// Crossings of parts farther apart along the contour than min_separation count; folds between
// nearer parts do not. Touching and collinear overlap (a doubled path) count as crossings.
TEST(Snake, SelfIntersectionTest) {
  Eigen::Matrix2Xd square(2, 4), bowtie(2, 4), doubled(2, 4);
  square << 0, 1, 1, 0, 0, 0, 1, 1;
  bowtie << 0, 1, 0, 1, 0, 0, 1, 1;
  doubled << 0, 1, 2, 1, 0, 0, 0, 0;  // there and back along one line
  EXPECT_FALSE(efg::apps::detail::self_intersects(square, true));
  EXPECT_FALSE(efg::apps::detail::self_intersects(square, false));
  EXPECT_TRUE(efg::apps::detail::self_intersects(bowtie, true));
  EXPECT_TRUE(efg::apps::detail::self_intersects(doubled, true));
  EXPECT_TRUE(efg::apps::detail::self_intersects(doubled, false));
  EXPECT_FALSE(efg::apps::detail::self_intersects(efg::apps::circle_contour(kCentre, 5, 50), true));
  // A figure eight (lobes 40 px apart along it) crosses at its centre whatever the separation
  // asked; the bow tie's crossing segments are 1 px apart, under a 2 px separation.
  Eigen::Matrix2Xd eight(2, 60);
  for (Index i = 0; i < eight.cols(); ++i) {
    const double t = 2 * pi * static_cast<double>(i) / static_cast<double>(eight.cols());
    eight.col(i) = kCentre + Eigen::Vector2d(20 * std::sin(t), 10 * std::sin(2 * t));
  }
  EXPECT_TRUE(efg::apps::detail::self_intersects(eight, true, 12.0));
  EXPECT_FALSE(efg::apps::detail::self_intersects(bowtie, true, 2.0));
}

// A 0 dB image (noise as strong as the signal) runs to completion and reports its result. The
// edge map's blur still leaves a usable GVF: measured Dice 0.993 (EFG) at 128^2; we assert
// completion and a Dice well above a failed segmentation (< 0.8), not the measured value.
TEST(Snake, ZeroDecibelImageCompletes) {
  const Index N = 96;
  const Eigen::Vector2d c((N - 1) / 2.0, (N - 1) / 2.0);
  const vision::Phantom p = vision::disk_phantom(N, N, c, 0.3 * N);
  const vision::GVFResult gvf = gvf_of(p, 0.0, 5);
  const efg::apps::FieldForce force(gvf.field);
  const Eigen::Matrix2Xd initial = efg::apps::circle_contour(c, 0.45 * N, 60);
  for (const SnakeResult& r : {efg::apps::efg_snake(initial, force, force.domain(), SnakeOptions{}),
                               efg::apps::fd_snake(initial, force, force.domain(), SnakeOptions{})}) {
    const Scores s = score(r, p);
    std::printf("0 dB: method=%s stop=%s iterations=%d dice=%.4f hausdorff_px=%.2f mean_dist_px=%.3f\n",
                r.method.c_str(), efg::apps::to_string(r.stop), r.iterations, s.dice, s.hausdorff, s.mean);
    EXPECT_LE(r.iterations, SnakeOptions{}.max_iterations);
    EXPECT_TRUE(inside(r.contour, force.domain()));
    EXPECT_GT(s.dice, 0.8) << r.method;
  }
}

using efg::test::error_of;

// Bad input: each case a clear efg::Error naming the value and what was expected.
TEST(Snake, RejectsBadInput) {
  efg::test::FpeTrapsOff guard;
  const RadialForce force{30, 0.5};
  const Eigen::Matrix2Xd circle = efg::apps::circle_contour(kCentre, 40, 30);
  auto both = [&](const Eigen::Matrix2Xd& initial, const SnakeOptions& o, const std::string& expected) {
    EXPECT_THAT(error_of([&] { efg::apps::efg_snake(initial, force, kDomain, o); }), HasSubstr(expected));
    EXPECT_THAT(error_of([&] { efg::apps::fd_snake(initial, force, kDomain, o); }), HasSubstr(expected));
  };
  // Initial contour outside the image.
  both(efg::apps::circle_contour(kCentre, 70, 30), SnakeOptions{}, "lies outside the image [0, 127] x [0, 127]");
  Eigen::Matrix2Xd bad = circle;
  bad(1, 4) = std::nan("");
  both(bad, SnakeOptions{}, "initial contour point 4 (");
  both(circle.leftCols(2), SnakeOptions{}, "needs at least 3");
  // Fewer particles than the basis needs (quadratic: 3 terms, at least 4 particles).
  SnakeOptions few;
  few.initial_particles = 3;
  EXPECT_THAT(error_of([&] { efg::apps::efg_snake(circle, force, kDomain, few); }),
              HasSubstr("3 particle(s); the 3-term basis needs at least 4 particles"));
  few.initial_particles = 4;
  EXPECT_THAT(error_of([&] { efg::apps::fd_snake(circle, force, kDomain, few); }), HasSubstr("needs at least 5"));
  // Non-positive parameters.
  auto with = [](auto set) {
    SnakeOptions o;
    set(o);
    return o;
  };
  both(circle, with([](SnakeOptions& o) { o.gamma = 0; }), "gamma = 0, expected a finite value > 0");
  both(circle, with([](SnakeOptions& o) { o.kappa = -1; }), "kappa = -1, expected a finite value > 0");
  both(circle, with([](SnakeOptions& o) { o.alpha = -0.5; }), "alpha = -0.5, expected a finite value >= 0");
  both(circle, with([](SnakeOptions& o) { o.beta = std::nan(""); }), "beta = nan");
  both(circle, with([](SnakeOptions& o) { o.spacing = 0; }), "spacing = 0 px");
  both(circle, with([](SnakeOptions& o) { o.tolerance = 0; }), "tolerance = 0 px");
  both(circle, with([](SnakeOptions& o) { o.max_iterations = 0; }), "max_iterations = 0");
  both(circle, with([](SnakeOptions& o) { o.min_spacing = 4; }), "min_spacing = 4 px");
  both(circle, with([](SnakeOptions& o) { o.max_spacing = 2.5; }), "max_spacing = 2.5 px");
  both(circle, with([](SnakeOptions& o) { o.alpha_profile = [](double) { return -1.0; }; }), "alpha_profile(");
  both(circle, with([](SnakeOptions& o) { o.alpha_profile = [](double) { return -1.0; }; }),
       ") = -1, expected a finite value >= 0");
  efg::apps::EfgSnakeOptions e;
  e.dmax = 1.0;
  EXPECT_THAT(error_of([&] { efg::apps::efg_snake(circle, force, kDomain, SnakeOptions{}, e); }),
              HasSubstr("dmax = 1, expected a finite value > 1"));
  e = {};
  e.gauss_points = 0;
  EXPECT_THAT(error_of([&] { efg::apps::efg_snake(circle, force, kDomain, SnakeOptions{}, e); }),
              HasSubstr("gauss_points = 0"));
  // A force that returns NaN.
  auto nan_force = [](const Eigen::Vector2d&) { return Eigen::Vector2d(std::nan(""), 0); };
  EXPECT_THAT(error_of([&] { efg::apps::efg_snake(circle, nan_force, kDomain, SnakeOptions{}); }),
              HasSubstr("expected finite values"));
  EXPECT_THAT(error_of([&] { efg::apps::fd_snake(circle, nan_force, kDomain, SnakeOptions{}); }),
              HasSubstr("expected finite values"));
  // A vector field whose components differ in size.
  const vision::VectorField mismatched{Eigen::ArrayXXd::Zero(3, 3), Eigen::ArrayXXd::Zero(2, 3)};
  EXPECT_THAT(error_of([&] { efg::apps::FieldForce f(mismatched); }),
              HasSubstr("expected two non-empty arrays of the same size"));
  // An image domain too small to hold a contour.
  EXPECT_THAT(error_of([&] { efg::apps::efg_snake(circle, force, efg::apps::ImageDomain{1, 128}, SnakeOptions{}); }),
              HasSubstr("expected at least 2 x 2 pixels"));
}

}  // namespace
