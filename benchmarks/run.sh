#!/usr/bin/env bash
# Runs the BVH, physics and pose-similarity benchmarks and records them:
# bash benchmarks/run.sh BUILD_DIR
#
# Writes benchmarks/results/<machine>/bvh.csv, physics.csv and similarity.csv (Google Benchmark's
# CSV: median, mean, stddev and cv of each benchmark over the repetitions) and machine.txt beside
# them, then prints our parse throughput against assimp's per file, the physics ratios and the
# nearest-frame search against the linear scan. <machine> is $TANDEM_BENCH_MACHINE, else "ci" when
# $CI is set, else the short host name. About 2.5 minutes with the defaults; BENCH_MIN_TIME /
# PHYSICS_MIN_TIME / SIMILARITY_MIN_TIME [s per repetition] and BENCH_REPETITIONS change that.
set -euo pipefail

if [ $# -ne 1 ]; then
  echo "usage: $0 BUILD_DIR" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
binary=$1/benchmarks/bvh_bench
physics_binary=$1/benchmarks/physics_bench
similarity_binary=$1/benchmarks/similarity_bench
supervisor_binary=$1/benchmarks/supervisor_bench
[ -x "$binary" ] || { echo "bench: no benchmark binary at $binary" >&2; exit 2; }
[ -x "$physics_binary" ] || { echo "bench: no benchmark binary at $physics_binary" >&2; exit 2; }
[ -x "$similarity_binary" ] || { echo "bench: no benchmark binary at $similarity_binary" >&2; exit 2; }
[ -x "$supervisor_binary" ] || { echo "bench: no benchmark binary at $supervisor_binary" >&2; exit 2; }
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
physics_csv=$out/physics.csv
similarity_csv=$out/similarity.csv
supervisor_csv=$out/supervisor.csv

"$binary" --benchmark_min_time="${BENCH_MIN_TIME:-1}" \
  --benchmark_repetitions="${BENCH_REPETITIONS:-3}" --benchmark_report_aggregates_only=true \
  --benchmark_out="$csv.tmp" --benchmark_out_format=csv
# the physics benchmarks: times per step in us, items are character-steps
"$physics_binary" --benchmark_min_time="${PHYSICS_MIN_TIME:-0.2}" \
  --benchmark_repetitions="${BENCH_REPETITIONS:-3}" --benchmark_report_aggregates_only=true \
  --benchmark_out="$physics_csv.tmp" --benchmark_out_format=csv
# the nearest frame of a 10 000-frame library: times per query in us
"$similarity_binary" --benchmark_min_time="${SIMILARITY_MIN_TIME:-0.2}" \
  --benchmark_repetitions="${BENCH_REPETITIONS:-3}" --benchmark_report_aggregates_only=true \
  --benchmark_out="$similarity_csv.tmp" --benchmark_out_format=csv
# the supervisor: per tick with 10 controllers, a supervised step against a plain KD one (us)
"$supervisor_binary" --benchmark_min_time="${PHYSICS_MIN_TIME:-0.2}" \
  --benchmark_repetitions="${BENCH_REPETITIONS:-3}" --benchmark_report_aggregates_only=true \
  --benchmark_out="$supervisor_csv.tmp" --benchmark_out_format=csv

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
  echo "bvh_bench:"
  sed '/^name,/,$d' "$csv.tmp"
  echo "physics_bench:"
  sed '/^name,/,$d' "$physics_csv.tmp"
  echo "similarity_bench:"
  sed '/^name,/,$d' "$similarity_csv.tmp"
  echo "supervisor_bench:"
  sed '/^name,/,$d' "$supervisor_csv.tmp"
} > "$out/machine.txt"
sed -n '/^name,/,$p' "$csv.tmp" > "$csv"
sed -n '/^name,/,$p' "$physics_csv.tmp" > "$physics_csv"
sed -n '/^name,/,$p' "$similarity_csv.tmp" > "$similarity_csv"
sed -n '/^name,/,$p' "$supervisor_csv.tmp" > "$supervisor_csv"
rm -f "$csv.tmp" "$physics_csv.tmp" "$similarity_csv.tmp" "$supervisor_csv.tmp"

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

