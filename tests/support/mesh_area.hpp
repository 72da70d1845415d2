#pragma once
// Area of a FEM mesh with each element's own map (Element::accurate_rule(3): exact for
// straight-sided elements), for the fem tests.

#include "efg/fem/mesh.hpp"

namespace efg::test {

template <class Element>
double mesh_area(const efg::fem::Mesh<Element>& mesh) {
  const auto rule = Element::accurate_rule(3);
  double area = 0;
  for (Index e = 0; e < mesh.num_elements(); ++e) {
    const auto X = mesh.element_nodes(e);
    for (Index q = 0; q < rule.size(); ++q)
      area += rule.weights[q] * (X * Element::shape_gradients(rule.points.col(q)).transpose()).determinant();
  }
  return area;
}

}  // namespace efg::test
