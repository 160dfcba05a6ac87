"""drmap against an outside oracle: Pinocchio (``pin`` on PyPI), a rigid-body library that
shares no code with drmap, on the shipped presets and on random chains this file writes as URDF.

What is compared, and through which of drmap's outputs (the binary, ``DRMAP_BIN``):

- **Link points** pⱼ: ``drmap simulate`` writes them (px_j, py_j, pz_j; tip_y_j, tip_z_j on a
  planar arm) at every sample, the first one being the initial configuration.
- **Inverse dynamics** τ = M(q) q̈ + h(q, q̇) + D q̇, with h = C(q, q̇) q̇ + g(q): ``simulate
  --policy track --kp 0 --kd 0`` writes the torque it applies at its first sample (tau_i), and
  with both gains 0 that torque is M(q₀) q̈_d + h(q₀, q̇₀) + D q̇₀ for the initial state given by
  --q0/--qd0 and the desired acceleration q̈_d of the trajectory at t = 0. The trajectory this
  file writes has three samples 1 s apart, q = 0, 0, A: drmap's finite-difference estimate of
  its acceleration at the first sample, (q₂ − 2q₁ + q₀)/h², is then exactly A. So
  g = τ(q, 0, 0), M's column k = (τ(q, 0, A eₖ) − g)/A, h = τ(q, q̇, 0) − D q̇, each from one run.
- **Forward dynamics with damping**: one RK4 step of ``simulate --policy free`` (τ = 0),
  ``hold`` (τ = g) and ``drm-push`` (the paper's Eq. 10 torque) is repeated here with the same
  classic RK4 stages, the accelerations from Pinocchio's ABA, q̈ = ABA(q, q̇, τ − D q̇); the step's
  increments (Δq, Δq̇)/dt are compared, which are the stage-weighted mean q̇ and q̈.
- **Jacobians**: drmap writes no Jacobian, so they are compared through what it computes from
  them: every index of ``eval`` (manip_j and dynmanip_j are products of the singular values of
  Jⱼ and Jⱼ M⁻¹, the hand's those of the task Jacobian Jₙ), the whole 3×3 matrix Λⱼ Λⱼᵀ (from
  ``eval --reach-dir u`` along six directions: reach_j(u)² = uᵀ Λⱼ Λⱼᵀ u), and the drm-push
  step, whose torque depends on Jⱼ, Jₙ and J̇ₙ q̇ as whole vectors.
- **Indices**: every column of ``eval`` (drmm_j, rmm_j, drmsi, manip_j, dynmanip_j, reach_j),
  recomputed here from Pinocchio's M and J literally by the paper's formulas with numpy's SVD
  and pseudo-inverse: Λⱼ = Jⱼ M⁻¹ [I − (Jₙ M⁻¹)⁺ Jₙ M⁻¹] (Eq. 15), Λᵏⱼ = Jⱼ [I − Jₙ⁺ Jₙ], the
  product of the r generic singular values (Eq. 23), the DRMSI of Eq. 24. The generic ranks
  are recomputed here too (docs/indices.md#rank-rule, on this file's own random configurations) and must
  equal the ranks drmap writes into map.json.
- **Maps**: the Panda's map on the CPU twin and on the GPU (lavapipe in CI), f32 and f64,
  against the same recomputation at sampled cells, to the accuracy contract (docs/accuracy.md).

Conventions, mapped (docs/conventions.md):

- drmap's joint coordinates are degrees (revolute, continuous) or metres (prismatic); Pinocchio
  takes radians and, for a continuous joint, the pair (cos q, sin q) (its configuration has two
  entries for one velocity). Joints off the chain (branches, fingers) are locked in both:
  drmap by ``--lock`` (default 0), Pinocchio by ``buildReducedModel`` at the same values, so
  their bodies count in M as part of the body they hang from. The URDF root is the world, and
  its own inertia counts in neither.
- Link j's point (j < n) is the origin of movable joint j + 1 at q_{j+1} = 0: in Pinocchio,
  the placement of joint j + 1 in its parent joint's frame, carried by joint j (a frame added
  there). The hand is the origin of the tip link's frame (its URDF body frame in Pinocchio).
  Jacobians are linear rows in world axes (LOCAL_WORLD_ALIGNED); a pose task's Jₙ is
  [linear; angular] in world axes, as Pinocchio's frame Jacobian in LOCAL_WORLD_ALIGNED.
- J̇ₙ q̇ is the hand's classical acceleration at q̈ = 0 (getFrameClassicalAcceleration).
- Gravity: −z of the base with 9.81 m/s² in both. Damping: D = diag of the URDF's
  ``<dynamics damping>`` (Pinocchio's ``model.damping``), applied as τ − D q̇ (Pinocchio's ABA has
  no friction of its own); the Coulomb ``friction`` attribute is ignored by both.
- A planar preset is the chain of ``Model::planar``, written here as URDF from the numbers its
  map.json gives (joints about +x, links along +z, each link a rod with inertia diag(I, I, 0)
  about its centre of mass, friction as damping); its Jacobians are Pinocchio's 3-row ones,
  whose x row is zero, so their singular values are those of drmap's 2-row ones.

"Relative" error is ‖a − b‖ / max(‖b‖, floor), b Pinocchio's (or the recomputation's) value,
‖·‖ the Euclidean (Frobenius) norm of the whole vector or matrix, and the floor 1e−12 times the
largest norm of that quantity over the arm (all links, all samples of the chain), so that an
exact zero (the Jacobian of a point on the first joint's axis) is compared absolutely.

Tolerances and where they come from:

- 1e−10 for points, M, h, g, the inverse and forward dynamics: issue 24, and a margin over
  what two correct f64 implementations of the same mechanics may differ by (κ(M) ≤ 1e5 on
  these arms, κ(M)·ε ≈ 2e−11; the worst measured is below 1e−12, printed by ``pytest -s``).
- 1e−9 for the indices and for Λⱼ Λⱼᵀ: issue 24 and the f64 contract of docs/accuracy.md, over the cells
  that are well conditioned (below); at least 90 % of all cells must be compared.
- Maps: docs/accuracy.md — f64 backends 1e−9 relative where the value exceeds 1e−6 of the map's max;
  f32 max|Δ| ≤ 1e−3 · max|reference| where σ_r(Jₙ)/σ₁(Jₙ) ≥ 1e−3.

A cell is well conditioned for an index when the hand's task is (σ_r/σ₁ ≥ 1e−3 of Jₙ M⁻¹ and of
Jₙ: the null space is then that of the generic rank, as docs/accuracy.md filters), the index's own r-th
singular value is at least 1e−6 of its first (a product of singular values is then insensitive
to rounding in relative terms), the (r+1)-th at most 1e−8 of the first (the rank is clear), and
for reach_j(u) when it is at least 1e−6 of σ₁(Λⱼ).
"""

