//! The accuracy contract (docs/accuracy.md): a backend's maps against the reference's, map by map.
//!
//! - f64: relative error ≤ 1e−9 wherever the reference exceeds 1e−6 of the map's max;
//! - f32: max |Δ| ≤ 1e−3 · max|reference| over cells where σ_min(Jₙ)/σ_max(Jₙ) ≥ 1e−3;
//! - both: the peak on the same grid cell, or on a neighbour whose reference value is within
//!   1e−5 relative of the reference peak, or anywhere on a cell that ties with it to 1e−12
//!   (symmetric maps); NaN in the same cells.

use crate::engine::{Job, Precision};
use crate::indices::{Measure, singular_values};
use crate::slice::{Axis, Slice};
use rayon::prelude::*;

/// Relative tolerance of f64 backends.
pub const F64_RELATIVE: f64 = 1e-9;
/// Tolerance of f32 backends, relative to the map's largest reference value.
pub const F32_OF_MAX: f64 = 1e-3;
/// σ_min(Jₙ)/σ_max(Jₙ) under which f32 cells are not compared (the DRMM is discontinuous there).
pub const WELL_CONDITIONED: f64 = 1e-3;
/// σ_min(Jₙ)/σ_max(Jₙ) under which f32 invcond cells are not compared: a ratio of σ_r to σ₁ is
/// as sensitive to the arm's geometry there as the f32 rounding of the joints' positions makes
/// it (docs/accuracy.md#invcond-in-f32).
pub const INVCOND_WELL_CONDITIONED: f64 = 1e-2;
/// How close a neighbouring peak's reference value must be.
pub const PEAK_NEIGHBOUR: f64 = 1e-5;
/// How close a peak's reference value must be anywhere on the grid to tie (symmetric maps).
pub const PEAK_TIE: f64 = 1e-12;

/// One map's comparison.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Comparison {
    /// `drmm_2`.
    pub name: String,
    /// Largest |reference| over the compared cells.
    pub max_reference: f64,
    /// Largest |Δ| over the compared cells.
    pub max_abs_error: f64,
    /// Largest relative error where the reference exceeds 1e−6 of its max.
    pub max_rel_error: f64,
    /// Cells compared.
    pub cells: usize,
    /// Cells where one is NaN and the other is not (within the compared cells).
    pub nan_mismatches: usize,
    /// Peak cells (flat indices) of the reference and of the backend.
    pub peaks: (Option<u64>, Option<u64>),
    /// Whether the peaks agree by the rule above.
    pub peak_agrees: bool,
    /// Whether the map meets the contract.
    pub pass: bool,
}

/// σ_r/σ₁ of the hand's task Jacobian Jₙ at each configuration of the slice (r the task's
/// generic rank; 0 where it is 0).
pub fn hand_conditioning(job: &Job) -> Vec<f64> {
    let model = &job.model;
    let r = model.ranks().task;
    (0..job.len())
        .into_par_iter()
        .map(|i| {
            let q = crate::engine::reference::config(job, i);
            let frames = crate::algorithm::Frames::new(model, &q);
            let s = singular_values(&crate::algorithm::task_jacobian(model, &frames));
            if r > 0 { s[r - 1] / s[0] } else { 0.0 }
        })
        .collect()
}

/// Whether each configuration of the slice is well-conditioned for f32 comparisons
/// ([`hand_conditioning`] at least [`WELL_CONDITIONED`]).
pub fn well_conditioned(job: &Job) -> Vec<bool> {
    hand_conditioning(job)
        .into_iter()
        .map(|c| c >= WELL_CONDITIONED)
        .collect()
}

fn argmax(map: &[f64]) -> Option<u64> {
    let mut best: Option<usize> = None;
    for (i, v) in map.iter().enumerate() {
        if v.is_finite() && best.is_none_or(|b| *v > map[b]) {
            best = Some(i);
        }
    }
    best.map(|b| b as u64)
}

/// Whether grid cells `a` and `b` are the same or neighbours (Chebyshev distance 1).
fn neighbours(slice: &Slice, a: u64, b: u64) -> bool {
    let (ia, ib) = (slice.unravel(a), slice.unravel(b));
    ia.iter().zip(&ib).all(|(x, y)| x.abs_diff(*y) <= 1)
}

