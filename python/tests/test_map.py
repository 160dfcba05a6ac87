"""`Arm.map` computes the arrays `drmap map` writes into NPY files, and the same map.json."""

import json
from collections.abc import Mapping

import numpy as np
import pytest

import drmap

AXES = {"q2": (1, 179, 37), "q4": (-30, 150, 23)}
SET = {"q1": "-q2/2", "q3": "-(q2+q4)/2"}
CLI_SLICE = ["--axis", "q2=1:179:37", "--axis", "q4=-30:150:23", "--set", "q1=-q2/2", "--set", "q3=-(q2+q4)/2"]
INDEX = ["drmm", "rmm", "drmsi", "manip", "dynmanip", "reach"]


def cli_map(cli, tmp_path, *args):
    """`drmap map ARGS --out DIR`: ({name: array}, map.json)."""
    out = tmp_path / "map"
    cli("map", *args, "--out", out, "--quiet")
    meta = json.loads((out / "map.json").read_text())
    return {m["name"]: np.load(out / m["file"]) for m in meta["maps"]}, meta


def assert_same_map(got, want_arrays, want_meta):
    assert list(got) == list(want_arrays)
    for name, want in want_arrays.items():
        a = got[name]
        assert a.dtype == want.dtype and a.shape == want.shape, name
        assert np.array_equal(a, want, equal_nan=True), name
    # everything map.json says but the timings: the arm, slice, ranks, options, backend,
    # statistics and peaks
    meta = dict(got.meta)
    assert set(meta) == set(want_meta)
    for key in want_meta:
        if key != "timings":
            assert meta[key] == want_meta[key], key
    assert set(meta["timings"]) == set(want_meta["timings"])


@pytest.mark.parametrize("backend,precision", [("cpu", "f32"), ("cpu", "f64"), ("reference", "f64")])
def test_a_planar_map_equals_the_clis_npy_files(cli, tmp_path, backend, precision):
    arm = drmap.Arm.preset("paper")
    want, meta = cli_map(
        cli, tmp_path, "--preset", "paper", *CLI_SLICE, "--index", ",".join(INDEX),
        "--backend", backend, "--precision", precision,
    )
    got = arm.map(axes=AXES, set=SET, index=INDEX, backend=backend, precision=precision)
    assert_same_map(got, want, meta)
    assert got["drmm_2"].shape == (37, 23)
    assert got["drmm_2"].dtype == np.dtype(precision.replace("f", "float"))
    assert got.meta["backend"] == backend


def test_a_3_axis_map_and_a_named_slice_equal_the_clis(cli, tmp_path):
    arm = drmap.Arm.preset("paper-rod")
    want, meta = cli_map(
        cli, tmp_path, "--preset", "paper-rod", "--axis", "q2=10:170:9", "--axis", "q3=-90:0:4",
        "--axis", "q4=5:175:6", "--set", "q1=-q2/2", "--index", "drmm,manip", "--link", "2,4",
        "--backend", "cpu",
    )
    got = arm.map(
        {"q2": "10:170:9", "q3": [-90, 0, 4], "q4": (5, 175, 6)}, set={"q1": "-q2/2"},
        index="drmm,manip", links=[2, 4], backend="cpu",
    )
    assert_same_map(got, want, meta)
    assert got.shape == (9, 4, 6) and list(got.axes) == ["q2", "q3", "q4"]
    (tmp_path / "map").rename(tmp_path / "first")
    want, meta = cli_map(
        cli, tmp_path, "--preset", "paper-rod", "--slice", "paper", "--axis", "q2=1:179:31",
        "--index", "rmm", "--backend", "cpu",
    )
    got = arm.map({"q2": (1, 179, 31)}, slice="paper", index="rmm", backend="cpu")
    assert_same_map(got, want, meta)


def test_a_shard_equals_the_clis_and_its_part_of_the_whole(cli, tmp_path):
    arm = drmap.Arm.preset("paper")
    want, meta = cli_map(
        cli, tmp_path, "--preset", "paper", *CLI_SLICE, "--index", "drmm", "--link", "2",
        "--backend", "cpu", "--shard", "2/3",
    )
    got = arm.map(AXES, set=SET, index="drmm", links=2, backend="cpu", shard=(2, 3))
    assert_same_map(got, want, meta)
    again = arm.map(AXES, set=SET, index="drmm", links=2, backend="cpu", shard="2/3")
    assert np.array_equal(again["drmm_2"], got["drmm_2"], equal_nan=True)
    whole = arm.map(AXES, set=SET, index="drmm", links=2, backend="cpu")["drmm_2"].ravel()
    s = got.meta["shard"]
    assert got.shape == (s["len"],) and 0 < s["start"] < whole.size
    assert np.array_equal(got["drmm_2"], whole[s["start"] : s["start"] + s["len"]], equal_nan=True)


