#pragma once
/// @file
/// Covering lists at quadrature points and the node-pair sparsity pattern they induce.
///
/// EFG matrices couple nodes I and J when some integration point lies in both supports. Rather
/// than emitting one triplet per (point, I, J) — about 1e8 triplets at 1e5 points — the pattern
/// is built once as a node adjacency (CSR, rows sorted), and matrices with B x B blocks per node
/// pair are laid out from it, so assembly accumulates straight into the final storage.
///
/// Block layout (column-major, DOF d = B * node + component): column B*J + c holds, for the k-th
/// neighbour I of J, rows B*I + r at position outer(B*J + c) + B*k + r.

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/SparseCore>

#include "efg/approx/node_cloud.hpp"
#include "efg/assembly/parallel.hpp"
#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/solve/linear.hpp"

namespace efg {

/// The nodes covering each of many points, ascending per point (compressed rows).
struct CoveringLists {
  std::vector<Index> offsets{0};
  std::vector<std::int32_t> nodes;

  Index point_count() const { return static_cast<Index>(offsets.size()) - 1; }
  Index entry_count() const { return static_cast<Index>(nodes.size()); }
  Index begin(Index p) const { return offsets[static_cast<std::size_t>(p)]; }
  Index end(Index p) const { return offsets[static_cast<std::size_t>(p + 1)]; }
  Index size(Index p) const { return end(p) - begin(p); }
  const std::int32_t* data(Index p) const { return nodes.data() + begin(p); }
};

/// Covering lists of the columns of `points`, computed in `threads` contiguous blocks.
/// @param cloud the nodes and supports.
/// @param points one column per point, finite.
/// @param threads 1..1024; the result does not depend on it.
/// @return the covering nodes of each point.
template <int Dim>
CoveringLists covering_lists(const NodeCloud<Dim>& cloud, const Eigen::Matrix<double, Dim, Eigen::Dynamic>& points,
                             int threads) {
  detail::require_threads(threads, "covering_lists");
  const Index count = points.cols();
  for (Index p = 0; p < count; ++p)
    EFG_REQUIRE(points.col(p).allFinite(), "covering_lists: point ", p, " is not finite");
  const Index blocks = std::max<Index>(1, std::min<Index>(threads, count));
  std::vector<CoveringLists> parts(static_cast<std::size_t>(blocks));
  detail::parallel_blocks(count, static_cast<int>(blocks), [&](Index first, Index last, Index b) {
    CoveringLists& part = parts[static_cast<std::size_t>(b)];
    part.offsets.reserve(static_cast<std::size_t>(last - first + 1));
    CoverQueryBuffer buffer;
    cloud.covering_each(points, first, last, [&part](Index, const std::vector<Index>& nodes) {
      for (Index I : nodes) part.nodes.push_back(static_cast<std::int32_t>(I));
      part.offsets.push_back(static_cast<Index>(part.nodes.size()));
    }, buffer);
  });
  CoveringLists all = std::move(parts[0]);
  for (std::size_t b = 1; b < parts.size(); ++b) {
    const Index shift = all.entry_count();
    for (std::size_t k = 1; k < parts[b].offsets.size(); ++k) all.offsets.push_back(parts[b].offsets[k] + shift);
    all.nodes.insert(all.nodes.end(), parts[b].nodes.begin(), parts[b].nodes.end());
  }
  return all;
}

/// Node adjacency: J's neighbours are all nodes that share an integration point with J
/// (J itself included when it covers any point). Rows ascending.
class NodePairPattern {
public:
  NodePairPattern() = default;

