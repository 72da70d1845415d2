#pragma once
/// @file
/// Domain2D: a 2D region bounded by closed polylines — one outer boundary and any number of
/// holes — whose segments carry integer tags so boundary conditions can be attached by tag.
///
/// Curved boundaries (circles, arcs) are sampled into polylines as finely as the caller asks;
/// the domain *is* that polygon (area(), contains() and the quadrature all refer to it), so the
/// geometric error against the true curve is the caller's choice of sampling.
///
/// Orientation is normalised on construction: the outer loop runs counter-clockwise, holes run
/// clockwise, whatever the caller passed, so every segment's outward normal (d_y, -d_x)/|d| for
/// d = end - start points out of the material. A segment i of a loop joins vertex i to vertex
/// i + 1 (the last one back to vertex 0); do not repeat the first vertex at the end.
///
/// Checked on construction (efg::Error names the loop, the vertex and the value): fewer than
/// 3 vertices, non-finite coordinates, zero-length segments, a loop of zero area, crossing
/// segments (within or between loops), a hole outside the outer boundary or inside another hole.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "efg/config.hpp"
#include "efg/error.hpp"

namespace efg {

namespace detail {
/// Every coefficient finite. (Eigen's allFinite() computes x - x, which raises FE_INVALID on
/// infinities and would trip floating-point traps before the clear error could be thrown.)
template <class Derived>
bool all_finite(const Eigen::DenseBase<Derived>& m) {
  for (Index j = 0; j < m.cols(); ++j)
    for (Index i = 0; i < m.rows(); ++i)
      if (!std::isfinite(m(i, j))) return false;
  return true;
}
}  // namespace detail

/// Default tags used by the Domain2D factories. Users may pass any integers of their own.
namespace boundary_tag {
inline constexpr int bottom = 1;
inline constexpr int right = 2;
inline constexpr int top = 3;
inline constexpr int left = 4;
inline constexpr int hole = 5;   ///< the hole of the plate with a hole
inline constexpr int outer = 6;  ///< outer circle of an annulus
inline constexpr int inner = 7;  ///< inner circle of an annulus
}  // namespace boundary_tag

/// Tags of a rectangle's four sides (and of the straight sides of the quarter plate).
struct RectangleTags {
  int bottom = boundary_tag::bottom;
  int right = boundary_tag::right;
  int top = boundary_tag::top;
  int left = boundary_tag::left;
};

/// A closed polyline: vertices (one column each) and one tag per segment i -> i+1.
struct ClosedPolyline {
  Eigen::Matrix2Xd vertices;  ///< one column each, the first not repeated at the end
  std::vector<int> tags;      ///< tags[i] belongs to the segment from vertex i to i + 1

  ClosedPolyline() = default;
  /// @param v the vertices.
  /// @param t one tag per segment (checked by Domain2D).
  ClosedPolyline(Eigen::Matrix2Xd v, std::vector<int> t) : vertices(std::move(v)), tags(std::move(t)) {}
  /// Every segment gets the same tag.
  /// @param v the vertices.
  /// @param tag the tag of every segment.
  ClosedPolyline(Eigen::Matrix2Xd v, int tag)
      : vertices(std::move(v)), tags(static_cast<std::size_t>(vertices.cols()), tag) {}

