// Stiff and extreme cases of variationally consistent integration (quadratic basis, 3x3 Gauss,
// order-2 corrections, NearSymmetricSolver unless stated): near-incompressibility, a strongly irregular cloud,
// coordinates scaled by 1e-6 and 1e6, and the penalty factor over ten decades. Each test states
// what it expects.
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "assembly/efg_problems.hpp"

namespace {

efg::test::CantileverSettings consistent_cantilever() {
  efg::test::CantileverSettings s;
  s.nx = 65;
  s.ny = 17;
  s.gauss = 3;
  s.dmax = 2.0;
  s.consistency = 2;
  s.threads = 2;
  return s;
}

// nu = 0.4999 in plane strain. The correction's symmetric part is amplified by the volumetric
// stiffness (lambda / mu = 5000): the symmetric part of the Petrov-Galerkin matrix becomes
// indefinite, which NearSymmetricSolver must report (not answer). The matrix itself is regular:
// SparseLU solves it. The pressure error then dominates for the quadratic basis whatever the
// rule (measured energy error 6.7e-3 consistent 3x3, 7.0e-3 plain 4x4, against 4.4e-4 at
// nu = 0.3), so expected: bounded like plain Gauss (within 1.5x of it) and the tip within 0.5 %.
TEST(ConsistentIntegrationExtreme, NearlyIncompressiblePlaneStrain) {
  efg::test::CantileverSettings s = consistent_cantilever();
  s.plane_strain = true;
  s.nu = 0.4999;
  const auto near_symmetric = efg::test::solve_cantilever<efg::QuadraticBasis<2>>(s);
  EXPECT_FALSE(near_symmetric.solved);
  EXPECT_NE(near_symmetric.factor.message.find("not positive definite"), std::string::npos)
      << near_symmetric.factor.message;
  s.sparse_lu = true;
  const auto r = efg::test::solve_cantilever<efg::QuadraticBasis<2>>(s);
  efg::test::CantileverSettings p = s;
  p.consistency = 0;
  p.gauss = 4;
  const auto plain = efg::test::solve_cantilever<efg::QuadraticBasis<2>>(p);
  ASSERT_TRUE(plain.solved && r.solved) << r.factor.message;
  std::printf("  nu = 0.4999 plane strain: energy error 3x3 consistent (SparseLU) %.3e, 4x4 plain %.3e; tip %.6e "
              "(exact %.6e)\n", r.errors.relative_energy(), plain.errors.relative_energy(), r.tip_deflection,
              r.exact_tip);
  EXPECT_LE(r.errors.relative_energy(), 1.5 * plain.errors.relative_energy());
  EXPECT_NEAR(r.tip_deflection, r.exact_tip, 5e-3 * std::abs(r.exact_tip));
}

// Interior nodes moved by up to 0.45 spacings (nearly touching): the symmetric part stays
// positive definite and the corrected 3x3 rule is at least as accurate as plain 3x3 Gauss on the
// same cloud (measured 3.0e-3 against 7.9e-3).
TEST(ConsistentIntegrationExtreme, StronglyIrregularCloud) {
  efg::test::CantileverSettings s = consistent_cantilever();
  s.jitter = 0.45;
  const auto vci = efg::test::solve_cantilever<efg::QuadraticBasis<2>>(s);
  s.consistency = 0;
  const auto plain = efg::test::solve_cantilever<efg::QuadraticBasis<2>>(s);
  ASSERT_TRUE(vci.solved) << vci.factor.message;
  ASSERT_TRUE(plain.solved) << plain.factor.message;
  std::printf("  jitter 0.45, 3x3: energy error consistent %.3e, plain %.3e\n", vci.errors.relative_energy(),
              plain.errors.relative_energy());
  EXPECT_LE(vci.errors.relative_energy(), plain.errors.relative_energy());
}

// All lengths scaled by 1e-6 and 1e6: the corrections use node-local coordinates scaled by the
// support radius and the penalty is relative, so the errors agree with the unscaled run to 1e-6.
TEST(ConsistentIntegrationExtreme, CoordinatesScaledBy1e6AndInverse) {
  efg::test::CantileverSettings s = consistent_cantilever();
  s.nx = 33;
  s.ny = 9;
  const auto ref = efg::test::solve_cantilever<efg::QuadraticBasis<2>>(s);
  ASSERT_TRUE(ref.solved) << ref.factor.message;
  for (double scale : {1e-6, 1e6}) {
    s.scale = scale;
    const auto r = efg::test::solve_cantilever<efg::QuadraticBasis<2>>(s);
    ASSERT_TRUE(r.solved) << r.factor.message;
    EXPECT_NEAR(r.errors.relative_energy(), ref.errors.relative_energy(), 1e-6 * ref.errors.relative_energy()) << scale;
    EXPECT_NEAR(r.tip_deflection, ref.tip_deflection, 1e-6 * std::abs(ref.tip_deflection)) << scale;
  }
}

// Penalty factor 1e1 ... 1e11 with the Petrov-Galerkin stiffness: every system is solved to the
// solver's tolerance or its failure is reported (message), never a NaN; the default f = 1e5 is
// within 15 % of the best energy error of the sweep (measured 9 %) (measured 3.7e-3, 2.4e-3, 2.7e-3, 8.7e-3,
// 4.1e-2, 0.20 for f = 1e1, 1e3, ..., 1e11: all solved).
TEST(ConsistentIntegrationExtreme, PenaltySweep) {
  double best = 1e300;
  for (int e = 1; e <= 11; e += 2) {
    efg::test::CantileverSettings s = consistent_cantilever();
    s.nx = 33;
    s.ny = 9;
    s.penalty = efg::Penalty::relative(std::pow(10.0, e));
    const auto r = efg::test::solve_cantilever<efg::QuadraticBasis<2>>(s);
    std::printf("  f 1e%-2d %s energy %.3e\n", e, r.solved ? "solved  " : "reported", r.solved ? r.errors.relative_energy() : 0.0);
    if (!r.solved) {
      EXPECT_FALSE(r.factor.message.empty());
      continue;
    }
    EXPECT_TRUE(std::isfinite(r.errors.relative_energy()) && std::isfinite(r.tip_deflection));
    best = std::min(best, r.errors.relative_energy());
  }
  efg::test::CantileverSettings s = consistent_cantilever();
  s.nx = 33;
  s.ny = 9;
  const auto standard = efg::test::solve_cantilever<efg::QuadraticBasis<2>>(s);
  ASSERT_TRUE(standard.solved) << standard.factor.message;
  EXPECT_LE(standard.errors.relative_energy(), 1.15 * best);
}

}  // namespace
