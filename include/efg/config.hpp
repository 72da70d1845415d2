#pragma once
/// @file
/// Version and project-wide types of efg.

#include <cstddef>

#define EFG_VERSION_MAJOR 0
#define EFG_VERSION_MINOR 1
#define EFG_VERSION_PATCH 0
#define EFG_VERSION_STRING "0.1.0"

namespace efg {

/// Signed index type used for nodes, points and degrees of freedom (matches Eigen::Index).
using Index = std::ptrdiff_t;

/// pi to double precision (std::numbers::pi is C++20).
inline constexpr double pi = 3.14159265358979323846;

}  // namespace efg