  Index size() const { return vertices.cols(); }
  /// @return the signed area by the shoelace formula: positive when counter-clockwise.
  double signed_area() const {
    const Index n = vertices.cols();
    double twice = 0;
    for (Index i = 0; i < n; ++i) {
      const Eigen::Vector2d a = vertices.col(i), b = vertices.col((i + 1) % n);
      twice += a.x() * b.y() - a.y() * b.x();
    }
    return 0.5 * twice;
  }
  /// @return the same loop traversed the other way; segment tags follow their segments.
  ClosedPolyline reversed() const {
    const Index n = vertices.cols();
    ClosedPolyline r;
    r.vertices.resize(2, n);
    r.tags.resize(static_cast<std::size_t>(n));
    for (Index i = 0; i < n; ++i) {
      r.vertices.col(i) = vertices.col((n - i) % n);
      // new segment i joins old vertices (n - i) % n and (n - i - 1): that is old segment n - i - 1
      r.tags[static_cast<std::size_t>(i)] = tags[static_cast<std::size_t>(n - i - 1)];
    }
    return r;
  }
};

/// Cosine and sine of `angle`, exact (0 or +-1) at multiples of pi/2 up to round-off, so arcs
/// that end on an axis end exactly on it.
/// @param angle radians, from +x toward +y.
/// @return (cos, sin).
inline Eigen::Vector2d unit_direction(double angle) {
  double c = std::cos(angle), s = std::sin(angle);
  if (std::abs(c) < 4 * std::numeric_limits<double>::epsilon()) c = 0, s = s > 0 ? 1 : -1;
  if (std::abs(s) < 4 * std::numeric_limits<double>::epsilon()) s = 0, c = c > 0 ? 1 : -1;
  return {c, s};
}

/// Points on a circular arc from begin_angle to end_angle (radians; counter-clockwise when
/// end > begin), `segments` chords, so segments + 1 columns including both ends.
/// @param centre finite.
/// @param radius finite, > 0.
/// @param begin_angle, end_angle finite and different, radians.
/// @param segments >= 1.
/// @return the points, one per column.
inline Eigen::Matrix2Xd arc_points(const Eigen::Vector2d& centre, double radius, double begin_angle,
                                   double end_angle, int segments) {
  EFG_REQUIRE(detail::all_finite(centre), "arc_points: centre = (", centre.x(), ", ", centre.y(), "), expected finite");
  EFG_REQUIRE(std::isfinite(radius) && radius > 0, "arc_points: radius = ", radius, ", expected finite and > 0");
  EFG_REQUIRE(std::isfinite(begin_angle) && std::isfinite(end_angle) && begin_angle != end_angle,
              "arc_points: angles ", begin_angle, " and ", end_angle, ", expected finite and different");
  EFG_REQUIRE(segments >= 1, "arc_points: segments = ", segments, ", expected at least 1");
  Eigen::Matrix2Xd p(2, segments + 1);
  for (int k = 0; k <= segments; ++k) {
    const double t = begin_angle + (end_angle - begin_angle) * (static_cast<double>(k) / segments);
    p.col(k) = centre + radius * unit_direction(t);
  }
  return p;
}

/// A full circle as a closed polyline of `segments` chords (counter-clockwise, first vertex at
/// angle 0), every segment tagged `tag`.
/// @param centre finite.
/// @param radius finite, > 0.
/// @param segments >= 3 chords.
/// @param tag of every segment.
/// @return the polyline (its area is slightly below the circle's).
inline ClosedPolyline circle_polyline(const Eigen::Vector2d& centre, double radius, int segments, int tag) {
  EFG_REQUIRE(segments >= 3, "circle_polyline: segments = ", segments, ", expected at least 3");
  const double two_pi = 2 * efg::pi;
  Eigen::Matrix2Xd p = arc_points(centre, radius, 0.0, two_pi, segments);
  return ClosedPolyline(p.leftCols(segments), tag);
}

/// Builds a closed polyline piece by piece: start(p), then line_to / arc_to, then close(tag).
class PolylineBuilder {
public:
  /// @param start the first vertex.
  explicit PolylineBuilder(const Eigen::Vector2d& start) { points_.push_back(start); }

