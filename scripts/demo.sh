#!/usr/bin/env bash
# The main demo on built-in data: left-ventricle motion over 16 frames of the tagged-MRI phantom
# at SNR 10 (examples/lv_tracking): the end-diastolic wall segmented by the elastic annulus, tag
# crossings and dense harmonic phases, the EFG model,
# Kalman filter + RTS smoother, displacement and strain against the exact ones. Writes its figures, CSV and HDF5/XDMF series
# into lv_tracking/ (or the folder given with --out); extra arguments go to the example (--help
# lists them). The MLS demo is examples/mls_fit.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh all
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target lv_tracking
out=(--out lv_tracking)
for a in "$@"; do case "$a" in --out|--out=*) out=() ;; esac; done
./build/release/examples/lv_tracking "${out[@]}" "$@"
