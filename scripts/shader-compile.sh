#!/usr/bin/env bash
# How long the GPU backend takes to compile a shader for a job shape: the figures of
# README.md#the-closed-form. Each case is a 2 × 2 map on `--backend gpu`; its map.json's
# `timings.compute_s` is then the pipeline's compile (the first map of a shape compiles it) and
# one dispatch of four configurations. Every case runs in a fresh process REPEAT times
# (default 3) and the least time is printed, with the adapter.
#
#   bash scripts/shader-compile.sh                 # drmap from target/release
#   DRMAP=path/to/drmap REPEAT=5 bash scripts/shader-compile.sh
#
# Mesa's shader disk cache is turned off (MESA_SHADER_CACHE_DISABLE), so that every run compiles.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${DRMAP:-target/release/drmap}
[ -x "$bin" ] || { echo "no $bin: cargo build --release first, or set DRMAP" >&2; exit 1; }
repeat=${REPEAT:-3}
export MESA_SHADER_CACHE_DISABLE=true
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

# An arm of 8 equal links (the planar engines' largest).
arm8=$scratch/arm8.toml
for _ in 1 2 3 4 5 6 7 8; do
  printf '[[link]]\nlength = 0.3\nmass = 1.0\ncom = 0.15\ninertia = 0.03\n' >> "$arm8"
done
every=drmm,rmm,drmsi,manip,dynmanip,reach

# name | arguments of drmap map
cases=(
  "planar, 4 links (paper), the DRMMs|--preset paper --axis q2=10:20:2 --axis q4=10:20:2 --index drmm"
  "planar, 8 links, every index|--robot $arm8 --axis q2=10:20:2 --axis q4=10:20:2 --index $every"
  "spatial, Panda position task, the DRMMs|--preset panda --axis q2=-10:10:2 --axis q4=-100:-80:2 --index drmm"
  "spatial, Panda pose task, every index|--preset panda --task pose --axis q2=-10:10:2 --axis q4=-100:-80:2 --index $every"
)
adapter=""
for case in "${cases[@]}"; do
  name=${case%%|*}
  read -r -a args <<< "${case#*|}"
  best=""
  for ((k = 0; k < repeat; k++)); do
    rm -rf "$scratch/map"
    "$bin" map "${args[@]}" --backend gpu --out "$scratch/map" -q
    read -r s adapter < <(python3 -c '
import json, sys
m = json.load(open(sys.argv[1]))
print(m["timings"]["compute_s"], m["adapter"])' "$scratch/map/map.json")
    best=$(python3 -c 'import sys; v = [float(x) for x in sys.argv[1:] if x]; print(min(v))' "$s" "$best")
  done
  printf '%-45s %6.2f s  (least of %d)\n' "$name" "$best" "$repeat"
done
echo "adapter: $adapter; $(nproc) CPUs; $(date -u +%F)"
