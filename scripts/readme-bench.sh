#!/usr/bin/env bash
# Runs every measurement of README.md#performance again, on this machine, and prints its figures
# in the order and the form of that section (scripts/readme-bench.py reads what the runs wrote):
#
#   1. `drmap bench --spatial none`, every thread: the planar table, the fitted slopes, the
#      kernel time, `of peak`, lavapipe against the CPU twin;
#   2. a 16384² paper map on the GPU (`drmap map`, every thread): time, writing, peak RSS;
#   3. five one-thread runs of the 4096² paper map on the CPU twin and the GPU: `/max`, compute
#      and write times, lavapipe against the twin;
#   4. three one-thread runs of the spatial shapes at 1024², the best of each: the spatial table;
#   5. an 8192² Panda map on the GPU, every thread (`drmap bench --spatial panda-position-8192`);
#   6. scripts/shader-compile.sh: the shader compiles of README.md#the-closed-form.
#
#   cargo build --release && bash scripts/readme-bench.sh      # about 10 minutes on 2 cores
#   DRMAP=path/to/drmap OUT=folder bash scripts/readme-bench.sh
#   QUICK=1 bash scripts/readme-bench.sh                      # small sizes: checks the script
#
# The JSON of every run stays in $OUT (default out/readme-bench); the maps go to a scratch
# folder that is removed. Threads are RAYON_NUM_THREADS (drmap) and LP_NUM_THREADS (lavapipe).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${DRMAP:-target/release/drmap}
[ -x "$bin" ] || { echo "no $bin: cargo build --release first, or set DRMAP" >&2; exit 1; }
out=${OUT:-out/readme-bench}
mkdir -p "$out"
rm -f "$out"/*.json "$out"/*.txt
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$scratch}
if [ -n "${QUICK:-}" ]; then
  sizes=64,128,256; cube=16; big=512; one=256; runs=2; best=1; spatial_steps=64; panda=128
  compiles=1
else
  sizes=256,1024,2048,4096,8192; cube=256; big=16384; one=4096; runs=5; best=3
  spatial_steps=1024; panda=8192; compiles=3
fi
one_thread() { RAYON_NUM_THREADS=1 LP_NUM_THREADS=1 "$@"; }
note() { echo "== $*" >&2; }

note "1. the planar bench, every thread"
"$bin" bench --size $sizes --cube $cube --spatial none --scratch "$scratch/bench" \
  --json "$out/planar.json" > "$out/planar.txt"

note "2. a ${big}² paper map on the GPU"
/usr/bin/time -f '%M' -o "$out/map-big-rss.txt" "$bin" map --preset paper --slice paper \
  --axis q2=1:179:$big --axis q4=1:179:$big --backend gpu --out "$scratch/map" -q
cp "$scratch/map/map.json" "$out/map-big.json"
du -sb "$scratch/map" | cut -f1 > "$out/map-big-bytes.txt"
rm -rf "$scratch/map"

note "3. the ${one}² paper map, one thread, $runs runs"
for ((k = 1; k <= runs; k++)); do
  one_thread "$bin" bench --backend cpu,gpu --size $one --cube 0 --spatial none \
    --scratch "$scratch/bench" --json "$out/one-thread-$k.json" > "$out/one-thread-$k.txt"
done

note "4. the spatial shapes at ${spatial_steps}², one thread, $best runs"
shapes=pa10-position-$spatial_steps,pa10-pose-$spatial_steps,panda-position-$spatial_steps,panda-pose-$spatial_steps
for ((k = 1; k <= best; k++)); do
  one_thread "$bin" bench --size 16 --cube 0 --spatial $shapes --scratch "$scratch/bench" \
    --json "$out/spatial-$k.json" > "$out/spatial-$k.txt"
done

note "5. a ${panda}² Panda map on the GPU, every thread"
"$bin" bench --backend gpu --precision f32 --size 16 --cube 0 \
  --spatial panda-position-$panda --scratch "$scratch/bench" --json "$out/panda-big.json" \
  > "$out/panda-big.txt"

note "6. shader compiles"
DRMAP="$bin" REPEAT=${REPEAT:-$compiles} bash scripts/shader-compile.sh > "$out/shader-compile.txt"

python3 scripts/readme-bench.py "$out"