# physics: medians of real time per step [us]; columns found by name (user counters vary)
echo
echo "Physics, median us per step (1 ms steps) from $physics_csv:"
awk -F, '
  NR == 1 { for (i = 1; i <= NF; ++i) { gsub(/"/, "", $i); col[$i] = i }; next }
  { gsub(/"/, "") }
  $1 ~ /_median$/ {
    name = $1; sub(/_median$/, "", name)
    t[name] = $col["real_time"]
    contacts[name] = ("contacts" in col) ? $col["contacts"] : ""
    feet[name] = ("feet_down" in col) ? $col["feet_down"] : ""
    if (name ~ /^Scaling\/pipeline\//) { split(name, p, "/"); n[++count] = p[3] }
    if ($col["error_occurred"] == "true") failed[name] = $col["error_message"]
  }
  END {
    raw = t["RawMjStep/tandem/walk_replay"]; pipe = t["Pipeline/kd_alpha0.5"]
    cmu = t["RawMjStep/cmu_humanoid/standing"]
    printf "(contacts per step: the walk replay %s, the pipeline %s; feet on the ground per character and step %s of 2)\n", contacts["RawMjStep/tandem/walk_replay"], contacts["Pipeline/kd_alpha0.5"], feet["Pipeline/kd_alpha0.5"]
    printf "raw mj_step, ours (walk replay)       %8.1f\n", raw
    printf "raw mj_step, ours (standing, no ctrl) %8.1f\n", t["RawMjStep/tandem/standing"]
    printf "raw mj_step, CMU humanoid (standing)  %8.1f\n", cmu
    printf "pipeline, KD alpha 0.5                %8.1f  ratio to raw %.2f (target <= 1.2), to CMU %.2f\n", pipe, pipe / raw, pipe / cmu
    printf "pipeline, KD y = 1                    %8.1f  ratio to raw %.2f\n", t["Pipeline/kd_y1"], t["Pipeline/kd_y1"] / raw
    printf "loop without metrics                  %8.1f\n", t["Loop/kd_alpha0.5"]
    printf "\n%4s %12s %14s %12s %14s %10s %10s\n", "N", "pipeline", "per char-step", "raw", "per char-step", "contacts", "feet down"
    best = 0
    for (i = 1; i <= count; ++i) {
      k = n[i]; a = t["Scaling/pipeline/" k]; r = t["Scaling/raw/" k]
      if (("Scaling/pipeline/" k) in failed) { printf "%4d  failed: %s\n", k, failed["Scaling/pipeline/" k]; continue }
      printf "%4d %12.1f %14.1f %12.1f %14.1f %10.1f %10.2f\n", k, a, a / k, r, r / k, contacts["Scaling/pipeline/" k], feet["Scaling/pipeline/" k]
      # characters at real time: largest N with a step <= 1000 us, linear between measured N
      if (a <= 1000) { best = k; lo_n = k; lo_t = a } else if (!hi_n && best > 0) { hi_n = k; hi_t = a }
    }
    if (hi_n) best = lo_n + (1000 - lo_t) * (hi_n - lo_n) / (hi_t - lo_t)
    else if (best > 0) best = best * 1000 / lo_t
    printf "characters at real time (1 kHz, one core): about %.1f%s\n", best, hi_n ? "" : " (extrapolated past the largest N that could be built)"
    printf "CMU humanoid raw step alone: %.1f per core\n", 1000 / cmu
  }' "$physics_csv"
awk -F, '
  NR == 1 { for (i = 1; i <= NF; ++i) { gsub(/"/, "", $i); col[$i] = i }; next }
  { gsub(/"/, "") }
  $1 ~ /^Parallel\/pipeline.*_median$/ { name = $1; sub(/_median$/, "", name); r[name] = $col["items_per_second"]; order[++k] = name }
  END {
    for (i = 1; i <= k; ++i) printf "%-45s %10.0f steps/s  %.2fx one thread\n", order[i], r[order[i]], r[order[i]] / r[order[1]]
  }' "$physics_csv"

# nearest frame by Eq. 1's similarity: medians of real time per query [us], PoseIndex::Nearest
# against the linear scan (budget: <= 50 us per query)
echo
echo "Pose search (10 000 frames x 114 dims), median us per query from $similarity_csv:"
awk -F, '
  NR == 1 { for (i = 1; i <= NF; ++i) { gsub(/"/, "", $i); col[$i] = i }; next }
  { gsub(/"/, "") }
  $1 ~ /_median$/ {
    name = $1; sub(/_median$/, "", name)
    t[name] = $col["real_time"]
    if (name ~ /^BM_PoseIndexNearest\/near\//) { split(name, p, "/"); blocks[++nb] = p[3] }
  }
  END {
    scan = t["BM_PoseIndexBruteForce"]
    printf "%-8s %10s %10s %9s   (block size 32, the default)\n", "queries", "nearest", "scan", "speedup"
    split("near far mixed", kinds, " ")
    for (k = 1; k <= 3; ++k) {
      n = t["BM_PoseIndexNearest/" kinds[k] "/32"]
      printf "%-8s %10.1f %10.1f %8.2fx\n", kinds[k], n, scan, (n > 0 ? scan / n : 0)
    }
    printf "\nnearest by block size (%d: one block, early abandoning alone):\n", blocks[nb]
    printf "%6s %10s %10s %10s\n", "block", "near", "far", "mixed"
    for (i = 1; i <= nb; ++i) {
      b = blocks[i]
      printf "%6s %10.1f %10.1f %10.1f\n", b, t["BM_PoseIndexNearest/near/" b], t["BM_PoseIndexNearest/far/" b], t["BM_PoseIndexNearest/mixed/" b]
    }
  }' "$similarity_csv"

# the live server on loopback (docs/performance.md): 4 performers, 16 viewers, 10 s
server_binary=$1/benchmarks/server_bench
if [ -x "$server_binary" ]; then
  echo
  "$server_binary" --seconds "${SERVER_SECONDS:-10}" --csv "$out/server.csv"
fi

echo
echo "Supervisor, median us from $supervisor_csv:"
awk -F, '
  { gsub(/"/, "") }
  $1 ~ /_median$/ { name = $1; sub(/_median$/, "", name); t[name] = $3 }
  END {
    printf "tick with 10 controllers     %8.2f  (budget <= 5)\n", t["Supervisor/tick/10_controllers"]
    printf "step, plain KD               %8.1f\n", t["Supervisor/step/plain_kd"]
    printf "step, supervised (tracking)  %8.1f  ratio %.2f (budget <= 1.3)\n",
           t["Supervisor/step/supervised"], t["Supervisor/step/supervised"] / t["Supervisor/step/plain_kd"]
  }' "$supervisor_csv"
