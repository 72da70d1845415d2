#pragma once
// Suspends floating-point traps for a scope: bad-input tests feed NaN on purpose, and comparing
// a NaN raises FE_INVALID.
#include <cfenv>

namespace efg::test {

class FpeTrapsOff {
public:
  FpeTrapsOff() {
#if defined(__GLIBC__)
    saved_ = fegetexcept();
    fedisableexcept(FE_ALL_EXCEPT);
#endif
  }
  ~FpeTrapsOff() {
#if defined(__GLIBC__)
    feclearexcept(FE_ALL_EXCEPT);
    feenableexcept(saved_);
#endif
  }
  FpeTrapsOff(const FpeTrapsOff&) = delete;
  FpeTrapsOff& operator=(const FpeTrapsOff&) = delete;

private:
  int saved_ = 0;
};

}  // namespace efg::test
