#pragma once
// Area enclosed by a closed polyline (shoelace formula), for the vision tests' contours.

#include <cmath>

#include "efg/vision/metrics.hpp"

namespace efg::test {

inline double shoelace_area(const efg::vision::Contour& c) {
  double twice = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector2d& p = c[i];
    const Eigen::Vector2d& q = c[(i + 1) % c.size()];
    twice += p.x() * q.y() - q.x() * p.y();
  }
  return std::abs(twice) / 2;
}

}  // namespace efg::test
