// Second translation unit: includes the same headers and instantiates the same templates.
#include <efg/efg.hpp>
#include <efg/elasticity.hpp>  // every Eigen-only header, instantiated in two units

double sum_of_shape_functions_other(const Eigen::Vector2d& x) {
  Eigen::Matrix2Xd nodes(2, 16);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) nodes.col(4 * i + j) << i, j;
  efg::SupportRule rule;
  rule.neighbours = 3;
  const efg::MLSApproximant<efg::LinearBasis<2>> mls(efg::make_node_cloud<2>(nodes, rule));
  return mls.evaluate(x, 0).values().sum();
}