import csv
import io
import json
import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO

if os.environ.get("DRMAP_BIN"):
    import pinocchio as pin  # CI names the binary and installs pin: no skip there
else:
    pin = pytest.importorskip("pinocchio")

# Issue 24's tolerances (see the docstring).
TOL_MODEL = 1e-10
TOL_INDEX = 1e-9
FLOOR = 1e-12
# Conditioning of a cell (docstring).
HAND_COND = 1e-3
SV_RATIO = 1e-6
RANK_GAP = 1e-8
# docs/accuracy.md.
F64_REL, F64_FLOOR = 1e-9, 1e-6
F32_ABS, F32_HAND = 1e-3, 1e-3

N_RANDOM_CHAINS = 24
CONFIGS_PER_CHAIN = 3
EVAL_ROWS = 24

WORST = {}  # quantity -> worst relative error seen (printed at the end with -s)


def note(name, err):
    WORST[name] = max(WORST.get(name, 0.0), float(err))


def rel(a, b, floor):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), floor))


# --------------------------------------------------------------------------------------------
# The oracle: Pinocchio on the same URDF.


def is_prismatic(joint_model):
    """JointModelPX/PY/PZ and JointModelPrismaticUnaligned (revolute ones are R…)."""
    return joint_model.shortname().startswith("JointModelP")


