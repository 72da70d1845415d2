// Edge map, gradient vector flow and field sampling (efg/vision/gvf.hpp).
#include "efg/vision/gvf.hpp"

#include <cmath>
#include <limits>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "efg/vision/phantoms.hpp"
#include "support/fpe_guard.hpp"

namespace {

using efg::Index;
using efg::vision::GVFOptions;
using efg::vision::GVFResult;
using efg::vision::VectorField;
using ::testing::HasSubstr;

// The discrete GVF operator written out independently of the solver: (G + mu L) x, where L is
// the 5-point negative Laplacian with missing (outside) neighbours dropped (Neumann).
Eigen::ArrayXXd gvf_operator(const Eigen::ArrayXXd& g, double mu, const Eigen::ArrayXXd& x) {
  Eigen::ArrayXXd y = g * x;
  for (Index c = 0; c < x.cols(); ++c)
    for (Index r = 0; r < x.rows(); ++r) {
      if (r > 0) y(r, c) += mu * (x(r, c) - x(r - 1, c));
      if (r + 1 < x.rows()) y(r, c) += mu * (x(r, c) - x(r + 1, c));
      if (c > 0) y(r, c) += mu * (x(r, c) - x(r, c - 1));
      if (c + 1 < x.cols()) y(r, c) += mu * (x(r, c) - x(r, c + 1));
    }
  return y;
}

struct Residuals {
  double u, v;
};

// Relative residuals ||G f_x - A u|| / ||G f_x|| (and for v) of a GVF result, recomputed here.
Residuals recomputed_residuals(const Eigen::ArrayXXd& f, double mu, const VectorField& field) {
  const VectorField grad = efg::vision::gradient(f);
  const Eigen::ArrayXXd g = grad.u.square() + grad.v.square();
  const Eigen::ArrayXXd bu = g * grad.u, bv = g * grad.v;
  // A zero right-hand side has the exact solution 0: then the absolute residual is reported.
  auto relative = [&](const Eigen::ArrayXXd& b, const Eigen::ArrayXXd& x) {
    const double r = (b - gvf_operator(g, mu, x)).matrix().norm(), scale = b.matrix().norm();
    return scale > 0 ? r / scale : r;
  };
  return {relative(bu, field.u), relative(bv, field.v)};
}

Eigen::ArrayXXd disk_edge_map(Index size, double radius, double sigma) {
  const auto disk = efg::vision::disk_phantom(size, size, {0.5 * (size - 1), 0.5 * (size - 1)}, radius);
  return efg::vision::edge_map(disk.image, sigma);
}

TEST(EdgeMap, NormalisedToUnitMaximum) {
  // |grad(G * I)|^2 / max: values in [0, 1], maximum exactly 1, and the strongest edges lie on
  // the disk boundary (radius 20), not in the flat interior or background.
  const auto disk = efg::vision::disk_phantom(64, 64, {31.5, 31.5}, 20);
  const Eigen::ArrayXXd f = efg::vision::edge_map(disk.image, 1.5);
  EXPECT_GE(f.minCoeff(), 0.0);
  EXPECT_DOUBLE_EQ(f.maxCoeff(), 1.0);
  Index r = 0, c = 0;
  f.maxCoeff(&r, &c);
  const double distance = std::hypot(c - 31.5, r - 31.5);
  EXPECT_NEAR(distance, 20.0, 2.0);  // within the blur width of the boundary
  EXPECT_LT(f(31, 31), 1e-6);        // centre is 20 px (> 13 sigma) from any edge
}

TEST(EdgeMap, StepEdgeHasGaussianProfile) {
  // A vertical step between x = 31 and x = 32 blurred with G_sigma has derivative
  // G_sigma(x - 31.5), so the normalised edge map is exp(-((x - 31.5)^2 - 1/4) / sigma^2) (peak
  // at the two pixels next to the step). Central differences and the pixel grid add an error
  // O(1 / sigma^2): measured 0.0099 at sigma = 3, tolerance 0.02 (a 10% error in sigma would
  // show as 0.07). Rows are identical (no y dependence).
  Eigen::ArrayXXd img = Eigen::ArrayXXd::Zero(5, 64);
  img.rightCols(32).setOnes();
  const double sigma = 3.0;
  const Eigen::ArrayXXd f = efg::vision::edge_map(img, sigma);
  for (Index c = 0; c < 64; ++c) {
    const double x = c - 31.5;
    EXPECT_NEAR(f(2, c), std::exp(-(x * x - 0.25) / (sigma * sigma)), 0.02) << "column " << c;
  }
  EXPECT_EQ((f.row(0) - f.row(4)).abs().maxCoeff(), 0.0);
  // The blur along y and along x are separate code paths: the transposed image must give the
  // transposed map; sigma = 20 makes the kernel (radius 80) reflect several times at the border.
  Eigen::ArrayXXd texture(23, 31);
  for (Index c = 0; c < 31; ++c)
    for (Index r = 0; r < 23; ++r) texture(r, c) = std::sin(0.7 * r + 0.2 * c * c) + (r > c ? 1.0 : 0.0);
  for (double s : {2.5, 20.0}) {
    const Eigen::ArrayXXd ft = efg::vision::edge_map(texture.transpose(), s);
    EXPECT_LT((ft.transpose() - efg::vision::edge_map(texture, s)).abs().maxCoeff(), 1e-12) << "sigma " << s;
  }
}

TEST(EdgeMap, RampWithoutSmoothingIsUniform) {
  // A linear ramp has the same central and one-sided difference everywhere, so the normalised
  // edge map is exactly 1 at every pixel.
  Eigen::ArrayXXd ramp(9, 13);
  for (Index c = 0; c < ramp.cols(); ++c)
    for (Index r = 0; r < ramp.rows(); ++r) ramp(r, c) = 0.25 * c - 0.5 * r;
  const Eigen::ArrayXXd f = efg::vision::edge_map(ramp, 0.0);
  EXPECT_LT((f - 1.0).abs().maxCoeff(), 1e-12);
}

TEST(EdgeMap, ConstantImageGivesZeroMap) {
  // No gradient anywhere: the map is all zero (no division by a zero maximum).
  const Eigen::ArrayXXd f = efg::vision::edge_map(Eigen::ArrayXXd::Constant(8, 8, 0.3), 2.0);
  EXPECT_EQ(f.abs().maxCoeff(), 0.0);
}

TEST(EdgeMap, BadInputIsRejected) {
  efg::test::FpeTrapsOff guard;
  EXPECT_THAT([] { efg::vision::edge_map(Eigen::ArrayXXd(), 1.0); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("image is empty")));
  EXPECT_THAT([] { efg::vision::edge_map(Eigen::ArrayXXd::Zero(4, 4), -1.0); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("sigma = -1")));
  EXPECT_THAT([] { efg::vision::edge_map(Eigen::ArrayXXd::Zero(4, 4), std::nan("")); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("sigma = nan")));
  EXPECT_THAT([] { efg::vision::edge_map(Eigen::ArrayXXd::Zero(4, 6), 1e9); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("expected 0 <= sigma <= 6 pixels")));
  Eigen::ArrayXXd huge = Eigen::ArrayXXd::Zero(4, 4);
  huge(1, 1) = 1e300;  // finite, but its squared gradient is not
  EXPECT_THAT([&] { efg::vision::edge_map(huge, 0.0); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("squared gradients overflow")));
  Eigen::ArrayXXd bad = Eigen::ArrayXXd::Zero(4, 5);
  bad(2, 3) = std::numeric_limits<double>::infinity();
  EXPECT_THAT([&] { efg::vision::edge_map(bad, 1.0); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("pixel (row 2, col 3) = inf")));
}

TEST(GradientVectorFlow, StableAndConvergedFromSmallToLargeMu) {
  // Implicit solve: for every mu in [0.01, 10] the solver must converge to the requested
  // tolerance, the residual it reports must match one recomputed with an independent operator,
  // and the field obeys the discrete maximum principle of the M-matrix system: each v_i is a
  // convex combination of grad f at pixel i and its neighbours, so |v| <= max |grad f| (slack
  // 1e-6 relative for the 1e-8 solve tolerance).
  const Eigen::ArrayXXd f = disk_edge_map(96, 30, 1.0);
  const VectorField grad = efg::vision::gradient(f);
  const double bound = std::max(grad.u.abs().maxCoeff(), grad.v.abs().maxCoeff());
  for (double mu : {0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0}) {
    SCOPED_TRACE("mu = " + std::to_string(mu));
    GVFOptions options;
    options.mu = mu;
    options.tolerance = 1e-8;
    const GVFResult result = efg::vision::gradient_vector_flow(f, options);
    EXPECT_TRUE(result.converged);
    EXPECT_LE(result.residual, options.tolerance);
    EXPECT_GE(result.iterations, 1);
    const Residuals check = recomputed_residuals(f, mu, result.field);
    EXPECT_LE(check.u, options.tolerance);
    EXPECT_LE(check.v, options.tolerance);
    EXPECT_NEAR(std::max(check.u, check.v), result.residual, 1e-3 * options.tolerance);
    EXPECT_TRUE(result.field.u.allFinite() && result.field.v.allFinite());
    EXPECT_LE(result.field.u.abs().maxCoeff(), bound * (1 + 1e-6));
    EXPECT_LE(result.field.v.abs().maxCoeff(), bound * (1 + 1e-6));
    EXPECT_GT(result.field.u.abs().maxCoeff(), 1e-3 * bound);  // not trivially zero
  }
}

TEST(GradientVectorFlow, ExtremeMuStillConverges) {
  // Far outside the useful range (mu = 1e-6 is nearly no smoothing, 1e6 nearly a constant
  // field) the system stays SPD and the preconditioned solve must still reach the tolerance.
  const Eigen::ArrayXXd f = disk_edge_map(64, 20, 1.0);
  for (double mu : {1e-6, 1e6}) {
    GVFOptions options;
    options.mu = mu;
    const GVFResult result = efg::vision::gradient_vector_flow(f, options);
    SCOPED_TRACE("mu = " + std::to_string(mu));
    EXPECT_TRUE(result.converged);
    const Residuals check = recomputed_residuals(f, mu, result.field);
    EXPECT_LE(std::max(check.u, check.v), options.tolerance);
  }
}

TEST(GradientVectorFlow, IterationCountDoesNotGrowWithImageSize) {
  // The multigrid preconditioner makes the CG iteration count (nearly) independent of the grid:
  // from 32^2 to 512^2 it stays within a few iterations. Plain or Jacobi-preconditioned CG would
  // need roughly 16 times more iterations at 512 than at 32. Bound 25: about twice what the
  // V-cycle needs, far below what a broken or missing preconditioner needs.
  int smallest = 0, largest = 0;
  for (Index size : {32, 128, 512}) {
    const GVFResult result = efg::vision::gradient_vector_flow(disk_edge_map(size, 0.3 * size, 1.0));
    SCOPED_TRACE("size = " + std::to_string(size));
    EXPECT_TRUE(result.converged);
    EXPECT_LE(result.iterations, 25);
    if (size == 32) smallest = result.iterations;
    largest = result.iterations;
  }
  EXPECT_LE(largest, smallest + 6);
}

TEST(GradientVectorFlow, OddAndDegenerateGridShapes) {
  // Coarsening handles odd sizes, very elongated grids and single rows/columns; each case must
  // converge and satisfy the recomputed residual.
  for (auto shape : {std::pair<Index, Index>{37, 101}, {101, 37}, {1, 80}, {80, 1}, {3, 3}, {2, 257}}) {
    const Index rows = shape.first, cols = shape.second;
    SCOPED_TRACE(std::to_string(rows) + " x " + std::to_string(cols));
    Eigen::ArrayXXd img(rows, cols);
    for (Index c = 0; c < cols; ++c)
      for (Index r = 0; r < rows; ++r) img(r, c) = std::sin(0.3 * c + 0.4) * std::cos(0.2 * r + 0.1) + 0.01 * r;
    const Eigen::ArrayXXd f = efg::vision::edge_map(img, 0.0);
    GVFOptions options;
    options.mu = 0.5;
    const GVFResult result = efg::vision::gradient_vector_flow(f, options);
    EXPECT_TRUE(result.converged);
    EXPECT_LE(result.residual, options.tolerance);
    const Residuals check = recomputed_residuals(f, options.mu, result.field);
    EXPECT_LE(check.u, options.tolerance);
    EXPECT_LE(check.v, options.tolerance);
  }
}

TEST(GradientVectorFlow, PointsTowardStraightEdgeFromBothSides) {
  // Binary edge map: a single bright column at x = 32. grad f is +-0.5 beside it; GVF diffuses
  // this into the flat regions, where u is harmonic with zero-flux borders, i.e. constant in x.
  // Expected: u > 0 everywhere left of the edge (pointing right, toward it), u < 0 right of it,
  // v = 0 (the data do not vary with y), and |u| does not vanish far from the edge.
  Eigen::ArrayXXd f = Eigen::ArrayXXd::Zero(40, 65);
  f.col(32).setOnes();
  GVFOptions options;
  options.mu = 0.2;
  options.tolerance = 1e-10;
  const GVFResult result = efg::vision::gradient_vector_flow(f, options);
  ASSERT_TRUE(result.converged);
  for (Index c = 0; c < 65; ++c) {
    SCOPED_TRACE("column " + std::to_string(c));
    for (Index r = 0; r < 40; ++r) {
      if (c < 32) {
        EXPECT_GT(result.field.u(r, c), 1e-3);
      } else if (c > 32) {
        EXPECT_LT(result.field.u(r, c), -1e-3);
      }
      EXPECT_NEAR(result.field.v(r, c), 0.0, 1e-12);
    }
  }
  // Symmetry about the edge column (mirror image problem): u(32 - k) = -u(32 + k).
  for (Index k = 1; k <= 32; ++k) EXPECT_NEAR(result.field.u(7, 32 - k), -result.field.u(7, 32 + k), 1e-9);
}

TEST(GradientVectorFlow, PointsTowardCircularEdgeFromBothSides) {
  // Binary edge map: a one-pixel ring of radius 16 around (32, 32). Inside, the field must point
  // outward (toward the ring) and outside inward, at every sampled angle, at radii 8 and 26.
  const Index size = 65;
  const Eigen::Vector2d centre(32, 32);
  Eigen::ArrayXXd f = Eigen::ArrayXXd::Zero(size, size);
  for (Index c = 0; c < size; ++c)
    for (Index r = 0; r < size; ++r)
      if (std::abs(std::hypot(c - centre.x(), r - centre.y()) - 16.0) <= 0.5) f(r, c) = 1.0;
  const GVFResult result = efg::vision::gradient_vector_flow(f, GVFOptions{});
  ASSERT_TRUE(result.converged);
  for (int k = 0; k < 24; ++k) {
    const double angle = 2 * M_PI * k / 24.0;
    const Eigen::Vector2d direction(std::cos(angle), std::sin(angle));
    SCOPED_TRACE("angle index " + std::to_string(k));
    const Eigen::Vector2d inside = efg::vision::sample(result.field, centre + 8.0 * direction);
    const Eigen::Vector2d outside = efg::vision::sample(result.field, centre + 26.0 * direction);
    // Outward/inward component clearly dominates: cosine with the radial direction > 0.9.
    EXPECT_GT(inside.dot(direction), 0.9 * inside.norm());
    EXPECT_LT(outside.dot(direction), -0.9 * outside.norm());
    EXPECT_GT(inside.norm(), 1e-3);
    EXPECT_GT(outside.norm(), 1e-3);
  }
}

TEST(GradientVectorFlow, ImplicitSolveMatchesLongExplicitIteration) {
  // Xu & Prince's explicit scheme v <- v + mu Lap(v) - G (v - grad f) (time step 1, stable for
  // mu <= 1/4) on the same discrete operator converges to the same fixed point. At mu = 0.1 on a
  // 24 x 24 edge map the slowest mode decays by about 1 - 3e-4 per step, so 2e5 steps take the
  // explicit error far below the 1e-7 comparison tolerance (solve tolerance 1e-10).
  const auto disk = efg::vision::disk_phantom(24, 24, {11.2, 12.1}, 6.5);
  const Eigen::ArrayXXd f = efg::vision::edge_map(disk.image, 2.0);
  const double mu = 0.1;
  GVFOptions options;
  options.mu = mu;
  options.tolerance = 1e-10;
  const GVFResult implicit = efg::vision::gradient_vector_flow(f, options);
  ASSERT_TRUE(implicit.converged);

  const VectorField grad = efg::vision::gradient(f);
  const Eigen::ArrayXXd g = grad.u.square() + grad.v.square();
  Eigen::ArrayXXd u = grad.u, v = grad.v;  // the original code starts from grad f
  double last_change = 0;
  for (int step = 0; step < 200000; ++step) {
    const Eigen::ArrayXXd du = g * grad.u - gvf_operator(g, mu, u);
    const Eigen::ArrayXXd dv = g * grad.v - gvf_operator(g, mu, v);
    u += du;
    v += dv;
    last_change = std::max(du.abs().maxCoeff(), dv.abs().maxCoeff());
    if (last_change < 1e-15) break;
  }
  EXPECT_LT(last_change, 1e-12);  // the explicit iteration itself has settled
  const double scale = std::max(u.abs().maxCoeff(), v.abs().maxCoeff());
  EXPECT_LT((implicit.field.u - u).abs().maxCoeff(), 1e-7 * scale);
  EXPECT_LT((implicit.field.v - v).abs().maxCoeff(), 1e-7 * scale);
}

TEST(GradientVectorFlow, EdgeMapConstantUpToRoundingGivesZeroField) {
  // The edge map of a linear ramp is 1 everywhere up to rounding (gradients ~1e-15): that is a
  // constant map, whose field is 0, not an ill-conditioned solve that fails to converge.
  Eigen::ArrayXXd ramp(80, 1);
  for (Index r = 0; r < 80; ++r) ramp(r, 0) = 0.01 * r;
  const GVFResult result = efg::vision::gradient_vector_flow(efg::vision::edge_map(ramp, 0.0));
  EXPECT_TRUE(result.converged);
  EXPECT_EQ(result.iterations, 0);
  EXPECT_EQ(result.field.v.abs().maxCoeff(), 0.0);
}

TEST(GradientVectorFlow, ConstantEdgeMapGivesZeroField) {
  // grad f = 0: the right-hand side vanishes and the exact solution is v = 0, reached without
  // iterating (the operator would be singular there, so it must not be factorised).
  const GVFResult result = efg::vision::gradient_vector_flow(Eigen::ArrayXXd::Constant(16, 20, 0.7));
  EXPECT_TRUE(result.converged);
  EXPECT_EQ(result.iterations, 0);
  EXPECT_EQ(result.residual, 0.0);
  EXPECT_EQ(result.field.u.rows(), 16);
  EXPECT_EQ(result.field.u.cols(), 20);
  EXPECT_EQ(result.field.u.abs().maxCoeff(), 0.0);
  EXPECT_EQ(result.field.v.abs().maxCoeff(), 0.0);
}

TEST(GradientVectorFlow, IterationLimitIsReportedNotHidden) {
  // One CG iteration cannot reach 1e-12 on this problem: the result says so.
  GVFOptions options;
  options.tolerance = 1e-12;
  options.max_iterations = 1;
  const GVFResult result = efg::vision::gradient_vector_flow(disk_edge_map(48, 15, 1.0), options);
  EXPECT_FALSE(result.converged);
  EXPECT_EQ(result.iterations, 1);
  EXPECT_GT(result.residual, options.tolerance);
}

TEST(GradientVectorFlow, BadInputIsRejected) {
  efg::test::FpeTrapsOff guard;
  const Eigen::ArrayXXd f = disk_edge_map(16, 5, 1.0);
  auto with_mu = [](double mu) {
    GVFOptions o;
    o.mu = mu;
    return o;
  };
  EXPECT_THAT([] { efg::vision::gradient_vector_flow(Eigen::ArrayXXd(0, 5)); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("image is empty (0 x 5)")));
  EXPECT_THAT([&] { efg::vision::gradient_vector_flow(f, with_mu(0.0)); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("mu = 0, expected a finite value > 0")));
  EXPECT_THAT([&] { efg::vision::gradient_vector_flow(f, with_mu(-0.2)); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("mu = -0.2")));
  EXPECT_THAT([&] { efg::vision::gradient_vector_flow(f, with_mu(std::nan(""))); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("mu = nan")));
  GVFOptions bad_tol;
  bad_tol.tolerance = 0;
  EXPECT_THAT([&] { efg::vision::gradient_vector_flow(f, bad_tol); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("tolerance = 0")));
  GVFOptions bad_iter;
  bad_iter.max_iterations = 0;
  EXPECT_THAT([&] { efg::vision::gradient_vector_flow(f, bad_iter); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("max_iterations = 0")));
  Eigen::ArrayXXd huge = f;
  huge(2, 2) = 1e160;  // |grad f|^2 ~ 1e320 overflows
  EXPECT_THAT([&] { efg::vision::gradient_vector_flow(huge); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("|grad f|^2 overflows")));
  // A mu that swamps the data term used to be reported as an edge map "too close to constant".
  EXPECT_THAT([&] { efg::vision::gradient_vector_flow(f, with_mu(1e300)); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("the data term is lost to rounding")));
  Eigen::ArrayXXd nan_map = f;
  nan_map(3, 4) = std::nan("");
  EXPECT_THAT([&] { efg::vision::gradient_vector_flow(nan_map); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("pixel (row 3, col 4) = nan")));
}

TEST(Sample, BilinearReproducesLinearFunctionsAndClamps) {
  // Bilinear interpolation is exact for a + b x + c y; outside the pixel-centre grid the point
  // is clamped to the border, so the value is that at the nearest border point.
  Eigen::ArrayXXd img(5, 7);
  auto linear = [](double x, double y) { return 0.3 + 0.7 * x - 1.1 * y; };
  for (Index c = 0; c < 7; ++c)
    for (Index r = 0; r < 5; ++r) img(r, c) = linear(c, r);
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(0, 0), Eigen::Vector2d(2.25, 3.5), Eigen::Vector2d(6, 4),
                                  Eigen::Vector2d(5.99, 0.01), Eigen::Vector2d(3, 2)})
    EXPECT_NEAR(efg::vision::sample(img, p), linear(p.x(), p.y()), 1e-12);
  EXPECT_NEAR(efg::vision::sample(img, {-3.0, 1.5}), linear(0, 1.5), 1e-12);
  EXPECT_NEAR(efg::vision::sample(img, {10.0, 9.0}), linear(6, 4), 1e-12);
  EXPECT_NEAR(efg::vision::sample(img, {2.5, -0.5}), linear(2.5, 0), 1e-12);

  VectorField field{img, -2 * img};
  const Eigen::Vector2d s = efg::vision::sample(field, {1.5, 2.5});
  EXPECT_NEAR(s.x(), linear(1.5, 2.5), 1e-12);
  EXPECT_NEAR(s.y(), -2 * linear(1.5, 2.5), 1e-12);

  // A 1 x 1 image is constant everywhere.
  EXPECT_EQ(efg::vision::sample(Eigen::ArrayXXd::Constant(1, 1, 0.4), {0.3, -2.0}), 0.4);
}

