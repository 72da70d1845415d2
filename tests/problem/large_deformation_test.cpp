// The Fig. 1 experiment (apps/ring_compression.hpp, issue 9): the LameRing exact solution checked
// directly (the inner displacement, the free outer surface, equilibrium, strain and stress of
// its displacement), the compressed ring at a coarse spacing with EFG re-seeded each increment
// against FEM on the initial mesh (and remeshed), the harder case squeezed into an oval, and bad
// input.
#include <cmath>
#include <cstdio>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "efg/apps/ring_compression.hpp"
#include "support/error_of.hpp"

namespace large_deformation_test {

using testing::HasSubstr;

efg::LameRing ring(bool plane_strain) {
  efg::LameRing r;
  r.a = 20;
  r.b = 50;
  r.c = {3, -2};
  r.E = 200;
  r.nu = 0.3;
  r.delta = -1.5;
  r.plane_strain = plane_strain;
  return r;
}

TEST(LameRing, InnerDisplacementFreeOuterSurfaceAndEquilibrium) {
  for (bool plane_strain : {false, true}) {
    const efg::LameRing r = ring(plane_strain);
    const Eigen::Matrix3d D = efg::fem::material_of(r).D();
    for (double t : {0.0, 0.7, 2.0, 4.1}) {
      const Eigen::Vector2d n(std::cos(t), std::sin(t));
      // u = delta n on r = a; zero traction on r = b (outward normal n).
      EXPECT_LT((r.displacement(r.c + r.a * n) - r.delta * n).norm(), 1e-12);
      EXPECT_LT(r.traction(r.c + r.b * n, n).norm(), 1e-12 * r.E);
      EXPECT_NEAR(r.radial_displacement(r.a), r.delta, 1e-12);
      for (double rho : {r.a, 0.5 * (r.a + r.b), r.b}) {
        const Eigen::Vector2d x = r.c + rho * n;
        // Strain of the displacement (central differences) and stress = D strain.
        const double h = 1e-4;
        const Eigen::Vector2d dx = (r.displacement(x + Eigen::Vector2d(h, 0)) - r.displacement(x - Eigen::Vector2d(h, 0))) / (2 * h);
        const Eigen::Vector2d dy = (r.displacement(x + Eigen::Vector2d(0, h)) - r.displacement(x - Eigen::Vector2d(0, h))) / (2 * h);
        const Eigen::Vector3d eps(dx.x(), dy.y(), dx.y() + dy.x());
        EXPECT_LT((r.strain(x) - eps).norm(), 1e-8);
        EXPECT_LT((r.stress(x) - D * r.strain(x)).norm(), 1e-10 * r.E);
        EXPECT_NEAR(r.radial_strain(x), eps(0) * n.x() * n.x() + eps(1) * n.y() * n.y() + eps(2) * n.x() * n.y(), 1e-8);
        EXPECT_NEAR(r.hoop_strain(x), r.radial_displacement(rho) / rho, 1e-12);
        // div sigma = 0.
        const Eigen::Vector3d sx = (r.stress(x + Eigen::Vector2d(h, 0)) - r.stress(x - Eigen::Vector2d(h, 0))) / (2 * h);
        const Eigen::Vector3d sy = (r.stress(x + Eigen::Vector2d(0, h)) - r.stress(x - Eigen::Vector2d(0, h))) / (2 * h);
        EXPECT_LT(std::abs(sx(0) + sy(2)) + std::abs(sx(2) + sy(1)), 1e-6 * r.E);
      }
    }
  }
}

TEST(LameRing, BadInputIsReported) {
  auto message = [](auto change, const Eigen::Vector2d& x) {
    efg::LameRing r = ring(true);
    change(r);
    return efg::test::error_of([&] { r.displacement(x); });
  };
  const Eigen::Vector2d inside(3 + 30, -2);
  EXPECT_EQ(message([](efg::LameRing&) {}, inside), "");
  EXPECT_THAT(message([](efg::LameRing& r) { r.a = 0; }, inside), HasSubstr("radii a = 0"));
  EXPECT_THAT(message([](efg::LameRing& r) { r.b = 10; }, inside), HasSubstr("0 < a < b"));
  EXPECT_THAT(message([](efg::LameRing& r) { r.nu = 0.5; }, inside), HasSubstr("Poisson's ratio nu = 0.5"));
  EXPECT_THAT(message([](efg::LameRing& r) { r.E = -1; }, inside), HasSubstr("Young's modulus E = -1"));
  EXPECT_THAT(message([](efg::LameRing& r) { r.delta = std::nan(""); }, inside), HasSubstr("delta = nan"));
  EXPECT_THAT(message([](efg::LameRing& r) { r.delta = -25; }, inside), HasSubstr("|delta| < a"));
  EXPECT_THAT(message([](efg::LameRing& r) { r.c.x() = std::numeric_limits<double>::infinity(); }, inside),
              HasSubstr("centre"));
  EXPECT_THAT(message([](efg::LameRing&) {}, Eigen::Vector2d(3, -2)), HasSubstr("at r = 0"));
  EXPECT_THAT(message([](efg::LameRing&) {}, Eigen::Vector2d(3 + 200, -2)), HasSubstr("at r = 200"));
  EXPECT_THAT(message([](efg::LameRing&) {}, Eigen::Vector2d(std::nan(""), 0)), HasSubstr("not finite"));
}

// 50 % in 3 increments at spacing 6 (about 250 EFG nodes, a 5 x 47 P1 ring mesh).
efg::apps::RingCompressionOptions coarse() {
  efg::apps::RingCompressionOptions o;
  o.spacing = 6;
  o.increments = 3;
  o.map_radial = o.map_angular = 0;
  return o;
}

TEST(LargeDeformation, EFGWithRefinementKeepsTheRadialStrainAccurate) {
  const efg::apps::RingCompressionOptions o = coarse();
  const auto efg_run = efg::apps::compress_ring(efg::apps::RingMethod::efg_refined, o);
  const auto fem_run = efg::apps::compress_ring(efg::apps::RingMethod::fem_initial, o);
  const auto remeshed = efg::apps::compress_ring(efg::apps::RingMethod::fem_remeshed, o);
  ASSERT_EQ(efg_run.increments.size(), 3u);
  ASSERT_EQ(fem_run.increments.size(), 3u);
  ASSERT_EQ(remeshed.increments.size(), 3u);
  const std::vector<Eigen::Vector2d> lame = efg::apps::lame_radii(o);
  for (std::size_t k = 0; k < 3; ++k)
    for (const auto* run : {&efg_run, &fem_run, &remeshed}) {
      const efg::apps::RingIncrement& i = run->increments[k];
      std::printf("  %s increment %d: a %.3f b %.3f nodes %td rel_l2 %.4f max %.4f (max |eps_rr| %.4f)\n",
                  efg::apps::to_string(run->method), i.increment, i.a, i.b, i.nodes, i.rel_l2_err_rr, i.max_err_rr,
                  i.max_abs_rr);
      // Each body stays near the exact sequence of radii.
      EXPECT_NEAR(i.a, lame[k].x(), 0.02);
      EXPECT_NEAR(i.b, lame[k].y(), 0.05);
    }
  const efg::apps::RingIncrement& efg_last = efg_run.increments.back();
  const efg::apps::RingIncrement& fem_last = fem_run.increments.back();
  const efg::apps::RingIncrement& efg_first = efg_run.increments.front();
  const efg::apps::RingIncrement& fem_first = fem_run.increments.front();
  EXPECT_NEAR(efg_last.a, 20, 0.02);  // the inner radius driven down from 30 by 2 x 5
  // Measured (Release): EFG 4.06 %, 4.01 %, 4.91 % over the increments; FEM on the initial
  // mesh 10.9 %, 13.3 %, 17.1 %.
  EXPECT_LT(efg_last.rel_l2_err_rr, 0.075);
  EXPECT_LT(efg_last.rel_l2_err_rr, 1.5 * efg_first.rel_l2_err_rr);  // measured 1.21 x
  EXPECT_LT(efg_last.rel_l2_err_rr, 0.5 * fem_last.rel_l2_err_rr);   // measured 0.29 x
  EXPECT_GT(fem_last.rel_l2_err_rr, 1.25 * fem_first.rel_l2_err_rr); // measured 1.57 x: FEM degrades
  // Remeshing at the spacing helps FEM too: measured 10.9 %, 13.0 %, 13.5 %.
  EXPECT_LT(remeshed.increments.back().rel_l2_err_rr, fem_last.rel_l2_err_rr);
}

// The harder case: the ring also squeezed into an oval (a pure strain of 20 % in all), the
// manufactured field imposed on the inner boundary and its traction on the outer one.
TEST(LargeDeformation, SqueezedIntoAnOval) {
  efg::apps::RingCompressionOptions o = coarse();
  o.squeeze = 0.2;
  const auto efg_run = efg::apps::compress_ring(efg::apps::RingMethod::efg_refined, o);
  const auto fem_run = efg::apps::compress_ring(efg::apps::RingMethod::fem_initial, o);
  const efg::apps::RingIncrement& e = efg_run.increments.back();
  const efg::apps::RingIncrement& f = fem_run.increments.back();
  std::printf("  squeezed, increment 3: EFG re-seeded %.4f, FEM on the initial mesh %.4f\n", e.rel_l2_err_rr, f.rel_l2_err_rr);
  EXPECT_TRUE(efg_run.map.empty() && fem_run.map.empty());  // no map for the oval
  // Measured (Release): EFG 5.81 %, FEM 16.0 %.
  EXPECT_LT(e.rel_l2_err_rr, 0.09);
  EXPECT_LT(e.rel_l2_err_rr, 0.5 * f.rel_l2_err_rr);
}

TEST(LargeDeformation, BadOptionsAreReported) {
  auto message = [](auto change) {
    efg::apps::RingCompressionOptions o = coarse();
    change(o);
    return efg::test::error_of([&] { efg::apps::compress_ring(efg::apps::RingMethod::fem_initial, o); });
  };
  EXPECT_THAT(message([](auto& o) { o.b = o.a; }), HasSubstr("0 < a < b"));
  EXPECT_THAT(message([](auto& o) { o.compression = 1; }), HasSubstr("compression = 1"));
  EXPECT_THAT(message([](auto& o) { o.increments = 0; }), HasSubstr("increments = 0"));
  EXPECT_THAT(message([](auto& o) { o.spacing = 40; }), HasSubstr("spacing = 40"));
  EXPECT_THAT(message([](auto& o) { o.map_radial = 4; }), HasSubstr("map grid 4 x 0"));
  EXPECT_THAT(message([](auto& o) { o.squeeze = -0.1; }), HasSubstr("squeeze = -0.1"));
}

}  // namespace large_deformation_test
