// The Timoshenko cantilever (plane stress, L = 48, D = 12, E = 3e7, nu = 0.3, P = 1000):
// tip deflection and convergence rates of EFG on regular and jittered clouds.
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "assembly/efg_problems.hpp"
#include "support/sanitizers.hpp"

namespace {

#if EFG_TEST_ASAN
constexpr int finest_level = 3;  // sanitizer builds run ~20x slower: one level less
#else
constexpr int finest_level = 4;
#endif

struct Ladder {
  std::vector<double> h, l2, energy, tip;
};

// Level k: (8 * 2^k + 1) x (2 * 2^k + 1) nodes, spacing 6 / 2^k; cells of one node spacing.
template <class Basis>
Ladder run(double jitter, int gauss, int first_level, int last_level, double dmax = 2.0) {
  Ladder out;
  for (int level = first_level; level <= last_level; ++level) {
    efg::test::CantileverSettings s;
    s.nx = 8 * (1 << level) + 1;
    s.ny = 2 * (1 << level) + 1;
    s.jitter = jitter;
    s.gauss = gauss;
    s.dmax = dmax;
    s.threads = 2;
    const auto r = efg::test::solve_cantilever<Basis>(s);
    EXPECT_TRUE(r.solved) << r.factor.message;
    out.h.push_back(r.h);
    out.l2.push_back(r.errors.relative_l2());
    out.energy.push_back(r.errors.relative_energy());
    out.tip.push_back(r.tip_deflection);
    std::printf("  nodes %4d x %3d  dofs %6ld  L2 %.3e  energy %.3e  tip %.7e\n", s.nx, s.ny, static_cast<long>(r.dofs),
                out.l2.back(), out.energy.back(), r.tip_deflection);
  }
  return out;
}

double rate(const std::vector<double>& h, const std::vector<double>& e, std::size_t k) {
  return std::log(e[k - 1] / e[k]) / std::log(h[k - 1] / h[k]);
}

void print_rates(const Ladder& l) {
  for (std::size_t k = 1; k < l.h.size(); ++k)
    std::printf("  rate %zu: L2 %.2f  energy %.2f\n", k, rate(l.h, l.l2, k), rate(l.h, l.energy, k));
}

// Tip deflection u_y(L, 0) -> -8.900e-3 (Timoshenko): within 1e-4 relative on 65 x 17 nodes
// (measured 2e-6) and better on every refinement from 33 x 9 on.
TEST(Cantilever, TipDeflectionConverges) {
  const Ladder l = run<efg::LinearBasis<2>>(0.0, 4, 2, 3);
  const double exact = efg::TimoshenkoCantilever{}.tip_deflection();
  EXPECT_NEAR(exact, -8.900e-3, 5e-7);
  EXPECT_NEAR(l.tip.back(), exact, 1e-4 * std::abs(exact));
  EXPECT_LT(std::abs(l.tip[1] - exact), std::abs(l.tip[0] - exact));
}

// Linear basis, regular cloud, 4x4 Gauss: energy rate >= 1.2 and L2 rate >= 2 on every
// refinement (measured: energy 1.9, 1.5, 1.4; L2 5.0, 3.2, 2.4 — the first steps are pre-asymptotic).
TEST(Cantilever, LinearBasisRatesRegularCloud) {
  std::printf("linear basis, regular cloud:\n");
  const Ladder l = run<efg::LinearBasis<2>>(0.0, 4, 1, finest_level);
  print_rates(l);
  for (std::size_t k = 1; k < l.h.size(); ++k) {
    EXPECT_GE(rate(l.h, l.energy, k), 1.2) << "step " << k;
    EXPECT_GE(rate(l.h, l.l2, k), 2.0) << "step " << k;
  }
}

// Least-squares slope of log e against log h over the whole ladder.
double fitted_rate(const std::vector<double>& h, const std::vector<double>& e) {
  const std::size_t n = h.size();
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double x = std::log(h[k]), y = std::log(e[k]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

// Linear basis, jittered cloud (interior nodes moved by up to 0.2 spacings, a new random
// realisation per level). Per-step rates fluctuate with the realisation (measured energy 1.2,
// 1.4, 1.0; L2 4.3, 1.7, 1.6), so the slope fitted over the ladder is asserted: theory for a
// linear basis is 1 (energy) and 2 (L2); measured fits 1.19 and 2.5. Asserted: energy >= 1.1
// (the 1.2 holds on regular clouds only, see above), L2 >= 2.
TEST(Cantilever, LinearBasisRatesJitteredCloud) {
  std::printf("linear basis, jittered cloud:\n");
  const Ladder l = run<efg::LinearBasis<2>>(0.2, 4, 1, finest_level);
  print_rates(l);
  const double re = fitted_rate(l.h, l.energy), rl = fitted_rate(l.h, l.l2);
  std::printf("  fitted: L2 %.2f  energy %.2f\n", rl, re);
  EXPECT_GE(re, 1.1);
  EXPECT_GE(rl, 2.0);
}

// Quadratic basis, 6x6 Gauss (4x4 leaves a quadrature floor near 2.5e-4 in energy). Measured,
// regular cloud: energy 2.5, 2.8, L2 4.2, 3.9 per step; jittered: fitted energy ~1.7, L2 ~3.4.
// Asserted: regular energy >= 2.2 and L2 >= 3 per step; jittered fits energy >= 1.4, L2 >= 2.8,
// above the linear basis on the same clouds.
TEST(Cantilever, QuadraticBasisRates) {
  std::printf("quadratic basis, regular cloud:\n");
  const Ladder l = run<efg::QuadraticBasis<2>>(0.0, 6, 1, finest_level - 1);
  print_rates(l);
  for (std::size_t k = 1; k < l.h.size(); ++k) {
    EXPECT_GE(rate(l.h, l.energy, k), 2.2) << "step " << k;
    EXPECT_GE(rate(l.h, l.l2, k), 3.0) << "step " << k;
  }
  std::printf("quadratic basis, jittered cloud:\n");
  const Ladder j = run<efg::QuadraticBasis<2>>(0.2, 6, 1, finest_level - 1);
  print_rates(j);
  const double re = fitted_rate(j.h, j.energy), rl = fitted_rate(j.h, j.l2);
  std::printf("  fitted: L2 %.2f  energy %.2f\n", rl, re);
  EXPECT_GE(re, 1.4);
  EXPECT_GE(rl, 2.8);
}

}  // namespace
