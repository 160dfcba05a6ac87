"""`Arm.eval` computes what `drmap eval` prints, bit for bit, on the same rows."""

import csv

import numpy as np
import pytest

import drmap


def cli_eval(cli, tmp_path, arm_args, names, rows, *options):
    """`drmap eval` of `rows` (a CSV with header `names`): {column: float64 array}."""
    src, out = tmp_path / "in.csv", tmp_path / "out.csv"
    with open(src, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        # repr round-trips every float64, as the CLI's output does
        w.writerows([[repr(float(x)) for x in row] for row in rows])
    cli("eval", *arm_args, "--configs", src, "--out", out, *options)
    with open(out, newline="") as f:
        table = list(csv.reader(f))
    header, body = table[0], table[1:]
    assert header[: len(names)] == names
    return {h: np.array([float(r[k]) for r in body]) for k, h in enumerate(header) if k >= len(names)}


def assert_bitwise(got, want):
    """Same NaNs, and every other value the same float64, bit for bit."""
    got, want = np.asarray(got, dtype=np.float64), np.asarray(want, dtype=np.float64)
    assert got.shape == want.shape
    assert np.array_equal(np.isnan(got), np.isnan(want))
    finite = ~np.isnan(want)
    assert np.array_equal(got[finite].view(np.uint64), want[finite].view(np.uint64)), (
        got[finite] - want[finite]
    )


def paper_rows():
    rng = np.random.default_rng(7)
    rows = rng.uniform(-180, 180, size=(40, 4))
    rows[0] = [0, 0, 0, 0]  # outstretched: the hand is singular, reconfiguration indices NaN
    rows[1] = [-59, 118, -129.5, 141]  # the paper's DRMM peak
    return rows


def test_eval_equals_the_cli_bit_for_bit_on_a_planar_arm(cli, tmp_path):
    arm = drmap.Arm.preset("paper")
    rows = paper_rows()
    want = cli_eval(cli, tmp_path, ["--preset", "paper"], arm.joint_names, rows)
    got = arm.eval(rows)
    assert list(got) == list(want) == arm.columns
    for name in want:
        assert got[name].shape == (len(rows),)
        assert_bitwise(got[name], want[name])
    # the outstretched arm is singular: undefined, not zero
    assert np.isnan(got["drmm_2"][0]) and got["drmm_2"][1] > 0


def test_eval_options_equal_the_clis(cli, tmp_path):
    arm = drmap.Arm.preset("paper-rod")
    rows = paper_rows()[:12]
    want = cli_eval(
        cli,
        tmp_path,
        ["--preset", "paper-rod"],
        arm.joint_names,
        rows,
        "--scale", "100", "--weights", "1,2,0.5", "--reach-dir", "1,1", "--rank", "numerical",
    )
    got = arm.eval(rows, scale=100, weights=[1, 2, 0.5], reach_dir=(1, 1), rank="numerical")
    for name in want:
        assert_bitwise(got[name], want[name])
    # the options matter: the default DRMSI differs
    default = arm.eval(rows)
    assert not np.allclose(default["drmsi"][1:], got["drmsi"][1:])


def test_eval_equals_the_cli_on_a_urdf_arm_with_limits(cli, tmp_path):
    arm = drmap.Arm.preset("panda")
    rng = np.random.default_rng(3)
    rows = rng.uniform(-170, 170, size=(25, 7))
    rows[0] = [0, -45, 0, -135, 0, 90, 45]  # the "ready" pose, within the limits
    want = cli_eval(cli, tmp_path, ["--preset", "panda"], arm.joint_names, rows)
    got = arm.eval(rows)
    assert list(got) == list(want) and list(got)[-1] == "within_limits"
    for name in want:
        if name == "within_limits":
            assert got[name].dtype == bool
            assert np.array_equal(got[name], want[name] == 1.0)
        else:
            assert_bitwise(got[name], want[name])
    # random angles leave some rows outside the limits, and the ready pose inside
    assert got["within_limits"][0] and not got["within_limits"].all()


def test_eval_keeps_the_leading_shape_and_takes_any_numbers():
    arm = drmap.Arm.preset("paper")
    rows = paper_rows()[:6]
    flat = arm.eval(rows)
    grid = arm.eval(rows.reshape(2, 3, 4))
    one = arm.eval(list(rows[1]))  # a list, one configuration
    ints = arm.eval(np.array([[0, 90, -45, 30]]))
    for name in flat:
        assert grid[name].shape == (2, 3)
        assert_bitwise(grid[name].ravel(), flat[name])
        assert one[name].shape == ()
        assert_bitwise(one[name], flat[name][1])
    assert_bitwise(ints["drmm_2"], arm.eval([[0.0, 90.0, -45.0, 30.0]])["drmm_2"])
    empty = arm.eval(np.zeros((0, 4)))
    assert empty["drmm_2"].shape == (0,)


def test_eval_reports_progress_to_a_callback():
    arm = drmap.Arm.preset("paper")
    rows = np.random.default_rng(1).uniform(-180, 180, size=(9000, 4))
    seen = []
    arm.eval(rows, progress=lambda done, total: seen.append((done, total)))
    assert seen and seen[-1] == (9000, 9000)
    assert all(t == 9000 for _, t in seen)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