TEST(Sample, BadInputIsRejected) {
  efg::test::FpeTrapsOff guard;
  EXPECT_THAT([] { efg::vision::sample(Eigen::ArrayXXd(), Eigen::Vector2d(0, 0)); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("image is empty")));
  EXPECT_THAT([] { efg::vision::sample(Eigen::ArrayXXd::Zero(3, 3), Eigen::Vector2d(std::nan(""), 1)); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("point (nan, 1) is not finite")));
  VectorField mismatched{Eigen::ArrayXXd::Zero(3, 3), Eigen::ArrayXXd::Zero(3, 4)};
  EXPECT_THAT([&] { efg::vision::sample(mismatched, Eigen::Vector2d(1, 1)); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("field components differ in size")));
}

// The public blur: a constant stays constant (renormalised kernel, reflected borders), sigma 0
// is the identity, a bad sigma is named.
TEST(GaussianBlur, ConstantIdentityAndBadSigma) {
  const Eigen::ArrayXXd c = Eigen::ArrayXXd::Constant(12, 9, 0.7);
  EXPECT_LT((efg::vision::gaussian_blur(c, 2.0) - 0.7).abs().maxCoeff(), 1e-14);
  Eigen::ArrayXXd img = Eigen::ArrayXXd::Zero(12, 9);
  img(5, 4) = 1;
  EXPECT_EQ((efg::vision::gaussian_blur(img, 0.0) - img).abs().maxCoeff(), 0.0);
  EXPECT_NEAR(efg::vision::gaussian_blur(img, 1.0).sum(), 1.0, 1e-12);
  EXPECT_THAT([&] { efg::vision::gaussian_blur(img, -1.0); },
              testing::ThrowsMessage<efg::Error>(testing::HasSubstr("gaussian_blur: sigma = -1")));
}

}  // namespace