def test_a_spatial_map_equals_the_clis(cli, tmp_path):
    arm = drmap.Arm.preset("panda")
    want, meta = cli_map(
        cli, tmp_path, "--preset", "panda", "--axis", "q2=-60:60:5", "--axis", "q4=-150:-30:4",
        "--set", "q6=90", "--index", "drmm,manip", "--backend", "auto",
    )
    got = arm.map({"q2": (-60, 60, 5), "q4": (-150, -30, 4)}, set={"q6": 90}, index=["drmm", "manip"])
    assert_same_map(got, want, meta)
    assert got.meta["robot"]["tip"] == "panda_hand"
    # the joints may be named by their URDF names too, as on the command line
    named = arm.map(
        {"panda_joint2": (-60, 60, 5), "panda_joint4": (-150, -30, 4)},
        set={"panda_joint6": 90}, index=["drmm", "manip"],
    )
    for name in want:
        assert np.array_equal(named[name], got[name], equal_nan=True), name


def test_maps_are_numpy_arrays_without_copies_with_their_axes():
    arm = drmap.Arm.preset("paper")
    m = arm.map(AXES, set=SET, index=["drmm", "rmm"], links=[2], backend="cpu", progress=False)
    a = m["drmm_2"]
    # the array is the vector the engine filled, not a copy: numpy does not own its data
    assert not a.flags.owndata and a.base is not None and type(a.base).__name__ == "PySliceContainer"
    assert a.flags.c_contiguous and a.flags.writeable
    assert m["drmm_2"] is a  # the same array every time, as from a dict
    # a Map is a mapping
    assert isinstance(m, Mapping) and len(m) == 2 and "rmm_2" in m and "drmm_3" not in m
    assert list(m) == m.keys() == ["drmm_2", "rmm_2"]
    assert dict(m).keys() == {"drmm_2", "rmm_2"} and m.get("nope") is None
    with pytest.raises(KeyError, match="drmm_2, rmm_2"):
        m["drmm_3"]
    # the axes' samples are numpy.linspace's, bit for bit
    for name, (lo, hi, steps) in AXES.items():
        assert np.array_equal(m.axes[name], np.linspace(lo, hi, steps))
    # the statistics of map.json are those of the arrays
    for entry in m.meta["maps"]:
        values = m[entry["name"]].astype(np.float64)
        assert entry["stats"]["nan_count"] == int(np.isnan(values).sum())
        assert entry["stats"]["max"] == np.nanmax(values)
        assert entry["peak"]["index"] == int(np.nanargmax(values))


def test_progress_goes_to_a_callback_or_a_tqdm_bar(monkeypatch):
    import sys
    import types

    arm = drmap.Arm.preset("paper")
    seen = []
    m = arm.map(
        {"q2": (1, 179, 300), "q4": (1, 179, 300)}, set=SET, backend="reference",
        progress=lambda done, total: seen.append((done, total)),
    )
    assert m.meta["backend"] == "reference"
    assert seen[-1] == (90000, 90000) and all(t == 90000 for _, t in seen)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)

    # by default: a tqdm.auto bar (a stand-in here, so that the test runs without tqdm too)
    bars = []

    class Bar:
        def __init__(self, **kwargs):
            self.kwargs, self.updates, self.closed = kwargs, [], False
            bars.append(self)

        def update(self, n):
            self.updates.append(n)

        def close(self):
            self.closed = True

    auto = types.ModuleType("tqdm.auto")
    auto.tqdm = Bar
    monkeypatch.setitem(sys.modules, "tqdm", types.ModuleType("tqdm"))
    monkeypatch.setitem(sys.modules, "tqdm.auto", auto)
    arm.map({"q2": (1, 179, 200), "q4": (1, 179, 200)}, set=SET, backend="cpu")
    (bar,) = bars
    assert bar.kwargs["total"] == 40000 and sum(bar.updates) == 40000 and bar.closed
    arm.map({"q2": (1, 179, 20)}, set={"q1": "-q2/2"}, backend="cpu", progress=False)
    assert len(bars) == 1
