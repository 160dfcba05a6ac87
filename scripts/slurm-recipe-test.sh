#!/usr/bin/env bash
# Runs the README's two distributed recipes (README.md#sharding-across-machines) for real and
# checks what the README promises of them:
#
#   1. the Slurm job array, taken from the README's text, submitted with `sbatch --wait` to the
#      Slurm of this machine (scripts/slurm-local.sh starts a single-node one), then the merge
#      its last line names;
#   2. the GNU parallel lines, taken from the README and run as they stand;
#   3. each merged map equals the map one run of `drmap map` writes, NPY file by NPY file, bit
#      for bit (cmp), and its map.json differs only in the timings;
#   4. a shard that fails makes `drmap merge` refuse, naming the missing shard: an array task
#      cancelled before it ran, and a GNU parallel part removed.
#
# The one change to the README's text: the job array's grid, 65536² cells (17 GB of float32),
# is run at STEPS² (default 256²) so that the test takes seconds; every other word of the
# recipe is the README's. The GNU parallel recipe (the 179² paper slice) runs unchanged.
#
# Usage: scripts/slurm-recipe-test.sh   (needs sbatch, squeue, scancel, scontrol; GNU parallel)
#        DRMAP_BIN=path/to/drmap STEPS=512 scripts/slurm-recipe-test.sh
set -euo pipefail

repo="$(cd "$(dirname "$0")/.." && pwd)"
readme="$repo/README.md"
drmap_bin="${DRMAP_BIN:-$repo/target/release/drmap}"
steps="${STEPS:-256}"
[ -x "$drmap_bin" ] || { echo "no drmap binary at $drmap_bin (cargo build --release, or DRMAP_BIN)" >&2; exit 1; }
for tool in sbatch squeue scancel scontrol parallel; do
  command -v "$tool" >/dev/null || { echo "slurm-recipe-test: '$tool' is not installed" >&2; exit 1; }
done

work="$(mktemp -d /tmp/drmap-recipes.XXXXXX)"
trap 'rm -rf "$work"' EXIT
# The recipes call `drmap`: put this binary first on the PATH (sbatch passes the PATH on to
# the job, --export=ALL being its default).
mkdir "$work/bin"
ln -s "$(readlink -f "$drmap_bin")" "$work/bin/drmap"
export PATH="$work/bin:$PATH"
# lavapipe (the software GPU `--backend auto` looks at) wants a runtime folder
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
  export XDG_RUNTIME_DIR="$work/xdg"
  mkdir -m 0700 "$XDG_RUNTIME_DIR"
fi

fail() { echo "slurm-recipe-test: FAIL: $*" >&2; exit 1; }

# The lines of the first ```sh block after the line that contains $1.
block_after() {
  awk -v marker="$1" '
    index($0, marker) { found = 1; next }
    found && /^```sh/ { inside = 1; next }
    inside && /^```/ { exit }
    inside { print }' "$readme"
}

# Bit-for-bit equality of two map folders: the same NPY files, each identical (cmp), and
# map.json equal but for the timings.
same_map() {
  local a="$1" b="$2" f n=0
  [ "$(cd "$a" && ls ./*.npy | sort)" = "$(cd "$b" && ls ./*.npy | sort)" ] ||
    fail "$a and $b hold different NPY files: $(ls "$a") / $(ls "$b")"
  for f in "$a"/*.npy; do
    cmp "$f" "$b/$(basename "$f")" || fail "$f differs from $b/$(basename "$f")"
    n=$((n + 1))
  done
  python3 - "$a/map.json" "$b/map.json" <<'EOF' || fail "$a/map.json and $b/map.json differ beyond the timings"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
for m in (a, b):
    m.pop("timings")
sys.exit(0 if a == b else 1)
EOF
  echo "  $n NPY file(s) equal bit for bit, map.json equal but for the timings"
}

# --------------------------------------------------------------------------------------------
echo "== 1. the Slurm job array (README.md, 'As a Slurm job array:')"
block_after "As a Slurm job array:" >"$work/readme-array.sh"
grep -q '^#SBATCH --array=' "$work/readme-array.sh" || fail "no job array in the README's recipe"
# the grid, 65536² in the README, at STEPS²
sed "s/:65536\b/:$steps/g" "$work/readme-array.sh" >"$work/array.sh"
[ "$(grep -o ":$steps\b" "$work/array.sh" | wc -l)" -eq 2 ] ||
  fail "the README's job array no longer has the two 65536-step axes this test scales down"
diff "$work/readme-array.sh" "$work/array.sh" | sed 's/^/  /' || true
tasks="$(sed -n 's/^#SBATCH --array=1-\([0-9]*\).*/\1/p' "$work/array.sh")"
merge_line="$(sed -n 's/^# then, once all tasks are done: *//p' "$work/array.sh")"
[ -n "$tasks" ] && [ -n "$merge_line" ] || fail "the recipe's array range or merge line moved"
merged_dir="$(sed -n 's/.*--out \([^ ]*\).*/\1/p' <<<"$merge_line")"
# one run: the same command line without the shard (its --out replaced)
one_line="$(grep '^drmap map\|^ *--' "$work/array.sh" | sed 's/\\$//' | tr -s ' \n' ' ' |
            sed 's/--shard [^ ]* --out [^ ]*/--out one/')"

