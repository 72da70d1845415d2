#pragma once
/// @file
/// A minimal fork-join helper: run fn(first, last, block) over `blocks` contiguous ranges of
/// [0, count), one thread per block, and rethrow the first exception (in block order). When the
/// system refuses a thread, the calling thread runs the blocks that got none.

#include <algorithm>
#include <exception>
#include <system_error>
#include <thread>
#include <vector>

#include "efg/config.hpp"
#include "efg/error.hpp"

namespace efg::detail {

template <class Fn>
void parallel_blocks(Index count, int threads, Fn&& fn) {
  const Index blocks = std::max<Index>(1, std::min<Index>(threads, count));
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(blocks));
  auto run = [&](Index b) {
    try {
      fn(count * b / blocks, count * (b + 1) / blocks, b);
    } catch (...) {
      errors[static_cast<std::size_t>(b)] = std::current_exception();
    }
  };
  if (blocks == 1) {
    run(0);
  } else {
    std::vector<std::thread> pool;
    pool.reserve(static_cast<std::size_t>(blocks - 1));
    Index started = 1;
    try {
      for (; started < blocks; ++started) pool.emplace_back(run, started);
    } catch (const std::system_error&) {
      // Out of threads (EAGAIN): the blocks from `started` on run here, after block 0.
    }
    run(0);
    for (Index b = started; b < blocks; ++b) run(b);
    for (auto& t : pool) t.join();
  }
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

/// Like parallel_blocks, with the block boundaries given explicitly (bounds.size() - 1 blocks).
template <class Fn>
void parallel_ranges(const std::vector<Index>& bounds, Fn&& fn) {
  const Index blocks = static_cast<Index>(bounds.size()) - 1;
  parallel_blocks(blocks, static_cast<int>(blocks), [&](Index first, Index last, Index) {
    for (Index b = first; b < last; ++b)
      fn(bounds[static_cast<std::size_t>(b)], bounds[static_cast<std::size_t>(b + 1)], b);
  });
}

inline void require_threads(int threads, const char* who) {
  EFG_REQUIRE(threads >= 1 && threads <= 1024, who, ": threads = ", threads, ", expected 1 <= threads <= 1024");
}

}  // namespace efg::detail
