// Computes MLS shape functions on a small grid and checks linear reproduction at one point.
#include <cmath>
#include <cstdio>

#include <efg/efg.hpp>

int main() {
  Eigen::Matrix2Xd nodes(2, 25);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) nodes.col(5 * i + j) << 0.25 * i, 0.25 * j;
  efg::SupportRule rule;
  rule.dmax = 2.0;
  rule.neighbours = 3;
  const efg::MLSApproximant<efg::LinearBasis<2>> mls(efg::make_node_cloud<2>(nodes, rule));
  const Eigen::Vector2d x(0.37, 0.61);
  const auto phi = mls.evaluate(x, 1);
  double sum = 0, xs = 0;
  for (efg::Index k = 0; k < phi.size(); ++k) {
    sum += phi.value(k);
    xs += phi.value(k) * nodes(0, phi.node(k));
  }
  std::printf("covering=%td sum=%.15f x=%.15f\n", phi.size(), sum, xs);
  return std::abs(sum - 1) < 1e-12 && std::abs(xs - x[0]) < 1e-12 ? 0 : 1;
}
