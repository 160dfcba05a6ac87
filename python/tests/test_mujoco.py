"""MJCF arms against MuJoCo itself: for the shipped Menagerie Panda and for generated files
(default classes, childclass, includes, frames, every orientation form, geoms with density or
mass, slide joints, joint offsets and references, armature), drmap's M, link points, point
Jacobians and bias forces agree with MuJoCo's mj_fullM, xanchor, mj_jac and qfrc_bias to 1e-10
relative, and the indices recomputed with numpy from MuJoCo's M and J agree with `eval` to 1e-9.
An MJCF and a URDF of the same arm give the same indices to 1e-12; a xacro file expanded by the
xacro program equals the same file given as .xacro."""

import os
import shutil
import subprocess

import numpy as np
import pytest

from conftest import REPO, cli_error
from test_eval import cli_eval

import drmap

# CI installs mujoco and xacro (.ci/run); elsewhere their tests are skipped.
if os.environ.get("CI"):
    import mujoco
else:
    mujoco = pytest.importorskip("mujoco")

PANDA = REPO / "assets" / "robots" / "menagerie" / "panda" / "panda.xml"

# Every reading rule at once: nested classes and childclass, a class on the element, frames,
# the five orientation forms (and both angle units), primitive geoms by density and by mass
# (fromto included), a slide joint, joint anchors and references, armature, a site as the hand,
# a locked finger off the chain and a second body with an <inertial> in a rotated frame.
GENERATED = """<mujoco model="generated">
  <compiler angle="{angle}" eulerseq="{seq}"/>
  <default>
    <joint damping="0.3" armature="0.02"/>
    <geom density="900"/>
    <default class="arm">
      <joint axis="0 1 0" range="{r1} {r2}"/>
      <geom type="capsule" size="0.035"/>
      <default class="wrist">
        <joint armature="0.004" damping="0.1" axis="1 0 0"/>
        <geom type="box" size="0.03 0.04 0.05" mass="0.7"/>
      </default>
    </default>
    <default class="slider"><joint type="slide" axis="0 0 1" range="-0.2 0.3" armature="0.5"/></default>
  </default>
  <worldbody>
    <body name="base" pos="0.1 -0.2 0.05" euler="{e1} {e2} {e3}" childclass="arm">
      <geom type="cylinder" size="0.06 0.04"/>
      <body name="l1" pos="0 0 0.1" axisangle="0 0 1 {a1}">
        <joint name="j1" axis="0 0 1" pos="0 0 0.02"/>
        <geom fromto="0 0 0 0.02 0 0.3"/>
        <geom type="sphere" size="0.05" pos="0 0 0.3" density="2000"/>
        <frame pos="0.01 0 0.3" quat="0.9 0.1 -0.3 0.2">
          <body name="l2" xyaxes="0 1 0 -1 0.2 0">
            <joint name="j2" pos="0 0.01 0" ref="{ref2}"/>
            <geom type="ellipsoid" size="0.04 0.05 0.12" pos="0 0 0.12" euler="{e3} 0 {e1}"/>
            <geom fromto="0 0 0 0 0 0.25" class="arm"/>
            <body name="l3" pos="0 0 0.25" zaxis="0.2 -0.3 1">
              <joint name="slide" class="slider" ref="0.05"/>
              <inertial pos="0.01 0.02 0.1" quat="0.7 0.2 0.1 0.4" mass="1.3" diaginertia="0.02 0.018 0.005"/>
              <body name="l4" pos="0 0 0.22" euler="0 {e2} 0">
                <joint name="j4" pos="0 0 -0.01" range="-100 100"/>
                <inertial pos="0 -0.01 0.08" mass="0.9" fullinertia="0.006 0.005 0.002 0.0004 -0.0003 0.0002"/>
                <body name="l5" pos="0 0 0.16" childclass="wrist">
                  <joint name="j5"/>
                  <geom pos="0 0 0.04"/>
                  <site name="tool" pos="0.01 0 0.09" zaxis="0 1 1"/>
                  <body name="finger" pos="0 0.02 0.1">
                    <joint name="grip" type="slide" axis="0 1 0" range="0 0.04"/>
                    <geom type="box" size="0.005 0.01 0.02" density="3000"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </frame>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def generated(tmp_path, angle="degree", seq="xyz"):
    """The generated arm, angles in degrees or radians (the same arm either way)."""
    deg = angle == "degree"
    a = (lambda x: x) if deg else np.radians
    text = GENERATED.format(
        angle=angle, seq=seq,
        r1=a(-160.0), r2=a(170.0), e1=a(20.0), e2=a(-35.0), e3=a(50.0), a1=a(30.0), ref2=a(15.0),
    )
    if not deg:
        text = text.replace('range="-100 100"', f'range="{np.radians(-100.0)} {np.radians(100.0)}"')
    path = tmp_path / f"generated-{angle}-{seq}.xml"
    path.write_text(text)
    return path


# The same arm again, split over an include (relative to the main file) and with a class whose
# joint sets its own default damping.
INCLUDED = """<mujoco model="with-include">
  <compiler angle="radian"/>
  <include file="parts/defaults.xml"/>
  <worldbody>
    <body name="b0">
      <geom type="sphere" size="0.05"/>
      <include file="parts/arm.xml"/>
    </body>
  </worldbody>