class Oracle:
    """Pinocchio's model of drmap's chain base → tip, joints off it locked."""

    def __init__(self, urdf_text, tip, task="position", lock=None, planar=False, gravity=None):
        full = pin.buildModelFromXML(urdf_text)
        lock = dict(lock or {})
        tip_frame = full.getFrameId(tip)
        assert tip_frame < len(full.frames), f"no frame {tip}"
        chain, j = set(), full.frames[tip_frame].parentJoint
        while j > 0:
            chain.add(j)
            j = full.parents[j]
        q_ref = pin.neutral(full)
        locked = []
        for jid in range(1, full.njoints):
            if jid in chain:
                continue
            locked.append(jid)
            value = lock.get(full.names[jid], 0.0)
            jm = full.joints[jid]
            if jm.nq == 2:  # continuous: (cos, sin)
                a = math.radians(value)
                q_ref[jm.idx_q : jm.idx_q + 2] = [math.cos(a), math.sin(a)]
            elif jm.nq == 1:
                q_ref[jm.idx_q] = value if is_prismatic(jm) else math.radians(value)
        self.model = pin.buildReducedModel(full, locked, q_ref) if locked else full
        m = self.model
        if gravity is not None:  # a planar arm's own (map.json); else both default to 9.81
            m.gravity = pin.Motion(np.array([0.0, 0.0, -gravity, 0.0, 0.0, 0.0]))
        self.n = m.njoints - 1
        assert m.nv == self.n
        self.names = [m.names[i] for i in range(1, m.njoints)]
        for i in range(2, m.njoints):
            assert m.parents[i] == i - 1, "not a serial chain"
        self.prismatic = [is_prismatic(m.joints[i]) for i in range(1, m.njoints)]
        # link points: joint j+1's placement in joint j's frame, as a frame carried by joint j
        self.point_frames = []
        for j in range(1, self.n):
            f = pin.Frame(f"drmap_point_{j}", j, m.jointPlacements[j + 1], pin.FrameType.OP_FRAME)
            self.point_frames.append(m.addFrame(f, False))
        self.hand = m.getFrameId(tip)
        self.task = task
        self.planar = planar
        self.data = m.createData()
        self.damping = np.array(m.damping, float)

    # coordinates: drmap's user units (deg, m) -> radians/metres -> Pinocchio's configuration
    def to_model(self, q_user):
        q = np.array(q_user, float)
        out = q.copy()
        for i, p in enumerate(self.prismatic):
            if not p:
                out[i] = np.deg2rad(q[i])
        return out

    def to_user(self, q_model):
        out = np.array(q_model, float)
        for i, p in enumerate(self.prismatic):
            if not p:
                out[i] = np.rad2deg(out[i])
        return out

    def config(self, q):
        cfg = np.zeros(self.model.nq)
        for i in range(self.n):
            jm = self.model.joints[i + 1]
            if jm.nq == 2:
                cfg[jm.idx_q : jm.idx_q + 2] = [math.cos(q[i]), math.sin(q[i])]
            else:
                cfg[jm.idx_q] = q[i]
        return cfg

    def kinematics(self, q):
        """Points (n, 3), point Jacobians (n−1 of 3×n), the task Jacobian, M (rad units)."""
        m, d = self.model, self.data
        c = self.config(q)
        pin.computeJointJacobians(m, d, c)  # forward kinematics too
        pin.updateFramePlacements(m, d)
        pts = [d.oMf[f].translation.copy() for f in self.point_frames]
        pts.append(d.oMf[self.hand].translation.copy())
        jac = [pin.getFrameJacobian(m, d, f, pin.LOCAL_WORLD_ALIGNED)[:3].copy()
               for f in self.point_frames]
        jn6 = pin.getFrameJacobian(m, d, self.hand, pin.LOCAL_WORLD_ALIGNED).copy()
        jn = jn6 if self.task == "pose" else jn6[:3]
        mm = pin.crba(m, d, c).copy()
        mm = np.triu(mm) + np.triu(mm, 1).T
        return np.array(pts), jac, jn, mm

    def nle(self, q, v):
        return pin.nonLinearEffects(self.model, self.data, self.config(q), np.asarray(v, float)).copy()

    def gravity(self, q):
        return pin.computeGeneralizedGravity(self.model, self.data, self.config(q)).copy()

    def inverse(self, q, v, a):
        return pin.rnea(self.model, self.data, self.config(q), np.asarray(v, float),
                        np.asarray(a, float)).copy()

    def aba(self, q, v, tau):
        """Forward dynamics with the joint damping: q̈ = ABA(q, q̇, τ − D q̇)."""
        v = np.asarray(v, float)
        return pin.aba(self.model, self.data, self.config(q), v, tau - self.damping * v).copy()

    def task_bias(self, q, v):
        """J̇ₙ q̇: the hand's classical acceleration at q̈ = 0, world axes."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, self.config(q), np.asarray(v, float), np.zeros(self.n))
        pin.updateFramePlacements(m, d)
        acc = pin.getFrameClassicalAcceleration(m, d, self.hand, pin.LOCAL_WORLD_ALIGNED)
        return np.concatenate([acc.linear, acc.angular]) if self.task == "pose" else acc.linear.copy()


# --------------------------------------------------------------------------------------------
# The paper's formulas, literally, with numpy.


def pinv_r(a, r):
    """Moore–Penrose pseudo-inverse keeping the r largest singular values (numpy's pinv with a
    cut between σ_r and σ_{r+1}; at well-conditioned cells this is np.linalg.pinv itself)."""
    s = np.linalg.svd(a, compute_uv=False)
    if r == 0:
        return np.zeros(a.T.shape)
    if r < len(s):
        cut = math.sqrt(s[r - 1] * max(s[r], 1e-300)) / s[0]
        return np.linalg.pinv(a, rcond=cut)
    return np.linalg.pinv(a, rcond=0.5 * s[r - 1] / s[0])


def prod_sv(a, r):
    s = np.linalg.svd(a, compute_uv=False)
    return float(np.prod(s[:r])), s


def lambdas(oracle, q, rt):
    pts, jac, jn, mm = oracle.kinematics(q)
    minv = np.linalg.inv(mm)
    n = oracle.n
    jnm = jn @ minv
    proj = np.eye(n) - pinv_r(jnm, rt) @ jnm                       # paper Eq. 10's projector
    projk = np.eye(n) - pinv_r(jn, rt) @ jn
    lam = [j @ minv @ proj for j in jac]                              # paper Eq. 15
    lamk = [j @ projk for j in jac]
    return dict(points=pts, jac=jac, jn=jn, M=mm, minv=minv, jnm=jnm, proj=proj,
                lam=lam, lamk=lamk)


def volume(s, r, scale=1.0):
    """Vⱼ of the DRMSI (docs/indices.md#drmsi): the ellipsoid's volume, area or length."""
    if r == 3:
        return 4.0 / 3.0 * math.pi * scale**3 * s[0] * s[1] * s[2]
    if r == 2:
        return math.pi * scale**2 * s[0] * s[1]
    if r == 1:
        return 2.0 * scale * s[0]
    return 0.0


INVCOND_FLOOR = 1e-2  # docs/indices.md#minsv-and-invcond


def menu(out, ok, family, j, s, r, verdict, unprojected=None):
    """minsv and invcond of a product (σ_r and σ_r / σ₁ of the same r): the invcond of a
    projected matrix NaN where its σ₁ is at most INVCOND_FLOOR of the unprojected matrix's
    Frobenius norm; cells within a factor 2 of that floor are not compared."""
    out[f"{family}_minsv_{j}"], ok[f"{family}_minsv_{j}"] = float(s[r - 1]), verdict
    ratio, near = float(s[r - 1] / s[0]), False
    if unprojected is not None:
        floor = INVCOND_FLOOR * np.linalg.norm(unprojected)
        near = floor / 2 < s[0] < 2 * floor
        if s[0] <= floor:
            ratio = float("nan")
    out[f"{family}_invcond_{j}"], ok[f"{family}_invcond_{j}"] = ratio, verdict and not near


def recompute(oracle, q, ranks, reach_dir):
    """Every index of eval at q (model units), with a conditioning verdict per index."""
    L = lambdas(oracle, q, ranks["task"])
    n, rt = oracle.n, ranks["task"]
    out, ok = {}, {}
    s_hand = np.linalg.svd(L["jnm"], compute_uv=False)
    s_handk = np.linalg.svd(L["jn"], compute_uv=False)
    hand_ok = s_hand[rt - 1] >= HAND_COND * s_hand[0] and s_handk[rt - 1] >= HAND_COND * s_handk[0]

    def cond(s, r):
        if r == 0 or s[0] == 0:
            return False
        gap = len(s) <= r or s[r] <= RANK_GAP * s[0]
        return bool(s[r - 1] >= SV_RATIO * s[0] and gap)

    drmsi, drmsi_ok = 0.0, hand_ok
    u = np.asarray(reach_dir, float)
    u = u / np.linalg.norm(u)
    for j in range(1, n):
        r = ranks["drmm"][j - 1]
        if r > 0:
            v, s = prod_sv(L["lam"][j - 1], r)
            out[f"drmm_{j}"], ok[f"drmm_{j}"] = v, hand_ok and cond(s, r)
            menu(out, ok, "drmm", j, s, r, ok[f"drmm_{j}"], L["jac"][j - 1] @ L["minv"])
            drmsi += volume(s, r)
            drmsi_ok = drmsi_ok and ok[f"drmm_{j}"]
            reach = float(np.linalg.norm(L["lam"][j - 1].T @ u))
            out[f"reach_{j}"] = reach
            ok[f"reach_{j}"] = ok[f"drmm_{j}"] and reach >= SV_RATIO * s[0]
        rk = ranks["rmm"][j - 1]
        if rk > 0:
            v, s = prod_sv(L["lamk"][j - 1], rk)
            out[f"rmm_{j}"], ok[f"rmm_{j}"] = v, hand_ok and cond(s, rk)
            menu(out, ok, "rmm", j, s, rk, ok[f"rmm_{j}"], L["jac"][j - 1])
    if any(ranks["drmm"]):  # no link with a DRMM: no drmsi column (an empty sum)
        out["drmsi"], ok["drmsi"] = drmsi, drmsi_ok
    for j in range(1, n + 1):
        jj = L["jac"][j - 1] if j < n else L["jn"]
        for name, mat in (("manip", jj), ("dynmanip", jj @ L["minv"])):
            r = ranks[name][j - 1]
            if r > 0:
                v, s = prod_sv(mat, r)
                out[f"{name}_{j}"], ok[f"{name}_{j}"] = v, cond(s, r)
                menu(out, ok, name, j, s, r, ok[f"{name}_{j}"])
    return out, ok, L


# --------------------------------------------------------------------------------------------
# Generic ranks, by the rule of docs/indices.md#rank-rule, on this file's own random configurations.


def numerical_rank(a, ref, tol=1e-4):
    s = np.linalg.svd(a, compute_uv=False)
    return int(np.sum(s > tol * ref)) if ref > 0 else 0


def generic_ranks(oracle, sampler, rng, samples=64):
    n = oracle.n
    ranks = dict(task=0, drmm=[0] * (n - 1), rmm=[0] * (n - 1), manip=[0] * n, dynmanip=[0] * n)
    qs = [oracle.to_model(sampler(rng)) for _ in range(samples)]
    for q in qs:  # the task's rank first
        _, _, jn, mm = oracle.kinematics(q)
        s = np.linalg.svd(jn @ np.linalg.inv(mm), compute_uv=False)
        ranks["task"] = max(ranks["task"], numerical_rank(jn @ np.linalg.inv(mm), s[0]))
    rt = ranks["task"]
    for q in qs:
        L = lambdas(oracle, q, rt)
        s = np.linalg.svd(L["jnm"], compute_uv=False)
        if np.sum(s > 1e-4 * s[0]) < rt:
            continue  # the task below its rank: left out
        mats = L["jac"] + [L["jn"]]
        ref_j = max(np.linalg.norm(m, 2) for m in mats)
        ref_jm = max(np.linalg.norm(m @ L["minv"], 2) for m in mats)
        for k, m in enumerate(mats):
            ranks["manip"][k] = max(ranks["manip"][k], numerical_rank(m, ref_j))
            ranks["dynmanip"][k] = max(ranks["dynmanip"][k], numerical_rank(m @ L["minv"], ref_jm))
        for j in range(n - 1):
            jm = L["jac"][j] @ L["minv"]
            ranks["drmm"][j] = max(ranks["drmm"][j],
                                   numerical_rank(L["lam"][j], np.linalg.norm(jm, 2)))
            ranks["rmm"][j] = max(ranks["rmm"][j],
                                  numerical_rank(L["lamk"][j], np.linalg.norm(L["jac"][j], 2)))
    return ranks


# --------------------------------------------------------------------------------------------
# drmap's side: the command line.


def read_csv(text):
    rows = list(csv.reader(io.StringIO(text)))
    header, body = rows[0], rows[1:]
    return {h: np.array([float(r[i]) for r in body]) for i, h in enumerate(header)}


def write_csv(path, header, rows):
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(repr(float(x)) for x in r) + "\n")


