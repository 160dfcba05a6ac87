"""`drmap explore` in a real browser: headless Chromium (Debian's chromium and chromium-driver)
driven by Selenium, against a server each test starts on a free loopback port. The page must
reach `ready` with no error in the browser's console, show the peak `drmap map` finds for the
same job, follow a slider to the map `drmap map --set …` gives, show the arm and `drmap eval`'s
values at a clicked cell, and do the same from a snapshot opened from file://.

Without chromium, chromedriver or selenium these tests are skipped, unless
DRMAP_REQUIRE_BROWSER=1 (as .ci/run sets), when that is a failure. DRMAP_SCREENSHOTS=DIR also
saves screenshots of the pages there (docs/explore-*.png come from it)."""

import csv
import io
import json
import os
import re
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest

from conftest import REPO

CHROMEDRIVER = "/usr/bin/chromedriver"
CHROMIUM = "/usr/bin/chromium"


def require(what):
    if os.environ.get("DRMAP_REQUIRE_BROWSER") == "1":
        pytest.fail(f"{what} is missing and DRMAP_REQUIRE_BROWSER=1")
    pytest.skip(f"{what} is missing")


@pytest.fixture(scope="module")
def driver():
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        require("selenium")
    for path in (CHROMEDRIVER, CHROMIUM):
        if not Path(path).exists():
            require(path)
    # The driver and the browser are given: Selenium Manager must not look for (or fetch) any.
    os.environ["SE_OFFLINE"] = "true"
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu",
                "--window-size=1600,1000", "--force-device-scale-factor=1",
                "--disable-background-networking", "--no-first-run"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=options)
    d.set_window_size(1600, 1000)
    yield d
    d.quit()


@pytest.fixture(scope="module")
def binary(cli):
    """The drmap binary the `cli` fixture runs."""
    named = os.environ.get("DRMAP_BIN")
    return Path(named) if named else REPO / "target" / "release" / "drmap"