</mujoco>
"""
INCLUDED_DEFAULTS = """<mujoco><default><joint axis="1 0 0" damping="2"/>
  <default class="heavy"><geom type="cylinder" size="0.04 0.1" density="7800"/></default>
</default></mujoco>"""
INCLUDED_ARM = """<mujoco>
  <body name="a1" pos="0 0 0.1" quat="0 0 0 1">
    <joint name="i1" axis="0 0 1"/>
    <geom class="heavy" pos="0 0 0.1"/>
    <body name="a2" pos="0 0 0.2" axisangle="1 0 0 0.5">
      <joint name="i2"/>
      <geom class="heavy" pos="0 0 0.1" euler="0.1 0.2 0.3"/>
      <body name="a3" pos="0 0 0.2">
        <joint name="i3" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0.1 0.2" size="0.03"/>
        <body name="a4" pos="0 0.1 0.2"><joint name="i4"/><geom type="box" size="0.02 0.02 0.05" mass="0.4"/></body>
      </body>
    </body>
  </body>
</mujoco>"""


def included(tmp_path):
    (tmp_path / "parts").mkdir(exist_ok=True)
    (tmp_path / "parts" / "defaults.xml").write_text(INCLUDED_DEFAULTS)
    (tmp_path / "parts" / "arm.xml").write_text(INCLUDED_ARM)
    path = tmp_path / "with-include.xml"
    path.write_text(INCLUDED)
    return path


def full_mass(model, data):
    """mj_fullM: M as a dense matrix (MuJoCo 3.3 and later take the data; before, its qM)."""
    full = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, full)
    except TypeError:
        mujoco.mj_fullM(model, full, data.qM)
    return full


def mujoco_state(model, data, arm, q, qd, hand):
    """MuJoCo at drmap's (q, qd) (degrees or metres, per second; every other joint at 0): M, the
    link points, their Jacobians and the bias forces of the chain's degrees of freedom."""
    data.qpos[:] = 0.0
    data.qvel[:] = 0.0
    joints = [model.joint(name) for name in arm.joint_names]
    for j, unit, x, v in zip(joints, arm.units, q, qd):
        scale = np.pi / 180 if unit == "deg" else 1.0
        data.qpos[j.qposadr[0]] = x * scale
        data.qvel[j.dofadr[0]] = v * scale
    mujoco.mj_forward(model, data)
    dofs = [j.dofadr[0] for j in joints]
    full = full_mass(model, data)
    n = len(joints)
    points, jacobians = [], []
    for k in range(n):
        if k + 1 < n:
            nxt = joints[k + 1]
            point = data.xanchor[nxt.id].copy()
            if model.jnt_type[nxt.id] == mujoco.mjtJoint.mjJNT_SLIDE:
                # MuJoCo anchors a slide where its body is written (q = ref); drmap's point is
                # where the joint's frame sits at q = 0
                point -= model.qpos0[nxt.qposadr[0]] * data.xaxis[nxt.id]
            body = model.body_parentid[model.jnt_bodyid[nxt.id]]
        else:
            kind, name = hand
            if kind == "site":
                point = data.site(name).xpos.copy()
                body = model.site(name).bodyid[0]
            else:
                point = data.body(name).xpos.copy()
                body = model.body(name).id
        jacp = np.zeros((3, model.nv))
        mujoco.mj_jac(model, data, jacp, None, point, body)
        points.append(point)
        jacobians.append(jacp[:, dofs])
    return {
        "mass": full[np.ix_(dofs, dofs)],
        "points": np.array(points),
        "jacobians": np.array(jacobians),
        "bias": data.qfrc_bias[dofs].copy(),
        "damping": model.dof_damping[dofs] * np.array([data.qvel[d] for d in dofs]),
    }