  /// A straight segment from the current point to p.
  /// @param p the next vertex.
  /// @param tag the segment's tag.
  /// @return this builder, for chaining.
  PolylineBuilder& line_to(const Eigen::Vector2d& p, int tag) {
    points_.push_back(p);
    tags_.push_back(tag);
    return *this;
  }
  /// A circular arc about `centre` from the current point to `end` (which must lie on the
  /// same circle, relative mismatch below 1e-9), sampled with `segments` chords, sweeping
  /// counter-clockwise when `counterclockwise`, else clockwise. The arc ends exactly at `end`.
  /// @param centre the circle's centre.
  /// @param end the arc's end, on the circle through the current point.
  /// @param segments chords, >= 1.
  /// @param tag of every chord.
  /// @param counterclockwise the sweep direction.
  /// @return this builder, for chaining.
  PolylineBuilder& arc_to(const Eigen::Vector2d& centre, const Eigen::Vector2d& end, int segments, int tag,
                          bool counterclockwise) {
    const Eigen::Vector2d start = points_.back();
    const double r0 = (start - centre).norm(), r1 = (end - centre).norm();
    EFG_REQUIRE(std::isfinite(r0) && r0 > 0 && std::isfinite(r1), "PolylineBuilder::arc_to: radius ", r0,
                ", expected finite and > 0");
    EFG_REQUIRE(std::abs(r0 - r1) <= 1e-9 * r0, "PolylineBuilder::arc_to: end point at radius ", r1,
                " but current point at radius ", r0, "; expected both on one circle");
    EFG_REQUIRE(segments >= 1, "PolylineBuilder::arc_to: segments = ", segments, ", expected at least 1");
    const double two_pi = 2 * efg::pi;
    const double a0 = std::atan2(start.y() - centre.y(), start.x() - centre.x());
    double a1 = std::atan2(end.y() - centre.y(), end.x() - centre.x());
    if (counterclockwise) {
      while (a1 <= a0) a1 += two_pi;
    } else {
      while (a1 >= a0) a1 -= two_pi;
    }
    const Eigen::Matrix2Xd p = arc_points(centre, r0, a0, a1, segments);
    for (int k = 1; k < segments; ++k) line_to(p.col(k), tag);
    return line_to(end, tag);
  }
  /// Closes the loop with a segment from the current point back to the start, tagged `tag`.
  /// If the current point already equals the start, that point is dropped instead.
  /// @param tag of the closing segment (unused when the current point is the start).
  /// @return the polyline.
  ClosedPolyline close(int tag) {
    std::vector<Eigen::Vector2d> pts = points_;
    std::vector<int> tags = tags_;
    if (pts.size() > 1 && pts.back() == pts.front()) {
      pts.pop_back();  // the last segment already returned to the start
    } else {
      tags.push_back(tag);
    }
    Eigen::Matrix2Xd v(2, static_cast<Index>(pts.size()));
    for (std::size_t i = 0; i < pts.size(); ++i) v.col(static_cast<Index>(i)) = pts[i];
    return ClosedPolyline(std::move(v), std::move(tags));
  }

private:
  std::vector<Eigen::Vector2d> points_;
  std::vector<int> tags_;
};

/// One straight boundary segment of a domain, oriented so the material lies on its left.
struct BoundarySegment {
  Eigen::Vector2d start;  ///< first vertex
  Eigen::Vector2d end;    ///< second vertex
  int tag = 0;            ///< the boundary tag
  Index loop = 0;   ///< 0: outer boundary; 1 + k: hole k
  Index index = 0;  ///< position within its loop: it joins vertices index and index + 1
  /// @return the unit tangent, start to end.
  Eigen::Vector2d tangent() const { return (end - start).normalized(); }
  /// @return the tangent turned clockwise: outward, since the material is on the left.
  Eigen::Vector2d normal() const {  ///< unit outward normal
    const Eigen::Vector2d d = (end - start).normalized();
    return {d.y(), -d.x()};
  }
  /// @return the segment's length.
  double length() const { return (end - start).norm(); }
};

/// Where a point lies relative to a domain.
enum class PointLocation { outside, inside, on_boundary };

namespace detail {

/// Squared distance from x to the segment [a, b].
inline double segment_distance_sq(const Eigen::Vector2d& x, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double len_sq = d.squaredNorm();
  double t = len_sq > 0 ? (x - a).dot(d) / len_sq : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (a + t * d - x).squaredNorm();
}

/// Orientation of c relative to the directed line a -> b: > 0 left, < 0 right, 0 on it.
inline double orient(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

/// Whether closed segments [a, b] and [c, d] share a point (exact predicates on the inputs'
/// doubles up to the rounding of orient()).
inline bool segments_intersect(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                               const Eigen::Vector2d& d) {
  const double o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  auto on = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r) {
    return std::min(p.x(), q.x()) <= r.x() && r.x() <= std::max(p.x(), q.x()) && std::min(p.y(), q.y()) <= r.y() &&
           r.y() <= std::max(p.y(), q.y());
  };
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) return true;
  if (o1 == 0 && on(a, b, c)) return true;
  if (o2 == 0 && on(a, b, d)) return true;
  if (o3 == 0 && on(c, d, a)) return true;
  if (o4 == 0 && on(c, d, b)) return true;
  return false;
}

/// Whether segment [a, b] meets the axis-aligned box (closed): bounding boxes overlap and the
/// box corners are not all strictly on one side of the segment's line (separating axes).
inline bool segment_meets_box(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::AlignedBox2d& box) {
  if (std::max(a.x(), b.x()) < box.min().x() || std::min(a.x(), b.x()) > box.max().x() ||
      std::max(a.y(), b.y()) < box.min().y() || std::min(a.y(), b.y()) > box.max().y())
    return false;
  const Eigen::Vector2d c[4] = {box.min(), {box.max().x(), box.min().y()}, box.max(), {box.min().x(), box.max().y()}};
  int positive = 0, negative = 0;
  for (const auto& p : c) {
    const double o = orient(a, b, p);
    positive += o > 0;
    negative += o < 0;
  }
  return !(positive == 4 || negative == 4);
}

}  // namespace detail

