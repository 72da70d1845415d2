#!/usr/bin/env bash
# The whole test suite on a fresh Debian bookworm machine: installs what it needs, then builds and
# runs the tests in Release (with the packaging tests) and under ASan+UBSan.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh all
jobs=$(nproc)
for preset in release asan; do
  echo "=== efg tests: $preset"
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" -j "$jobs"
  ctest --preset "$preset" -j "$jobs"
done