def drmap_state(arm, q, qd=None):
    """drmap's side of ``mujoco_state``, from ``Arm.kinematics`` and ``Arm.dynamics`` (SI units):
    M, the link points (the skeleton past joint 1's origin), their Jacobians, and MuJoCo's
    bias h + g and damping D q̇."""
    kin = arm.kinematics(q)
    dyn = arm.dynamics(q, qd=np.zeros(arm.n) if qd is None else qd)
    return {
        "mass": dyn["M"],
        "points": kin["skeleton"][1:],
        "jacobians": kin["link_jacobians"],
        "bias": dyn["h"] + dyn["g"],
        "damping": dyn["damping"],
    }


def rel_err(got, want):
    return np.abs(got - want).max() / max(np.abs(want).max(), 1e-300)


def random_rows(arm, rng, count):
    """Configurations within the joint limits (continuous joints ±180°), and rates."""
    lo = np.array([l[0] if l else -180.0 for l in arm.limits])
    hi = np.array([l[1] if l else 180.0 for l in arm.limits])
    q = rng.uniform(lo, hi, size=(count, arm.n))
    qd = rng.uniform(-60, 60, size=(count, arm.n)) * np.array(
        [1.0 if u == "deg" else 0.01 for u in arm.units]
    )
    return q, qd


