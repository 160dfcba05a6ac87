//! The colour scale of a heatmap: the range of values the colour map spans (the data's, clipped
//! to percentiles, or given) and whether it is logarithmic.

use super::HeatmapOptions;

/// The `p`-th percentile (0…100) of sorted values, interpolated linearly (numpy's default).
fn percentile(sorted: &[f64], p: f64) -> f64 {
    let pos = (p.clamp(0.0, 100.0) / 100.0) * (sorted.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos.fract());
    if i + 1 < sorted.len() {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    } else {
        sorted[i]
    }
}

/// The colour scale of a map: the range and whether it is logarithmic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Scale {
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
}

impl Scale {
    pub(super) fn of(values: &[f64], opts: &HeatmapOptions) -> Scale {
        let mut finite: Vec<f64> = values
            .iter()
            .copied()
            .filter(|v| v.is_finite() && (!opts.log || *v > 0.0))
            .collect();
        // a log scale needs positive values; without any, fall back to linear
        let log = opts.log && !finite.is_empty();
        if opts.log && !log {
            finite = values.iter().copied().filter(|v| v.is_finite()).collect();
        }
        finite.sort_by(f64::total_cmp);
        let (mut lo, mut hi) = match (opts.range, opts.clip_percentiles, finite.is_empty()) {
            (Some((lo, hi)), _, _) => (lo.min(hi), lo.max(hi)),
            (None, _, true) => (0.0, 1.0),
            (None, Some((a, b)), false) => {
                (percentile(&finite, a.min(b)), percentile(&finite, a.max(b)))
            }
            (None, None, false) => (finite[0], finite[finite.len() - 1]),
        };
        if log && lo <= 0.0 {
            lo = finite[0];
            hi = hi.max(lo);
        }
        if hi <= lo {
            // a constant map: centre it on a small range so it gets the middle colour
            let d = if log {
                0.0
            } else if lo == 0.0 {
                0.5
            } else {
                0.5 * lo.abs()
            };
            if log {
                (lo, hi) = (lo / 2.0, lo * 2.0);
            } else {
                (lo, hi) = (lo - d, lo + d);
            }
        }
        Scale { lo, hi, log }
    }

    /// Position of `v` in the colour range, clamped to 0…1; NaN for NaN.
    pub fn t(&self, v: f64) -> f64 {
        if v.is_nan() {
            return f64::NAN;
        }
        let t = if self.log {
            if v <= 0.0 {
                0.0
            } else {
                (v.log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10())
            }
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        t.clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::opts;

    #[test]
    fn log_scale_and_percentile_clipping_set_the_range() {
        let dims = [10, 10];
        let values: Vec<f64> = (0..100).map(|k| k as f64).collect();
        let mut o = opts([100, 100]);
        o.clip_percentiles = Some((10.0, 90.0));
        let (_, l) = super::super::render(&values, dims, &o);
        assert!(
            (l.scale.lo - 9.9).abs() < 1e-9 && (l.scale.hi - 89.1).abs() < 1e-9,
            "{:?}",
            l.scale
        );
        o.clip_percentiles = None;
        o.log = true;
        let (_, l) = super::super::render(&values, dims, &o);
        assert_eq!((l.scale.lo, l.scale.hi, l.scale.log), (1.0, 99.0, true));
        assert_eq!(l.scale.t(0.0), 0.0);
        assert!((l.scale.t(99f64.sqrt()) - 0.5).abs() < 1e-12);
    }
}
