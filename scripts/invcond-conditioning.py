#!/usr/bin/env python3
"""How sensitive an invcond is to the arm's geometry where the hand is nearly singular: the
figures of docs/accuracy.md#invcond-in-f32, reproduced with Pinocchio in f64
(python/tests/test_accuracy_doc.py checks them against the text).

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
# The cell: tests/gpu_spatial.rs's pa10 position slice of 2 axes (seed 7), q2 at 12 of 15 steps
# over ±103.4°, q6 = 0 at the middle of its axis; `bent` the same with q4 = 30°.
Q2 = -103.39996868429633 + 12 * 2 * 103.39996868429633 / 14
CELL = [-5.994687256789718, Q2, -24.075849501482868, 0.3028115500152724,
        158.77877441087216, 0.0, -108.410040137765 + 0.25 * Q2]
BENT = CELL[:3] + [30.0] + CELL[4:]


def drmm_invcond(oracle, q_user, link=3, rank=2, task_rank=3):
    """σ_rank / σ₁ of Λ_link = J_link M⁻¹ (I − (Jₙ M⁻¹)⁺ Jₙ M⁻¹), literally (paper Eq. 15),
    and the singular values of Jₙ. pa10's link 3 has a DRMM of generic rank 2."""
    _, jac, jn, mm = oracle.kinematics(oracle.to_model(q_user))
    minv = np.linalg.inv(mm)
    rows = np.linalg.svd(jn @ minv)[2][:task_rank]
    lam = jac[link - 1] @ minv @ (np.eye(len(mm)) - rows.T @ rows)
    s = np.linalg.svd(lam, compute_uv=False)
    return s[rank - 1] / s[0], np.linalg.svd(jn, compute_uv=False)


def sensitivity(q_user, seed=0):
    """(σ₃/σ₁ of Jₙ, drmm_invcond_3, its largest change over DRAWS arms whose joint origins
    move by ±STEP along each axis)."""
    oracle = Oracle((ROOT / "assets" / "robots" / "pa10.urdf").read_text(), "pa10_flange")
    rng = np.random.default_rng(seed)
    exact, s = drmm_invcond(oracle, q_user)
    placements = [pin.SE3(p) for p in oracle.model.jointPlacements]
    worst = 0.0
    for _ in range(DRAWS):
        for i in range(1, oracle.model.njoints):
            moved = pin.SE3(placements[i])
            moved.translation = moved.translation + rng.choice([-1.0, 1.0], 3) * STEP
            oracle.model.jointPlacements[i] = moved
        worst = max(worst, abs(drmm_invcond(oracle, q_user)[0] - exact))
    return s[2] / s[0], exact, worst


def f32_errors(drmap, q4, backends=("cpu", "gpu")):
    """For each backend that runs, in f32 against the reference on the cell's slice with q4:
    the largest |Δ| of drmm_invcond_3 on the q6 = 0 column (`invcond`); manip_minsv_5's
    largest relative error over cells above 1e-6 of its largest value (`minsv_rel`), that
    largest value (`minsv_max`) and the grid cells of its peak, the reference's and the f32
    map's (`minsv_peaks`)."""
    slice_args = ["--axis", "q2=-103.39996868429633:103.39996868429633:15",
                  "--axis", "q6=-181.4999832484497:181.4999832484497:15",
                  "--set", "q5=158.77877441087216", "--set", f"q4={q4}",
                  "--set", "q3=-24.075849501482868", "--set", "q1=-5.994687256789718",
                  "--set", "q7=-108.410040137765+0.25*q2"]
    maps, out = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for backend in ("reference",) + tuple(backends):
            precision = "f64" if backend == "reference" else "f32"
            run = subprocess.run(
                [drmap, "map", "--preset", "pa10", *slice_args, "--index",
                 "drmm_invcond,manip_minsv", "--link", "3,5", "--backend", backend,
                 "--precision", precision, "--out", f"{tmp}/{backend}", "--quiet"],
                capture_output=True, text=True)
            if run.returncode == 0:
                maps[backend] = {k: np.load(f"{tmp}/{backend}/{k}.npy")
                                 for k in ("drmm_invcond_3", "manip_minsv_5")}
    ref = maps["reference"]
    for backend in backends:
        if backend in maps:
            got = maps[backend]
            invcond = np.nanmax(np.abs(got["drmm_invcond_3"] - ref["drmm_invcond_3"])[:, 7])
            w = ref["manip_minsv_5"]
            big = np.isfinite(w) & (np.abs(w) > 1e-6 * np.nanmax(np.abs(w)))
            rel = np.max(np.abs(got["manip_minsv_5"][big] - w[big]) / np.abs(w[big]))
            peaks = [tuple(int(i) for i in np.unravel_index(np.nanargmax(m), m.shape))
                     for m in (w, got["manip_minsv_5"])]
            out[backend] = dict(invcond=float(invcond), minsv_rel=float(rel),
                                minsv_max=float(np.nanmax(w)), minsv_peaks=peaks)
    return out


def main():
    for name, q in [("q4 = 0.30° (the cell)", CELL), ("q4 = 30°", BENT)]:
        ratio, exact, worst = sensitivity(q)
        print(f"{name}: hand σ3/σ1 = {ratio:.2e}, drmm_invcond_3 = {exact:.1e}; "
              f"joint origins moved by ±2^-24 m ({DRAWS} draws): max |Δ| = {worst:.1e}")
        if len(sys.argv) > 1:
            for backend, e in f32_errors(sys.argv[1], q[3]).items():
                print(f"    {backend} f32: drmm_invcond_3 on the q6 = 0 column max |Δ| = "
                      f"{e['invcond']:.1e}; manip_minsv_5 (max {e['minsv_max']:.1e}) max "
                      f"relative error {e['minsv_rel']:.1e}, peak at {e['minsv_peaks'][1]} "
                      f"(reference {e['minsv_peaks'][0]})")


if __name__ == "__main__":
    main()