CASES = {
    "menagerie-panda": lambda tmp: (PANDA, {"tip": "hand"}, ("body", "hand")),
    "generated-degree": lambda tmp: (generated(tmp), {"tip": "tool"}, ("site", "tool")),
    "generated-radian-XYZ": lambda tmp: (
        generated(tmp, "radian", "XYZ"), {"tip": "l5"}, ("body", "l5")
    ),
    "generated-zyX-pose": lambda tmp: (
        generated(tmp, "degree", "zyX"), {"tip": "tool", "task": "pose"}, ("site", "tool")
    ),
    "included": lambda tmp: (included(tmp), {}, ("body", "a4")),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_rigid_body_quantities_are_mujocos(tmp_path, case):
    path, kwargs, hand = CASES[case](tmp_path)
    arm = drmap.Arm.from_mjcf(path, **kwargs)
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    q, qd = random_rows(arm, np.random.default_rng(7), 12)
    worst = {}
    for qi, qdi in zip(q, qd):
        ours = drmap_state(arm, qi, qdi)
        theirs = mujoco_state(model, data, arm, qi, qdi, hand)
        for name in ["mass", "points", "jacobians", "bias", "damping"]:
            worst[name] = max(worst.get(name, 0.0), rel_err(ours[name], theirs[name]))
    for name, err in worst.items():
        assert err <= 1e-10, f"{case}: {name} differs from MuJoCo's by {err:.2e} relative"


def numpy_indices(mass, jacobians, task, rank_tol=1e-4):
    """§3/§10's literal indices from M and the Jacobians (numpy's SVD and pseudo-inverse), the
    ranks counted at this configuration as the generic rank rule counts them."""
    n = mass.shape[0]
    minv = np.linalg.inv(mass)
    jn = task
    pinv = np.linalg.pinv(jn @ minv)
    project = np.eye(n) - pinv @ (jn @ minv)
    kin = np.eye(n) - np.linalg.pinv(jn) @ jn

    def product(a, rank):
        s = np.linalg.svd(a, compute_uv=False)
        return np.prod(s[:rank]) if rank > 0 else np.nan

    # a point on the first joint's axis has a Jacobian of rounding noise: rank 0
    floor = 1e-9 * np.linalg.norm(task) * max(np.linalg.norm(minv), 1.0)

    def rank(a, base):
        s = np.linalg.svd(a, compute_uv=False)
        top = max(np.linalg.svd(base, compute_uv=False).max(), floor)
        return int((s > rank_tol * top).sum())

    out = {}
    for j in range(1, n):
        jj = jacobians[j - 1]
        lam = jj @ minv @ project
        lamk = jj @ kin
        out[f"drmm_{j}"] = (lam, rank(lam, jj @ minv))
        out[f"rmm_{j}"] = (lamk, rank(lamk, jj))
    return out


def test_eval_is_numpys_indices_of_mujocos_m_and_j(tmp_path):
    """drmm, rmm, manip, dynmanip and reach of every link from MuJoCo's M and J by numpy."""
    for case in ["menagerie-panda", "generated-degree"]:
        path, kwargs, hand = CASES[case](tmp_path)
        arm = drmap.Arm.from_mjcf(path, **kwargs)
        model = mujoco.MjModel.from_xml_path(str(path))
        data = mujoco.MjData(model)
        q, _ = random_rows(arm, np.random.default_rng(3), 10)
        values = arm.eval(q)
        n = arm.n
        worst = 0.0
        for row, qi in enumerate(q):
            st = mujoco_state(model, data, arm, qi, np.zeros(n), hand)
            mass, jac = st["mass"], st["jacobians"]
            minv = np.linalg.inv(mass)
            hand_j = jac[-1]
            ind = numpy_indices(mass, jac, hand_j)
            for name, (a, r) in ind.items():
                if name not in values:
                    assert r == 0, f"{case}: {name} left out but of rank {r}"
                    continue
                s = np.linalg.svd(a, compute_uv=False)
                want = np.prod(s[:r])
                got = values[name][row]
                worst = max(worst, abs(got - want) / abs(want))
                if name.startswith("drmm"):
                    j = int(name.split("_")[1])
                    reach = np.sqrt(np.array([0, 0, 1.0]) @ a @ a.T @ np.array([0, 0, 1.0]))
                    worst = max(worst, abs(values[f"reach_{j}"][row] - reach) / reach)
            for j in range(1, n + 1):
                jj = jac[j - 1]
                for name, a in [(f"manip_{j}", jj), (f"dynmanip_{j}", jj @ minv)]:
                    if name not in values:
                        continue
                    s = np.linalg.svd(a, compute_uv=False)
                    r = min(3, j) if j < n else 3
                    r = min(r, int((s > 1e-4 * max(s.max(), 1e-9)).sum()))
                    want = np.prod(s[:r])
                    worst = max(worst, abs(values[name][row] - want) / abs(want))
        assert worst <= 1e-9, f"{case}: eval differs from numpy on MuJoCo's M and J by {worst:.2e}"


# One arm, as MJCF and as URDF: the same numbers in each format's words (URDF's rpy is MJCF's
# extrinsic XYZ euler).
SAME_MJCF = """<mujoco model="same">
  <compiler angle="radian" eulerseq="XYZ" autolimits="true"/>
  <worldbody>
    <body name="base">
      <body name="l1" pos="0 0 0.2">
        <joint name="j1" axis="0 0 1" range="-2.5 2.5" damping="0.4"/>
        <inertial pos="0 0.01 0.12" mass="3.1" fullinertia="0.031 0.029 0.008 0.001 -0.002 0.0015"/>
        <body name="l2" pos="0 0 0.25" euler="-1.5707963267948966 0 0.3">
          <joint name="j2" axis="0 0 1" range="-1.8 1.8" damping="0.4"/>
          <inertial pos="0.02 -0.1 0" mass="2.2" fullinertia="0.02 0.008 0.019 -0.001 0.0005 0.002"/>
          <body name="l3" pos="0 -0.3 0" euler="1.5707963267948966 0.1 0">
            <joint name="j3" axis="0 0 1" damping="0.2"/>
            <inertial pos="0.01 0.03 -0.06" mass="1.7" fullinertia="0.012 0.011 0.004 -0.0009 -0.0011 -0.0013"/>
            <body name="l4" pos="0.08 0 0" euler="1.5707963267948966 0 0">
              <joint name="j4" axis="0 0 1" range="-3 -0.1" damping="0.2"/>
              <inertial pos="-0.05 0.1 0.02" mass="1.4" fullinertia="0.009 0.007 0.01 0.0021 -0.0004 0.0025"/>
              <body name="l5" pos="-0.08 0.35 0" euler="-1.5707963267948966 0 0">
                <joint name="j5" axis="0 0 1" damping="0.1"/>
                <inertial pos="0 0.04 -0.04" mass="0.9" fullinertia="0.012 0.01 0.003 -0.0007 -0.0013 0.0001"/>
                <body name="hand" pos="0 0 0.12" euler="0 0 -0.7853981633974483">
                  <inertial pos="-0.01 0 0.03" mass="0.6" fullinertia="0.001 0.0025 0.0017 0 0 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def same_urdf():
    """SAME_MJCF's arm, written as URDF from the same numbers."""
    links = [
        ("l1", "0 0.01 0.12", "3.1", (0.031, 0.029, 0.008, 0.001, -0.002, 0.0015)),
        ("l2", "0.02 -0.1 0", "2.2", (0.02, 0.008, 0.019, -0.001, 0.0005, 0.002)),
        ("l3", "0.01 0.03 -0.06", "1.7", (0.012, 0.011, 0.004, -0.0009, -0.0011, -0.0013)),
        ("l4", "-0.05 0.1 0.02", "1.4", (0.009, 0.007, 0.01, 0.0021, -0.0004, 0.0025)),
        ("l5", "0 0.04 -0.04", "0.9", (0.012, 0.01, 0.003, -0.0007, -0.0013, 0.0001)),
        ("hand", "-0.01 0 0.03", "0.6", (0.001, 0.0025, 0.0017, 0, 0, 0)),
    ]
    joints = [
        ("j1", "revolute", "base", "l1", "0 0 0.2", "0 0 0", (-2.5, 2.5), 0.4),
        ("j2", "revolute", "l1", "l2", "0 0 0.25", "-1.5707963267948966 0 0.3", (-1.8, 1.8), 0.4),
        ("j3", "continuous", "l2", "l3", "0 -0.3 0", "1.5707963267948966 0.1 0", None, 0.2),
        ("j4", "revolute", "l3", "l4", "0.08 0 0", "1.5707963267948966 0 0", (-3, -0.1), 0.2),
        ("j5", "continuous", "l4", "l5", "-0.08 0.35 0", "-1.5707963267948966 0 0", None, 0.1),
        ("flange", "fixed", "l5", "hand", "0 0 0.12", "0 0 -0.7853981633974483", None, 0.0),
    ]
    out = ['<?xml version="1.0"?>', '<robot name="same">', '<link name="base"/>']
    for name, com, mass, (xx, yy, zz, xy, xz, yz) in links:
        out.append(
            f'<link name="{name}"><inertial><origin xyz="{com}"/><mass value="{mass}"/>'
            f'<inertia ixx="{xx}" iyy="{yy}" izz="{zz}" ixy="{xy}" ixz="{xz}" iyz="{yz}"/>'
            "</inertial></link>"
        )
    for name, kind, parent, child, xyz, rpy, limit, damping in joints:
        lim = f'<limit lower="{limit[0]}" upper="{limit[1]}"/>' if limit else ""
        out.append(
            f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="0 0 1"/>{lim}'
            f'<dynamics damping="{damping}"/></joint>'
        )
    out.append("</robot>")
    return "\n".join(out)


@pytest.mark.parametrize("task", ["position", "pose"])
def test_an_mjcf_and_a_urdf_of_the_same_arm_have_the_same_indices(tmp_path, task):
    (tmp_path / "same.xml").write_text(SAME_MJCF)
    (tmp_path / "same.urdf").write_text(same_urdf())
    a = drmap.Arm.from_mjcf(tmp_path / "same.xml", tip="hand", task=task)
    b = drmap.Arm.from_urdf(tmp_path / "same.urdf", tip="hand", task=task)
    assert a.joint_names == b.joint_names and a.limits == b.limits
    rows = np.random.default_rng(4).uniform(-170, 170, size=(40, 5))
    got, want = a.eval(rows), b.eval(rows)
    assert list(got) == list(want)
    for name in want:
        # 1e-12 of each value, or of the column's largest near singular configurations (where
        # a value 1e-5 of the largest carries the rounding of the whole column, ~3e-15)
        w = want[name].astype(float)
        np.testing.assert_allclose(
            got[name].astype(float), w, rtol=1e-12, atol=1e-12 * np.nanmax(np.abs(w)), err_msg=name
        )
    # and MuJoCo agrees that the MJCF is the URDF: the same M
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "same.xml"))
    data = mujoco.MjData(model)
    st = mujoco_state(model, data, a, rows[0], np.zeros(5), ("body", "hand"))
    assert rel_err(drmap_state(b, rows[0])["mass"], st["mass"]) <= 1e-10


