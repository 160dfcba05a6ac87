#!/usr/bin/env bash
# The CPU twins' instructions, counted by callgrind, for two or more drmap binaries on the same
# maps: `drmap map --preset ARM [--task TASK]` over q2 × q4 (−80°…80°, 128²), `--index drmm
# --backend cpu`, limits ignored, in f32 and f64: the paper's planar arm and the spatial presets.
# The count is the whole run's less that of the same map at 1 × 1 (loading the arm, sampling its
# ranks, starting up): the tile loop and writing the NPY files. Unlike a wall-clock bench, it is
# the same from run to run whatever else the machine is doing.
#
#   scripts/kernel-instructions.sh BINARY BINARY [MORE ...]
#
# valgrind 3.19 does not decode AVX-512: on such a CPU, build the binaries for one it decodes,
# e.g. `RUSTFLAGS="-C target-cpu=x86-64-v3" cargo build --release` (this overrides
# .cargo/config.toml's target-cpu=native). The maps include pa10 cut at its sixth joint
# (`--tip pa10_link6`, position only: a 6-joint arm is not redundant for the pose).
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 BINARY BINARY [MORE ...]" >&2; exit 2; }
command -v valgrind >/dev/null || { echo "$0: valgrind is not installed" >&2; exit 2; }

instructions() {
  # Instructions of binary $1 running `map` with options $2…
  local bin=$1 dir
  shift
  dir=$(mktemp -d)
  if ! valgrind --tool=callgrind --callgrind-out-file="$dir/cg.out" "$bin" map "$@" \
      --index drmm --backend cpu --ignore-limits --out "$dir/map" >/dev/null 2>"$dir/err"; then
    tail -3 "$dir/err" >&2
    rm -rf "$dir"
    return 1
  fi
  callgrind_annotate "$dir/cg.out" 2>/dev/null | awk '/PROGRAM TOTALS/ {gsub(",", "", $1); print $1; exit}'
  rm -rf "$dir"
}

count() {
  # The map's instructions over q2 × q4 128² less those at 1 × 1, binary $1, options $2…
  local bin=$1 big small
  shift
  big=$(instructions "$bin" "$@" --axis q2=-80:80:128 --axis q4=-80:80:128)
  small=$(instructions "$bin" "$@" --axis q2=0:0:1 --axis q4=0:0:1)
  echo $((big - small))
}

printf '%-28s %-4s' map prec
for bin in "$@"; do printf ' %16s' "$(basename "$bin")"; done
printf '  ratios to the first\n'
maps=("paper -" "pa10 position" "pa10 pose" "panda position" "panda pose" "pa10-6 position")
for m in "${maps[@]}"; do
  read -r arm task <<<"$m"
  opts=(--preset "${arm%-6}")
  [ "$task" = - ] || opts+=(--task "$task")
  [ "$arm" = pa10-6 ] && opts+=(--tip pa10_link6)
  for prec in f32 f64; do
    counts=()
    for bin in "$@"; do counts+=("$(count "$bin" "${opts[@]}" --precision "$prec")"); done
    printf '%-28s %-4s' "$arm $task" "$prec"
    for c in "${counts[@]}"; do printf ' %16s' "$c"; done
    for c in "${counts[@]:1}"; do printf '  %.4f' "$(echo "$c / ${counts[0]}" | bc -l)"; done
    printf '\n'
  done
done