  /// The union of the pairs of every list set. `threads` splits the work over node ranges;
  /// the result does not depend on it.
  /// @param node_count the nodes of the cloud the lists index.
  /// @param sets the covering lists of every point set (domain, boundary, ...).
  /// @param threads 1..1024.
  NodePairPattern(Index node_count, const std::vector<const CoveringLists*>& sets, int threads) : nodes_(node_count) {
    detail::require_threads(threads, "NodePairPattern");
    EFG_REQUIRE(node_count > 0 && node_count < std::numeric_limits<std::int32_t>::max(), "NodePairPattern: ",
                node_count, " nodes, expected 1 .. 2^31 - 2");
    // Inverse map node -> (set, point), by counting sort.
    std::vector<Index> start(static_cast<std::size_t>(node_count + 1), 0);
    for (const CoveringLists* s : sets)
      for (std::int32_t I : s->nodes) {
        EFG_REQUIRE(I >= 0 && I < node_count, "NodePairPattern: node index ", I, " out of range [0, ", node_count, ")");
        ++start[static_cast<std::size_t>(I) + 1];
      }
    for (std::size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
    // Points are numbered globally across the sets: point p of set s is base[s] + p.
    std::vector<Index> base(sets.size() + 1, 0);
    for (std::size_t s = 0; s < sets.size(); ++s) base[s + 1] = base[s] + sets[s]->point_count();
    EFG_REQUIRE(base.back() < std::numeric_limits<std::int32_t>::max(), "NodePairPattern: ", base.back(),
                " points, expected fewer than 2^31 - 1");
    std::vector<std::int32_t> refs(static_cast<std::size_t>(start.back()));
    {
      std::vector<Index> fill(start.begin(), start.end() - 1);
      for (std::size_t s = 0; s < sets.size(); ++s)
        for (Index p = 0; p < sets[s]->point_count(); ++p)
          for (Index e = sets[s]->begin(p); e < sets[s]->end(p); ++e)
            refs[static_cast<std::size_t>(fill[static_cast<std::size_t>(sets[s]->nodes[static_cast<std::size_t>(e)])]++)] =
                static_cast<std::int32_t>(base[s] + p);
    }
    // Per node: union of the covering lists that contain it (marker array per thread).
    const Index blocks = std::max<Index>(1, std::min<Index>(threads, node_count));
    std::vector<std::vector<std::int32_t>> rows(static_cast<std::size_t>(node_count));
    detail::parallel_blocks(node_count, static_cast<int>(blocks), [&](Index first, Index last, Index) {
      std::vector<Index> mark(static_cast<std::size_t>(node_count), -1);
      std::vector<std::int32_t> row;
      for (Index J = first; J < last; ++J) {
        row.clear();
        const std::int32_t* previous = nullptr;
        Index previous_size = -1;
        for (Index r = start[static_cast<std::size_t>(J)]; r < start[static_cast<std::size_t>(J + 1)]; ++r) {
          const Index global = refs[static_cast<std::size_t>(r)];
          const auto set = static_cast<std::size_t>(std::upper_bound(base.begin(), base.end(), global) - base.begin() - 1);
          const CoveringLists& s = *sets[set];
          const Index point = global - base[set];
          const std::int32_t* list = s.data(point);
          const Index n = s.size(point);
          // Neighbouring points often share a list; skip exact repeats cheaply.
          if (n == previous_size && std::equal(list, list + n, previous)) continue;
          previous = list;
          previous_size = n;
          for (Index k = 0; k < n; ++k) {
            const std::int32_t I = list[k];
            if (mark[static_cast<std::size_t>(I)] != J) {
              mark[static_cast<std::size_t>(I)] = J;
              row.push_back(I);
            }
          }
        }
        std::sort(row.begin(), row.end());
        rows[static_cast<std::size_t>(J)] = row;
      }
    });
    offsets_.assign(static_cast<std::size_t>(node_count + 1), 0);
    for (Index J = 0; J < node_count; ++J)
      offsets_[static_cast<std::size_t>(J + 1)] = offsets_[static_cast<std::size_t>(J)] +
                                                  static_cast<Index>(rows[static_cast<std::size_t>(J)].size());
    neighbours_.reserve(static_cast<std::size_t>(offsets_.back()));
    for (auto& row : rows) {
      neighbours_.insert(neighbours_.end(), row.begin(), row.end());
      std::vector<std::int32_t>().swap(row);
    }
  }

  Index node_count() const { return nodes_; }
  /// @return the number of (I, J) node pairs, both orders counted.
  Index pair_count() const { return offsets_.empty() ? 0 : offsets_.back(); }
  Index degree(Index J) const { return offsets_[static_cast<std::size_t>(J + 1)] - offsets_[static_cast<std::size_t>(J)]; }
  const std::int32_t* neighbours(Index J) const { return neighbours_.data() + offsets_[static_cast<std::size_t>(J)]; }
  Index neighbour_offset(Index J) const { return offsets_[static_cast<std::size_t>(J)]; }

  /// @param I, J node indices.
  /// @return the position k of I among J's neighbours, or -1 when they share no point.
  Index find(Index I, Index J) const {
    const std::int32_t* first = neighbours(J);
    const std::int32_t* last = first + degree(J);
    const std::int32_t* it = std::lower_bound(first, last, static_cast<std::int32_t>(I));
    return it != last && *it == I ? static_cast<Index>(it - first) : -1;
  }

  /// @param block the block size B (2 for 2D elasticity).
  /// @param J node.
  /// @param c component, 0 <= c < B.
  /// @return the start of column B*J + c in block_matrix(B)'s stored entries.
  Index column_start(int block, Index J, int c) const {
    return static_cast<Index>(block) * block * offsets_[static_cast<std::size_t>(J)] +
           static_cast<Index>(c) * block * degree(J);
  }

  /// @param block the block size B >= 1.
  /// @return the (B n) x (B n) matrix holding every block of the pattern, all values zero, compressed.
  SparseMatrix block_matrix(int block) const {
    EFG_REQUIRE(block >= 1 && block <= 8, "NodePairPattern::block_matrix: block size ", block, ", expected 1 .. 8");
    const Index B = block, n = nodes_ * B, nnz = B * B * pair_count();
    EFG_REQUIRE(nnz < std::numeric_limits<int>::max(), "NodePairPattern::block_matrix: ", nnz,
                " entries exceed the 32-bit index range of efg::SparseMatrix");
    SparseMatrix A(n, n);
    A.resizeNonZeros(nnz);
    int* outer = A.outerIndexPtr();
    int* inner = A.innerIndexPtr();
    double* values = A.valuePtr();
    for (Index J = 0; J < nodes_; ++J)
      for (int c = 0; c < block; ++c) {
        const Index col = B * J + c, s = column_start(block, J, c);
        outer[col] = static_cast<int>(s);
        const std::int32_t* row = neighbours(J);
        for (Index k = 0; k < degree(J); ++k)
          for (Index r = 0; r < B; ++r) {
            inner[s + B * k + r] = static_cast<int>(B * row[k] + r);
            values[s + B * k + r] = 0.0;
          }
      }
    outer[n] = static_cast<int>(nnz);
    return A;
  }

private:
  Index nodes_ = 0;
  std::vector<Index> offsets_;
  std::vector<std::int32_t> neighbours_;
};

}  // namespace efg
