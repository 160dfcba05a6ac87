#!/usr/bin/env bash
# Records what a fixed set of drmap commands writes, so that a reshaping of the code can be
# shown not to change behaviour: run it with the old binary and with the new one, then compare.
#
#   scripts/behaviour.sh OLD_BINARY out/behaviour-old
#   scripts/behaviour.sh target/release/drmap out/behaviour-new
#   scripts/behaviour.sh --compare out/behaviour-old out/behaviour-new
#
# Every command runs on the CPU twin or the f64 reference (the GPU adapter may differ between
# runs). Timings are the only thing allowed to differ: JSON files are compared with the keys
# that hold times removed, the printed text and summary.md with durations and rates replaced;
# every other file (NPY, CSV, PNG) byte for byte.
set -euo pipefail

strip_timings() {
  # JSON with every key that holds a time or a rate removed, keys sorted.
  python3 - "$1" <<'EOF'
import json, sys
TIMING = ("seconds", "_s", "time", "elapsed", "rate", "per_s", "duration_s", "created")
def clean(v):
    if isinstance(v, dict):
        return {k: clean(x) for k, x in v.items()
                if not any(k == t or k.endswith(t) for t in TIMING)}
    if isinstance(v, list):
        return [clean(x) for x in v]
    return v
with open(sys.argv[1]) as f:
    print(json.dumps(clean(json.load(f)), sort_keys=True, indent=1))
EOF
}

untimed() {
  # Text with its durations and rates replaced by T.
  sed -E -e 's/[0-9.]+(e[-+]?[0-9]+)? configurations\/s/T/g' -e 's/[0-9][0-9.]*(e[-+]?[0-9]+)? ?(ms|s|µs)\b/T/g' "$1"
}

if [ "${1:-}" = "--compare" ]; then
  a=$2 b=$3 bad=0
  (cd "$a" && find . -type f | sort) >/tmp/behaviour-a.$$
  (cd "$b" && find . -type f | sort) >/tmp/behaviour-b.$$
  if ! diff -u /tmp/behaviour-a.$$ /tmp/behaviour-b.$$; then
    echo "the two runs wrote different sets of files"; bad=1
  fi
  while read -r f; do
    [ -f "$b/$f" ] || continue
    case "$f" in
      *.json)
        if ! diff -q <(strip_timings "$a/$f") <(strip_timings "$b/$f") >/dev/null; then
          echo "DIFFERS (beyond timings): $f"; diff <(strip_timings "$a/$f") <(strip_timings "$b/$f") | head -20; bad=1
        fi ;;
      *.log|*.stdout|*.md)
        if ! diff -q <(untimed "$a/$f") <(untimed "$b/$f") >/dev/null; then
          echo "DIFFERS (beyond timings): $f"; diff <(untimed "$a/$f") <(untimed "$b/$f") | head -10; bad=1
        fi ;;
      *)
        if ! cmp -s "$a/$f" "$b/$f"; then echo "DIFFERS: $f"; bad=1; fi ;;
    esac
  done </tmp/behaviour-a.$$
  rm -f /tmp/behaviour-a.$$ /tmp/behaviour-b.$$
  n=$(cd "$a" && find . -type f | wc -l)
  if [ $bad = 0 ]; then echo "same: $n files (timings aside)"; else echo "behaviour changed"; exit 1; fi
  exit 0
fi

bin=$(realpath "$1")
out=$2
rm -rf "$out"
mkdir -p "$out"
out=$(realpath "$out")
cd "$(dirname "$0")/.."
ex=$PWD/examples
cd "$out"
run() { local name=$1; shift; "$bin" "$@" >"$name.stdout" 2>"$name.log" || { echo "failed: $*"; exit 1; }; }

# The paper's maps (every index the paper draws), on the twin, in both precisions.
run paper-f32 map --preset paper --slice paper --index drmm,rmm,drmsi,reach,manip,dynmanip \
    --backend cpu --precision f32 --out paper-f32 --png
run paper-f64 map --preset paper --slice paper --index drmm,rmm,drmsi --backend cpu \
    --precision f64 --out paper-f64
# A spatial map (the Panda, the README's slice) on the twin, and on the reference.
run panda-map map --preset panda --axis panda_joint2=-100:100:101 --axis q4=-170:-10:81 \
    --set panda_joint6=90 --set 'q1=-panda_joint2/2' --index drmm,manip --link 3 --backend cpu \
    --out panda-map
run panda-ref map --preset panda --axis q2=-100:100:17 --axis q4=-170:-10:13 --task pose \
    --backend reference --out panda-ref
# The twin's other instances (src/engine/cpu/common.rs, `with_size`): the Panda with
# its hand at link 6 (6 joints, an instance of its own) and at link 5 (5 joints, the padded
# instance).
run panda6-map map --preset panda --tip panda_link6 --axis q2=-100:100:33 --axis q4=-170:-10:29 \
    --index drmm,rmm,manip,dynmanip,drmsi --backend cpu --out panda6-map
run panda5-map map --preset panda --tip panda_link5 --axis q2=-100:100:33 \
    --axis q4=-170:-10:29 --index drmm,rmm,manip,dynmanip,drmsi,reach --backend cpu --precision f64 \
    --out panda5-map
# eval of the paper arm, the Panda and the URDF example.
run eval-paper eval --preset paper --configs "$ex/configs.csv" --out eval-paper.csv
run eval-panda eval --preset panda --configs "$ex/panda-configs.csv" --out eval-panda.csv
run eval-panda-gradient eval --preset panda --configs "$ex/panda-configs.csv" --gradient \
    --out eval-panda-gradient.csv
run eval-urdf eval --urdf "$ex/my_arm.urdf" --tip tool0 --task pose --lock finger_joint=0.02 \
    --configs "$ex/q.csv" --out eval-urdf.csv
# track (every method) and simulate (a push and the tracked trajectory).
run track track --preset paper --path "$ex/paper-line.csv" --q0=-15,30,-60,100 \
    --objective drmm:2 --method pinv,gradient,global --out track.csv
run simulate-push simulate --preset pa10 --q0=0,30,0,60,0,45,0 --policy drm-push --link 3 \
    --dir 0,0,1 --duration 0.1 --dt 1e-3 --out pa10-push.csv
run simulate-track simulate --preset paper --policy track --traj track_gradient.csv --dt 1e-3 \
    --out track-sim.csv
# atlas of the PA-10: its summary and maps.
run atlas atlas --preset pa10 --at=0,30,0,60,45,30,0 --out atlas-pa10
# A sharded map and its merge.
for k in 1 2 3; do
  run "shard$k" map --preset paper --slice paper --axis q2=1:179:97 --axis q4=1:179:61 \
      --index drmm --backend cpu --shard "$k/3" --out "parts/$k"
done
run merge merge --out merged parts/1 parts/2 parts/3
echo "recorded $(find . -type f | wc -l) files in $out"
