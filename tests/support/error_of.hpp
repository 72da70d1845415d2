#pragma once
// error_of(f): the message of the efg::Error that f() throws, or "" when it throws none, so a
// bad-input test can check both that it fails and that the message names the problem.

#include <string>

#include "efg/error.hpp"

namespace efg::test {

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const efg::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace efg::test