class Domain2D {
public:
  /// The region inside `outer` and outside every hole. Orientation is fixed up (see top).
  /// @param outer the outer boundary, at least 3 vertices, one tag per segment.
  /// @param holes loops strictly inside `outer`, disjoint from each other.
  /// @throws efg::Error for a degenerate, self-intersecting or crossing loop.
  explicit Domain2D(ClosedPolyline outer, std::vector<ClosedPolyline> holes = {}) {
    loops_.reserve(holes.size() + 1);
    loops_.push_back(std::move(outer));
    for (auto& h : holes) loops_.push_back(std::move(h));
    for (std::size_t k = 0; k < loops_.size(); ++k) validate_loop(k);
    if (loops_[0].signed_area() < 0) loops_[0] = loops_[0].reversed();
    for (std::size_t k = 1; k < loops_.size(); ++k)
      if (loops_[k].signed_area() > 0) loops_[k] = loops_[k].reversed();
    build_segments();
    check_crossings();
    check_holes_nested();
    build_slabs();
  }

  /// Axis-aligned rectangle [lo, hi], sides tagged by `tags`.
  /// @param lo, hi corners, hi > lo in x and y.
  /// @param tags the four sides' tags.
  /// @return the domain.
  static Domain2D rectangle(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, const RectangleTags& tags = {}) {
    EFG_REQUIRE(detail::all_finite(lo) && detail::all_finite(hi), "Domain2D::rectangle: corners (", lo.x(), ", ",
                lo.y(), ") and (",
                hi.x(), ", ", hi.y(), "), expected finite");
    EFG_REQUIRE(hi.x() > lo.x() && hi.y() > lo.y(), "Domain2D::rectangle: hi = (", hi.x(), ", ", hi.y(),
                ") must exceed lo = (", lo.x(), ", ", lo.y(), ") in both coordinates");
    Eigen::Matrix2Xd v(2, 4);
    v << lo.x(), hi.x(), hi.x(), lo.x(), lo.y(), lo.y(), hi.y(), hi.y();
    return Domain2D(ClosedPolyline(v, {tags.bottom, tags.right, tags.top, tags.left}));
  }

