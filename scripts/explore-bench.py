#!/usr/bin/env python3
"""How fast `drmap explore` answers, side by side with `drmap map`, in one run (not a test).

    scripts/explore-bench.py [--bin target/release/drmap] [--runs 10] [--no-browser] [--json]

For a 256² Panda map (position task, DRMM of link 3, --backend cpu, f32, RAYON_NUM_THREADS=2):

1. the server's answer to POST /api/map, timed by the client (round trip on loopback), with the
   engine's own time the server reports (X-Drmap-Compute-Seconds);
2. `drmap map` for the same job, its map.json `compute_s` (the engine's time on the tiles);
3. in headless Chromium (Debian's chromium and chromedriver), the time from a slider's change
   (a key press on it) to the repainted map, as the page measures it (document.body.dataset.latencyMs).

Runs of 1 and 2 alternate, so that both see the same machine. The issue's targets: the answer
within 1.2 × compute_s; slider to repaint within compute_s + 50 ms. Prints medians and minima.
"""
import argparse
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ARM = ["--preset", "panda", "--task", "position"]
AXES = ["q2=-100:100:256", "q4=-176:-4:256"]
SET = ["q1=0", "q3=0", "q5=0", "q6=90", "q7=45"]
JOB = {"axes": AXES, "set": SET, "index": "drmm", "link": 3, "precision": "f32", "backend": "cpu"}


def env():
    return dict(os.environ, RAYON_NUM_THREADS="2",
                XDG_RUNTIME_DIR=os.environ.get("XDG_RUNTIME_DIR", "/tmp"))


def start_server(binary):
    args = [binary, "explore", *ARM, "--backend", "cpu", "--port", "0", "--link", "3"]
    args += [f"--axis={a}" for a in AXES] + [f"--set={s}" for s in SET]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env())
    url = proc.stdout.readline().strip()
    if not url.startswith("http://"):
        sys.exit(f"the server did not start: {proc.stderr.read()}")
    return proc, url


def server_answer(url):
    """POST /api/map on a plain socket (urllib's own work would add milliseconds to the
    answer): seconds to the last byte, the engine's seconds, the body's length."""
    host, port = url[len("http://"):].rstrip("/").rsplit(":", 1)
    body = json.dumps(JOB).encode()
    head = (f"POST /api/map HTTP/1.1\r\nHost: {host}:{port}\r\nContent-Type: application/json\r\n"
            f"Content-Length: {len(body)}\r\n\r\n").encode()
    t = time.perf_counter()
    with socket.create_connection((host, int(port))) as s:
        s.sendall(head + body)
        chunks = []
        while True:
            chunk = s.recv(1 << 20)
            if not chunk:
                break
            chunks.append(chunk)
    wall = time.perf_counter() - t
    data = b"".join(chunks)
    head, _, payload = data.partition(b"\r\n\r\n")
    if not head.startswith(b"HTTP/1.1 200"):
        sys.exit(f"the server refused the map: {data[:300]!r}")
    compute = next(float(line.split(b":", 1)[1]) for line in head.split(b"\r\n")
                   if line.lower().startswith(b"x-drmap-compute-seconds:"))
    return wall, compute, len(payload)


def drmap_map(binary, out):
    args = [binary, "map", *ARM, "--backend", "cpu", "--index", "drmm", "--link", "3",
            "--out", str(out), "-q"]
    args += [f"--axis={a}" for a in AXES] + [f"--set={s}" for s in SET]
    subprocess.run(args, check=True, env=env(), capture_output=True)
    return json.loads((out / "map.json").read_text())["timings"]["compute_s"]


def browser_latencies(url, runs):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.keys import Keys
    os.environ["SE_OFFLINE"] = "true"
    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu",
              "--window-size=1600,1000"):
        options.add_argument(a)
    d = webdriver.Chrome(service=Service(executable_path="/usr/bin/chromedriver"), options=options)
    try:
        d.get(url)
        wait(d, "return document.body.dataset.ready === '1' && document.body.dataset.busy === '0'")
        slider = d.find_elements("css selector", "#joints input[type=range]")[2]  # q5
        out = []
        for k in range(runs + 1):
            seq = int(d.execute_script("return document.body.dataset.mapSeq"))
            slider.send_keys(Keys.ARROW_RIGHT if k % 2 == 0 else Keys.ARROW_LEFT)
            wait(d, f"return Number(document.body.dataset.mapSeq) > {seq} && document.body.dataset.busy === '0'")
            if k > 0:  # the first warms the page up
                out.append(float(d.execute_script("return document.body.dataset.latencyMs")) / 1000)
            time.sleep(0.2)
        return out
    finally:
        d.quit()


def wait(d, condition, timeout=120):
    t = time.time()
    while time.time() - t < timeout:
        if d.execute_script(condition):
            return
        time.sleep(0.01)
    raise TimeoutError(condition)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bin", default=str(ROOT / "target" / "release" / "drmap"))
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--no-browser", action="store_true")
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    proc, url = start_server(a.bin)
    answers, engine, computes = [], [], []
    try:
        server_answer(url)  # warm up: pages faulted in, the backend opened
        with tempfile.TemporaryDirectory() as tmp:
            for k in range(a.runs):
                wall, c, size = server_answer(url)
                answers.append(wall)
                engine.append(c)
                computes.append(drmap_map(a.bin, Path(tmp) / f"m{k}"))
        latencies = [] if a.no_browser else browser_latencies(url, a.runs)
    finally:
        proc.send_signal(2)
        proc.wait(timeout=20)
    med = statistics.median
    result = {
        "job": "panda position task, drmm_3, 256x256, cpu f32, RAYON_NUM_THREADS=2",
        "cpus": os.cpu_count(),
        "runs": a.runs,
        "server_answer_s": {"median": med(answers), "min": min(answers)},
        "server_engine_s": {"median": med(engine), "min": min(engine)},
        "drmap_map_compute_s": {"median": med(computes), "min": min(computes)},
        "answer_over_compute": med(answers) / med(computes),
    }
    if latencies:
        result["slider_to_repaint_s"] = {"median": med(latencies), "min": min(latencies)}
        result["repaint_minus_compute_s"] = med(latencies) - med(computes)
    if a.json:
        print(json.dumps(result, indent=2))
        return
    ms = lambda s: f"{s * 1000:7.1f} ms"
    print(f"{result['job']}, {a.runs} runs each, {os.cpu_count()} cores")
    print(f"{'':34} {'median':>10} {'min':>10}")
    rows = [("server: POST /api/map answered", answers), ("server: its engine time", engine),
            ("drmap map: compute_s", computes)]
    if latencies:
        rows.append(("browser: slider to repainted map", latencies))
    for name, v in rows:
        print(f"{name:34} {ms(med(v)):>10} {ms(min(v)):>10}")
    ratio = result["answer_over_compute"]
    print(f"answer / compute_s = {ratio:.2f} (target ≤ 1.2): {'met' if ratio <= 1.2 else 'NOT met'}")
    if latencies:
        extra = result["repaint_minus_compute_s"]
        print(f"slider to repaint − compute_s = {extra * 1000:.1f} ms (target ≤ 50 ms): "
              f"{'met' if extra <= 0.05 else 'NOT met'}")


if __name__ == "__main__":
    main()