mkdir "$work/slurm" && cd "$work/slurm"
start=$(date +%s)
sbatch --wait --quiet "$work/array.sh" || fail "sbatch --wait: the job array failed"
echo "  $tasks array tasks done in $(( $(date +%s) - start )) s"
[ "$(ls -d parts/* | wc -l)" -eq "$tasks" ] || fail "expected $tasks parts, got: $(ls parts)"
echo "  \$ $merge_line"
eval "$merge_line"
echo "  \$ $one_line"
eval "$one_line"
same_map "$merged_dir" one

echo "== 4a. an array task that never ran: merge must refuse, naming its shard"
rm -rf parts "$merged_dir"
job="$(sbatch --parsable --hold "$work/array.sh")"
job="${job%%;*}"
killed=5
scancel "${job}_${killed}"
scontrol release "$job"
for _ in $(seq 600); do
  [ -z "$(squeue -h -j "$job" 2>/dev/null)" ] && break
  sleep 0.2
done
[ -z "$(squeue -h -j "$job")" ] || fail "job $job did not finish"
[ ! -e "parts/$killed" ] || fail "the cancelled task $killed left parts/$killed"
[ "$(ls -d parts/* | wc -l)" -eq $((tasks - 1)) ] || fail "expected $((tasks - 1)) parts, got: $(ls parts)"
if out="$(eval "$merge_line" 2>&1)"; then
  fail "drmap merge accepted the parts without shard $killed"
fi
echo "  drmap merge: $out"
grep -qF "shard $killed/$tasks missing" <<<"$out" || fail "the refusal does not name shard $killed/$tasks: $out"
[ ! -e "$merged_dir" ] || fail "the refused merge left $merged_dir"

# --------------------------------------------------------------------------------------------
echo "== 2. GNU parallel (README.md, 'With GNU parallel')"
block_after "With GNU parallel" >"$work/parallel.sh"
grep -q '^parallel ' "$work/parallel.sh" || fail "no parallel line in the README's recipe"
sed 's/^/  $ /' "$work/parallel.sh"
mkdir "$work/parallel" && cd "$work/parallel"
start=$(date +%s)
bash -euo pipefail "$work/parallel.sh" </dev/null
echo "  done in $(( $(date +%s) - start )) s"
pmerged="$(sed -n 's/^drmap merge --out \([^ ]*\).*/\1/p' "$work/parallel.sh")"
pone="$(sed -n 's/^parallel \(drmap map .*\) --shard [^ ]* --out [^ ]*\(.*\) ::: .*/\1 --out one\2/p' "$work/parallel.sh")"
[ -n "$pmerged" ] && [ -n "$pone" ] || fail "the parallel recipe's lines moved"
echo "  \$ $pone"
eval "$pone"
same_map "$pmerged" one

echo "== 4b. a GNU parallel part removed: merge must refuse, naming its shard"
pcount="$(ls -d parts/* | wc -l)"
rm -rf "parts/3" "$pmerged"
if out="$(drmap merge --out "$pmerged" parts/* 2>&1)"; then
  fail "drmap merge accepted the parts without shard 3"
fi
echo "  drmap merge: $out"
grep -qF "shard 3/$pcount missing" <<<"$out" || fail "the refusal does not name shard 3/$pcount: $out"

echo "slurm-recipe-test: the README's Slurm and GNU parallel recipes ran as written; merged maps equal one run bit for bit; a missing shard is refused by name"