  /// The quarter model of a plate with a circular hole: the square [0, side]^2 minus the disc of
  /// `radius` about the origin, the quarter arc sampled with `arc_segments` chords. Tags: y = 0
  /// bottom, x = side right, y = side top, x = 0 left, the arc `hole_tag`. Curve area:
  /// side^2 - pi radius^2 / 4 (the polygon's is slightly larger).
  /// @param side > radius.
  /// @param radius > 0.
  /// @param arc_segments chords of the quarter arc, >= 1.
  /// @param tags the straight sides' tags.
  /// @param hole_tag the arc's tag.
  /// @return the domain.
  static Domain2D quarter_plate_with_hole(double side, double radius, int arc_segments, const RectangleTags& tags = {},
                                          int hole_tag = boundary_tag::hole) {
    EFG_REQUIRE(std::isfinite(side) && std::isfinite(radius) && radius > 0 && side > radius,
                "Domain2D::quarter_plate_with_hole: side = ", side, ", radius = ", radius,
                ", expected finite with 0 < radius < side");
    PolylineBuilder b({radius, 0.0});
    b.line_to({side, 0.0}, tags.bottom).line_to({side, side}, tags.right).line_to({0.0, side}, tags.top);
    b.line_to({0.0, radius}, tags.left);
    b.arc_to({0.0, 0.0}, {radius, 0.0}, arc_segments, hole_tag, false);
    return Domain2D(b.close(hole_tag));
  }

  /// The ring between two concentric circles, each sampled with its own number of chords.
  /// @param centre the circles' centre.
  /// @param inner_radius, outer_radius 0 < inner < outer.
  /// @param outer_segments, inner_segments chords, >= 3 each.
  /// @param outer_tag, inner_tag the circles' tags.
  /// @return the domain.
  static Domain2D annulus(const Eigen::Vector2d& centre, double inner_radius, double outer_radius, int outer_segments,
                          int inner_segments, int outer_tag = boundary_tag::outer,
                          int inner_tag = boundary_tag::inner) {
    EFG_REQUIRE(std::isfinite(inner_radius) && std::isfinite(outer_radius) && inner_radius > 0 &&
                    outer_radius > inner_radius,
                "Domain2D::annulus: inner_radius = ", inner_radius, ", outer_radius = ", outer_radius,
                ", expected finite with 0 < inner < outer");
    return Domain2D(circle_polyline(centre, outer_radius, outer_segments, outer_tag),
                    {circle_polyline(centre, inner_radius, inner_segments, inner_tag)});
  }

  /// @return loop 0, the outer boundary (counter-clockwise), then the holes (clockwise).
  const std::vector<ClosedPolyline>& loops() const { return loops_; }
  /// @return the outer boundary, counter-clockwise.
  const ClosedPolyline& outer() const { return loops_[0]; }
  /// @return the number of holes.
  Index hole_count() const { return static_cast<Index>(loops_.size()) - 1; }
  /// @return all boundary segments, loop by loop, material on their left.
  const std::vector<BoundarySegment>& segments() const { return segments_; }
  /// @return the distinct tags in use, sorted.
  std::vector<int> tags() const {
    std::vector<int> t;
    for (const auto& s : segments_) t.push_back(s.tag);
    std::sort(t.begin(), t.end());
    t.erase(std::unique(t.begin(), t.end()), t.end());
    return t;
  }
  /// @param tag any integer.
  /// @return whether a boundary segment carries it.
  bool has_tag(int tag) const {
    for (const auto& s : segments_)
      if (s.tag == tag) return true;
    return false;
  }

