#!/usr/bin/env bash
# Compile cost of each public header: a translation unit that includes it and instantiates
# nothing, compiled with the project's Release flags (-std=c++17 -O2), one at a time. Writes
# <out>/include_cost.csv (header, wall seconds, CPU seconds, peak MiB) and prints the load
# average beside it. CPU seconds (user time) move less than wall seconds on a loaded machine.
# Usage: bench/include_cost.sh [OUT_DIR] [HEADER...]   (default: every include/efg/**/*.hpp)
# EFG_INCLUDE_DIR=<tree>/include measures another checkout's headers (e.g. before a change);
# EFG_SYNTAX_ONLY=1 compiles with -fsyntax-only (the front end, where the cost is; faster), as
# the suite's packaging.headers_self_contained does to prove each header compiles on its own.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
include=${EFG_INCLUDE_DIR:-$root/include}
out=${1:-.}
shift || true
mkdir -p "$out"
mode=(-O2 -c)
[ "${EFG_SYNTAX_ONLY:-0}" = 1 ] && mode=(-fsyntax-only)
flags=(-std=c++17 -I"$include" -isystem /usr/include/eigen3 -isystem /usr/include/opencv4
       -isystem /usr/include/suitesparse -isystem /usr/include/hypre $(pkg-config --cflags hdf5-serial 2>/dev/null || true)
       $(pkg-config --cflags mpi-c 2>/dev/null || pkg-config --cflags ompi-c 2>/dev/null || true))
if [ $# -gt 0 ]; then headers=("$@"); else
  mapfile -t headers < <(cd "$include" && find efg -name '*.hpp' | sort)
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
csv="$out/include_cost.csv"
echo "header,seconds,cpu_seconds,peak_mib" > "$csv"
echo "include_cost: ${#headers[@]} headers, load average $(cut -d' ' -f1-3 /proc/loadavg)"
for h in "${headers[@]}"; do
  printf '#include <%s>\nint main() { return 0; }\n' "$h" > "$work/tu.cpp"
  if /usr/bin/time -f "%e %U %M" -o "$work/time" g++ "${flags[@]}" "${mode[@]}" "$work/tu.cpp" -o "$work/tu.o" 2> "$work/err"; then
    read -r seconds cpu kib < "$work/time"
    echo "$h,$seconds,$cpu,$((kib / 1024))" >> "$csv"
    printf '  %-40s %6.2f s %6.2f s CPU %5d MiB\n' "$h" "$seconds" "$cpu" "$((kib / 1024))"
  else
    echo "  $h: does not compile on its own:" >&2
    head -5 "$work/err" >&2
    exit 1
  fi
done
echo "wrote $csv; load average at the end $(cut -d' ' -f1-3 /proc/loadavg)"
