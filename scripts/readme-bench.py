#!/usr/bin/env python3
"""Prints the figures of README.md#performance from the runs of scripts/readme-bench.sh.

Usage: python3 scripts/readme-bench.py OUT   (the folder the script wrote; standard library only)

Every figure printed is a column of `drmap bench --json` (or of `drmap map`'s map.json), or a
ratio of two of them, as the README states it: per-thread rates, the fitted slopes and R², the
kernel's share of compute, `of peak` (rate × counted operations / (2 × the measured f32 FMA
peak)), `/max` (end to end over the longer of compute and write), lavapipe's speed over the CPU
twin's.
"""

import glob
import json
import os
import sys


def load(path):
    with open(path) as f:
        return json.load(f)


def sci(x):
    """6.1 · 10⁷, as the README's tables write rates."""
    if x == 0:
        return "0"
    e = 0
    while abs(x) >= 10:
        x /= 10
        e += 1
    while abs(x) < 1:
        x *= 10
        e -= 1
    if round(abs(x), 1) >= 10:
        x /= 10
        e += 1
    sup = str(e).translate(str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹"))
    return f"{x:.1f} · 10{sup}"


def row(rows, backend, precision, prefix):
    hits = [r for r in rows if r["backend"] == backend and r["precision"] == precision
            and r["slice"].startswith(prefix)]
    return hits[0] if hits else None


def of_peak(r, doc):
    return r["rate"] * r["operations"] / (2 * doc["fma_peak_f32_per_s"])


def span(values, fmt="{:.2f}"):
    values = sorted(values)
    if not values:
        return "-"
    lo, hi = fmt.format(values[0]), fmt.format(values[-1])
    return lo if lo == hi else f"{lo}–{hi}"


def main(out):
    planar = load(os.path.join(out, "planar.json"))
    rows = planar["rows"]
    threads = planar["threads"]
    sizes = sorted({int(r["slice"].split()[1].rstrip("²")) for r in rows
                    if r["slice"].startswith("paper")})
    largest = f"paper {sizes[-1]}²"
    cube = sorted({r["slice"] for r in rows if r["slice"].startswith("3-axis")})
    gpu_name = next((r["adapter"] for r in rows if r["backend"] == "gpu"), "no GPU")

    print(f"# 1. planar, {threads} threads (drmap bench --spatial none); GPU: {gpu_name}")
    print(f"| backend | precision | map | configurations/s ({threads} threads) | per thread |")
    print("|---|---|---|---|---|")
    for backend in ["cpu", "gpu"]:
        for precision, prefix in [("f32", largest), ("f64", largest)] + \
                [("f32", c) for c in cube]:
            r = row(rows, backend, precision, prefix)
            if r:
                print(f"| {backend} | {precision} | {r['slice'].split(' ', 1)[1]} | "
                      f"{sci(r['rate'])} | {sci(r['rate_per_thread'])} |")
    r = row(rows, "reference", "f64", "paper")
    if r:
        print(f"| reference | f64 | {r['slice'].split(' ', 1)[1]} | {sci(r['rate'])} | "
              f"{sci(r['rate_per_thread'])} |")
    fits = {(f["backend"], f["precision"]): f for f in planar["scaling"]}
    for (backend, precision), f in sorted(fits.items()):
        print(f"slope {backend} {precision}: {f['slope_s']:.3g} s per configuration "
              f"(R² = {f['r2']:.5f}), {sizes[0]}² to {sizes[-1]}²")
    for precision in ["f32", "f64"]:
        if ("gpu", precision) in fits and ("cpu", precision) in fits:
            ratio = fits[("cpu", precision)]["slope_s"] / fits[("gpu", precision)]["slope_s"]
            print(f"lavapipe / CPU twin, {precision}, by the slopes: {ratio:.2f}×")
    for c in cube:
        g, cp = row(rows, "gpu", "f32", c), row(rows, "cpu", "f32", c)
        if g and cp:
            print(f"lavapipe / CPU twin, f32, {c}: {g['rate'] / cp['rate']:.2f}×")
    kernel_size = 4096 if 4096 in sizes else sizes[-1]
    g = row(rows, "gpu", "f32", f"paper {kernel_size}²")
    if g and g.get("kernel_s"):
        print(f"lavapipe kernel at {kernel_size}² f32: {g['kernel_s']:.2f} s of the "
              f"{g['compute_s']:.2f} s compute")
    cpu_rows = [r for r in rows if r["backend"] == "cpu" and r["slice"] in [largest] + cube]
    print(f"CPU twin, {largest} and {', '.join(cube)}: operations per configuration "
          f"{span([r['operations'] for r in cpu_rows], '{:.0f}')}; of peak "
          f"{span([100 * of_peak(r, planar) for r in cpu_rows], '{:.0f}')} % "
          f"(FMA peak {planar['fma_peak_f32_per_s']:.3g}/s)")

    print("\n# 2. the large paper map on the GPU (drmap map)")
    meta = load(os.path.join(out, "map-big.json"))
    rss_kib = int(open(os.path.join(out, "map-big-rss.txt")).read().split()[-1])
    size = int(open(os.path.join(out, "map-big-bytes.txt")).read())
    axes = meta["axes"]
    cells = axes[0]["steps"] * axes[1]["steps"]
    t = meta["timings"]
    print(f"{axes[0]['steps']}², {cells / 1e6:.0f} M configurations, {size / 1e9:.1f} GB of NPY, "
          f"{meta['backend']} {meta['precision']} ({meta['adapter']}): {t['total_s']:.1f} s end "
          f"to end, writer busy {t['write_s']:.2g} s, computing {t['compute_s']:.2g} s, "
          f"peak RSS {rss_kib / 1024:.0f} MiB")

    print("\n# 3. one thread, the paper map")
    runs = [load(p) for p in sorted(glob.glob(os.path.join(out, "one-thread-*.json")))]
    for precision in ["f32", "f64"]:
        cpu = [row(d["rows"], "cpu", precision, "paper") for d in runs]
        gpu = [row(d["rows"], "gpu", precision, "paper") for d in runs]
        cpu = [r for r in cpu if r]
        gpu = [r for r in gpu if r]
        if not cpu:
            continue
        print(f"cpu {precision} {cpu[0]['slice']}: /max {span([r['overlap'] for r in cpu])} "
              f"({len(cpu)} runs); compute {span([r['compute_s'] for r in cpu])} s, "
              f"writing {span([r['write_s'] for r in cpu])} s")
        if gpu:
            ratios = [g["rate"] / c["rate"] for g, c in zip(gpu, cpu)]
            print(f"lavapipe / CPU twin, {precision}, one thread: {span(ratios)}×")

    print("\n# 4. spatial shapes, one thread, best of the runs")
    runs = [load(p) for p in sorted(glob.glob(os.path.join(out, "spatial-*.json")))]
    shapes = []
    for r in runs[0]["rows"]:
        if r["spatial"] and r["slice"] not in shapes:
            shapes.append(r["slice"])
    print("| backend | precision | " + " | ".join(shapes) + " |")
    print("|---|---|" + "---|" * len(shapes))
    best = {}
    for d in runs:
        for r in d["rows"]:
            if r["spatial"]:
                key = (r["backend"], r["precision"], r["slice"])
                if key not in best or r["rate"] > best[key]["rate"]:
                    best[key] = r
    for backend, precision in [("cpu", "f32"), ("cpu", "f64"), ("gpu", "f32"), ("gpu", "f64"),
                               ("reference", "f64")]:
        cells = [best.get((backend, precision, s)) for s in shapes]
        if any(cells):
            grid = next((c["sub_grid"] for c in cells if c and c["sub_grid"]), None)
            label = f"{backend} ({grid} sub-grid)" if grid else backend
            print(f"| {label} | {precision} | " +
                  " | ".join(sci(c["rate"]) if c else "-" for c in cells) + " |")
    cpu = [best[k] for k in best if k[0] == "cpu"]
    print("spatial twin: operations per configuration "
          f"{span([r['operations'] for r in cpu], '{:.0f}')}; of peak "
          f"{span([100 * of_peak(r, runs[0]) for r in cpu], '{:.0f}')} %")
    for precision in ["f32", "f64"]:
        ratios = [best[("gpu", precision, s)]["rate"] / best[("cpu", precision, s)]["rate"]
                  for s in shapes
                  if ("gpu", precision, s) in best and ("cpu", precision, s) in best]
        if ratios:
            print(f"lavapipe / spatial twin, {precision}: {span(ratios)}×")

    print("\n# 5. the large Panda map on the GPU, every thread")
    d = load(os.path.join(out, "panda-big.json"))
    for r in d["rows"]:
        if r["spatial"]:
            print(f"{r['slice']} {r['precision']} on {r['adapter']}, {r['threads']} threads: "
                  f"{r['total_s']:.2g} s end to end, peak RSS {r['peak_rss_mib']:.0f} MiB")

    print("\n# 6. shader compiles (scripts/shader-compile.sh)")
    print(open(os.path.join(out, "shader-compile.txt")).read().rstrip())


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