  /// The vertices where a segment tagged `tag_a` meets one tagged `tag_b` (in either order
  /// along the loop), e.g. the corner where a clamped edge meets a loaded one, for conditions
  /// imposed at isolated points. One column per vertex, in loop order.
  /// @param tag_a, tag_b boundary tags (equal: vertices between two segments of that tag).
  /// @return the vertices; none when the tags never meet.
  Eigen::Matrix2Xd junctions(int tag_a, int tag_b) const {
    std::vector<Eigen::Vector2d> found;
    for (const auto& l : loops_) {
      const Index n = l.size();
      for (Index i = 0; i < n; ++i) {
        const int before = l.tags[static_cast<std::size_t>((i + n - 1) % n)];
        const int after = l.tags[static_cast<std::size_t>(i)];
        if ((before == tag_a && after == tag_b) || (before == tag_b && after == tag_a))
          found.push_back(l.vertices.col(i));
      }
    }
    Eigen::Matrix2Xd m(2, static_cast<Index>(found.size()));
    for (std::size_t k = 0; k < found.size(); ++k) m.col(static_cast<Index>(k)) = found[k];
    return m;
  }

  /// @return the bounding box of the outer boundary.
  Eigen::AlignedBox2d bounding_box() const { return box_; }
  /// @return the length of the bounding box's diagonal: the length scale for tolerances.
  double diameter() const { return box_.diagonal().norm(); }
  /// @return the distance within which a point counts as on the boundary (1e-12 of the diameter).
  double boundary_tolerance() const { return tolerance_; }
  /// @return the exact area of the polygon (outer minus holes).
  double area() const {
    double a = 0;
    for (const auto& l : loops_) a += l.signed_area();  // holes are clockwise, so negative
    return a;
  }
  /// @return the length of the whole boundary.
  double perimeter() const {
    double p = 0;
    for (const auto& s : segments_) p += s.length();
    return p;
  }
  /// @param tag a boundary tag.
  /// @return the total length of the segments with `tag` (0 when none has it).
  double perimeter(int tag) const {
    double p = 0;
    for (const auto& s : segments_)
      if (s.tag == tag) p += s.length();
    return p;
  }

  /// @param x any point.
  /// @return inside, outside or on the boundary (within boundary_tolerance()).
  PointLocation locate(const Eigen::Vector2d& x) const {
    EFG_REQUIRE(detail::all_finite(x), "Domain2D::locate: point (", x.x(), ", ", x.y(), "), expected finite");
    const double tol = tolerance_;
    if (x.x() < box_.min().x() - tol || x.x() > box_.max().x() + tol || x.y() < box_.min().y() - tol ||
        x.y() > box_.max().y() + tol)
      return PointLocation::outside;
    const auto& slab = slabs_[slab_of(x.y())];
    bool inside = false;
    for (Index s : slab) {
      const auto& seg = segments_[static_cast<std::size_t>(s)];
      const Eigen::Vector2d& a = seg.start;
      const Eigen::Vector2d& b = seg.end;
      if (detail::segment_distance_sq(x, a, b) <= tol * tol) return PointLocation::on_boundary;
      // Crossing rule, half-open in y so a ray through a vertex counts once.
      if ((a.y() > x.y()) != (b.y() > x.y())) {
        const double xi = a.x() + (x.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
        if (x.x() < xi) inside = !inside;
      }
    }
    return inside ? PointLocation::inside : PointLocation::outside;
  }
  /// @param x any point.
  /// @return true inside the closed domain: interior or on the boundary; points in holes are outside.
  bool contains(const Eigen::Vector2d& x) const { return locate(x) != PointLocation::outside; }

  /// @param x any point.
  /// @return the distance from x to the nearest boundary segment (brute force over all segments).
  double distance_to_boundary(const Eigen::Vector2d& x) const {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& s : segments_) best = std::min(best, detail::segment_distance_sq(x, s.start, s.end));
    return std::sqrt(best);
  }

private:
  std::vector<ClosedPolyline> loops_;
  std::vector<BoundarySegment> segments_;
  Eigen::AlignedBox2d box_;
  double tolerance_ = 0;
  // Horizontal slabs of the bounding box, each listing the segments whose y-range (widened by
  // the tolerance) overlaps it: an inside test visits only the segments near its y.
  std::vector<std::vector<Index>> slabs_;
  double slab_y0_ = 0, slab_height_ = 1;

