#pragma once
/// @file
/// Containers for MLS shape functions: ShapeFunctions<Dim> at one point, ShapeTable<Dim> for many.
///
/// Derivatives are packed per node: gradients as Dim numbers, Hessians as the upper triangle in
/// row order (2D: xx, xy, yy; 3D: xx, xy, xz, yy, yz, zz). Buffers only grow, so a container
/// reused across points stops allocating once it has seen the largest neighbourhood.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#if defined(__linux__) && !defined(EFG_NO_HUGE_PAGES)
#include <sys/mman.h>
#endif

#include "efg/config.hpp"
#include "efg/error.hpp"

namespace efg {

/// Number of independent second derivatives in Dim dimensions.
template <int Dim>
constexpr int hessian_size = Dim * (Dim + 1) / 2;

/// Position of d2/dx_i dx_j in the packed Hessian (symmetric in i, j).
/// @param dim space dimension, 1-3.
/// @param i, j coordinates, 0 <= i, j < dim, in either order.
/// @return the index in [0, hessian_size<dim>): rows of the upper triangle, xx, xy, (xz,) yy, ...
constexpr int hessian_index(int dim, int i, int j) {
  if (i > j) {
    const int t = i;
    i = j;
    j = t;
  }
  // rows 0..i-1 hold dim, dim-1, ... entries
  return i * dim - i * (i - 1) / 2 + (j - i);
}

/// The MLS shape functions phi_I at one point and their derivatives up to order(), for the
/// covering nodes only: entry k belongs to node node(k). Filled by MLSApproximant::evaluate.
template <int Dim>
class ShapeFunctions {
public:
  static constexpr int dim = Dim;
  static constexpr int hsize = hessian_size<Dim>;

  /// @return the number of covering nodes (entries).
  Index size() const { return static_cast<Index>(nodes_.size()); }
  /// @return the highest derivative order held (0: values, 1: + gradients, 2: + Hessians).
  int order() const { return order_; }
  /// @return the reciprocal 1-norm condition number 1 / (|S|_1 |S^{-1}|_1) of the
  ///         equilibrated moment matrix S at the point: exact by default, an estimate (never
  ///         below the exact value) with MLSOptions::rcond = RcondMethod::estimate.
  double rcond() const { return rcond_; }

  const std::vector<Index>& nodes() const { return nodes_; }
  /// @param k entry, 0 <= k < size() (unchecked).
  /// @return the node index of entry k (ascending in k).
  Index node(Index k) const { return nodes_[static_cast<std::size_t>(k)]; }
  /// @param k entry, 0 <= k < size() (unchecked).
  /// @return phi of entry k's node at the point.
  double value(Index k) const { return values_[static_cast<std::size_t>(k)]; }
  /// @param k entry, 0 <= k < size() (unchecked).
  /// @param i coordinate, 0 <= i < Dim.
  /// @return d phi / d x_i of entry k; needs order() >= 1 (asserted in debug builds).
  double gradient(Index k, int i) const {
    EFG_ASSERT(order_ >= 1);
    return gradients_[static_cast<std::size_t>(k * Dim + i)];
  }
  /// @param k entry, 0 <= k < size() (unchecked).
  /// @param i, j coordinates, in either order.
  /// @return d2 phi / dx_i dx_j of entry k; needs order() == 2 (asserted in debug builds).
  double hessian(Index k, int i, int j) const {
    EFG_ASSERT(order_ >= 2);
    return hessians_[static_cast<std::size_t>(k * hsize + hessian_index(Dim, i, j))];
  }

  /// @return the size() values phi, entry order.
  Eigen::Map<const Eigen::VectorXd> values() const { return {values_.data(), size()}; }
  /// @return a Dim x size() view whose column k is the gradient of entry k.
  /// @throws efg::Error when evaluated with order 0.
  Eigen::Map<const Eigen::Matrix<double, Dim, Eigen::Dynamic>> gradients() const {
    EFG_REQUIRE(order_ >= 1, "ShapeFunctions::gradients: evaluated with derivative order ", order_,
                ", expected order >= 1");
    return {gradients_.data(), Dim, size()};
  }
  /// @return a view whose column k is the packed Hessian (hessian_index) of entry k.
  /// @throws efg::Error when evaluated with order < 2.
  Eigen::Map<const Eigen::Matrix<double, hessian_size<Dim>, Eigen::Dynamic>> hessians() const {
    EFG_REQUIRE(order_ >= 2, "ShapeFunctions::hessians: evaluated with derivative order ", order_,
                ", expected order 2");
    return {hessians_.data(), hsize, size()};
  }

  /// @param u nodal parameters, one per node of the cloud (indexed by node(k), unchecked).
  /// @return u^h at the point: the sum over covering nodes of phi_I u_I. The u_I are parameters,
  ///         not nodal values: MLS does not interpolate (except with SingularWeight).
  double interpolate(const Eigen::Ref<const Eigen::VectorXd>& u) const {
    double sum = 0;
    for (Index k = 0; k < size(); ++k) sum += value(k) * u[node(k)];
    return sum;
  }