class Drmap:
    """One arm as drmap's command line selects it."""

    def __init__(self, cli, tmp, arm_args):
        self.cli, self.tmp, self.args = cli, Path(tmp), [str(a) for a in arm_args]
        self.tmp.mkdir(parents=True, exist_ok=True)
        out = self.tmp / "probe"
        cli("map", *self.args, "--axis", "q1=0:1:2", "--index", "manip", "--backend",
            "reference", "--out", out, "-q")
        self.meta = json.loads((out / "map.json").read_text())
        self.ranks = self.meta["ranks"]
        robot = self.meta["robot"]
        self.n = self.ranks["n"]
        self.joints = robot.get("joints")
        self.planar = self.joints is None
        self.calls = 0

    def eval(self, rows, reach_dir=None):
        path = self.tmp / "configs.csv"
        write_csv(path, [f"q{i}" for i in range(1, self.n + 1)], rows)
        extra = [] if reach_dir is None else ["--reach-dir", ",".join(map(num, reach_dir))]
        self.calls += 1
        return read_csv(self.cli("eval", *self.args, "--configs", path, *extra).stdout)

    def simulate(self, q_user, qd_user, policy, dt, duration, extra=()):
        out = self.tmp / "sim.csv"
        self.calls += 1
        self.cli("simulate", *self.args, "--q0", ",".join(map(num, q_user)),
                 "--qd0", ",".join(map(num, qd_user)), "--policy", policy,
                 "--dt", num(dt), "--duration", num(duration), *extra, "--out", out)
        return read_csv(out.read_text())

    def torque(self, q_user, qd_user, acc_user):
        """τ at the first sample of --policy track with K_p = K_d = 0, the trajectory's
        acceleration at t = 0 being acc_user (user units per s²), and the points there."""
        traj = self.tmp / "traj.csv"
        write_csv(traj, ["t"] + [f"q{i}" for i in range(1, self.n + 1)],
                  [[0.0] + [0.0] * self.n, [1.0] + [0.0] * self.n, [2.0] + list(acc_user)])
        sim = self.simulate(q_user, qd_user, "track", 1e-3, 0.0,
                            ("--traj", traj, "--kp", "0", "--kd", "0"))
        tau = np.array([sim[f"tau{i}"][0] for i in range(1, self.n + 1)])
        return tau, points_of(sim, self.n, 0)


def points_of(sim, n, row):
    pts = []
    for j in range(1, n + 1):
        if f"px_{j}" in sim:
            pts.append([sim[f"px_{j}"][row], sim[f"py_{j}"][row], sim[f"pz_{j}"][row]])
        else:
            pts.append([0.0, sim[f"tip_y_{j}"][row], sim[f"tip_z_{j}"][row]])
    return np.array(pts)


def state_of(sim, n, row, oracle):
    q = oracle.to_model([sim[f"q{i}"][row] for i in range(1, n + 1)])
    qd = oracle.to_model([sim[f"qd{i}"][row] for i in range(1, n + 1)])
    return q, qd


def rk4(q, v, dt, accel):
    """The classic RK4 step drmap's simulate takes (src/algorithm/forward.rs), literally."""
    k1 = accel(q, v)
    q2, v2 = q + dt / 2 * v, v + dt / 2 * k1
    k2 = accel(q2, v2)
    q3, v3 = q + dt / 2 * v2, v + dt / 2 * k2
    k3 = accel(q3, v3)
    q4, v4 = q + dt * v3, v + dt * k3
    k4 = accel(q4, v4)
    return (q + dt / 6 * (v + 2 * v2 + 2 * v3 + v4), v + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4))


# --------------------------------------------------------------------------------------------
# The arms: presets and random chains.


def planar_urdf(links):
    """A planar TOML arm (map.json's fields) as the chain of Model::planar, in URDF."""
    parts = ['<?xml version="1.0"?>', '<robot name="planar">', '<link name="base"/>']
    parent, offset = "base", 0.0
    for i, l in enumerate(links, 1):
        inertia = l["inertia"]
        parts += [
            f'<link name="l{i}"><inertial><origin xyz="0 0 {l["com"]!r}"/>'
            f'<mass value="{l["mass"]!r}"/><inertia ixx="{inertia!r}" iyy="{inertia!r}" '
            f'izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>',
            f'<joint name="q{i}" type="continuous"><parent link="{parent}"/>'
            f'<child link="l{i}"/><origin xyz="0 0 {offset!r}"/><axis xyz="1 0 0"/>'
            f'<dynamics damping="{l.get("friction", 0.0)!r}"/></joint>',
        ]
        parent, offset = f"l{i}", l["length"]
    parts += ['<link name="hand"/>',
              f'<joint name="hand_fix" type="fixed"><parent link="{parent}"/><child link="hand"/>'
              f'<origin xyz="0 0 {offset!r}"/></joint>', "</robot>"]
    return "\n".join(parts)


def num(x):
    """A number as URDF and the command line read it back exactly."""
    return repr(float(x))


def r3(x):
    return " ".join(num(v) for v in x)


def random_rotation(rng):
    a = rng.normal(size=(3, 3))
    qm, rr = np.linalg.qr(a)
    qm = qm @ np.diag(np.sign(np.diag(rr)))
    return qm if np.linalg.det(qm) > 0 else -qm


