#pragma once
// circle_contour(c, r, n): n points of the circle about c of radius r, counter-clockwise from +x,
// the closed contour the vision tests start from or compare with.

#include <cmath>

#include <Eigen/Core>

#include "efg/vision/metrics.hpp"

namespace efg::test {

inline efg::vision::Contour circle_contour(const Eigen::Vector2d& centre, double radius, int points) {
  efg::vision::Contour c;
  for (int k = 0; k < points; ++k) {
    const double t = 2 * M_PI * k / points;
    c.push_back(centre + radius * Eigen::Vector2d(std::cos(t), std::sin(t)));
  }
  return c;
}

}  // namespace efg::test