def test_the_panda_mjcf_preset_is_its_shipped_file_and_the_urdf_panda_but_for_armature():
    preset = drmap.Arm.preset("panda-mjcf")
    shipped = drmap.Arm.from_mjcf(PANDA, tip="hand")
    urdf = drmap.Arm.preset("panda")
    assert preset.joint_names == [f"joint{i}" for i in range(1, 8)]
    assert preset.limits == shipped.limits == urdf.limits
    rows = np.random.default_rng(9).uniform(-100, 100, size=(8, 7))
    a, b = preset.eval(rows), shipped.eval(rows)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    # The two Pandas share kinematics and inertias: their Jacobians agree to the hand quaternion's
    # 7 digits, and M differs by Menagerie's armature of 0.1 kg·m² on the diagonal.
    for q in rows:
        m, u = drmap_state(preset, q), drmap_state(urdf, q)
        assert rel_err(m["jacobians"], u["jacobians"]) <= 1e-12
        assert rel_err(m["mass"] - 0.1 * np.eye(7), u["mass"]) <= 1e-6
        np.testing.assert_allclose(m["bias"], u["bias"], rtol=0, atol=1e-6 * np.abs(u["bias"]).max())
    assert np.allclose(a["manip_7"], urdf.eval(rows)["manip_7"], rtol=1e-12)