/// Compares `got` (a backend of `precision`) against `want` (the reference), map by map.
pub fn compare(
    job: &Job,
    want: &[Vec<f64>],
    got: &[Vec<f64>],
    precision: Precision,
) -> Vec<Comparison> {
    let hand = match precision {
        Precision::F32 => Some(hand_conditioning(job)),
        Precision::F64 => None,
    };
    job.quantities
        .iter()
        .zip(want.iter().zip(got))
        .map(|(q, (w, g))| {
            // An f32 invcond is compared where the hand is ten times better conditioned than
            // the other maps need (INVCOND_WELL_CONDITIONED). And an f32 minsv or invcond, whose
            // values lie far below σ₁ of their matrix (where the f32 rounding of the matrix,
            // ε σ₁, is a relative error ε σ₁ / σ_r), has its peak where the reference at the
            // f32 peak is within twice the map's largest error of the reference's peak: two far
            // cells within it trade places.
            let menu_f32 = precision == Precision::F32 && q.kind.measure() != Measure::Product;
            let floor = if menu_f32 && q.kind.measure() == Measure::Invcond {
                INVCOND_WELL_CONDITIONED
            } else {
                WELL_CONDITIONED
            };
            let compared = |i: usize| hand.as_ref().is_none_or(|h| h[i] >= floor);
            let max_ref = (0..w.len())
                .filter(|&i| compared(i) && w[i].is_finite())
                .fold(0.0f64, |m, i| m.max(w[i].abs()));
            let (mut abs, mut rel, mut cells, mut nan) = (0.0f64, 0.0f64, 0, 0);
            for i in (0..w.len()).filter(|&i| compared(i)) {
                cells += 1;
                if w[i].is_nan() != g[i].is_nan() {
                    nan += 1;
                    continue;
                }
                if w[i].is_finite() {
                    let d = (g[i] - w[i]).abs();
                    abs = abs.max(d);
                    if w[i].abs() > 1e-6 * max_ref {
                        rel = rel.max(d / w[i].abs());
                    }
                }
            }
            let peaks = (argmax(w), argmax(g));
            // A map flat to within the precision's tolerance (manip of link 1, a constant) has
            // no peak to move: its argmax is decided by rounding.
            let tolerance = match precision {
                Precision::F64 => F64_RELATIVE,
                Precision::F32 => F32_OF_MAX,
            };
            let min_ref = w
                .iter()
                .filter(|v| v.is_finite())
                .fold(f64::INFINITY, |m, v| m.min(v.abs()));
            let flat = max_ref - min_ref <= tolerance * max_ref;
            let peak_agrees = match peaks {
                (Some(a), Some(b)) => {
                    a == b
                        || flat
                        || (w[b as usize] - w[a as usize]).abs() <= PEAK_TIE * w[a as usize].abs()
                        || (neighbours(&job.slice, a, b)
                            && (w[b as usize] - w[a as usize]).abs()
                                <= PEAK_NEIGHBOUR * w[a as usize].abs())
                        || (menu_f32 && (w[b as usize] - w[a as usize]).abs() <= 2.0 * abs)
                }
                (None, None) => true,
                _ => false,
            };
            let within = match precision {
                Precision::F64 => rel <= F64_RELATIVE,
                Precision::F32 => abs <= F32_OF_MAX * max_ref,
            };
            Comparison {
                name: q.name(),
                max_reference: max_ref,
                max_abs_error: abs,
                max_rel_error: rel,
                cells,
                nan_mismatches: nan,
                peaks,
                peak_agrees,
                pass: within && nan == 0 && peak_agrees,
            }
        })
        .collect()
}