  static std::string loop_label(std::size_t k) {
    return k == 0 ? std::string("outer boundary") : "hole " + std::to_string(k - 1);
  }

  void validate_loop(std::size_t k) const {
    const ClosedPolyline& l = loops_[k];
    const Index n = l.vertices.cols();
    EFG_REQUIRE(n >= 3, "Domain2D: ", loop_label(k),
                " has ", n, " vertices, expected at least 3");
    EFG_REQUIRE(static_cast<Index>(l.tags.size()) == n, "Domain2D: ", loop_label(k), " has ", l.tags.size(),
                " segment tags for ", n,
                " vertices, expected one tag per segment");
    for (Index i = 0; i < n; ++i)
      EFG_REQUIRE(detail::all_finite(l.vertices.col(i)), "Domain2D: ", loop_label(k), " vertex ", i,
                  " = (", l.vertices(0, i), ", ",
                  l.vertices(1, i), "), expected finite coordinates");
    for (Index i = 0; i < n; ++i) {
      const Index j = (i + 1) % n;
      EFG_REQUIRE(l.vertices.col(i) != l.vertices.col(j), "Domain2D: ", loop_label(k), " segment ", i,
                  " from vertex ", i, " to vertex ", j,
                  " has zero length at (", l.vertices(0, i), ", ", l.vertices(1, i), ")",
                  j == 0 ? "; do not repeat the first vertex at the end" : "");
    }
    const double extent = (l.vertices.rowwise().maxCoeff() - l.vertices.rowwise().minCoeff()).norm();
    EFG_REQUIRE(std::abs(l.signed_area()) > 1e-14 * extent * extent, "Domain2D: ", loop_label(k),
                " encloses zero area (", l.signed_area(),
                "), expected a proper polygon");
  }

  void build_segments() {
    segments_.clear();
    box_.setEmpty();
    for (std::size_t k = 0; k < loops_.size(); ++k) {
      const ClosedPolyline& l = loops_[k];
      const Index n = l.vertices.cols();
      for (Index i = 0; i < n; ++i) {
        BoundarySegment s;
        s.start = l.vertices.col(i);
        s.end = l.vertices.col((i + 1) % n);
        s.tag = l.tags[static_cast<std::size_t>(i)];
        s.loop = static_cast<Index>(k);
        s.index = i;
        segments_.push_back(s);
        box_.extend(s.start);
      }
    }
    tolerance_ = 1e-12 * box_.diagonal().norm();
  }