def inertial(rng, mass_range=(0.3, 3.0)):
    mass = rng.uniform(*mass_range)
    s = mass * rng.uniform(0.001, 0.02, size=3)          # second moments: a physical body
    principal = np.array([s[1] + s[2], s[0] + s[2], s[0] + s[1]])
    com = rng.uniform(-0.1, 0.1, size=3)
    if rng.random() < 0.5:  # diagonal tensor in a turned inertial frame
        rpy = rng.uniform(-math.pi, math.pi, size=3)
        i = np.diag(principal)
    else:                   # full tensor, inertial frame aligned
        rpy = np.zeros(3)
        rot = random_rotation(rng)
        i = rot @ np.diag(principal) @ rot.T
    return (f'<inertial><origin xyz="{r3(com)}" rpy="{r3(rpy)}"/><mass value="{num(mass)}"/>'
            f'<inertia ixx="{num(i[0,0])}" ixy="{num(i[0,1])}" ixz="{num(i[0,2])}" '
            f'iyy="{num(i[1,1])}" iyz="{num(i[1,2])}" izz="{num(i[2,2])}"/></inertial>')


def random_axis(rng):
    if rng.random() < 0.3:
        a = np.zeros(3)
        a[rng.integers(3)] = rng.choice([-1.0, 1.0])
        return a
    a = rng.normal(size=3)
    return a / np.linalg.norm(a)


def random_origin(rng, reach=0.3):
    return (f'<origin xyz="{r3(rng.uniform(-reach, reach, size=3))}" '
            f'rpy="{r3(rng.uniform(-math.pi, math.pi, size=3))}"/>')


