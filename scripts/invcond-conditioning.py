#!/usr/bin/env python3
"""How sensitive an invcond is to the arm's geometry where the hand is nearly singular: the
figures of docs/accuracy.md#invcond-in-f32, reproduced with Pinocchio in f64.

At the pa10 cell where lavapipe's f32 drmm_invcond_3 was 6.3e-4 off (the hand's
σ₃(Jₙ)/σ₁(Jₙ) = 1.0e-3, the wrist straight), the index is computed in f64 for the arm as shipped
and for arms whose joint origins are moved by ±2⁻²⁴ m — the rounding of a position of about
1 m in f32 — and the largest change over the draws is printed, beside the same at the same
configuration with the elbow bent (q4 = 30°). With a drmap binary, it also maps the cell's
slice with the reference and in f32 (CPU twin, and the GPU where wgpu finds an adapter) and
prints the f32 maps' largest |Δ| of drmm_invcond_3 on the wrist-straight column, q6 = 0.

    python scripts/invcond-conditioning.py [target/release/drmap]   # needs `pin` and numpy
"""
import pathlib
import subprocess
import sys
import tempfile

import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "python" / "tests"))
from test_pinocchio import Oracle  # noqa: E402  (the chain and link points drmap uses)

DRAWS = 100
STEP = 2.0**-24  # metres


def drmm_invcond(oracle, q_user, link, rank, task_rank):
    """σ_rank / σ₁ of Λ_link = J_link M⁻¹ (I − (Jₙ M⁻¹)⁺ Jₙ M⁻¹), literally (paper Eq. 15)."""
    _, jac, jn, mm = oracle.kinematics(oracle.to_model(q_user))
    jnm = jn @ np.linalg.inv(mm)
    rows = np.linalg.svd(jnm)[2][:task_rank]
    lam = jac[link - 1] @ np.linalg.inv(mm) @ (np.eye(len(mm)) - rows.T @ rows)
    s = np.linalg.svd(lam, compute_uv=False)
    return s[rank - 1] / s[0], np.linalg.svd(jn, compute_uv=False)


def f32_errors(drmap, q4):
    """max |Δ| of f32 drmm_invcond_3 against the reference on the slice's q6 = 0 column."""
    slice_args = ["--axis", "q2=-103.39996868429633:103.39996868429633:15",
                  "--axis", "q6=-181.4999832484497:181.4999832484497:15",
                  "--set", "q5=158.77877441087216", "--set", f"q4={q4}",
                  "--set", "q3=-24.075849501482868", "--set", "q1=-5.994687256789718",
                  "--set", "q7=-108.410040137765+0.25*q2"]
    maps, out = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for backend, precision in [("reference", "f64"), ("cpu", "f32"), ("gpu", "f32")]:
            run = subprocess.run(
                [drmap, "map", "--preset", "pa10", *slice_args, "--index", "drmm_invcond",
                 "--link", "3", "--backend", backend, "--precision", precision,
                 "--out", f"{tmp}/{backend}", "--quiet"], capture_output=True, text=True)
            if run.returncode == 0:
                maps[backend] = np.load(f"{tmp}/{backend}/drmm_invcond_3.npy")
    for backend in ("cpu", "gpu"):
        if backend in maps:
            out[backend] = float(np.nanmax(np.abs(maps[backend] - maps["reference"])[:, 7]))
    return out


def main():
    oracle = Oracle((ROOT / "assets" / "robots" / "pa10.urdf").read_text(), "pa10_flange")
    # The cell: tests/gpu_spatial.rs's pa10 position slice of 2 axes (seed 7), q2 at 12 of 15
    # steps over ±103.4°, q6 = 0 at the middle of its axis.
    q2 = -103.39996868429633 + 12 * 2 * 103.39996868429633 / 14
    cell = [-5.994687256789718, q2, -24.075849501482868, 0.3028115500152724,
            158.77877441087216, 0.0, -108.410040137765 + 0.25 * q2]
    bent = list(cell)
    bent[3] = 30.0
    rng = np.random.default_rng(0)
    placements = [pin.SE3(p) for p in oracle.model.jointPlacements]
    # drmm of pa10's link 3 has generic rank 2 (map.json's ranks.drmm), the task rank 3.
    for name, q in [("q4 = 0.30° (the cell)", cell), ("q4 = 30°", bent)]:
        exact, s = drmm_invcond(oracle, q, 3, 2, 3)
        worst = 0.0
        for _ in range(DRAWS):
            for i in range(1, oracle.model.njoints):
                moved = pin.SE3(placements[i])
                moved.translation = moved.translation + rng.choice([-1.0, 1.0], 3) * STEP
                oracle.model.jointPlacements[i] = moved
            worst = max(worst, abs(drmm_invcond(oracle, q, 3, 2, 3)[0] - exact))
        for i in range(1, oracle.model.njoints):
            oracle.model.jointPlacements[i] = placements[i]
        print(f"{name}: hand σ3/σ1 = {s[2] / s[0]:.2e}, drmm_invcond_3 = {exact:.1e}; "
              f"joint origins moved by ±2^-24 m ({DRAWS} draws): max |Δ| = {worst:.1e}")
        if len(sys.argv) > 1:
            for backend, err in f32_errors(sys.argv[1], q[3]).items():
                print(f"    {backend} f32 on its slice's q6 = 0 column: max |Δ| = {err:.1e}")


if __name__ == "__main__":
    main()
