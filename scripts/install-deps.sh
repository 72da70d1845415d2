#!/usr/bin/env bash
# Installs the Debian packages efg builds, tests and benchmarks with. Idempotent: apt-get runs
# only when a package is missing. Usage: scripts/install-deps.sh [core|all|test]
#   core  compiler, CMake, Eigen, nanoflann, GoogleTest, Google Benchmark, CLI11
#   all   core + the optional components (CHOLMOD, OpenCV, HDF5, Spectra, hypre with OpenMPI),
#         matplotlib for plots, h5py and venv for the meshio round-trip test (meshio itself comes from PyPI in a venv),
#         Doxygen for the API reference (target efg_reference; no graphviz: HAVE_DOT = NO), GNU
#         time for bench/include_cost.sh (peak memory; packaging.headers_self_contained runs it)
#   test  all + Clang 16 with its sanitizer runtimes and llvm-symbolizer, for the asan and tsan
#         presets (scripts/test.sh: they compile the tests in half GCC's time)
set -euo pipefail
set_name=${1:-all}
core=(g++ cmake ninja-build pkg-config libeigen3-dev libnanoflann-dev libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev)
optional=(libsuitesparse-dev libopenblas-dev libopencv-dev libhdf5-dev libspectra-dev libhypre-dev python3-matplotlib
          python3-h5py python3-venv doxygen time)
sanitizers=(clang-16 libclang-rt-16-dev llvm-16)
case "$set_name" in
  core) wanted=("${core[@]}") ;;
  all) wanted=("${core[@]}" "${optional[@]}") ;;
  test) wanted=("${core[@]}" "${optional[@]}" "${sanitizers[@]}") ;;
  *) echo "install-deps.sh: unknown set '$set_name', expected core, all or test" >&2; exit 2 ;;
esac
missing=()
for p in "${wanted[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "install-deps.sh: installing ${missing[*]}"
sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
