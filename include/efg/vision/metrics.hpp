#pragma once
/// @file
/// Segmentation measures against ground truth: Dice overlap of masks, Hausdorff and mean distance
/// between contours, and polygon rasterisation. Eigen only.
///
/// Conventions (all of efg::vision): pixel (r, c) has its centre at x = c, y = r. A Contour is a
/// polyline of points (x, y); a closed contour joins its last point back to its first (the first
/// point is not repeated). Contour distances are point-to-segment distances, so they are exact for
/// the polylines and approximate smooth curves as well as the polylines are sampled.

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/error.hpp"

namespace efg::vision {

/// A binary image, rows x columns like the gray images.
using Mask = Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic>;
/// A polyline or polygon in pixel coordinates (x = column, y = row); closed ones do not repeat
/// the first point.
using Contour = std::vector<Eigen::Vector2d>;

/// A wall between two closed contours, e.g. the myocardium of one frame (the inner contour, the
/// endocardium, inside the outer one, the epicardium).
struct WallContours {
  Contour endocardium, epicardium;  ///< the wall lies between them
};

/// Whether a contour's last point joins its first.
enum class Closure { closed, open };

/// Largest accepted |x| or |y| of a contour point, px: beyond it a double no longer resolves a
/// pixel's fraction and squared distances approach overflow.
constexpr double kMaxContourCoordinate = 1e15;

namespace detail {

inline void require_contour(const Contour& contour, std::size_t min_points, const char* who, const char* name) {
  EFG_REQUIRE(contour.size() >= min_points, who, ": ", name, " has ", contour.size(), " points, expected at least ",
              min_points);
  for (std::size_t i = 0; i < contour.size(); ++i) {
    const Eigen::Vector2d& p = contour[i];
    EFG_REQUIRE(std::isfinite(p.x()) && std::isfinite(p.y()), who, ": ", name, " point ", i, " = (", p.x(), ", ",
                p.y(), ") is not finite");
    EFG_REQUIRE(std::abs(p.x()) <= kMaxContourCoordinate && std::abs(p.y()) <= kMaxContourCoordinate, who, ": ", name,
                " point ", i, " = (", p.x(), ", ", p.y(), ") is beyond |x|, |y| <= ", kMaxContourCoordinate, " px");
  }
}

// Per-pixel fraction of ss x ss sub-samples that lie inside the polygons (even-odd rule).
// Sub-sample (k, m) of pixel (r, c) sits at x = c - 1/2 + (m + 1/2)/ss, y = r - 1/2 + (k + 1/2)/ss,
// so ss = 1 samples the pixel centres.
inline Eigen::ArrayXXd polygon_coverage(const std::vector<Contour>& polygons, Index rows, Index cols, int ss) {
  Eigen::ArrayXXd cover = Eigen::ArrayXXd::Zero(rows, cols);
  const Index sub_cols = cols * ss;
  std::vector<double> crossings;
  std::vector<int> row_count(static_cast<std::size_t>(sub_cols) + 1);
  const double inv = 1.0 / ss;
  for (Index r = 0; r < rows; ++r) {
    for (int k = 0; k < ss; ++k) {
      const double y = static_cast<double>(r) - 0.5 + (k + 0.5) * inv;
      crossings.clear();
      for (const Contour& poly : polygons) {
        const std::size_t n = poly.size();
        for (std::size_t i = 0; i < n; ++i) {
          const Eigen::Vector2d& p = poly[i];
          const Eigen::Vector2d& q = poly[(i + 1) % n];
          if ((p.y() <= y) != (q.y() <= y)) {
            const double t = (y - p.y()) / (q.y() - p.y());  // in [0, 1]; no difference of x overflows
            crossings.push_back((1 - t) * p.x() + t * q.x());
          }
        }
      }
      std::sort(crossings.begin(), crossings.end());
      std::fill(row_count.begin(), row_count.end(), 0);
      for (std::size_t i = 0; i + 1 < crossings.size(); i += 2) {
        // Sub-columns j with crossings[i] < x_j <= crossings[i + 1], x_j = (j + 1/2)/ss - 1/2.
        const double lo = std::floor((crossings[i] + 0.5) * ss - 0.5) + 1;
        const double hi = std::floor((crossings[i + 1] + 0.5) * ss - 0.5);
        const double first = std::max(lo, 0.0), last = std::min(hi, static_cast<double>(sub_cols - 1));
        if (!(first <= last)) continue;  // outside the image (or not a number): no sub-column
        row_count[static_cast<std::size_t>(first)] += 1;
        row_count[static_cast<std::size_t>(last) + 1] -= 1;
      }
      int running = 0;
      for (Index j = 0; j < sub_cols; ++j) {
        running += row_count[static_cast<std::size_t>(j)];
        if (running > 0) cover(r, j / ss) += 1;
      }
    }
  }
  return cover / static_cast<double>(ss * ss);
}

inline double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Distance from every point of `from` to the polyline `to`.
inline std::vector<double> distances_to(const Contour& from, const Contour& to, Closure closure) {
  std::vector<double> d(from.size(), std::numeric_limits<double>::infinity());
  const std::size_t segments = to.size() == 1 ? 1 : (closure == Closure::closed ? to.size() : to.size() - 1);
  for (std::size_t i = 0; i < from.size(); ++i)
    for (std::size_t s = 0; s < segments; ++s)
      d[i] = std::min(d[i], point_segment_distance(from[i], to[s], to[(s + 1) % to.size()]));
  return d;
}

// Arc-length weights of the points of a polyline (half of each adjacent segment), so the mean of
// a per-point quantity does not depend on how unevenly the polyline is sampled.
inline std::vector<double> arc_length_weights(const Contour& line, Closure closure) {
  const std::size_t n = line.size();
  std::vector<double> w(n, 0.0);
  if (n == 1) return {1.0};
  const std::size_t segments = closure == Closure::closed ? n : n - 1;
  for (std::size_t s = 0; s < segments; ++s) {
    const double len = (line[(s + 1) % n] - line[s]).norm();
    w[s] += len / 2;
    w[(s + 1) % n] += len / 2;
  }
  double total = 0;
  for (double x : w) total += x;
  if (total == 0) std::fill(w.begin(), w.end(), 1.0);  // all points coincide
  return w;
}

}  // namespace detail

/// Dice coefficient 2 |A and B| / (|A| + |B|) of two masks of the same size; 1 when both are empty.
/// @param a, b masks of one size, not 0 x 0 (else efg::Error).
/// @return the coefficient in [0, 1].
inline double dice(const Mask& a, const Mask& b) {
  EFG_REQUIRE(a.size() > 0 && b.size() > 0, "dice: a mask is empty (", a.rows(), " x ", a.cols(), " and ", b.rows(),
              " x ", b.cols(), "), expected at least one pixel");
  EFG_REQUIRE(a.rows() == b.rows() && a.cols() == b.cols(), "dice: mask sizes differ (", a.rows(), " x ", a.cols(),
              " vs ", b.rows(), " x ", b.cols(), ")");
  const double both = static_cast<double>((a && b).count());
  const double sum = static_cast<double>(a.count() + b.count());
  return sum == 0 ? 1.0 : 2.0 * both / sum;
}

/// Pixels of a rows x cols image whose centre lies inside the polygons (even-odd rule, so a
/// contour inside another makes a hole).
/// @param polygons at least one, each with at least 3 finite points.
/// @param rows, cols the image size, > 0.
/// @return the mask.
inline Mask rasterize(const std::vector<Contour>& polygons, Index rows, Index cols) {
  EFG_REQUIRE(rows > 0 && cols > 0, "rasterize: image size ", rows, " x ", cols, ", expected positive");
  EFG_REQUIRE(!polygons.empty(), "rasterize: no polygons given");
  for (const Contour& p : polygons) detail::require_contour(p, 3, "rasterize", "polygon");
  return detail::polygon_coverage(polygons, rows, cols, 1) > 0.5;
}

/// Pixels of a rows x cols image whose centre lies inside the closed polygon.
/// @param polygon at least 3 finite points.
/// @param rows, cols the image size, > 0.
/// @return the mask.
inline Mask rasterize(const Contour& polygon, Index rows, Index cols) {
  return rasterize(std::vector<Contour>{polygon}, rows, cols);
}

/// Distance from p to the polyline (closed: including the segment from the last point to the first).
/// @param p any point.
/// @param contour at least one finite point.
/// @param closure whether the closing segment counts.
/// @return the distance, px.
inline double distance_to_contour(const Eigen::Vector2d& p, const Contour& contour, Closure closure = Closure::closed) {
  detail::require_contour(contour, 1, "distance_to_contour", "contour");
  return detail::distances_to(Contour{p}, contour, closure).front();
}

/// Symmetric Hausdorff distance: the largest distance from a point of either contour to the other
/// polyline. Both contours have the same closure.
/// @param a, b at least one finite point each.
/// @param closure of both.
/// @return the distance, px.
inline double hausdorff_distance(const Contour& a, const Contour& b, Closure closure = Closure::closed) {
  detail::require_contour(a, 1, "hausdorff_distance", "contour a");
  detail::require_contour(b, 1, "hausdorff_distance", "contour b");
  double h = 0;
  for (double d : detail::distances_to(a, b, closure)) h = std::max(h, d);
  for (double d : detail::distances_to(b, a, closure)) h = std::max(h, d);
  return h;
}

/// Symmetric mean contour distance: the average of (mean distance from a to b) and (mean
/// distance from b to a), each mean weighted by arc length along the contour it runs over.
/// @param a, b at least one finite point each.
/// @param closure of both.
/// @return the distance, px.
inline double mean_contour_distance(const Contour& a, const Contour& b, Closure closure = Closure::closed) {
  detail::require_contour(a, 1, "mean_contour_distance", "contour a");
  detail::require_contour(b, 1, "mean_contour_distance", "contour b");
  auto weighted_mean = [closure](const Contour& from, const Contour& to) {
    const std::vector<double> d = detail::distances_to(from, to, closure);
    const std::vector<double> w = detail::arc_length_weights(from, closure);
    double num = 0, den = 0;
    for (std::size_t i = 0; i < d.size(); ++i) {
      num += w[i] * d[i];
      den += w[i];
    }
    return num / den;
  };
  return 0.5 * (weighted_mean(a, b) + weighted_mean(b, a));
}

}  // namespace efg::vision
