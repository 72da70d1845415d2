// First translation unit; links with two_tu_other.cpp, which includes the same headers.
#include <cmath>
#include <cstdio>

#include <efg/efg.hpp>
#include <efg/elasticity.hpp>  // every Eigen-only header, instantiated in two units

double sum_of_shape_functions_other(const Eigen::Vector2d& x);

int main() {
  Eigen::Matrix2Xd nodes(2, 16);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) nodes.col(4 * i + j) << i, j;
  efg::SupportRule rule;
  rule.neighbours = 3;
  const efg::MLSApproximant<efg::LinearBasis<2>> mls(efg::make_node_cloud<2>(nodes, rule));
  const Eigen::Vector2d x(1.3, 1.7);
  const double here = mls.evaluate(x, 0).values().sum();
  const double there = sum_of_shape_functions_other(x);
  std::printf("partition of unity: %.16f (this unit) %.16f (other unit)\n", here, there);
  return std::abs(here - 1) < 1e-13 && std::abs(there - 1) < 1e-13 ? 0 : 1;
}
