#!/usr/bin/env bash
# Runs the BVH benchmarks and records them: bash benchmarks/run.sh BUILD_DIR
#
# Writes benchmarks/results/<machine>/bvh.csv (Google Benchmark's CSV: median, mean, stddev and
# cv of each benchmark over the repetitions) and machine.txt beside it, then prints our parse
# throughput against assimp's per file. <machine> is $TANDEM_BENCH_MACHINE, else "ci" when $CI is
# set, else the short host name. About 1.5 minutes with the defaults; BENCH_MIN_TIME [s per
# repetition] and BENCH_REPETITIONS change that.
set -euo pipefail

if [ $# -ne 1 ]; then
  echo "usage: $0 BUILD_DIR" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
binary=$1/benchmarks/bvh_bench
[ -x "$binary" ] || { echo "bench: no benchmark binary at $binary" >&2; exit 2; }
if [ -n "${TANDEM_BENCH_MACHINE:-}" ]; then
  machine=$TANDEM_BENCH_MACHINE
elif [ -n "${CI:-}" ]; then
  machine=ci
else
  machine=$(hostname -s)
fi
out=$here/results/$machine
mkdir -p "$out"
csv=$out/bvh.csv

"$binary" --benchmark_min_time="${BENCH_MIN_TIME:-1}" \
  --benchmark_repetitions="${BENCH_REPETITIONS:-3}" --benchmark_report_aggregates_only=true \
  --benchmark_out="$csv.tmp" --benchmark_out_format=csv

# Google Benchmark puts its context (date, CPUs, load) above the CSV header: keep the CSV clean
# and the context in machine.txt. ("Library was built as DEBUG" there is about Debian's
# libbenchmark itself, not about Tandem's code.)
{
  echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "nproc: $(nproc)"
  echo "cpu: $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)"
  echo "compiler: $(grep -s '^CMAKE_CXX_COMPILER:' "$1/CMakeCache.txt" | cut -d= -f2)"
  echo "build type: $(grep -s '^CMAKE_BUILD_TYPE:' "$1/CMakeCache.txt" | cut -d= -f2)"
  echo "commit: $(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)"
  sed '/^name,/,$d' "$csv.tmp"
} > "$out/machine.txt"
sed -n '/^name,/,$p' "$csv.tmp" > "$csv"
rm -f "$csv.tmp"

# ours / assimp per file, from the medians; rates are per CPU second (Google Benchmark's default)
echo
echo "BVH parse, median MB/s (1 MB = 1e6 bytes) from $csv:"
awk -F, '
  { gsub(/"/, "") }
  $1 ~ /^ParseBvh\/(tandem|assimp)\/.*_median$/ {
    split($1, part, "/")
    file = part[3]; sub(/_median$/, "", file)
    rate[part[2], file] = $6 / 1e6
    if (!(file in seen)) { seen[file] = 1; order[++n] = file }
  }
  END {
    printf "%-66s %9s %9s %7s\n", "file", "tandem", "assimp", "ratio"
    for (i = 1; i <= n; ++i) {
      f = order[i]; t = rate["tandem", f]; a = rate["assimp", f]
      printf "%-66s %9.1f %9.1f %7s\n", f, t, a, (a > 0 ? sprintf("%.2fx", t / a) : "n/a")
    }
  }' "$csv"
