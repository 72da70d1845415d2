#pragma once
// expect_error(f, part): f() must throw an efg::Error whose message contains `part`, so a
// bad-input test checks both that the call fails and that the message names the problem.

#include <gtest/gtest.h>

#include <string>

#include "efg/error.hpp"

namespace efg::test {

template <class F>
void expect_error(F&& f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "expected efg::Error mentioning '" << part << "'";
  } catch (const efg::Error& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

}  // namespace efg::test
