#!/usr/bin/env bash
# Fails if a module includes a header of a module it may not depend on (architecture.md).
set -euo pipefail
root="${1:?usage: check_layering.sh REPO}"
declare -A allowed=(
  [core]="core"
  [anim]="core anim"
  [io]="core anim io"
  [models]="core models"
  [physics]="core anim physics"
  [control]="core anim physics control"
  [recognition]="core anim recognition"
  [motion_graph]="core anim motion_graph"
  [cipc]="core anim models cipc"
  [controllers]="core anim physics control recognition motion_graph controllers"
  [supervisor]="core anim physics control controllers supervisor"
  [runtime]="core anim io physics control recognition controllers supervisor runtime"
  [server]="core anim io physics control recognition controllers supervisor runtime server"
)
status=0
for module in "${!allowed[@]}"; do
  for dir in "$root/include/tandem/$module" "$root/src/$module"; do
    [ -d "$dir" ] || continue
    while IFS= read -r line; do
      file="${line%%:*}"
      used=$(sed -E 's/.*#include "tandem\/([a-z_]+)\/.*/\1/' <<<"$line")
      if ! grep -qw "$used" <<<"${allowed[$module]}"; then
        echo "layering: $file includes tandem/$used, but $module may use only: ${allowed[$module]}"
        status=1
      fi
    done < <(grep -rHn '#include "tandem/' "$dir" || true)
  done
done
[ $status -eq 0 ] && echo "module layering: ok"
exit $status
