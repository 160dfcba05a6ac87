"""The index menu (docs/indices.md#minsv-and-invcond) against outside computations: Robotics
Toolbox for Python's `manipulability(method="yoshikawa" | "minsingular" | "invcondition")` on its
own Panda, and numpy's SVD of the reference's own matrices where no toolbox has the index
(`drmm_minsv`, …). Also the menu's names on the command line and in maps.

Robotics Toolbox (`roboticstoolbox-python`) is the oracle: CI installs it; without DRMAP_BIN
(a developer's run) the tests that need it are skipped where it is missing."""

import os

import numpy as np
import pytest

import drmap

if os.environ.get("DRMAP_BIN"):
    import roboticstoolbox as rtb  # CI installs it: no skip there
else:
    rtb = pytest.importorskip("roboticstoolbox")

METHODS = {"manip": "yoshikawa", "manip_minsv": "minsingular", "manip_invcond": "invcondition"}


def panda_configurations(count, seed):
    """Configurations within the Panda's limits (degrees), away from them by 5 %."""
    arm = drmap.Arm.preset("panda")
    lo = np.array([l[0] for l in arm.limits])
    hi = np.array([l[1] for l in arm.limits])
    margin = 0.05 * (hi - lo)
    return np.random.default_rng(seed).uniform(lo + margin, hi - margin, size=(count, arm.n))


@pytest.mark.parametrize(
    "task, axes, hand_axes",
    [("position", "trans", "all"), ("pose", "all", "all"), ("pose", "trans", "trans"),
     ("pose", "rot", "rot")],
)
def test_the_hands_menu_is_robotics_toolboxs_manipulability_on_its_panda(task, axes, hand_axes):
    # Robotics Toolbox's Panda (its franka_description xacro) ends at panda_link8, the flange,
    # and its manipulability() takes by default the gripper's tool point 0.1034 m beyond it;
    # drmap's panda ends at panda_hand, fixed to the flange with a turn about z and no offset.
    # So the Jacobian given to Robotics Toolbox is its own jacob0 at panda_link8: the same
    # point, the same world-frame Jacobian. (manipulability(end="panda_link8") gives 0 in
    # Robotics Toolbox 1.5.)
    robot = rtb.models.Panda()
    arm = drmap.Arm.preset("panda", task=task)
    q = panda_configurations(25, seed=5)
    ours = arm.eval(q, hand_axes=hand_axes)
    n = arm.n
    for name, method in METHODS.items():
        theirs = np.array(
            [robot.manipulability(J=robot.jacob0(np.radians(qi), end="panda_link8"),
                                  method=method, axes=axes) for qi in q]
        )
        got = ours[f"{name}_{n}"]
        np.testing.assert_allclose(
            got, theirs, rtol=1e-9, err_msg=f"{name} ({task}, {hand_axes})"
        )
    # the menu's numbers are no copies of each other
    assert not np.allclose(ours[f"manip_minsv_{n}"], ours[f"manip_invcond_{n}"])


def test_every_link_menu_is_numpys_svd_of_the_references_matrices():
    # the Pinocchio-checked Jacobians and M of Arm.kinematics / Arm.dynamics, numpy's SVD of
    # Jⱼ, Jⱼ M⁻¹ and the paper's Λⱼ = Jⱼ M⁻¹ (I − (Jₙ M⁻¹)⁺ Jₙ M⁻¹), σ_r and σ_r / σ₁ over the
    # generic rank each product takes
    arm = drmap.Arm.preset("panda")
    n = arm.n
    rows = panda_configurations(12, seed=11)
    values = arm.eval(rows)
    compared = 0
    for k, q in enumerate(rows):
        kin = arm.kinematics(q)
        m_inv = np.linalg.inv(arm.dynamics(q)["M"])
        hand = kin["task_jacobian"] @ m_inv
        projector = np.eye(n) - np.linalg.pinv(hand) @ hand
        for j in range(1, n + 1):
            jac = kin["link_jacobians"][j - 1] if j < n else kin["task_jacobian"]
            families = {"manip": jac, "dynmanip": jac @ m_inv}
            if j < n:
                families["drmm"] = jac @ m_inv @ projector
            for family, matrix in families.items():
                product = f"{family}_{j}"
                if product not in values:
                    continue
                s = np.linalg.svd(matrix, compute_uv=False)
                # the generic rank: how many singular values the product multiplies
                r = next((r for r in range(1, len(s) + 1)
                          if np.isclose(np.prod(s[:r]), values[product][k], rtol=1e-6)), None)
                assert r is not None, f"{product} at row {k} is no product of σ₁…σ_r"

                for name, want in [("minsv", s[r - 1]), ("invcond", s[r - 1] / s[0])]:
                    got = values[f"{family}_{name}_{j}"][k]
                    err = abs(got - want) / abs(want)
                    compared += 1
                    assert err <= 1e-9, f"{family}_{name}_{j} at row {k}: {got} vs {want}"
    # 12 rows × (7 manip + 7 dynmanip + the links with a DRMM) × 2
    assert compared > 12 * 14 * 2


def test_the_fast_paths_give_the_hands_menu_of_a_pose_tasks_parts(tmp_path):
    # --axes trans|rot: the CPU twin's hand under a pose task, against the reference's
    arm = drmap.Arm.preset("panda", task="pose")
    n = arm.n
    index = ["manip", "manip_minsv", "manip_invcond", "dynmanip", "dynmanip_minsv",
             "dynmanip_invcond"]
    axes = {"q2": (-60, 60, 9), "q4": (-150, -30, 7)}
    for hand_axes in ["trans", "rot"]:
        want = arm.map(axes, index=index, links=[n], backend="reference", hand_axes=hand_axes)
        got = arm.map(axes, index=index, links=[n], backend="cpu", precision="f64",
                      hand_axes=hand_axes)
        for name in want:
            np.testing.assert_allclose(got[name], want[name], rtol=1e-9, err_msg=name)
        whole = arm.map(axes, index=["manip"], links=[n], backend="reference")
        assert not np.allclose(whole[f"manip_{n}"], want[f"manip_{n}"])
    # six rows have no closed form of their smallest singular value: refused, not guessed
    with pytest.raises(ValueError, match="six rows"):
        arm.map(axes, index=["manip_minsv"], links=[n], backend="cpu")
    # a position task has no parts to take
    with pytest.raises(ValueError, match="pose task"):
        drmap.Arm.preset("panda").map(axes, index=["manip"], hand_axes="rot")
