"""The paper's peaks on its 1° grid: DRMM₂ at (q2, q4) = (118°, 141°), RMM₂ at (90°, 90°)
(T. Feng, Y. Kobayashi, M. Minami, A. Yanou, "Dynamic Reconfiguration Manipulability Analysis
of Redundant Robot"; the same check as tests/paper.rs)."""

import numpy as np
import pytest

import drmap

GRID = {"q2": (1, 179, 179), "q4": (1, 179, 179)}
SET = {"q1": "-q2/2", "q3": "-(q2+q4)/2"}


def peak(m, name):
    a = m[name]
    i, j = np.unravel_index(np.nanargmax(a), a.shape)
    return (float(m.axes["q2"][i]), float(m.axes["q4"][j]))


@pytest.mark.parametrize("backend", ["auto", "reference"])
def test_the_papers_peaks(backend):
    arm = drmap.Arm.preset("paper")
    m = arm.map(GRID, set=SET, index=["drmm", "rmm"], links=[2], backend=backend, precision="f32")
    assert m.shape == (179, 179)
    assert peak(m, "drmm_2") == (118.0, 141.0)
    assert peak(m, "rmm_2") == (90.0, 90.0)
    # map.json's peaks say the same
    peaks = {e["name"]: e["peak"]["at"] for e in m.meta["maps"]}
    assert peaks == {"drmm_2": [118.0, 141.0], "rmm_2": [90.0, 90.0]}
    # the peak's value is the f64 reference's at that configuration
    exact = arm.eval([-59.0, 118.0, -129.5, 141.0])["drmm_2"]
    tol = 1e-5 if m["drmm_2"].dtype == np.float32 else 1e-12
    assert np.nanmax(m["drmm_2"]) == pytest.approx(float(exact), rel=tol)


def test_the_named_slice_is_the_papers_and_the_rod_arm_moves_only_the_drmm_peak():
    paper = drmap.Arm.preset("paper").map(GRID, slice="paper", index="drmm,rmm", links=2)
    assert peak(paper, "drmm_2") == (118.0, 141.0) and peak(paper, "rmm_2") == (90.0, 90.0)
    rod = drmap.Arm.preset("paper-rod").map(GRID, slice="paper", index="drmm,rmm", links=2)
    # the RMM is kinematic: the inertia model does not move it, but it moves the DRMM's peak
    assert peak(rod, "rmm_2") == (90.0, 90.0)
    assert peak(rod, "drmm_2") != (118.0, 141.0)