def random_chain(seed):
    """A random serial chain as URDF, with fixed joints, massless frames and branches off the
    chain (some with their own joints below them), and what drmap needs to cut it."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 9))
    task = "pose" if n >= 7 and rng.random() < 0.5 else "position"
    links = ['<link name="base">' + inertial(rng) + "</link>"]
    joints = []
    chain_links = []
    limits = {}  # name -> (lo, hi) in user units, or None (continuous)
    kinds = {}
    parent = "base"
    for i in range(1, n + 1):
        if rng.random() < 0.3:  # a fixed joint first, into a link that may be massless
            name = f"f{i}"
            massless = rng.random() < 0.5
            links.append(f'<link name="{name}_link">' + ("" if massless else inertial(rng)) + "</link>")
            joints.append(f'<joint name="{name}" type="fixed"><parent link="{parent}"/>'
                          f'<child link="{name}_link"/>{random_origin(rng)}</joint>')
            parent = f"{name}_link"
        kind = rng.choice(["revolute", "revolute", "continuous", "prismatic"])
        name = f"j{i}"
        kinds[name] = kind
        axis = random_axis(rng)
        limit = ""
        if kind == "revolute":
            lo, hi = -rng.uniform(0.8, 3.0), rng.uniform(0.8, 3.0)
            limit = f'<limit lower="{num(lo)}" upper="{num(hi)}" effort="10" velocity="2"/>'
            limits[name] = (math.degrees(lo), math.degrees(hi))
        elif kind == "prismatic":
            lo, hi = -rng.uniform(0.05, 0.3), rng.uniform(0.05, 0.3)
            limit = f'<limit lower="{num(lo)}" upper="{num(hi)}" effort="10" velocity="2"/>'
            limits[name] = (lo, hi)
        else:
            limits[name] = None
        dyn = ""
        if rng.random() < 0.8:
            dyn = f'<dynamics damping="{num(rng.uniform(0.0, 0.5))}"'
            dyn += f' friction="{num(rng.uniform(0, 1))}"/>' if rng.random() < 0.5 else "/>"
        child = f"l{i}"
        links.append(f'<link name="{child}">' + inertial(rng) + "</link>")
        joints.append(f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
                      f'<child link="{child}"/>{random_origin(rng)}<axis xyz="{r3(axis)}"/>'
                      f"{limit}{dyn}</joint>")
        chain_links.append(child)
        parent = child
    tip = parent
    if rng.random() < 0.6:  # the hand a frame beyond the last body
        tip = "hand"
        links.append('<link name="hand"/>' if rng.random() < 0.5 else
                     '<link name="hand">' + inertial(rng, (0.1, 0.5)) + "</link>")
        joints.append(f'<joint name="hand_fix" type="fixed"><parent link="{parent}"/>'
                      f'<child link="hand"/>{random_origin(rng, 0.15)}</joint>')
    # branches off the chain: drmap locks them (their bodies count in M)
    lock = {}
    for b in range(int(rng.integers(1, 4))):
        at = rng.choice(chain_links + [tip])
        kind = rng.choice(["revolute", "prismatic", "continuous", "fixed"])
        bname = f"branch{b}"
        links.append(f'<link name="{bname}_link">' + inertial(rng, (0.1, 1.0)) + "</link>")
        limit = ""
        if kind == "revolute":
            limit = '<limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>'
        elif kind == "prismatic":
            limit = '<limit lower="0" upper="0.05" effort="1" velocity="1"/>'
        axis = "" if kind == "fixed" else f'<axis xyz="{r3(random_axis(rng))}"/>'
        joints.append(f'<joint name="{bname}" type="{kind}"><parent link="{at}"/>'
                      f'<child link="{bname}_link"/>{random_origin(rng, 0.1)}{axis}{limit}</joint>')
        if kind in ("revolute", "continuous") and rng.random() < 0.7:
            lock[bname] = float(rng.uniform(-60, 60))
        elif kind == "prismatic" and rng.random() < 0.7:
            lock[bname] = float(rng.uniform(0, 0.05))
        if rng.random() < 0.5:  # a body below the branch, on a joint of its own
            links.append(f'<link name="{bname}_sub">' + inertial(rng, (0.1, 0.5)) + "</link>")
            joints.append(f'<joint name="{bname}_sub_joint" type="revolute"><parent link="{bname}_link"/>'
                          f'<child link="{bname}_sub"/>{random_origin(rng, 0.1)}'
                          f'<axis xyz="{r3(random_axis(rng))}"/>'
                          '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
    text = "\n".join(['<?xml version="1.0"?>', f'<robot name="random{seed}">', *links, *joints,
                      "</robot>"])
    return dict(text=text, tip=tip, task=task, lock=lock, limits=[limits[f"j{i}"] for i in range(1, n + 1)])


def sampler_for(limits):
    """Random configurations inside the joint limits (user units; continuous ±180°)."""
    def sample(rng):
        q = []
        for lim in limits:
            if lim is None:
                q.append(rng.uniform(-180.0, 180.0))
            else:
                lo, hi = lim
                q.append(rng.uniform(lo + 0.02 * (hi - lo), hi - 0.02 * (hi - lo)))
        return np.array(q)
    return sample


def limits_from_meta(joints):
    out = []
    for j in joints:
        lim = j.get("limits")
        out.append(None if lim is None else (float(lim[0]), float(lim[1])))
    return out


def arms(cli, tmp_path_factory):
    """(label, Drmap, Oracle, sampler) for the presets and the random chains."""
    found = []
    for preset in ("paper", "paper-rod"):
        d = Drmap(cli, tmp_path_factory.mktemp(preset), ["--preset", preset])
        links = d.meta["robot"]["links"]
        o = Oracle(planar_urdf(links), "hand", planar=True, gravity=d.meta["robot"]["gravity"])
        found.append((preset, d, o, lambda rng, n=d.n: rng.uniform(-180, 180, size=n)))
    for preset, path in (("pa10", "pa10.urdf"), ("panda", "panda.urdf")):
        d = Drmap(cli, tmp_path_factory.mktemp(preset), ["--preset", preset])
        text = (REPO / "assets" / "robots" / path).read_text()
        o = Oracle(text, d.meta["robot"]["tip"], task=d.meta["robot"]["task"])
        found.append((preset, d, o, sampler_for(limits_from_meta(d.joints))))
    for seed in range(N_RANDOM_CHAINS):
        spec = random_chain(seed)
        tmp = tmp_path_factory.mktemp(f"random{seed}")
        urdf = tmp / f"random{seed}.urdf"
        urdf.write_text(spec["text"])
        args = ["--urdf", urdf, "--tip", spec["tip"], "--task", spec["task"]]
        for k, v in spec["lock"].items():
            args += ["--lock", f"{k}={num(v)}"]
        d = Drmap(cli, tmp, args)
        o = Oracle(spec["text"], spec["tip"], task=spec["task"], lock=spec["lock"])
        found.append((f"random{seed}", d, o, sampler_for(spec["limits"])))
    return found


@pytest.fixture(scope="module")
def all_arms(cli, tmp_path_factory):
    return arms(cli, tmp_path_factory)


# --------------------------------------------------------------------------------------------
# The tests.


def test_the_chains_are_the_same_joints(all_arms):
    """The oracle's reduced model has drmap's joints, in drmap's order and units; the random
    chains have every kind of joint, fixed joints, branches and pose tasks."""
    for label, d, o, _ in all_arms:
        assert d.n == o.n, label
        if not d.planar:
            assert [j["name"] for j in d.joints] == o.names, label
            units = ["m" if p else "deg" for p in o.prismatic]
            assert [j["unit"] for j in d.joints] == units, label
    randoms = [random_chain(seed) for seed in range(N_RANDOM_CHAINS)]
    assert len(randoms) >= 20
    text = "\n".join(r["text"] for r in randoms)
    for kind in ("revolute", "continuous", "prismatic", "fixed"):
        assert f'type="{kind}"' in text, kind
    assert sum(bool(r["lock"]) for r in randoms) >= 5
    assert sum(r["task"] == "pose" for r in randoms) >= 2


def test_points_jacobians_m_h_g_and_forward_dynamics_agree_with_pinocchio(all_arms):
    """Link points, M, h, g, damping and forward dynamics (free, hold, drm-push) to 1e−10."""
    rng = np.random.default_rng(2024)
    checked = 0
    for label, d, o, sample in all_arms:
        n = o.n
        rt = d.ranks["task"]
        cases = []
        for _ in range(CONFIGS_PER_CHAIN):
            q_user = sample(rng)
            v_user = rng.uniform(-60, 60, size=n)  # deg/s (m/s for prismatic joints: scaled)
            v_user = np.where(o.prismatic, v_user / 200.0, v_user)
            cases.append((q_user, v_user))
        errs = {k: [] for k in ("points", "g", "M", "h", "tau", "free", "hold", "push")}
        scale = {k: 0.0 for k in errs}
        for q_user, v_user in cases:
            q, v = o.to_model(q_user), o.to_model(v_user)
            zeros = np.zeros(n)
            pts, _, _, mm = o.kinematics(q)
            # g and the points: a = 0, at rest
            g_d, pts_d = d.torque(q_user, zeros, zeros)
            g_p = o.gravity(q)
            errs["points"].append((pts_d, pts))
            errs["g"].append((g_d, g_p))
            # M, column by column: q̈_d = A eₖ (A = 100 rad/s², in user units)
            cols = []
            for k in range(n):
                acc_user = np.zeros(n)
                acc_user[k] = 100.0 if o.prismatic[k] else np.rad2deg(100.0)
                acc = o.to_model(acc_user)
                tau_k, _ = d.torque(q_user, zeros, acc_user)
                cols.append((tau_k - g_d) / acc[k])
            errs["M"].append((np.array(cols).T, mm))
            # h = C q̇ + g with the damping apart: τ(q, q̇, 0) − D q̇
            tau_v, _ = d.torque(q_user, v_user, zeros)
            errs["h"].append((tau_v - o.damping * v, o.nle(q, v)))
            # whole inverse dynamics at a random acceleration
            acc_user = rng.uniform(-300, 300, size=n)
            acc_user = np.where(o.prismatic, acc_user / 100.0, acc_user)
            tau_a, _ = d.torque(q_user, v_user, acc_user)
            errs["tau"].append((tau_a, o.inverse(q, v, o.to_model(acc_user)) + o.damping * v))
            # forward dynamics: one RK4 step of each policy
            dt = 1e-3
            for policy, torque in (("free", lambda q, v: np.zeros(n)),
                                   ("hold", lambda q, v: o.gravity(q))):
                sim = d.simulate(q_user, v_user, policy, dt, dt)
                q0, v0 = state_of(sim, n, 0, o)
                q1, v1 = state_of(sim, n, 1, o)
                qr, vr = rk4(q0, v0, dt, lambda q, v: o.aba(q, v, torque(q, v)))
                got = np.concatenate([(q1 - q0) / dt, (v1 - v0) / dt])
                want = np.concatenate([(qr - q0) / dt, (vr - v0) / dt])
                errs[policy].append((got, want))
            # drm-push: the paper's Eq. 10 torque with a commanded hand acceleration
            pushable = [j for j in range(1, n) if d.ranks["drmm"][j - 1] > 0]
            if pushable:
                link = int(rng.choice(pushable))
                direction = rng.normal(size=3)
                if o.planar:
                    direction[0] = 0.0
                hand_acc = rng.normal(size=6 if o.task == "pose" else 3)
                if o.planar:
                    hand_acc[0] = 0.0
                flags = ["--link", str(link),
                         "--dir", ",".join(map(num, direction[1:] if o.planar else direction)),
                         "--hand-acc", ",".join(map(num, hand_acc[1:] if o.planar else hand_acc))]
                sim = d.simulate(q_user, v_user, "drm-push", dt, dt, flags)
                q0, v0 = state_of(sim, n, 0, o)
                q1, v1 = state_of(sim, n, 1, o)
                u = direction / np.linalg.norm(direction)

                def push(q, v):
                    L = lambdas(o, q, rt)
                    lam = L["lam"][link - 1]
                    l = lam.T @ u
                    l = l / np.linalg.norm(l)
                    bias = o.task_bias(q, v)
                    jn_acc = hand_acc[: L["jn"].shape[0]]
                    tau_t = pinv_r(L["jnm"], rt) @ (jn_acc - bias) + L["proj"] @ l  # Eq. 10
                    return o.aba(q, v, tau_t + o.nle(q, v) + o.damping * v)

                qr, vr = rk4(q0, v0, dt, push)
                errs["push"].append((np.concatenate([(q1 - q0) / dt, (v1 - v0) / dt]),
                                     np.concatenate([(qr - q0) / dt, (vr - v0) / dt])))
        for k, pairs in errs.items():
            if not pairs:
                continue
            floor = FLOOR * max(np.linalg.norm(b) for _, b in pairs)
            for a, b in pairs:
                e = rel(a, b, floor)
                note(k, e)
                assert e <= TOL_MODEL, f"{label}: {k} differs from Pinocchio by {e:.3e}:\n{a}\n{b}"
                checked += 1
    assert checked > 0


def module_arm(drmap_module, d):
    """The same arm through the Python module, from the command-line arguments of `d`."""
    args, opts, k = d.args, {"lock": {}}, 0
    while k < len(args):
        flag, value = args[k], args[k + 1]
        if flag == "--lock":
            name, v = value.split("=")
            opts["lock"][name] = float(v)
        else:
            opts[flag[2:]] = value
        k += 2
    if "preset" in opts:
        return drmap_module.Arm.preset(opts["preset"])
    return drmap_module.Arm.from_urdf(opts["urdf"], tip=opts["tip"], task=opts["task"],
                                      lock=opts["lock"] or None)


def test_the_modules_jacobians_m_h_g_and_forward_dynamics_are_pinocchios(all_arms):
    """Element by element, through the module (Arm.kinematics, Arm.dynamics): every link point
    and its Jacobian, the hand's task Jacobian, M, h + g (Pinocchio's nonLinearEffects), g,
    D q̇ and q̈ under random torques (ABA with the damping) to 1e−10 relative."""
    drmap_module = pytest.importorskip("drmap")
    if os.environ.get("CI"):
        assert hasattr(drmap_module, "Arm"), "CI installs the module"
    rng = np.random.default_rng(77)
    checked = 0
    for label, d, o, sample in all_arms:
        arm = module_arm(drmap_module, d)
        assert arm.n == o.n, label
        n = o.n
        for _ in range(CONFIGS_PER_CHAIN):
            q_user = sample(rng)
            qd_user = rng.uniform(-60, 60, size=n)
            tau = rng.uniform(-5, 5, size=n)
            q, qd = o.to_model(q_user), o.to_model(qd_user)
            pts, jac, jn, mm = o.kinematics(q)
            k = arm.kinematics(q_user)
            scale_p = max(np.linalg.norm(p) for p in pts)
            assert rel(k["skeleton"][1:], pts, FLOOR * scale_p) < TOL_MODEL, label
            scale_j = max(np.linalg.norm(j) for j in jac + [jn])
            for j in range(n - 1):
                assert rel(k["link_jacobians"][j], jac[j], FLOOR * scale_j) < TOL_MODEL, (label, j)
            hand = pin.getFrameJacobian(o.model, o.data, o.hand, pin.LOCAL_WORLD_ALIGNED)[:3]
            assert rel(k["link_jacobians"][n - 1], hand, FLOOR * scale_j) < TOL_MODEL, label
            assert rel(k["task_jacobian"], jn, FLOOR * scale_j) < TOL_MODEL, label
            dyn = arm.dynamics(q_user, qd=qd_user, tau=tau)
            assert rel(dyn["M"], mm, FLOOR * np.linalg.norm(mm)) < TOL_MODEL, label
            g = o.gravity(q)
            nle = o.nle(q, qd)
            floor = FLOOR * max(np.linalg.norm(nle), np.linalg.norm(g), 1.0)
            assert rel(dyn["g"], g, floor) < TOL_MODEL, label
            assert rel(dyn["h"] + dyn["g"], nle, floor) < TOL_MODEL, label
            assert rel(dyn["damping"], o.damping * qd, floor) < TOL_MODEL, label
            qdd = o.aba(q, qd, tau)
            assert rel(dyn["qdd"], qdd, FLOOR * max(np.linalg.norm(qdd), 1.0)) < TOL_MODEL, label
            for name, err in (("module M", rel(dyn["M"], mm, FLOOR)),
                              ("module J", rel(k["task_jacobian"], jn, FLOOR))):
                note(name, err)
            checked += 1
    assert checked >= 28 * CONFIGS_PER_CHAIN


def test_every_index_of_eval_is_the_papers_formula_on_pinocchios_m_and_j(all_arms):
    """eval's columns against the literal recomputation, the generic ranks, and Λⱼ Λⱼᵀ whole."""
    rng = np.random.default_rng(7)
    compared = total = 0
    for label, d, o, sample in all_arms:
        n = o.n
        ranks = generic_ranks(o, sample, np.random.default_rng(99))
        for key in ("task", "drmm", "rmm", "manip", "dynmanip"):
            assert ranks[key] == d.ranks[key], f"{label}: generic rank of {key}: {ranks[key]} here, {d.ranks[key]} in drmap"
        rows = np.array([sample(rng) for _ in range(EVAL_ROWS)])
        dirs = ([(0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (0.0, 1.0, 1.0)] if o.planar else
                [(0, 0, 1), (1, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 1), (0, 1, 1)])
        evals = [d.eval(rows, reach_dir=None if o.planar and k == 0 else
                        (u[1:] if o.planar else u)) for k, u in enumerate(dirs)]
        base = evals[0]
        columns = [c for c in base if not c.startswith("q") and c != "within_limits"]
        for i, row in enumerate(rows):
            q = o.to_model(row)
            want, ok, L = recompute(o, q, d.ranks, dirs[0])
            assert sorted(columns) == sorted(want), f"{label}: columns {columns} vs {sorted(want)}"
            for c in columns:
                total += 1
                if not ok[c]:
                    continue
                compared += 1
                got = base[c][i]
                if want[c] != want[c]:  # an invcond under the floor: NaN in drmap too
                    assert got != got, f"{label} row {i} {c}: drmap {got!r}, Pinocchio+numpy NaN"
                    continue
                e = abs(got - want[c]) / abs(want[c])
                note("index " + c.split("_")[0], e)
                assert e <= TOL_INDEX, f"{label} row {i} {c}: drmap {got!r}, Pinocchio+numpy {want[c]!r} ({e:.2e})"
            # Λⱼ Λⱼᵀ from reach along the six directions (polarisation)
            for j in range(1, n):
                if f"reach_{j}" not in base or not ok[f"drmm_{j}"]:
                    continue
                lam = L["lam"][j - 1]
                s_want = lam @ lam.T
                sq = [evals[k][f"reach_{j}"][i] ** 2 for k in range(len(dirs))]
                if o.planar:
                    s_got = np.zeros((3, 3))
                    s_got[2, 2], s_got[1, 1] = sq[0], sq[1]
                    s_got[1, 2] = s_got[2, 1] = sq[2] - (sq[0] + sq[1]) / 2
                else:
                    zz, xx, yy, xy, xz, yz = sq
                    s_got = np.array([[xx, xy - (xx + yy) / 2, xz - (xx + zz) / 2],
                                      [0, yy, yz - (yy + zz) / 2],
                                      [0, 0, zz]])
                    s_got = np.triu(s_got) + np.triu(s_got, 1).T
                e = rel(s_got, s_want, FLOOR * np.linalg.norm(s_want))
                note("Lambda Lambda^T", e)
                assert e <= TOL_INDEX, f"{label} row {i}: Λ_{j}Λ_{j}ᵀ differs by {e:.2e}"
    assert compared >= 0.9 * total, f"only {compared} of {total} cells were well conditioned"
    print(f"\nindices: {compared} of {total} cells compared")


def panda_map_job(d, steps=40):
    """A 2-axis slice of the Panda inside its limits, from its map.json (no numbers here)."""
    lims = limits_from_meta(d.joints)
    names = [j["name"] for j in d.joints]
    axes = {1: steps, 3: steps}  # q2, q4: the shoulder and the elbow
    args, sets = [], {}
    for k, (lo, hi) in enumerate(lims):
        lo, hi = lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo)
        if k in axes:
            args += ["--axis", f"q{k + 1}={num(lo)}:{num(hi)}:{axes[k]}"]
        else:
            sets[k] = lo + (0.3 + 0.1 * k) * (hi - lo)
            args += ["--set", f"q{k + 1}={num(sets[k])}"]
    return args, sets, names


