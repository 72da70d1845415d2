#!/usr/bin/env bash
# The main demo on built-in data: MLS fits of a known function on scattered nodes at increasing
# node counts, printing error against run time. Extra arguments go to the example.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh all
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target mls_fit
./build/release/examples/mls_fit "$@"