class Served:
    """`drmap explore ARGS --port 0` until closed; `url` from its first line."""

    def __init__(self, binary, *args):
        env = dict(os.environ, XDG_RUNTIME_DIR=os.environ.get("XDG_RUNTIME_DIR", "/tmp"),
                   RAYON_NUM_THREADS=os.environ.get("RAYON_NUM_THREADS", "2"))
        self.proc = subprocess.Popen(
            [str(binary), "explore", "--port", "0", "--backend", "cpu", *map(str, args)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        self.url = self.proc.stdout.readline().strip()
        assert self.url.startswith("http://127.0.0.1:"), self.proc.stderr.read()

    def close(self):
        self.proc.send_signal(2)
        assert self.proc.wait(timeout=20) == 130


def wait(driver, condition, timeout=90, what="the page"):
    start = time.time()
    while time.time() - start < timeout:
        value = driver.execute_script(condition)
        if value:
            return value
        time.sleep(0.05)
    error = driver.execute_script("return document.getElementById('error').textContent")
    raise AssertionError(f"{what}: timed out waiting for {condition!r} (error: {error!r})")


def severe_logs(driver):
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def open_page(driver, url):
    driver.get(url)
    wait(driver, "return document.body.dataset.ready === '1' && document.body.dataset.busy !== '1'")
    wait(driver, "return Number(document.body.dataset.evalSeq || 0) > 0", what="the first point")


def shown_job(driver):
    return json.loads(driver.execute_script("return document.body.dataset.job"))


def map_of(cli, tmp_path, arm, job):
    """map.json of `drmap map` for the page's job."""
    out = tmp_path / f"map{time.monotonic_ns()}"
    args = ["map", *arm, "--backend", "cpu", "--out", out, f"--index={job['index']}"]
    args += [f"--axis={a}" for a in job["axes"]] + [f"--set={s}" for s in job["set"]]
    if "link" in job:
        args.append(f"--link={job['link']}")
    if job.get("precision"):
        args.append(f"--precision={job['precision']}")
    cli(*args)
    return json.loads((out / "map.json").read_text())


def check_peak(driver, meta):
    peak = meta["maps"][0]["peak"]
    el = driver.find_element("id", "peak")
    assert float(el.get_attribute("data-value")) == peak["value"]
    shown = float(el.text.split()[1])
    assert shown == float(f"{peak['value']:.4g}"), (el.text, peak)
    assert json.loads(el.get_attribute("data-at")) == peak["at"]


def eval_row(cli, tmp_path, arm, q):
    n = len(q)
    src = tmp_path / f"q{time.monotonic_ns()}.csv"
    src.write_text(",".join(f"q{k + 1}" for k in range(n)) + "\n" + ",".join(repr(x) for x in q) + "\n")
    rows = list(csv.reader(io.StringIO(cli("eval", *arm, "--configs", src).stdout)))
    return dict(zip(rows[0][n:], map(float, rows[1][n:])))


def check_panel(driver, cli, tmp_path, arm):
    q = json.loads(driver.find_element("id", "config").get_attribute("data-q"))
    want = eval_row(cli, tmp_path, arm, q)
    cells = driver.find_elements("css selector", "#values td[data-column]")
    got = {c.get_attribute("data-column"): c for c in cells}
    assert list(got) == list(want)
    for name, value in want.items():
        cell = got[name]
        v = float(cell.get_attribute("data-value"))
        assert v == value or (v != v and value != value), (name, v, value)
        if name != "within_limits" and value == value:
            shown = re.match(r"[-+]?[0-9.]+(e[-+]?[0-9]+)?", cell.text).group(0)
            assert float(shown) == float(f"{value:.4g}"), (name, cell.text, value)
    return q


def arm_drawn(driver):
    """Pixels of the arm's canvas that are neither white nor the grid's light grey."""
    return driver.execute_script("""
        const c = document.getElementById('arm');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let k = 0; k < d.length; k += 4) if (d[k] < 200 || d[k + 1] < 200 || d[k + 2] < 200) n++;
        return n;""")


def click_cell(driver, fx, fy):
    """Clicks the map at fractions (fx, fy) of its plot area (0, 0: bottom left)."""
    from selenium.webdriver.common.action_chains import ActionChains
    canvas = driver.find_element("id", "map")
    x, y, w, h = map(float, canvas.get_attribute("data-plot").split(","))
    border = driver.execute_script("return [arguments[0].clientLeft, arguments[0].clientTop]", canvas)
    rect = canvas.rect
    px = border[0] + x + fx * w - rect["width"] / 2
    py = border[1] + y + (1 - fy) * h - rect["height"] / 2
    before = int(driver.execute_script("return document.body.dataset.evalSeq"))
    ActionChains(driver).move_to_element_with_offset(canvas, int(px), int(py)).click().perform()
    wait(driver, f"return Number(document.body.dataset.evalSeq) > {before}", what="the click")


def screenshot(driver, name):
    """The whole page, as tall as it is, into DRMAP_SCREENSHOTS/name (if set)."""
    folder = os.environ.get("DRMAP_SCREENSHOTS")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        height = min(1600, driver.execute_script("return document.documentElement.scrollHeight") + 8)
        metrics = {"width": 1600, "height": height, "deviceScaleFactor": 1, "mobile": False}
        driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", metrics)
        time.sleep(0.5)
        driver.save_screenshot(str(Path(folder) / name))
        driver.execute_cdp_cmd("Emulation.clearDeviceMetricsOverride", {})
        time.sleep(0.3)


PAPER = ["--preset", "paper"]
PANDA = ["--preset", "panda"]


def test_the_paper_arm_page_shows_drmap_maps_peak_and_evals_values(driver, binary, cli, tmp_path):
    server = Served(binary, *PAPER)
    try:
        open_page(driver, server.url)
        assert severe_logs(driver) == []
        job = shown_job(driver)
        assert job["axes"] == ["q2=1:179:256", "q4=1:179:256"]
        check_peak(driver, map_of(cli, tmp_path, PAPER, job))
        assert arm_drawn(driver) > 500
        check_panel(driver, cli, tmp_path, PAPER)
        click_cell(driver, 0.3, 0.7)
        q = check_panel(driver, cli, tmp_path, PAPER)
        assert q[1] != pytest.approx(118, abs=5)  # not the peak any more
        screenshot(driver, "explore-paper.png")
        assert severe_logs(driver) == []
    finally:
        server.close()


def test_a_slider_recomputes_the_panda_map_as_drmap_map_set(driver, binary, cli, tmp_path):
    from selenium.webdriver.common.keys import Keys
    arm = [*PANDA, "--task", "position"]
    server = Served(binary, *arm, "--axis", "q2=-100:100:128", "--axis", "q4=-176:-4:128",
                    "--set", "q6=90", "--set", "q7=45", "--link", "3")
    try:
        open_page(driver, server.url)
        assert severe_logs(driver) == []
        first = shown_job(driver)
        check_peak(driver, map_of(cli, tmp_path, arm, first))
        sliders = driver.find_elements("css selector", "#joints input[type=range]")
        assert len(sliders) == 5  # seven joints, two on the axes
        slider = driver.find_element("id", "joint5-slider")  # q6: moves the hand, so M and Jₙ
        k = 5
        before = int(driver.execute_script("return document.body.dataset.mapSeq"))
        old = float(slider.get_attribute("value"))
        slider.send_keys(*([Keys.ARROW_RIGHT] * 15))
        wait(driver, f"return Number(document.body.dataset.mapSeq) > {before} && "
                     "document.body.dataset.busy === '0'", what="the slider's map")
        time.sleep(0.3)
        wait(driver, "return document.body.dataset.busy === '0'")
        job = shown_job(driver)
        new = float(slider.get_attribute("value"))
        assert new != old
        assert f"q{k + 1}={slider.get_attribute('value')}" in job["set"], job
        assert job["set"] != first["set"]
        meta = map_of(cli, tmp_path, arm, job)
        check_peak(driver, meta)
        assert meta["maps"][0]["peak"] != map_of(cli, tmp_path, arm, first)["maps"][0]["peak"]
        click_cell(driver, 0.62, 0.41)
        check_panel(driver, cli, tmp_path, arm)
        assert arm_drawn(driver) > 500
        screenshot(driver, "explore-panda.png")
        assert severe_logs(driver) == []
    finally:
        server.close()


def test_the_snapshot_opens_from_file_and_shows_the_same(driver, binary, cli, tmp_path):
    view = ["--axis", "q2=1:179:96", "--axis", "q4=1:179:96", "--set", "q1=-q2/2",
            "--set", "q3=-(q2+q4)/2", "--link", "2"]
    page = tmp_path / "view.html"
    cli("explore", *PAPER, *view, "--backend", "cpu", "--html", page)
    assert page.stat().st_size < 20_000_000
    open_page(driver, page.as_uri())
    assert severe_logs(driver) == []
    job = shown_job(driver)
    check_peak(driver, map_of(cli, tmp_path, PAPER, job))
    check_panel(driver, cli, tmp_path, PAPER)
    click_cell(driver, 0.25, 0.8)
    check_panel(driver, cli, tmp_path, PAPER)
    assert arm_drawn(driver) > 500
    screenshot(driver, "explore-snapshot.png")
    assert severe_logs(driver) == []


def test_python_serves_the_api_of_drmap_explore(cli, tmp_path):
    """drmap.explore needs no browser to be checked: its API answers as the binary's does."""
    import drmap
    arm = drmap.Arm.preset("panda")
    url = drmap.explore(arm, axes={"q2": (-90, 90, 20), "q4": (-170, -10, 16)},
                        set={"q6": 90}, link=3, backend="cpu")
    assert url.startswith("http://127.0.0.1:") and url.endswith("/")
    info = json.loads(urllib.request.urlopen(url + "api/arm", timeout=30).read())
    assert (info["name"], info["n"], info["tasks"]) == ("panda", 7, ["position"])
    job = {"axes": ["q2=-90:90:20", "q4=-170:-10:16"],
           "set": ["q1=0", "q3=0", "q5=0", "q6=90", "q7=0"], "index": "drmm", "link": 3}
    request = urllib.request.Request(url + "api/map", data=json.dumps(job).encode(),
                                     headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=60) as r:
        npy = r.read()
        summary = json.loads(r.headers["X-Drmap-Map"])
    meta = map_of(cli, tmp_path, PANDA, job)
    assert summary["peak"] == meta["maps"][0]["peak"]
    out = sorted(tmp_path.glob("map*"))[-1]
    assert npy == (out / "drmm_3.npy").read_bytes()
    with pytest.raises(ValueError, match="two joints"):
        drmap.explore(arm, axes={"q2": (1, 179, 64)})
    with pytest.raises(ValueError, match="bind"):
        drmap.explore(arm, bind="nowhere")


def test_python_serves_the_same_page(driver, binary, cli, tmp_path):
    import drmap
    arm = drmap.Arm.preset("paper")
    url = drmap.explore(arm, axes={"q2": (1, 179, 64), "q4": (1, 179, 64)},
                        set={"q1": "-q2/2", "q3": "-(q2+q4)/2"}, link=2, backend="cpu")
    assert url.startswith("http://127.0.0.1:")
    info = json.loads(urllib.request.urlopen(url + "api/arm", timeout=30).read())
    assert info["name"] == "paper" and info["n"] == 4
    open_page(driver, url)
    assert severe_logs(driver) == []
    check_peak(driver, map_of(cli, tmp_path, PAPER, shown_job(driver)))
