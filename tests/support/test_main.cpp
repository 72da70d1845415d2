// Test main for every efg test program. With EFG_FPE_TRAPS=1 in the environment, invalid
// operations, division by zero and overflow trap (SIGFPE) at their source, so a NaN is caught
// where it is made rather than where it is noticed.
#include <cfenv>
#include <cstdlib>
#include <cstring>

#include <gtest/gtest.h>

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
#if defined(__GLIBC__)
  if (const char* traps = std::getenv("EFG_FPE_TRAPS"); traps && std::strcmp(traps, "1") == 0)
    feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
#endif
  return RUN_ALL_TESTS();
}
