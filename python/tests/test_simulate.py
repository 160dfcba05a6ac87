"""`Arm.simulate` returns, as arrays, the trajectory `drmap simulate` writes, bit for bit."""

import csv
import io

import numpy as np

from test_eval import assert_bitwise

import drmap


def cli_simulate(cli, *args):
    out = cli("simulate", *args, "--out", "-").stdout
    rows = list(csv.reader(io.StringIO(out)))
    return rows[0], np.array([[float(x) for x in r] for r in rows[1:]])


def check(cli, arm, cli_args, q0, **kwargs):
    header, table = cli_simulate(cli, *cli_args)
    got = arm.simulate(q0, **kwargs)
    n = arm.n
    s = table.shape[0]
    assert got["t"].shape == (s,) and got["q"].shape == (s, n) and got["points"].shape == (s, n, 3)
    assert_bitwise(got["t"], table[:, 0])
    assert_bitwise(got["q"], table[:, 1 : 1 + n])
    assert_bitwise(got["qd"], table[:, 1 + n : 1 + 2 * n])
    points = table[:, 1 + 2 * n :]
    if arm.planar:
        assert header[1 + 2 * n] == "tip_y_1"
        assert_bitwise(got["points"][:, :, 1:].reshape(s, -1), points)
        assert not got["points"][:, :, 0].any()
    else:
        assert header[1 + 2 * n] == "px_1"
        assert_bitwise(got["points"].reshape(s, -1), points)
    return got


def test_simulations_equal_the_clis(cli):
    paper = drmap.Arm.preset("paper")
    got = check(
        cli, paper,
        ["--preset", "paper", "--q0", "0,90,-45,30", "--policy", "drm-push", "--link", "2",
         "--dir", "0,1", "--duration", "0.2", "--dt", "0.01"],
        [0, 90, -45, 30], duration=0.2, dt=0.01, policy="drm-push", link=2, dir=(0, 1),
    )
    # the push holds the hand (paper §3.2) while the pushed point moves
    hand, pushed = got["points"][:, -1], got["points"][:, 1]
    drift, moved = np.abs(hand - hand[0]).max(), np.abs(pushed - pushed[0]).max()
    assert moved > 1e-3 and drift < 1e-2 * moved, (drift, moved)
    check(
        cli, drmap.Arm.preset("panda"),
        ["--preset", "panda", "--q0", "0,-45,0,-135,0,90,45", "--qd0", "10,0,0,0,0,0,0",
         "--policy", "hold", "--duration", "0.05", "--dt", "0.01"],
        [0, -45, 0, -135, 0, 90, 45], qd0=[10, 0, 0, 0, 0, 0, 0], duration=0.05, dt=0.01,
        policy="hold",
    )
    check(
        cli, paper,
        ["--preset", "paper", "--q0", "0,90,0,0", "--policy", "free", "--duration", "0.033", "--dt", "0.01"],
        [0, 90, 0, 0], duration=0.033, dt=0.01,
    )
