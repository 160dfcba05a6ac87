//! Fitting a map to the plot's pixels: area averaging where the map has more cells than the plot
//! has pixels, the nearest cell where it has fewer; NaN cells are left out of the means.

/// For each of `m` output pixels along an axis of `n` cells: the source cells and their weights.
/// Reducing (m < n): every cell overlapping the pixel, weighted by the overlap; enlarging or
/// equal: the one cell under the pixel's centre.
fn axis_weights(n: usize, m: usize) -> Vec<Vec<(usize, f64)>> {
    (0..m)
        .map(|p| {
            if m >= n {
                let c = (((p as f64 + 0.5) * n as f64 / m as f64).floor() as usize).min(n - 1);
                vec![(c, 1.0)]
            } else {
                let (a, b) = (
                    p as f64 * n as f64 / m as f64,
                    (p + 1) as f64 * n as f64 / m as f64,
                );
                let mut w = Vec::new();
                let mut c = a.floor() as usize;
                while (c as f64) < b && c < n {
                    let overlap = (b.min(c as f64 + 1.0) - a.max(c as f64)).max(0.0);
                    if overlap > 1e-12 {
                        w.push((c, overlap));
                    }
                    c += 1;
                }
                w
            }
        })
        .collect()
}

/// Resamples a C-order map of dims [n0, n1] to `size` = [m0, m1] pixels (same order), by area
/// averaging where it shrinks and nearest cell where it grows. NaN cells are left out of the
/// means; a pixel is NaN only if every cell under it is.
pub fn resample(values: &[f64], dims: [usize; 2], size: [usize; 2]) -> Vec<f64> {
    assert_eq!(values.len(), dims[0] * dims[1], "values do not match dims");
    let wx = axis_weights(dims[0], size[0]);
    let wy = axis_weights(dims[1], size[1]);
    let mut out = vec![f64::NAN; size[0] * size[1]];
    for (p, xs) in wx.iter().enumerate() {
        for (q, ys) in wy.iter().enumerate() {
            let (mut sum, mut weight) = (0.0, 0.0);
            for &(i, a) in xs {
                for &(j, b) in ys {
                    let v = values[i * dims[1] + j];
                    if !v.is_nan() {
                        sum += a * b * v;
                        weight += a * b;
                    }
                }
            }
            if weight > 0.0 {
                out[p * size[1] + q] = sum / weight;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn area_averaging_of_4x4_to_2x2_gives_the_block_means() {
        let values: Vec<f64> = (0..16).map(|k| (k * k) as f64).collect();
        let out = resample(&values, [4, 4], [2, 2]);
        let block = |i0: usize, j0: usize| {
            let mut s = 0.0;
            for i in i0..i0 + 2 {
                for j in j0..j0 + 2 {
                    s += values[i * 4 + j];
                }
            }
            s / 4.0
        };
        assert_eq!(
            out,
            vec![block(0, 0), block(0, 2), block(2, 0), block(2, 2)]
        );
        // NaN cells are left out of the mean; all-NaN blocks stay NaN
        let mut v = values.clone();
        v[0] = f64::NAN;
        v[2] = f64::NAN;
        v[3] = f64::NAN;
        v[6] = f64::NAN;
        v[7] = f64::NAN;
        let out = resample(&v, [4, 4], [2, 2]);
        assert_eq!(out[0], (v[1] + v[4] + v[5]) / 3.0);
        assert!(out[1].is_nan());
        // non-integer reduction keeps the mean of a constant map and weights by overlap
        let ones = vec![2.5; 7 * 5];
        assert!(
            resample(&ones, [7, 5], [3, 2])
                .iter()
                .all(|&x| (x - 2.5).abs() < 1e-12)
        );
        let ramp: Vec<f64> = (0..3).flat_map(|i| [i as f64]).collect();
        let out = resample(&ramp, [3, 1], [2, 1]);
        // pixel 0 covers cells 0 (weight 1) and 1 (weight ½): (0 + ½·1)/1.5
        assert!((out[0] - 1.0 / 3.0).abs() < 1e-12 && (out[1] - 5.0 / 3.0).abs() < 1e-12);
        // enlargement repeats cells
        let up = resample(&[1.0, 2.0], [2, 1], [4, 1]);
        assert_eq!(up, vec![1.0, 1.0, 2.0, 2.0]);
    }
}
