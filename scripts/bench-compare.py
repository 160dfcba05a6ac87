#!/usr/bin/env python3
"""`drmap bench` of two or more binaries, alternated in one run, and their rates per shape.

    scripts/bench-compare.py OLD_BINARY NEW_BINARY [MORE ...] [--rounds 5] [--options BENCH OPTIONS]

Each round runs every binary once with the same `drmap bench` options and `--json`, in an
order that turns by one each round (so that none always runs first). The table gives, per
backend, precision and shape, each binary's best rate over the rounds and its ratio to the
first binary's best, then the same for the medians. On a shared machine the other tenants only
ever slow a run down, so the best of several alternated runs is the steadier figure; the
median says how far the noise goes. The default options measure the CPU twins and the GPU
backend (lavapipe, where there is no other adapter) at sizes that take long enough to time.
"""

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

DEFAULT = [
    "--size", "1024,2048",
    "--cube", "128",
    "--spatial", "pa10-position-1024,pa10-pose-1024,panda-position-1024,panda-pose-1024",
    "--precision", "f32,f64",
    "--backend", "cpu,gpu",
]


def bench(binary, options, scratch):
    out = Path(scratch) / "bench.json"
    subprocess.run(
        [binary, "bench", *options, "--scratch", str(Path(scratch) / "maps"), "--json", str(out)],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    rows = json.loads(out.read_text())["rows"]
    return {(r["backend"], r["precision"], r["slice"]): r["rate"] for r in rows}


def table(rates, names, pick, label):
    print(f"{label} rate over the rounds, alternating (configurations/s)")
    head = " ".join(f"{Path(n).name[-11:]:>11} {'ratio':>6}" for n in names[1:])
    print(f"{'backend':8} {'prec':5} {'shape':22} {Path(names[0]).name[-11:]:>11} {head}")
    lowest = [1.0] * len(names)
    for key in sorted(rates[0]):
        base = pick(rates[0][key])
        cells = []
        for b in range(1, len(names)):
            rate = pick(rates[b].get(key, [float("nan")]))
            lowest[b] = min(lowest[b], rate / base)
            cells.append(f"{rate:11.4e} {rate / base:6.3f}")
        print(f"{key[0]:8} {key[1]:5} {key[2]:22} {base:11.4e} {' '.join(cells)}")
    for b in range(1, len(names)):
        print(f"lowest {label} ratio of {names[b]}: {lowest[b]:.3f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("binaries", nargs="+")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--options", nargs=argparse.REMAINDER, default=None,
                        help="drmap bench options (the rest of the line)")
    args = parser.parse_args()
    names = args.binaries
    options = args.options or DEFAULT
    rates = [{} for _ in names]
    with tempfile.TemporaryDirectory() as scratch:
        for k in range(args.rounds):
            for step in range(len(names)):
                b = (k + step) % len(names)
                for key, rate in bench(names[b], options, scratch).items():
                    rates[b].setdefault(key, []).append(rate)
            print(f"round {k + 1}/{args.rounds} done", file=sys.stderr)
    table(rates, names, max, "best")
    table(rates, names, statistics.median, "median")


if __name__ == "__main__":
    main()