  // Segments that share no endpoint must not meet; neighbours must not overlap. Sweep over x.
  void check_crossings() const {
    const Index m = static_cast<Index>(segments_.size());
    std::vector<Index> order(static_cast<std::size_t>(m));
    for (Index i = 0; i < m; ++i) order[static_cast<std::size_t>(i)] = i;
    auto xmin = [&](Index i) { return std::min(segments_[i].start.x(), segments_[i].end.x()); };
    auto xmax = [&](Index i) { return std::max(segments_[i].start.x(), segments_[i].end.x()); };
    std::sort(order.begin(), order.end(), [&](Index a, Index b) { return xmin(a) < xmin(b); });
    for (std::size_t p = 0; p < order.size(); ++p) {
      const Index i = order[p];
      const auto& si = segments_[static_cast<std::size_t>(i)];
      for (std::size_t q = p + 1; q < order.size() && xmin(order[q]) <= xmax(i); ++q) {
        const Index j = order[q];
        const auto& sj = segments_[static_cast<std::size_t>(j)];
        const Index n = loops_[static_cast<std::size_t>(si.loop)].size();
        const bool i_then_j = si.loop == sj.loop && (si.index + 1) % n == sj.index;
        const bool j_then_i = si.loop == sj.loop && (sj.index + 1) % n == si.index;
        if (i_then_j || j_then_i) {
          // Neighbours share a vertex; they must not fold back onto each other, and must not
          // meet anywhere else (impossible for straight segments unless they fold).
          const Eigen::Vector2d shared = i_then_j ? si.end : si.start;
          const Eigen::Vector2d pi = i_then_j ? si.start : si.end;
          const Eigen::Vector2d pj = i_then_j ? sj.end : sj.start;
          const bool folds = detail::orient(pi, shared, pj) == 0 && (pi - shared).dot(pj - shared) > 0;
          EFG_REQUIRE(!folds, "Domain2D: boundary folds back on itself at (", shared.x(), ", ", shared.y(),
                      "), expected a simple polygon");
          continue;
        }
        EFG_REQUIRE(!detail::segments_intersect(si.start, si.end, sj.start, sj.end), "Domain2D: ",
                    loop_label(static_cast<std::size_t>(si.loop)), " segment from (", si.start.x(), ", ", si.start.y(),
                    ") to (", si.end.x(), ", ", si.end.y(), ") crosses ", loop_label(static_cast<std::size_t>(sj.loop)),
                    " segment from (", sj.start.x(), ", ", sj.start.y(), ") to (", sj.end.x(), ", ", sj.end.y(),
                    "), expected non-intersecting boundary loops");
      }
    }
  }

  // With no crossings, a hole is inside the outer loop (and outside the other holes) iff its
  // first vertex is.
  void check_holes_nested() const {
    for (std::size_t k = 1; k < loops_.size(); ++k) {
      const Eigen::Vector2d p = loops_[k].vertices.col(0);
      EFG_REQUIRE(inside_loop(loops_[0], p), "Domain2D: hole ", k - 1, " (first vertex (", p.x(), ", ", p.y(),
                  ")) lies outside the outer boundary, expected every hole inside it");
      for (std::size_t o = 1; o < loops_.size(); ++o)
        EFG_REQUIRE(o == k || !inside_loop(loops_[o], p), "Domain2D: hole ", k - 1, " lies inside hole ", o - 1,
                    ", expected disjoint holes");
    }
  }

  static bool inside_loop(const ClosedPolyline& l, const Eigen::Vector2d& x) {
    const Index n = l.vertices.cols();
    bool inside = false;
    for (Index i = 0; i < n; ++i) {
      const Eigen::Vector2d a = l.vertices.col(i), b = l.vertices.col((i + 1) % n);
      if ((a.y() > x.y()) != (b.y() > x.y())) {
        const double xi = a.x() + (x.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
        if (x.x() < xi) inside = !inside;
      }
    }
    return inside;
  }

  std::size_t slab_of(double y) const {
    const double t = std::floor((y - slab_y0_) / slab_height_);
    const double last = static_cast<double>(slabs_.size() - 1);
    return static_cast<std::size_t>(std::clamp(t, 0.0, last));
  }

  void build_slabs() {
    const std::size_t count = std::clamp<std::size_t>(segments_.size() / 2, 1, 4096);
    slabs_.assign(count, {});
    slab_y0_ = box_.min().y();
    slab_height_ = (box_.max().y() - box_.min().y()) / static_cast<double>(count);
    for (std::size_t s = 0; s < segments_.size(); ++s) {
      const auto& seg = segments_[s];
      const std::size_t lo = slab_of(std::min(seg.start.y(), seg.end.y()) - tolerance_);
      const std::size_t hi = slab_of(std::max(seg.start.y(), seg.end.y()) + tolerance_);
      for (std::size_t k = lo; k <= hi; ++k) slabs_[k].push_back(static_cast<Index>(s));
    }
  }
};

}  // namespace efg
