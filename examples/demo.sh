#!/usr/bin/env bash
# The default demo (make demo): Tandem's own authored walk, inspected, exported to glTF, and
# simulated in examples/ball_hit.toml (the support rule y = alpha^k at alpha = 0.5 while a 1 kg
# ball hits the chest at 6 m/s). Usage: examples/demo.sh PATH/TO/tandem
set -euo pipefail
tandem="${1:?usage: demo.sh PATH/TO/tandem}"
here="$(cd "$(dirname "$0")" && pwd)"
out="${TANDEM_DEMO_OUT:-$here/../out/demo}"
mkdir -p "$out"
out="$(cd "$out" && pwd)"

echo "== tandem info examples/walk_wave.bvh"
"$tandem" info "$here/walk_wave.bvh"
echo
echo "== tandem convert examples/walk_wave.bvh -> glTF"
"$tandem" convert "$here/walk_wave.bvh" "$out/walk_wave.glb"
echo
echo "== tandem run examples/ball_hit.toml"
"$tandem" run "$here/ball_hit.toml" -o "$out/ball_hit"
echo
echo "demo output: $out/ball_hit (replay.html: open it in a browser; actor.bvh, actor.glb, metrics.csv, summary.json, events.jsonl)"
echo "             and $out/walk_wave.glb (Blender: File > Import > glTF 2.0; or any glTF viewer)"