@pytest.mark.parametrize("backend,precision", [("cpu", "f64"), ("cpu", "f32"), ("gpu", "f64"), ("gpu", "f32")])
def test_the_panda_map_agrees_with_the_recomputation_at_sampled_cells(cli, tmp_path, backend, precision):
    d = Drmap(cli, tmp_path / "arm", ["--preset", "panda"])
    o = Oracle((REPO / "assets" / "robots" / "panda.urdf").read_text(), d.meta["robot"]["tip"],
               task=d.meta["robot"]["task"])
    args, sets, _ = panda_map_job(d)
    out = tmp_path / "map"
    done = cli("map", "--preset", "panda", *args, "--index", "drmm,rmm,drmsi,manip,dynmanip,reach",
               "--backend", backend, "--precision", precision, "--out", out, "-q", check=False)
    if done.returncode != 0:
        if backend == "gpu" and os.environ.get("DRMAP_REQUIRE_GPU") != "1" and (
                "adapter" in done.stderr.lower() or "gpu" in done.stderr.lower()):
            pytest.skip(f"no GPU: {done.stderr.strip()}")
        raise AssertionError(done.stderr)
    meta = json.loads((out / "map.json").read_text())
    assert meta["backend"] == backend and meta["precision"] == precision
    grids = [np.linspace(a["from"], a["to"], a["steps"]) for a in meta["axes"]]
    axis_joint = [int(a["name"][1:]) - 1 for a in meta["axes"]]
    maps = {m["name"]: np.load(out / m["file"]) for m in meta["maps"]}
    shape = tuple(len(g) for g in grids)
    rng = np.random.default_rng(3)
    cells = list(rng.choice(np.prod(shape), size=150, replace=False))
    for m in maps.values():  # and each map's peak
        if np.isfinite(m).any():
            cells.append(int(np.nanargmax(m)))
    ref = {name: np.full(len(cells), np.nan) for name in maps}
    hand = np.zeros(len(cells))
    for c, flat in enumerate(cells):
        idx = np.unravel_index(flat, shape)
        q_user = np.zeros(o.n)
        for k, v in sets.items():
            q_user[k] = v
        for axis, (joint, i) in enumerate(zip(axis_joint, idx)):
            q_user[joint] = grids[axis][i]
        want, ok, L = recompute(o, o.to_model(q_user), d.ranks, (0, 0, 1))
        s = np.linalg.svd(L["jn"], compute_uv=False)
        hand[c] = s[d.ranks["task"] - 1] / s[0]
        for name in maps:
            ref[name][c] = want[name]
    compared = 0
    for name, m in maps.items():
        got = np.array([m.flat[f] for f in cells], dtype=np.float64)
        want = ref[name]
        if precision == "f64":
            big = np.nanmax(np.abs(m)) * F64_FLOOR
            sel = (np.abs(want) > big) & (hand >= HAND_COND)
            assert np.isfinite(got[sel]).all(), f"{name}: NaN where the recomputation has a value"
            e = np.abs(got[sel] - want[sel]) / np.abs(want[sel])
            worst = float(e.max()) if e.size else 0.0
            note(f"map {backend} f64", worst)
            assert worst <= F64_REL, f"{backend} f64 {name}: relative error {worst:.2e}"
        else:
            sel = hand >= F32_HAND
            assert np.isfinite(got[sel]).all(), f"{name}: NaN where the recomputation has a value"
            err = np.abs(got[sel] - want[sel]).max() / np.abs(want[sel]).max()
            note(f"map {backend} f32", err)
            assert err <= F32_ABS, f"{backend} f32 {name}: max|Δ| = {err:.2e} · max|ref|"
        compared += int(sel.sum())
    assert compared >= 0.8 * len(cells) * len(maps)


def test_zz_report_the_worst_errors():
    """Prints the worst relative error of every quantity compared (run with -s)."""
    for k, v in sorted(WORST.items()):
        print(f"worst relative error, {k}: {v:.2e}")
