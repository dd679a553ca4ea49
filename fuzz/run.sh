#!/usr/bin/env bash
# Runs one fuzzer for a bounded time: bash fuzz/run.sh BINARY SECONDS
#
# The binary's name says what it reads and so which seeds it starts from:
#   bvh_fuzz       fuzz/seeds/bvh/* (hand-written) plus, from the shared capture folder (never
#                  copied into the repository), the first ~8 KB of every file cut at a line end
#                  and the small files whole; dictionary fuzz/bvh.dict
#   model_fuzz     fuzz/seeds/model/* and the recognizer models in examples/
#   toml_fuzz      fuzz/seeds/toml/* and every TOML file in examples/ (scenes, ACTIONS.toml,
#                  TEST.toml, body mappings); dictionary fuzz/toml.dict
#   protocol_fuzz  fuzz/seeds/protocol/*: a binary pose frame, JSON frames, hellos, commands
#   cipc_fuzz      fuzz/seeds/cipc/*: an authored 12-frame CIPC model (two partners turning)
# New inputs go to a work corpus beside the binary (in the build tree), kept between runs. Exits
# non-zero on any crash, hang, leak, sanitizer report or property violation, and says where the
# reproducer is (TANDEM_FUZZ_ARTIFACTS, default /tmp/fuzz-crashes/).
set -euo pipefail

if [ $# -ne 2 ]; then
  echo "usage: $0 BINARY SECONDS" >&2
  exit 2
fi
binary=$(realpath "$1")
seconds=$2
here=$(cd "$(dirname "$0")" && pwd)
repo=$(dirname "$here")
mocap=${TANDEM_MOCAP_DIR:-$repo/../shared/data/mocap}
artifacts=${TANDEM_FUZZ_ARTIFACTS:-/tmp/fuzz-crashes}
kind=$(basename "$binary")
kind=${kind%_fuzz}
work=$(dirname "$binary")/corpus-$kind
max_len=16384

[ -x "$binary" ] || { echo "fuzz: no fuzzer binary at $binary" >&2; exit 2; }
if [ "$kind" = bvh ] && [ ! -d "$mocap" ]; then
  echo "fuzz: motion-capture folder not found at $mocap (set TANDEM_MOCAP_DIR)" >&2
  exit 2
fi
mkdir -p "$work" "$artifacts"
seeds=$(mktemp -d)
log=$(mktemp)
trap 'rm -rf "$seeds" "$log"' EXIT

dict=()
case "$kind" in
  bvh)
    cp "$here"/seeds/bvh/* "$seeds"/
    dict=(-dict="$here/bvh.dict")
    for f in "$mocap"/*.bvh; do
      name=$(basename "$f" .bvh)
      if [ "$(stat -c %s "$f")" -le "$max_len" ]; then
        cp "$f" "$seeds/$name.whole.bvh"
      fi
      # the head of the file up to its last complete line: the hierarchy and a few frames, with
      # 'Frames:' set to the frame lines kept so that the seed parses and reaches the writer
      head -c 8192 "$f" | sed '$d' | awk '
        { line[NR] = $0 }
        /^[ \t]*Frames[ \t]*:/ { frames_at = NR }
        /^[ \t]*Frame[ \t]*Time/ { time_at = NR }
        END {
          for (i = 1; i <= NR; ++i) {
            if (i == frames_at && time_at > 0) {
              cr = line[i] ~ /\r$/ ? "\r" : ""
              print "Frames: " (NR - time_at) cr
            } else {
              print line[i]
            }
          }
        }' > "$seeds/$name.head.bvh"
    done
    ;;
  model)
    cp "$here"/seeds/model/* "$seeds"/
    max_len=65536  # a small trained model is ~40 KB
    for f in "$repo"/examples/*.json; do cp "$f" "$seeds/$(basename "$f")"; done
    ;;
  toml)
    cp "$here"/seeds/toml/* "$seeds"/
    dict=(-dict="$here/toml.dict")
    find "$repo/examples" -name '*.toml' | while read -r f; do
      cp "$f" "$seeds/$(basename "$(dirname "$f")")_$(basename "$f")"
    done
    ;;
  protocol)
    cp "$here"/seeds/protocol/* "$seeds"/
    ;;
  cipc)
    cp "$here"/seeds/cipc/* "$seeds"/
    ;;
  *)
    echo "fuzz: no seeds for $binary (expected bvh_fuzz, model_fuzz, toml_fuzz," \
         "protocol_fuzz or cipc_fuzz)" >&2
    exit 2
    ;;
esac
echo "fuzz: $(ls "$seeds" | wc -l) seeds, work corpus $work ($(ls "$work" | wc -l) inputs), ${seconds}s"

# UBSan already aborts (-fno-sanitize-recover); the options make the reports complete.
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
# the full log goes to $log; the terminal gets it without the per-input NEW/REDUCE lines
set +e
"$binary" "$work" "$seeds" "${dict[@]}" -max_total_time="$seconds" \
  -max_len="$max_len" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
  -artifact_prefix="$artifacts/" 2>&1 | tee "$log" | grep -v -E '^#[0-9]+\s+(NEW|REDUCE|pulse)|# Uses: '
status=${PIPESTATUS[0]}
set -e

execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
echo "fuzz: summary: ${execs:-?} execs (${rate:-?}/s), corpus $(ls "$work" | wc -l) inputs," \
     "exit $status"
if [ "$status" -ne 0 ]; then
  crash=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tail -1)
  echo "fuzz: FAILED: reproducer ${crash:-not written (see the log above)};" \
       "rerun it with: $binary ${crash:-<file>}" >&2
  exit "$status"
fi
