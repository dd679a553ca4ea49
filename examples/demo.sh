#!/usr/bin/env bash
# The default demo (make demo): inspect Tandem's own authored example motion and convert it to
# glTF and to a resampled BVH. Usage: examples/demo.sh PATH/TO/tandem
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
echo "== tandem convert examples/walk_wave.bvh -> BVH at 60 fps, seconds 1 to 3"
"$tandem" convert "$here/walk_wave.bvh" "$out/walk_wave_60fps.bvh" --fps 60 --range 1:3
echo
echo "demo output: $out/walk_wave.glb"
echo "             (Blender: File > Import > glTF 2.0; or any glTF viewer)"
