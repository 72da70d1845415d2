// Batch evaluation: evaluate_batch with 1 and 3 threads equals pointwise evaluate bit for bit
// (same arithmetic per point, whichever thread runs it; the batch kernel of orders 0 and 1
// performs the scalar kernel's operations lane by lane, see mls_lanes_test.cpp), the workspace
// overloads equal the allocating ones, and an error inside a worker thread reaches the caller
// as efg::Error.
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "approx/clouds.hpp"
#include "efg/efg.hpp"
#include "support/fpe_guard.hpp"
#include "support/sanitizers.hpp"

namespace {

using efg::Index;
using efg::SupportShape;
using efg::test::CloudKind;

// Limits the address space to the current size plus `headroom` bytes (for a forked child).
[[maybe_unused]] void cap_address_space_above_current(long headroom) {
  long pages = 0;
  std::FILE* statm = std::fopen("/proc/self/statm", "r");
  if (statm == nullptr || std::fscanf(statm, "%ld", &pages) != 1) std::_Exit(3);
  std::fclose(statm);
  const auto limit = static_cast<rlim_t>(pages * sysconf(_SC_PAGESIZE) + headroom);
  const rlimit cap{limit, limit};
  if (setrlimit(RLIMIT_AS, &cap) != 0) std::_Exit(4);
}

// True when starting `count` threads at once fails for at least one of them.
[[maybe_unused]] bool thread_start_fails(int count) {
  std::vector<std::thread> started;
  std::atomic<bool> release{false};
  bool failed = false;
  try {
    for (int t = 0; t < count; ++t)
      started.emplace_back([&] {
        while (!release) std::this_thread::yield();
      });
  } catch (const std::system_error&) {
    failed = true;
  }
  release = true;
  for (auto& t : started) t.join();
  return failed;
}

template <class MLS>
void expect_table_equals_pointwise(const MLS& mls, const typename MLS::Points& points, int order, int threads) {
  constexpr int D = MLS::dim;
  const auto table = mls.evaluate_batch(points, order, threads);
  ASSERT_EQ(table.point_count(), points.cols());
  EXPECT_EQ(table.order, order);
  ASSERT_EQ(static_cast<Index>(table.rconds.size()), points.cols());
  EXPECT_EQ(table.offsets.front(), 0);
  Index entries = 0;
  for (Index p = 0; p < points.cols(); ++p) {
    const auto s = mls.evaluate(points.col(p), order);
    ASSERT_EQ(table.end(p) - table.begin(p), s.size()) << "point " << p;
    EXPECT_EQ(table.rconds[static_cast<std::size_t>(p)], s.rcond());
    for (Index k = 0; k < s.size(); ++k) {
      const Index e = table.begin(p) + k;
      EXPECT_EQ(table.node(e), s.node(k));
      EXPECT_EQ(table.value(e), s.value(k)) << "point " << p << ", entry " << k;
      for (int i = 0; i < D && order >= 1; ++i) {
        EXPECT_EQ(table.gradient(e, i), s.gradient(k, i));
        for (int j = 0; j < D && order >= 2; ++j) EXPECT_EQ(table.hessian(e, i, j), s.hessian(k, i, j));
      }
    }
    entries += s.size();
  }
  EXPECT_EQ(table.entry_count(), entries);
  EXPECT_EQ(static_cast<Index>(table.values.size()), entries);
  EXPECT_EQ(static_cast<Index>(table.gradients.size()), order >= 1 ? entries * D : 0);
  EXPECT_EQ(static_cast<Index>(table.hessians.size()), order >= 2 ? entries * efg::hessian_size<D> : 0);
}

TEST(Batch, OneAndThreeThreadsEqualPointwiseEvaluation2D) {
  const auto cloud = efg::test::make_cloud<2>(CloudKind::graded, 12, 800, 6, 2.0, SupportShape::circular);
  const efg::MLSApproximant<efg::QuadraticBasis<2>, efg::CubicSpline> mls(cloud);
  const auto points = efg::test::random_points<2>(101, 0.02, 0.98, 801);  // not a multiple of 3
  for (int order : {0, 1, 2})
    for (int threads : {1, 3}) {
      SCOPED_TRACE("order " + std::to_string(order) + ", threads " + std::to_string(threads));
      expect_table_equals_pointwise(mls, points, order, threads);
    }
}

TEST(Batch, RectangularSupports3DAndMoreThreadsThanPoints) {
  const auto cloud = efg::test::make_cloud<3>(CloudKind::jittered, 5, 810, 4, 2.0, SupportShape::rectangular);
  const efg::MLSApproximant<efg::LinearBasis<3>, efg::QuarticSpline> mls(cloud);
  expect_table_equals_pointwise(mls, efg::test::random_points<3>(20, 0.05, 0.95, 811), 2, 3);
  expect_table_equals_pointwise(mls, efg::test::random_points<3>(2, 0.05, 0.95, 812), 1, 3);
  // No points: an empty table.
  const auto empty = mls.evaluate_batch(efg::test::Points<3>(3, 0), 1, 3);
  EXPECT_EQ(empty.point_count(), 0);
  EXPECT_EQ(empty.entry_count(), 0);
}

// Fewer threads than asked for: with the address space capped a little above what the process
// uses, thread stacks cannot be mapped and std::thread throws; the batch used to let that
// escape past joinable threads (std::terminate). Now the calling thread runs the blocks that
// got no thread, with the same result. Sanitizers reserve terabytes of shadow memory, which no
// address-space cap allows, so the check runs without them.
TEST(Batch, RefusedThreadsRunOnTheCallingThread) {
#if EFG_TEST_ASAN || EFG_TEST_TSAN
  GTEST_SKIP() << "sanitizer shadow memory exceeds any address-space cap";
#else
  const auto cloud = efg::test::make_cloud<2>(CloudKind::jittered, 8, 830, 6, 2.0, SupportShape::circular);
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> mls(cloud);
  const auto points = efg::test::random_points<2>(200, 0.05, 0.95, 831);
  const auto serial = mls.evaluate_batch(points, 1, 1);
  EXPECT_EXIT(
      {
        cap_address_space_above_current(32 << 20);
        if (!thread_start_fails(64)) std::_Exit(2);  // the cap did not bite: the test would prove nothing
        const auto capped = mls.evaluate_batch(points, 1, 64);
        std::_Exit(capped.values == serial.values && capped.gradients == serial.gradients ? 0 : 1);
      },
      testing::ExitedWithCode(0), "");
#endif
}

TEST(Batch, WorkspaceOverloadsEqualAllocatingOnes) {
  // One workspace and result reused across points of very different neighbourhood sizes (a
  // graded cloud): stale buffer contents must never leak into a later point.
  const auto cloud = efg::test::make_cloud<2>(CloudKind::graded, 12, 820, 3, 3.0, SupportShape::circular);
  using MLS = efg::MLSApproximant<efg::LinearBasis<2>, efg::TruncatedGaussian>;
  const MLS mls(cloud);
  MLS::Workspace ws;
  efg::ShapeFunctions<2> out;
  const auto points = efg::test::random_points<2>(60, 0.02, 0.98, 821);
  for (Index p = 0; p < points.cols(); ++p) {
    const int order = static_cast<int>(p % 3);
    mls.evaluate(points.col(p), order, out, ws);
    const auto fresh = mls.evaluate(points.col(p), order);
    ASSERT_EQ(out.nodes(), fresh.nodes());
    EXPECT_EQ(out.order(), order);
    EXPECT_EQ(out.values(), fresh.values());
    if (order >= 1) {
      EXPECT_EQ(out.gradients(), fresh.gradients());
    }
    if (order >= 2) {
      EXPECT_EQ(out.hessians(), fresh.hessians());
    }
    // evaluate_nodes with the covering list, and with extra non-covering nodes (documented to
    // contribute zero), gives the same shape functions on the covering nodes.
    efg::ShapeFunctions<2> listed;
    mls.evaluate_nodes(points.col(p), fresh.nodes(), order, listed, ws);
    EXPECT_EQ(listed.values(), fresh.values());
  }
}

// ShapeTable::reserve (what evaluate_batch sizes its tables with; above 4 MB it also advises
// huge pages) keeps the entries, gives the capacity asked for the derivatives of the table's
// order only, and later appends land after the kept entries.
TEST(Batch, TableReserveKeepsEntriesAndSizesOnlyTheOrdersBuffers) {
  const auto cloud = efg::test::make_cloud<2>(CloudKind::regular, 8, 830, 3, 2.5, SupportShape::circular);
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> mls(cloud);
  const auto points = efg::test::random_points<2>(9, 0.1, 0.9, 831);
  const auto table = mls.evaluate_batch(points, 1);
  efg::ShapeTable<2> reserved;
  reserved.order = 1;
  for (Index p = 0; p < 4; ++p) reserved.append(mls.evaluate(points.col(p), 1));
  const std::size_t entries = std::size_t(1) << 20, point_count = std::size_t(1) << 16;  // 8-16 MB buffers
  reserved.reserve(entries, point_count);
  EXPECT_GE(reserved.nodes.capacity(), entries);
  EXPECT_GE(reserved.values.capacity(), entries);
  EXPECT_GE(reserved.gradients.capacity(), 2 * entries);
  EXPECT_EQ(reserved.hessians.capacity(), 0u);  // order 1: no Hessian buffer
  EXPECT_GE(reserved.rconds.capacity(), point_count);
  EXPECT_GE(reserved.offsets.capacity(), point_count + 1);
  for (Index p = 4; p < points.cols(); ++p) reserved.append(mls.evaluate(points.col(p), 1));
  EXPECT_EQ(reserved.offsets, table.offsets);
  EXPECT_EQ(reserved.nodes, table.nodes);
  EXPECT_EQ(reserved.values, table.values);
  EXPECT_EQ(reserved.gradients, table.gradients);
  EXPECT_EQ(reserved.rconds, table.rconds);
}

TEST(Batch, ExtraNonCoveringNodesContributeZero) {
  const auto cloud = efg::test::make_cloud<2>(CloudKind::jittered, 8, 830, 3, 2.0, SupportShape::circular);
  using MLS = efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline>;
  const MLS mls(cloud);
  const Eigen::Vector2d x(0.4, 0.6);
  const auto covering = mls.evaluate(x, 2);
  std::vector<Index> all(static_cast<std::size_t>(cloud.size()));
  for (Index i = 0; i < cloud.size(); ++i) all[static_cast<std::size_t>(i)] = i;
  MLS::Workspace ws;
  efg::ShapeFunctions<2> everything;
  mls.evaluate_nodes(x, all, 2, everything, ws);
  ASSERT_EQ(everything.size(), cloud.size());
  // Zero weight outside the support: exactly zero values and derivatives there; the covering
  // nodes agree to round-off (the moment matrix sums the same nonzero terms).
  Index k = 0;
  for (Index i = 0; i < cloud.size(); ++i) {
    if (k < covering.size() && covering.node(k) == i) {
      EXPECT_NEAR(everything.value(i), covering.value(k), 1e-15);
      EXPECT_NEAR(everything.gradient(i, 0), covering.gradient(k, 0), 1e-13);
      EXPECT_NEAR(everything.hessian(i, 0, 1), covering.hessian(k, 0, 1), 1e-11);
      ++k;
    } else {
      EXPECT_EQ(everything.value(i), 0.0) << "node " << i;
      EXPECT_EQ(everything.gradient(i, 1), 0.0) << "node " << i;
      EXPECT_EQ(everything.hessian(i, 1, 1), 0.0) << "node " << i;
    }
  }
  EXPECT_EQ(k, covering.size());
}

TEST(Batch, ErrorInAWorkerThreadReachesTheCaller) {
  efg::test::FpeTrapsOff guard;  // one case feeds NaN
  const auto cloud = efg::test::make_cloud<2>(CloudKind::regular, 8, 0, 3, 2.0, SupportShape::circular);
  const efg::MLSApproximant<efg::LinearBasis<2>, efg::CubicSpline> mls(cloud);
  for (Index bad : {Index(0), Index(15), Index(29)}) {  // first, middle and last of the 3 blocks
    efg::test::Points<2> points = efg::test::random_points<2>(30, 0.1, 0.9, 840);
    points.col(bad) << 10.0, 10.0;  // covered by no node
    for (int threads : {1, 3}) {
      SCOPED_TRACE("bad point " + std::to_string(bad) + ", threads " + std::to_string(threads));
      EFG_EXPECT_ERROR(mls.evaluate_batch(points, 1, threads), "(10, 10)", "covered by 0 node");
    }
    points.col(bad) << std::numeric_limits<double>::quiet_NaN(), 0.5;
    EFG_EXPECT_ERROR(mls.evaluate_batch(points, 0, 3), "not finite");
  }
}

}  // namespace
