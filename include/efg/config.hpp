#pragma once
/// @file
/// Version and project-wide types of efg.

#include <cstddef>
#include <type_traits>

#define EFG_VERSION_MAJOR 0
#define EFG_VERSION_MINOR 1
#define EFG_VERSION_PATCH 0
#define EFG_VERSION_STRING "0.1.0"

/// Some classes and functions built on Eigen's dense or sparse kernels are templates over
/// `Number = double` only so that a translation unit that includes their header and never uses
/// them instantiates none of those kernels (include cost, docs/benchmarks.md). Only double is
/// implemented; this states it in the body of each such template.
#define EFG_DEFERRED_DOUBLE(Number) \
  static_assert(std::is_same<Number, double>::value, "efg: only Number = double is implemented")

namespace efg {

/// Signed index type used for nodes, points and degrees of freedom (matches Eigen::Index).
using Index = std::ptrdiff_t;

/// pi to double precision (std::numbers::pi is C++20).
inline constexpr double pi = 3.14159265358979323846;

}  // namespace efg