def test_the_cli_reads_mjcf_as_the_module_does(cli, tmp_path):
    path = generated(tmp_path)
    arm = drmap.Arm.from_mjcf(path, tip="tool", lock={"grip": 0.03})
    rows, _ = random_rows(arm, np.random.default_rng(1), 6)
    want = cli_eval(
        cli, tmp_path, ["--mjcf", path, "--tip", "tool", "--lock", "grip=0.03"], arm.joint_names, rows
    )
    got = arm.eval(rows)
    assert list(got) == list(want)
    for name in want:
        np.testing.assert_array_equal(got[name].astype(float), want[name].astype(float), err_msg=name)


def test_a_map_of_an_arm_with_armature_agrees_on_every_backend(tmp_path):
    """The spatial closed form adds armature to M as the reference does (CPU twin here; the
    GPU shader in the Rust tests)."""
    arm = drmap.Arm.preset("panda-mjcf")
    grid = {"joint2": (-80, 80, 9), "joint4": (-170, -10, 7)}
    ref = arm.map(grid, set={"joint6": 90}, index="drmm,dynmanip", backend="reference", progress=False)
    cpu = arm.map(grid, set={"joint6": 90}, index="drmm,dynmanip", backend="cpu", precision="f64", progress=False)
    assert cpu.meta["backend"] == "cpu"
    for name in ref:
        np.testing.assert_allclose(cpu[name], ref[name], rtol=1e-9, atol=1e-9 * np.nanmax(ref[name]))


