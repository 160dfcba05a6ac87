"""URDF arms: the keyword arguments cut the chain as the command line's flags do, a planar arm
written as URDF has the planar arm's indices (turned out of its plane too), and the hand's
manipulability is that of a Jacobian taken by finite differences of the arm's own points."""

import numpy as np
import pytest

from conftest import REPO
from test_eval import assert_bitwise, cli_eval

import drmap

MY_ARM = REPO / "examples" / "my_arm.urdf"


def test_from_urdf_with_tip_task_and_lock_equals_the_cli(cli, tmp_path):
    arm = drmap.Arm.from_urdf(MY_ARM, tip="tool0", task="pose", lock={"finger_joint": 0.02})
    assert arm.n == 7 and arm.joint_names[0] != "q1" and not arm.planar
    rows = np.random.default_rng(5).uniform(-90, 90, size=(10, 7))
    want = cli_eval(
        cli, tmp_path,
        ["--urdf", MY_ARM, "--tip", "tool0", "--task", "pose", "--lock", "finger_joint=0.02"],
        arm.joint_names, rows,
    )
    got = arm.eval(rows)
    assert list(got) == list(want)
    for name in want:
        assert_bitwise(got[name].astype(np.float64), want[name])
    # the finger's position moves mass, not the chain: manip stays, dynmanip changes
    closed = drmap.Arm.from_urdf(MY_ARM, tip="tool0", task="pose", lock={"finger_joint": 0.0})
    other = closed.eval(rows)
    assert_bitwise(other["manip_7"], got["manip_7"])
    assert not np.allclose(other["dynmanip_7"], got["dynmanip_7"], rtol=1e-9, atol=0)


def test_the_panda_preset_is_its_shipped_urdf():
    preset = drmap.Arm.preset("panda")
    shipped = drmap.Arm.from_urdf(REPO / "assets" / "robots" / "panda.urdf", tip="panda_hand")
    assert preset.joint_names == shipped.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert preset.limits == shipped.limits and all(l is not None for l in preset.limits)
    rows = np.random.default_rng(11).uniform(-100, 100, size=(8, 7))
    a, b = preset.eval(rows), shipped.eval(rows)
    for name in a:
        assert_bitwise(a[name].astype(np.float64), b[name].astype(np.float64))


def test_the_hand_manipulability_is_that_of_a_finite_difference_jacobian():
    arm = drmap.Arm.preset("panda")
    q = np.array([10.0, -30.0, 20.0, -120.0, 15.0, 100.0, 40.0])
    h = 1e-4  # rad
    hand = lambda q: arm.simulate(q, duration=0.0, dt=1.0)["points"][0, -1]
    jac = np.empty((3, 7))
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = np.degrees(h)
        jac[:, i] = (hand(q + dq) - hand(q - dq)) / (2 * h)
    expected = np.sqrt(np.linalg.det(jac @ jac.T))
    assert arm.eval(q)["manip_7"] == pytest.approx(expected, rel=1e-6)


def planar_urdf(links, turn=0.0):
    """The planar arm `links` (map.json's fields) as URDF: joints about x, links along z; the
    whole arm turned by `turn` rad about the vertical at its base."""
    parts = ['<?xml version="1.0"?>', '<robot name="urdf-paper">', '<link name="base"/>']
    parent, offset = "base", 0.0
    for i, l in enumerate(links, 1):
        I = l["inertia"]
        parts += [
            f'<link name="l{i}"><inertial><origin xyz="0 0 {l["com"]!r}"/><mass value="{l["mass"]!r}"/>'
            f'<inertia ixx="{I!r}" iyy="{I!r}" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>',
            f'<joint name="j{i}" type="continuous"><parent link="{parent}"/><child link="l{i}"/>'
            f'<origin xyz="0 0 {offset!r}" rpy="0 0 {turn if i == 1 else 0.0!r}"/><axis xyz="1 0 0"/></joint>',
        ]
        parent, offset = f"l{i}", l["length"]
    parts += [
        '<link name="hand"/>',
        f'<joint name="tip" type="fixed"><parent link="{parent}"/><child link="hand"/>'
        f'<origin xyz="0 0 {offset!r}"/></joint>',
        "</robot>",
    ]
    return "\n".join(parts)


@pytest.mark.parametrize("turn", [0.0, 0.7])
def test_a_planar_arm_written_as_urdf_has_the_planar_arms_indices(tmp_path, turn):
    toml_arm = drmap.Arm.preset("paper")
    links = toml_arm.map({"q2": (1, 179, 2)}, set={"q1": 0}, progress=False).meta["robot"]["links"]
    path = tmp_path / "paper.urdf"
    path.write_text(planar_urdf(links, turn))
    urdf_arm = drmap.Arm.from_urdf(path)
    # unturned, drmap recognises the planar arm (and its fast paths compute it)
    assert urdf_arm.planar == (turn == 0.0)
    rows = np.random.default_rng(2).uniform(-170, 170, size=(30, 4))
    want, got = toml_arm.eval(rows), urdf_arm.eval(rows)
    for name in ["drmm_1", "drmm_2", "drmm_3", "rmm_2", "drmsi", "manip_2", "manip_4", "dynmanip_4", "reach_2"]:
        np.testing.assert_allclose(got[name], want[name], rtol=1e-9, atol=1e-12, err_msg=name)
    # a map of the URDF arm is the map of the planar arm
    grid = {"q2": (1, 179, 19), "q4": (1, 179, 17)}
    set_ = {"q1": "-q2/2", "q3": "-(q2+q4)/2"}
    a = toml_arm.map(grid, set=set_, index="drmm", links=2, backend="reference", progress=False)
    b = urdf_arm.map(grid, set=set_, index="drmm", links=2, backend="reference", progress=False)
    np.testing.assert_allclose(b["drmm_2"], a["drmm_2"], rtol=1e-9)
    if turn == 0.0:
        # recognised as planar, it maps on the CPU fast path exactly as the TOML arm does
        a = toml_arm.map(grid, set=set_, index="drmm,rmm", backend="cpu", progress=False)
        b = urdf_arm.map(grid, set=set_, index="drmm,rmm", backend="cpu", progress=False)
        assert b.meta["backend"] == "cpu"
        for name in a:
            assert np.array_equal(b[name], a[name], equal_nan=True), name
