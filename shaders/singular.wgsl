// singular.wgsl — singular values of the 3-column matrices of the spatial closed form (Jⱼᵀ,
// M⁻¹Jⱼᵀ, Ỹⱼ and the kinematic Yⱼ): `product`, the product of the r largest
// (docs/closed-form.md#spatial-arms), and `spread`, the smallest and the smallest over the
// largest. src/engine/gpu/pipeline.rs puts this text after shaders/spatial.wgsl, whose `Jac`,
// `dot_to`, `axpy_to` and `ratio` it uses. The twin of src/engine/cpu/spatial/singular.rs, step
// for step.

// The squared area ‖a‖²‖b − proj_a b‖².
fn area2(a: Vector, b: Vector, len: u32) -> real {
    let aa = dot_to(a, a, len);
    let perp = axpy_to(b, ratio(dot_to(a, b, len), aa), a, len);
    return aa * dot_to(perp, perp, len);
}

// Newton steps of `eigenvalue` (twin of NEWTON_STEPS).
const NEWTON_STEPS: u32 = 12u;

// A root of λ³ − e₁λ² + e₂λ − e₃ by Newton's method from `start` (twin of `eigenvalue`).
fn eigenvalue(e1: real, e2: real, e3: real, start: real) -> real {
    var x = start;
    for (var step = 0u; step < NEWTON_STEPS; step++) {
        let f = ((x - e1) * x + e2) * x - e3;
        let slope = (3.0 * x - 2.0 * e1) * x + e2;
        x = x - select(0.0, f / slope, slope > 0.0);
    }
    return x;
}

// The product of the `rank` largest singular values of the n×3 matrix with columns y, from e₁, e₂,
// e₃ of YᵀY without forming it (twin of `product`): rank 3 √e₃; rank 2 √(e₂ − λ₃(e₁ − λ₃)); rank 1 √λ₁.
fn product(y: Jac, rank: u32, len: u32) -> real {
    if rank == 0u {
        return 0.0;
    }
    let aa = dot_to(y[0], y[0], len);
    let b = axpy_to(y[1], ratio(dot_to(y[0], y[1], len), aa), y[0], len);
    let c1 = axpy_to(y[2], ratio(dot_to(y[0], y[2], len), aa), y[0], len);
    let bb = dot_to(b, b, len);
    let c2 = axpy_to(c1, ratio(dot_to(b, c1, len), bb), b, len);
    let e3 = aa * bb * dot_to(c2, c2, len);
    if rank >= 3u {
        return sqrt(e3);
    }
    let e2 = aa * bb + aa * dot_to(c1, c1, len) + area2(y[1], y[2], len);
    let e1 = aa + dot_to(y[1], y[1], len) + dot_to(y[2], y[2], len);
    if rank == 2u {
        let lowest = eigenvalue(e1, e2, e3, 0.0);
        return sqrt(fma(lowest, lowest - e1, e2));
    }
    return sqrt(eigenvalue(e1, e2, e3, e1));
}

// Cyclic sweeps of `orthogonalize` (twin of JACOBI_SWEEPS).
const JACOBI_SWEEPS: u32 = 5u;

// The squared singular values of the n×3 matrix with columns y (entries past `len` zero), by
// one-sided Jacobi rotations of the columns, t = tan θ = sign(d) 2γ / (|d| + √(d² + 4γ²)) (twin
// of `orthogonalize`). The pairs (p, q) are constants of the unrolled k: (0, 1), (0, 2), (1, 2).
fn orthogonalize(columns: Jac, len: u32) -> V3 {
    var y = columns;
    for (var sweep = 0u; sweep < JACOBI_SWEEPS; sweep++) {
        for (var k = 0u; k < 3u; k++) {
            const p = select(0u, 1u, k == 2u);
            const q = select(1u, 2u, k >= 1u);
            let gamma = dot_to(y[p], y[q], len);
            let d = dot_to(y[q], y[q], len) - dot_to(y[p], y[p], len);
            let root = sqrt(fma(d, d, 4.0 * gamma * gamma));
            let size = max(d, -d) + root;
            let signed = select(gamma, -gamma, 0.0 > d);
            let t = ratio(2.0 * signed, size);
            let cs = 1.0 / sqrt(fma(t, t, 1.0));
            let sn = t * cs;
            for (var i = 0u; i < N; i++) {
                if i < len {
                    let a = y[p][i];
                    let b = y[q][i];
                    y[p][i] = fma(cs, a, -(sn * b));
                    y[q][i] = fma(sn, a, cs * b);
                }
            }
        }
    }
    return V3(dot_to(y[0], y[0], len), dot_to(y[1], y[1], len), dot_to(y[2], y[2], len));
}

// σ_min and σ_min/σ_max of the `rank` largest singular values of Y, given their product w, and
// λ₁ = σ_max² (twin of `spread`): rank 2 σ₂ = w / σ₁, rank 3 σ₃ = w / (σ₁σ₂).
fn spread(y: Jac, rank: u32, w: real, len: u32) -> V3 {
    if rank < 2u {
        return V3(w, 1.0, w * w);
    }
    let e = orthogonalize(y, len);
    let largest = max(max(e.x, e.y), e.z);
    let middle = max(min(e.x, e.y), min(max(e.x, e.y), e.z));
    var low: real;
    if rank == 2u {
        low = ratio(w, sqrt(largest));
    } else {
        low = ratio(w, sqrt(largest * middle));
    }
    return V3(low, ratio(low, sqrt(largest)), largest);
}