# A xacro file with a macro and arguments.
XACRO = """<?xml version="1.0"?>
<robot name="macro_arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="length" default="0.3"/>
  <xacro:arg name="mass" default="1.0"/>
  <xacro:property name="L" value="$(arg length)"/>
  <xacro:property name="m" value="$(arg mass)"/>
  <xacro:macro name="segment" params="i parent axis">
    <link name="l${i}">
      <inertial><origin xyz="0 0 ${L/2}"/><mass value="${m}"/>
        <inertia ixx="${m*L*L/12}" iyy="${m*L*L/12}" izz="${m*0.001}" ixy="0" ixz="0" iyz="0"/></inertial>
    </link>
    <joint name="j${i}" type="revolute">
      <parent link="${parent}"/><child link="l${i}"/>
      <origin xyz="0 0 ${L if i > 1 else 0.1}"/><axis xyz="${axis}"/>
      <limit lower="-2.9" upper="2.9" effort="10" velocity="1"/>
    </joint>
  </xacro:macro>
  <link name="base"/>
  <xacro:segment i="1" parent="base" axis="0 0 1"/>
  <xacro:segment i="2" parent="l1" axis="0 1 0"/>
  <xacro:segment i="3" parent="l2" axis="0 1 0"/>
  <xacro:segment i="4" parent="l3" axis="1 0 0"/>
  <link name="tool"/>
  <joint name="flange" type="fixed"><parent link="l4"/><child link="tool"/><origin xyz="0 0 ${L}"/></joint>
</robot>
"""

needs_xacro = pytest.mark.skipif(
    shutil.which("xacro") is None and not os.environ.get("CI"), reason="no xacro program"
)


@needs_xacro
def test_a_xacro_file_equals_its_expansion(cli, tmp_path):
    source = tmp_path / "arm.urdf.xacro"
    source.write_text(XACRO)
    args = {"length": "0.35", "mass": "1.7"}
    expanded = subprocess.run(
        ["xacro", str(source), *[f"{k}:={v}" for k, v in args.items()]],
        capture_output=True, text=True, check=True,
    ).stdout
    (tmp_path / "arm.urdf").write_text(expanded)
    plain = drmap.Arm.from_urdf(tmp_path / "arm.urdf")
    direct = drmap.Arm.from_urdf(source, xacro_args=args)
    assert plain.joint_names == direct.joint_names == ["j1", "j2", "j3", "j4"]
    rows = np.random.default_rng(8).uniform(-150, 150, size=(10, 4))
    a, b = plain.eval(rows), direct.eval(rows)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    # the arguments matter: the defaults give another arm
    default = drmap.Arm.from_urdf(source).eval(rows)
    assert not np.allclose(default["dynmanip_4"], a["dynmanip_4"])
    # and through the command line, with --xacro-arg
    cli_args = ["--urdf", source] + [x for k, v in args.items() for x in ["--xacro-arg", f"{k}:={v}"]]
    want = cli_eval(cli, tmp_path, cli_args, plain.joint_names, rows)
    for name in want:
        np.testing.assert_array_equal(want[name].astype(float), a[name].astype(float), err_msg=name)


@needs_xacro
def test_xacros_errors_are_passed_on_with_the_file_named(cli, tmp_path):
    bad = tmp_path / "bad.xacro"
    bad.write_text(XACRO.replace("${m*0.001}", "${undefined_thing}"))
    message = cli_error(cli, "eval", "--urdf", bad, "--configs", tmp_path / "none.csv")
    assert str(bad) in message and "xacro failed" in message and "undefined_thing" in message
    with pytest.raises(ValueError, match="xacro failed"):
        drmap.Arm.from_urdf(bad)


def test_without_the_xacro_program_the_error_says_how_to_get_it(tmp_path):
    source = tmp_path / "arm.xacro"
    source.write_text(XACRO)
    binary = os.environ.get("DRMAP_BIN", str(REPO / "target" / "release" / "drmap"))
    if not os.path.isfile(binary):
        pytest.skip("no drmap binary")
    done = subprocess.run(
        [binary, "eval", "--urdf", str(source), "--configs", str(tmp_path / "q.csv")],
        capture_output=True, text=True, env={"PATH": str(tmp_path)},
    )
    assert done.returncode == 1
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "pip install xacro" in lines[0] and str(source) in lines[0], lines
