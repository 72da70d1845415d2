#pragma once
/// @file
/// efg::Error and the checks that raise it.
///
/// Misuse and bad input (NaN coordinates, empty clouds, mismatched sizes, a point covered by too
/// few nodes) throw efg::Error with a message that names the offending value and what was
/// expected. EFG_REQUIRE is always on; EFG_ASSERT guards internal invariants in debug builds only.

#include <cassert>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace efg {

/// What efg throws for misuse and bad input; what() names the value and what was expected.
class Error : public std::runtime_error {
public:
  /// @param message the full text, starting with "efg: " when raised by EFG_REQUIRE.
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

namespace detail {

template <class... Parts>
std::string concat(Parts&&... parts) {
  std::ostringstream out;
  out.precision(17);
  (out << ... << std::forward<Parts>(parts));
  return out.str();
}

template <class... Parts>
[[noreturn]] void throw_error(Parts&&... parts) {
  throw Error("efg: " + concat(std::forward<Parts>(parts)...));
}

}  // namespace detail
}  // namespace efg

/// Throws efg::Error built from the streamed message parts when `cond` is false.
#define EFG_REQUIRE(cond, ...)                      \
  do {                                              \
    if (!(cond)) ::efg::detail::throw_error(__VA_ARGS__); \
  } while (false)

/// Debug-only internal invariant.
#define EFG_ASSERT(cond) assert(cond)
