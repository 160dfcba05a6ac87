#!/usr/bin/env bash
# The drmap library's release compile time in two checkouts, alternated, as issue 22 measures
# it: `touch src/lib.rs`, then `cargo build --release --timings`, and the library's own
# duration read from cargo's timing report (the binary's link and the dependencies, already
# built, are not counted).
#
#   scripts/compile-time.sh OLD_CHECKOUT NEW_CHECKOUT [ROUNDS]
#
# Each checkout builds in its own target folder: its target/, or OLD_TARGET_DIR and
# NEW_TARGET_DIR. Build each once before, so that only the library is compiled. Nothing else
# should run meanwhile.
set -euo pipefail
old=$(realpath "$1") new=$(realpath "$2") rounds=${3:-2}

lib_seconds() {
  # The drmap library's duration in the newest timing report under $1.
  python3 - "$1" <<'EOF'
import glob, json, os, re, sys
report = max(glob.glob(os.path.join(sys.argv[1], "cargo-timing-*.html")), key=os.path.getmtime)
units = json.loads(re.search(r"const UNIT_DATA = (\[.*?\]);", open(report).read(), re.S).group(1))
print(next(round(u["duration"], 1) for u in units if u["name"] == "drmap" and not u["target"].strip()))
EOF
}

for k in $(seq "$rounds"); do
  for tree in "$old" "$new"; do
    if [ "$tree" = "$old" ]; then target=${OLD_TARGET_DIR:-$old/target}; else target=${NEW_TARGET_DIR:-$new/target}; fi
    touch "$tree/src/lib.rs"
    (cd "$tree" && CARGO_TARGET_DIR=$target cargo build --release --timings --quiet 2>/dev/null)
    echo "round $k  $(basename "$tree")  $(git -C "$tree" rev-parse --short HEAD)  library $(lib_seconds "$target/cargo-timings") s"
  done
done