/// A coarser version of `slice` with at most about `max_cells` configurations: each swept axis
/// keeps its range and gets fewer samples (the reference is slow; the check needs a sample).
pub fn coarsen(slice: &Slice, max_cells: u64) -> Slice {
    if slice.len() <= max_cells {
        return slice.clone();
    }
    let factor = (slice.len() as f64 / max_cells as f64).powf(1.0 / slice.axes.len() as f64);
    let mut out = slice.clone();
    out.axes = slice
        .axes
        .iter()
        .map(|a| Axis {
            steps: if a.steps > 1 {
                ((a.steps as f64 / factor).floor() as usize).max(2)
            } else {
                1
            },
            ..a.clone()
        })
        .collect();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coarsening_keeps_ranges_and_bounds_the_size() {
        let s = Slice::paper(4096);
        let c = coarsen(&s, 40_000);
        assert!(c.len() <= 40_000 && c.len() > 20_000, "{}", c.len());
        assert_eq!((c.axes[0].from, c.axes[0].to), (1.0, 179.0));
        assert_eq!(coarsen(&Slice::paper(11), 40_000), Slice::paper(11));
    }

    #[test]
    fn a_wrong_value_or_a_moved_peak_fails() {
        let model = crate::model::planar::Robot::preset("paper")
            .unwrap()
            .model()
            .unwrap();
        let kinds = [crate::engine::Kind::Drmm];
        let q = crate::engine::Quantity::select(model.ranks(), &kinds, &[2]).unwrap();
        let job = Job::builder(model, Slice::paper(5))
            .quantities(q)
            .build()
            .unwrap();
        let want = vec![(0..25).map(|i| i as f64).collect::<Vec<_>>()];
        assert!(compare(&job, &want, &want, Precision::F64)[0].pass);
        let mut got = want.clone();
        got[0][3] *= 1.0 + 1e-6;
        assert!(!compare(&job, &want, &got, Precision::F64)[0].pass);
        let mut moved = want.clone();
        moved[0][0] = 30.0;
        let c = &compare(&job, &want, &moved, Precision::F64)[0];
        assert!(!c.peak_agrees && !c.pass);
        // a flat map's argmax is rounding: a "moved" peak there is no failure
        let flat = vec![vec![0.3; 25]];
        let mut jitter = flat.clone();
        jitter[0][7] += 1e-12;
        assert!(compare(&job, &flat, &jitter, Precision::F64)[0].pass);
        let mut nan = want.clone();
        nan[0][5] = f64::NAN;
        assert_eq!(
            compare(&job, &want, &nan, Precision::F64)[0].nan_mismatches,
            1
        );
    }

    /// f32 invcond: compared down to 0 where the hand is well conditioned, left out where
    /// σ_r(Jₙ)/σ₁(Jₙ) is below INVCOND_WELL_CONDITIONED but not below WELL_CONDITIONED (where a
    /// product is still compared).
    #[test]
    fn f32_invcond_is_compared_where_the_hand_is_ten_times_better_conditioned() {
        use crate::engine::Kind;
        let model = crate::testing::preset("paper");
        let kinds = [Kind::Drmm, Kind::DrmmInvcond];
        let q = crate::engine::Quantity::select(model.ranks(), &kinds, &[2]).unwrap();
        let job = Job::builder(model, Slice::paper(64))
            .quantities(q)
            .build()
            .unwrap();
        let hand = hand_conditioning(&job);
        let good = hand
            .iter()
            .position(|&h| h >= INVCOND_WELL_CONDITIONED)
            .unwrap();
        let band = hand
            .iter()
            .position(|&h| (WELL_CONDITIONED..INVCOND_WELL_CONDITIONED).contains(&h))
            .expect("a cell between the two thresholds");
        let want = vec![vec![0.5; job.len() as usize]; 2];
        for cell in [good, band] {
            let mut got = want.clone();
            let mut small = want.clone();
            // An invcond near 0 off by 2 % of the map's largest value.
            small[1][cell] = 1e-3;
            got[0][cell] += 0.01;
            got[1][cell] = 1e-3 + 0.01;
            let c = compare(&job, &small, &got, Precision::F32);
            assert!(!c[0].pass, "the product at {cell} (hand {:e})", hand[cell]);
            assert_eq!(
                c[1].pass,
                cell == band,
                "invcond at {cell} (hand {:e})",
                hand[cell]
            );
        }
    }
}
