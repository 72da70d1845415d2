#!/usr/bin/env bash
# The whole test suite on a fresh Debian bookworm machine: installs what it needs, then
#   1. a Release build of the examples and benchmarks (compiled at -O0: CI checks that they
#      build; timing them is bench/'s job) with the packaging tests (install, find_package,
#      add_subdirectory, the README example), and
#   2. every test program under AddressSanitizer + UndefinedBehaviorSanitizer (-O1, assertions on;
#      tests/approx at -O0, see tests/CMakeLists.txt), and
#   3. the threaded paths (tests/threads) under ThreadSanitizer: about a minute.
# Stages 2 and 3 are compiled by Clang 16 (presets asan, tsan): on 2 cores it builds the sanitized
# tests in 25 min of CPU against GCC's 46 and runs them as fast; GCC builds stage 1, so the headers
# are compiled with both compilers' warnings as errors.
# The test programs are built once, sanitized: on 2 cores a second, plain Release build of them
# would double the suite's time. `cmake --preset release && ctest --preset release` runs them
# without sanitizers.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh test
jobs=$(nproc)
passed=0
failed=0
status=0
run_ctest() {  # <label> <build dir> [ctest args...]
  local label=$1 dir=$2 log summary total nfail
  shift 2
  log=$(mktemp)
  ${EFG_CTEST_PREFIX:-} ctest --test-dir "$dir" -j "$jobs" --output-on-failure "$@" 2>&1 | tee "$log" || status=1
  summary=$(grep -E '^[0-9]+% tests passed, [0-9]+ tests failed out of [0-9]+' "$log" | tail -n 1 || true)
  if [ -z "$summary" ]; then
    echo "efg tests ($label): no ctest summary"
    status=1
  else
    total=$(sed -E 's/.* out of ([0-9]+).*/\1/' <<<"$summary")
    nfail=$(sed -E 's/.*passed, ([0-9]+) tests failed.*/\1/' <<<"$summary")
    passed=$((passed + total - nfail))
    failed=$((failed + nfail))
  fi
  rm -f "$log"
}

echo "=== efg: examples, benchmarks and packaging (Release)"
cmake --preset release -B build/ci-release -DEFG_UNIT_TESTS=OFF -DEFG_OPTIMIZE_PROGRAMS=OFF >/dev/null
cmake --build build/ci-release -j "$jobs"
run_ctest packaging build/ci-release

echo "=== efg tests: asan"
cmake --preset asan >/dev/null
cmake --build --preset asan -j "$jobs"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  run_ctest asan build/asan

echo "=== efg tests: tsan"
cmake --preset tsan >/dev/null
cmake --build --preset tsan -j "$jobs"
# Without address-space randomisation: ThreadSanitizer refuses some kernels' mmap layouts.
EFG_CTEST_PREFIX="setarch $(uname -m) -R" TSAN_OPTIONS=halt_on_error=1 run_ctest tsan build/tsan --tests-regex '^threads\.'
echo "efg: $passed passed, $failed failed"
exit $status
