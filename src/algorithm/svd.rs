//! Singular values and pseudo-inverses of the small dense matrices of the indices, accurate to
//! rounding (one-sided Jacobi).

use nalgebra::DMatrix;

/// The thin SVD of `a` by one-sided Jacobi rotations (Hestenes): the columns of a (or of aᵀ,
/// whichever is taller) are rotated in pairs until every pair is orthogonal to ε; their norms
/// are the singular values, the rotations V. It is accurate to rounding, which nalgebra's
/// `svd` (0.34) is not on the matrices of a pose task: on 3 of the 64 rank samples of
/// `examples/my_arm.urdf`, its factors of Jₙ M⁻¹ (6×7, singular values 2·10³ … 0.2) rebuilt
/// the matrix only to 6·10⁻⁴ of its norm, I − (Jₙ M⁻¹)⁺ Jₙ M⁻¹ gained a second direction of
/// 10⁻², and the sampled generic ranks came out 2 where the null space is a line; scaling
/// the matrix or tightening its threshold moved the failures elsewhere (`tests/spatial.rs`).
/// The singular values are not sorted; `u` and `v_t` are always computed.
fn svd(a: &DMatrix<f64>) -> nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn> {
    let tall = a.nrows() >= a.ncols();
    let mut g = if tall { a.clone() } else { a.transpose() };
    let q = g.ncols();
    let mut v = DMatrix::<f64>::identity(q, q);
    for _sweep in 0..80 {
        let mut rotated = false;
        for i in 0..q {
            for j in i + 1..q {
                let alpha = g.column(i).norm_squared();
                let beta = g.column(j).norm_squared();
                let gamma = g.column(i).dot(&g.column(j));
                if gamma == 0.0 || gamma.abs() <= f64::EPSILON * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for m in [&mut g, &mut v] {
                    for r in 0..m.nrows() {
                        let (x, y) = (m[(r, i)], m[(r, j)]);
                        m[(r, i)] = c * x - s * y;
                        m[(r, j)] = s * x + c * y;
                    }
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let sigma = nalgebra::DVector::from_iterator(q, (0..q).map(|k| g.column(k).norm()));
    for k in 0..q {
        if sigma[k] > 0.0 {
            let inv = 1.0 / sigma[k];
            g.column_mut(k).scale_mut(inv);
        }
    }
    let (u, v_t) = if tall {
        (g, v.transpose())
    } else {
        (v, g.transpose())
    };
    nalgebra::SVD {
        u: Some(u),
        v_t: Some(v_t),
        singular_values: sigma,
    }
}

/// The pseudo-inverse by SVD, keeping the `rank` largest singular values (those above 1e−300,
/// so that a zero matrix has a zero pseudo-inverse).
pub fn pinv_of_rank(a: &DMatrix<f64>, rank: usize) -> DMatrix<f64> {
    let svd = svd(a);
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&x, &y| svd.singular_values[y].total_cmp(&svd.singular_values[x]));
    let (u, v_t) = (svd.u.expect("asked for U"), svd.v_t.expect("asked for V"));
    let mut out = DMatrix::zeros(a.ncols(), a.nrows());
    for &k in order.iter().take(rank) {
        let s = svd.singular_values[k];
        if s > 1e-300 {
            out += v_t.row(k).transpose() * u.column(k).transpose() / s;
        }
    }
    out
}

/// Singular values, largest first.
pub fn singular_values(a: &DMatrix<f64>) -> Vec<f64> {
    let mut s: Vec<f64> = svd(a).singular_values.iter().copied().collect();
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn the_jacobi_svd_rebuilds_every_shape_to_rounding() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(4);
        for (rows, cols) in [(3, 7), (6, 7), (7, 6), (2, 4), (3, 3), (1, 5), (6, 12)] {
            for _ in 0..20 {
                // rows of very different scales, like a pose task's linear and angular rows
                // through M⁻¹, and a rank-deficient row now and then
                let mut a = DMatrix::from_fn(rows, cols, |_, _| rng.random_range(-1.0..1.0));
                for r in 0..rows {
                    let scale = 10f64.powf(rng.random_range(-4.0..4.0));
                    a.row_mut(r).scale_mut(scale);
                }
                if rows > 1 && rng.random_bool(0.3) {
                    let first = a.row(0).into_owned();
                    a.set_row(rows - 1, &(first * 0.5));
                }
                let d = svd(&a);
                let (u, v_t) = (d.u.clone().unwrap(), d.v_t.clone().unwrap());
                let k = rows.min(cols);
                assert_eq!((u.shape(), v_t.shape()), ((rows, k), (k, cols)));
                let rebuilt = &u * DMatrix::from_diagonal(&d.singular_values) * &v_t;
                assert!((&rebuilt - &a).norm() <= 1e-14 * a.norm(), "{rows}x{cols}");
                // the singular vectors of the non-zero singular values are orthonormal (those of
                // a zero one, rank deficiency's rounding, are whatever direction it left)
                let top = d.singular_values.max();
                let kept: Vec<usize> = (0..k)
                    .filter(|&c| d.singular_values[c] > 1e-10 * top)
                    .collect();
                assert!(kept.len() + 1 >= k, "{rows}x{cols}: {}", d.singular_values);
                for &x in &kept {
                    for &y in &kept {
                        let want = if x == y { 1.0 } else { 0.0 };
                        assert!((u.column(x).dot(&u.column(y)) - want).abs() < 1e-12);
                        assert!((v_t.row(x).dot(&v_t.row(y)) - want).abs() < 1e-12);
                    }
                }
                assert!(d.singular_values.iter().all(|&x| x >= 0.0));
            }
        }
    }
}