  // Raw access for kernels that fill or stream the buffers.
  std::vector<Index>& mutable_nodes() { return nodes_; }
  void resize(Index n, int order) {
    const auto m = static_cast<std::size_t>(n);
    nodes_.resize(m);
    // The value and derivative buffers only grow (size() is that of nodes_), so that a container
    // reused across points neither shrinks nor zero-fills them each time.
    grow(values_, m);
    if (order >= 1) grow(gradients_, m * Dim);
    if (order >= 2) grow(hessians_, m * hsize);
    order_ = order;
  }
  double* value_data() { return values_.data(); }
  double* gradient_data() { return gradients_.data(); }
  double* hessian_data() { return hessians_.data(); }
  const double* value_data() const { return values_.data(); }
  const double* gradient_data() const { return gradients_.data(); }
  const double* hessian_data() const { return hessians_.data(); }
  void set_rcond(double r) { rcond_ = r; }

private:
  static void grow(std::vector<double>& v, std::size_t size) {
    if (v.size() < size) v.resize(size);
  }

  std::vector<Index> nodes_;
  std::vector<double> values_, gradients_, hessians_;
  int order_ = 0;
  double rcond_ = 0;
};

namespace detail {

/// Reserves `count` elements and, on Linux, asks for transparent huge pages over the new
/// buffer (madvise(MADV_HUGEPAGE), a hint; define EFG_NO_HUGE_PAGES to leave it out). A table
/// of 160k points is 60-140 MB written once: with 4 KB pages the page faults cost about as much
/// as the batch kernel itself (measured), with 2 MB pages a 512th of the faults. Only for
/// buffers that are then filled: an advised page is backed in full at its first touch.
template <class T>
void reserve_filled(std::vector<T>& v, std::size_t count) {
  v.reserve(count);
#if defined(__linux__) && !defined(EFG_NO_HUGE_PAGES) && defined(MADV_HUGEPAGE)
  constexpr std::size_t huge = std::size_t(2) << 20;
  const std::size_t bytes = v.capacity() * sizeof(T);
  if (bytes < 2 * huge) return;
  constexpr std::uintptr_t page = 4096;
  const auto begin = (reinterpret_cast<std::uintptr_t>(v.data()) + page - 1) & ~(page - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(v.data()) + bytes) & ~(page - 1);
  if (end > begin) static_cast<void>(madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE));
#endif
}

}  // namespace detail

/// Shape functions at many points in compressed-row form: the entries of point p are
/// offsets[p] .. offsets[p+1]-1.
template <int Dim>
struct ShapeTable {
  static constexpr int dim = Dim;
  static constexpr int hsize = hessian_size<Dim>;
  int order = 0;
  std::vector<Index> offsets{0};
  std::vector<Index> nodes;
  std::vector<double> values, gradients, hessians;
  std::vector<double> rconds;  // one per point

  Index point_count() const { return static_cast<Index>(offsets.size()) - 1; }
  Index entry_count() const { return static_cast<Index>(nodes.size()); }
  Index begin(Index p) const { return offsets[static_cast<std::size_t>(p)]; }
  Index end(Index p) const { return offsets[static_cast<std::size_t>(p + 1)]; }
  Index node(Index e) const { return nodes[static_cast<std::size_t>(e)]; }
  double value(Index e) const { return values[static_cast<std::size_t>(e)]; }
  double gradient(Index e, int i) const { return gradients[static_cast<std::size_t>(e * Dim + i)]; }
  double hessian(Index e, int i, int j) const {
    return hessians[static_cast<std::size_t>(e * hsize + hessian_index(Dim, i, j))];
  }

  /// Capacity for `entries` entries over `points` points in total, for the derivatives `order`
  /// asks for.
  /// @param entries total (node, point) pairs; @param points total points.
  /// @param huge_pages on Linux, advise transparent huge pages for large buffers (see
  ///        detail::reserve_filled): for a table that will be filled up to about this size.
  void reserve(std::size_t entries, std::size_t points, bool huge_pages = true) {
    const auto reserve_buffer = [huge_pages](auto& buffer, std::size_t count) {
      if (huge_pages)
        detail::reserve_filled(buffer, count);
      else
        buffer.reserve(count);
    };
    reserve_buffer(nodes, entries);
    reserve_buffer(values, entries);
    if (order >= 1) reserve_buffer(gradients, entries * Dim);
    if (order >= 2) reserve_buffer(hessians, entries * hsize);
    rconds.reserve(points);
    offsets.reserve(points + 1);
  }

  void append(const ShapeFunctions<Dim>& s) {
    nodes.insert(nodes.end(), s.nodes().begin(), s.nodes().end());
    values.insert(values.end(), s.value_data(), s.value_data() + s.size());
    if (order >= 1) gradients.insert(gradients.end(), s.gradient_data(), s.gradient_data() + s.size() * Dim);
    if (order >= 2) hessians.insert(hessians.end(), s.hessian_data(), s.hessian_data() + s.size() * hsize);
    rconds.push_back(s.rcond());
    offsets.push_back(static_cast<Index>(nodes.size()));
  }

  void append(const ShapeTable& other) {
    const Index shift = entry_count();
    for (std::size_t p = 1; p < other.offsets.size(); ++p) offsets.push_back(other.offsets[p] + shift);
    nodes.insert(nodes.end(), other.nodes.begin(), other.nodes.end());
    values.insert(values.end(), other.values.begin(), other.values.end());
    gradients.insert(gradients.end(), other.gradients.begin(), other.gradients.end());
    hessians.insert(hessians.end(), other.hessians.begin(), other.hessians.end());
    rconds.insert(rconds.end(), other.rconds.begin(), other.rconds.end());
  }
};

}  // namespace efg
