//! Tick positions with round values, their labels, and the "×10ⁿ" factor for very large or
//! small numbers.

/// Round tick values inside [lo, hi] (either order), about `target` of them: steps of
/// 1, 2 or 5 × 10ᵏ, and for `degrees` also 15, 30, 45, 90, 180 and 360 (when ≥ 10).
/// Every tick is an integer multiple of the step, so 0 is a tick whenever it is in range.
pub fn nice_ticks(lo: f64, hi: f64, target: usize, degrees: bool) -> Vec<f64> {
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    if !lo.is_finite() || !hi.is_finite() {
        return Vec::new();
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()).max(f64::MIN_POSITIVE) {
        return vec![lo];
    }
    let target = target.max(2) as f64;
    let rough = (hi - lo) / target;
    let k = rough.log10().floor() as i32;
    // steps as mantissa × 10^exponent, so tick values are computed without accumulated error
    let mut candidates: Vec<(f64, i32)> = Vec::new();
    for e in (k - 1)..=(k + 1) {
        for m in [1.0, 2.0, 5.0] {
            candidates.push((m, e));
        }
    }
    let value = |(m, e): (f64, i32)| {
        if e >= 0 {
            m * 10f64.powi(e)
        } else {
            m / 10f64.powi(-e)
        }
    };
    if degrees {
        // in degrees, 20 and 50 are less round than 15, 30 and 45: keep 10, 100, 1000, …
        candidates.retain(|&c| value(c) < 10.0 || c.0 == 1.0);
        candidates.extend([15.0, 30.0, 45.0, 90.0, 180.0, 360.0].map(|m| (m, 0)));
    }
    let count = |step: f64| ((hi / step + 1e-9).floor() - (lo / step - 1e-9).ceil()) as i64 + 1;
    let Some(best) = candidates
        .iter()
        .copied()
        .filter(|&c| count(value(c)) >= 2)
        .min_by(|&a, &b| {
            let da = (count(value(a)) as f64 - target).abs();
            let db = (count(value(b)) as f64 - target).abs();
            // prefer fewer ticks on a tie (less crowded labels)
            da.total_cmp(&db).then(value(b).total_cmp(&value(a)))
        })
    else {
        return vec![lo, hi];
    };
    let step = value(best);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last)
        .map(|i| {
            if i == 0 {
                0.0
            } else {
                value((i as f64 * best.0, best.1))
            }
        })
        .collect()
}

/// Ticks for a log10 axis over [lo, hi] (lo > 0): the powers of ten inside, with 2 and 5 between
/// them when fewer than three decades are shown; falls back to linear ticks inside one decade.
pub fn log_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    if lo <= 0.0 || !lo.is_finite() || !hi.is_finite() {
        return Vec::new();
    }
    let (e0, e1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let inside = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    let decades: Vec<f64> = (e0..=e1)
        .map(|e| 10f64.powi(e))
        .filter(|&v| inside(v))
        .collect();
    let mut ticks = decades.clone();
    if decades.len() < 3 {
        for e in e0..=e1 {
            for m in [2.0, 5.0] {
                let v = m * 10f64.powi(e);
                if inside(v) {
                    ticks.push(v);
                }
            }
        }
        ticks.sort_by(f64::total_cmp);
    } else if decades.len() > target.max(2) {
        let every = decades.len().div_ceil(target.max(2));
        ticks = decades.iter().copied().step_by(every).collect();
    }
    if ticks.len() < 2 {
        return nice_ticks(lo, hi, target, false);
    }
    ticks
}

/// The power of ten by which tick labels are divided, shown once as "×10ⁿ": 0 for values of
/// ordinary size (largest magnitude in [0.01, 10⁴)).
pub fn offset_exponent(lo: f64, hi: f64) -> i32 {
    let big = lo.abs().max(hi.abs());
    if !big.is_finite() || big == 0.0 || (1e-2..1e4).contains(&big) {
        0
    } else {
        big.log10().floor() as i32
    }
}

/// "×10⁻³" for an exponent.
pub fn times_ten_to(e: i32) -> String {
    format!("×10{}", superscript(e))
}

/// An integer in superscript digits.
pub fn superscript(e: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if e < 0 {
        s.push('⁻');
    }
    for c in e.unsigned_abs().to_string().chars() {
        s.push(DIGITS[c.to_digit(10).expect("a digit") as usize]);
    }
    s
}

/// Labels for linear ticks, all with the decimals their spacing needs, divided by 10^`exponent`.
pub fn labels(ticks: &[f64], exponent: i32) -> Vec<String> {
    let scale = 10f64.powi(-exponent);
    let scaled: Vec<f64> = ticks.iter().map(|t| t * scale).collect();
    let step = scaled
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(f64::INFINITY, f64::min);
    let decimals = if step.is_finite() && step > 0.0 {
        (-(step.log10() + 1e-9).floor()).max(0.0) as usize
    } else {
        scaled
            .first()
            .map(|v| {
                if *v == 0.0 {
                    0
                } else {
                    (2.0 - v.abs().log10().floor()).max(0.0) as usize
                }
            })
            .unwrap_or(0)
    };
    scaled
        .iter()
        .map(|v| minus(format!("{:.*}", decimals, v)))
        .collect()
}

/// Labels for log ticks: "10⁻³" for powers of ten outside [0.01, 1000], plain numbers otherwise.
/// When every tick is a power of ten and one of them needs "10ⁿ", all are written so.
pub fn log_labels(ticks: &[f64]) -> Vec<String> {
    let exponent = |t: f64| t.log10().round() as i32;
    let is_power = |t: f64| (t / 10f64.powi(exponent(t)) - 1.0).abs() < 1e-9;
    let all_powers = ticks.iter().all(|&t| is_power(t));
    let any_far = ticks
        .iter()
        .any(|&t| is_power(t) && !(-2..=3).contains(&exponent(t)));
    ticks
        .iter()
        .map(|&t| {
            let e = exponent(t);
            if is_power(t) && (!(-2..=3).contains(&e) || (all_powers && any_far)) {
                format!("10{}", superscript(e))
            } else {
                format_significant(t, 3)
            }
        })
        .collect()
}

/// A number with `digits` significant digits, no trailing zeros, scientific outside
/// [10⁻³, 10⁶), with a true minus sign.
pub fn format_significant(v: f64, digits: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return minus(format!("{v}"));
    }
    let e = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&e) {
        let mantissa = v / 10f64.powi(e);
        let m = trim(format!("{:.*}", digits.saturating_sub(1), mantissa));
        return minus(format!("{m}×10{}", superscript(e)));
    }
    let decimals = (digits as i32 - 1 - e).max(0) as usize;
    minus(trim(format!("{:.*}", decimals, v)))
}

fn trim(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Replaces the hyphen of negative numbers with the typographic minus sign.
fn minus(s: String) -> String {
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().any(|c| c != '0' && c != '.') => format!("−{rest}"),
        Some(rest) => rest.to_string(),
        None => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn is_round(v: f64, step: f64) -> bool {
        ((v / step) - (v / step).round()).abs() < 1e-9
    }

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        for &(lo, hi, target, degrees) in &[
            (0.5, 179.5, 6, true),
            (1.0, 179.0, 6, true),
            (-180.0, 180.0, 6, true),
            (0.0, 0.512, 5, false),
            (-0.37, 1.21, 6, false),
            (1e-6, 3.3e-6, 5, false),
            (1234.0, 5678.0, 5, false),
            (0.0, 12.0, 8, true),
        ] {
            let t = nice_ticks(lo, hi, target, degrees);
            assert!(
                t.len() >= 2 && t.len() <= 2 * target + 1,
                "{lo}..{hi}: {t:?}"
            );
            let step = t[1] - t[0];
            // equally spaced, inside the range, spaced by a round step
            for w in t.windows(2) {
                assert!(((w[1] - w[0]) - step).abs() < 1e-9 * step.abs().max(1.0));
            }
            assert!(t[0] >= lo - 1e-12 && *t.last().unwrap() <= hi + 1e-12);
            let mantissa = step / 10f64.powf(step.log10().floor());
            let round = [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-9)
                || (degrees && [15.0, 30.0, 45.0, 90.0, 180.0].contains(&step));
            assert!(round, "{lo}..{hi}: step {step}");
            for &v in &t {
                assert!(is_round(v, step), "{v} not a multiple of {step}");
            }
            // covering: no gap of more than one step at either end
            assert!(t[0] - lo < step + 1e-12 && hi - t.last().unwrap() < step + 1e-12);
        }
        // degrees prefer multiples of 30 over 20 or 50 on a half-turn
        assert_eq!(
            nice_ticks(0.5, 179.5, 6, true),
            vec![30.0, 60.0, 90.0, 120.0, 150.0]
        );
        assert_eq!(
            nice_ticks(-180.0, 180.0, 5, true),
            vec![-180.0, -90.0, 0.0, 90.0, 180.0]
        );
        assert_eq!(
            nice_ticks(0.0, 1.0, 5, false),
            vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
        );
    }

    #[test]
    fn labels_have_the_needed_decimals_and_a_true_minus() {
        assert_eq!(
            labels(&[-0.5, 0.0, 0.5, 1.0], 0),
            ["−0.5", "0.0", "0.5", "1.0"]
        );
        assert_eq!(labels(&[30.0, 60.0, 90.0], 0), ["30", "60", "90"]);
        assert_eq!(labels(&[0.0, 1e4, 2e4], 4), ["0", "1", "2"]);
        assert_eq!(labels(&[0.1, 0.2, 0.3], 0), ["0.1", "0.2", "0.3"]);
        assert_eq!(labels(&[0.0, 0.05, 0.1], 0), ["0.00", "0.05", "0.10"]);
        assert_eq!(labels(&[0.0, 2e-4, 4e-4], -4), ["0", "2", "4"]);
        assert_eq!(offset_exponent(0.0, 3.3e-6), -6);
        assert_eq!(offset_exponent(0.0, 0.5), 0);
        assert_eq!(offset_exponent(0.0, 25000.0), 4);
        assert_eq!(times_ten_to(-12), "×10⁻¹²");
        assert_eq!(format_significant(0.51234, 3), "0.512");
        assert_eq!(format_significant(-2.5e-5, 3), "−2.5×10⁻⁵");
        assert_eq!(format_significant(118.0, 3), "118");
        assert_eq!(log_ticks(1e-4, 1.0, 6), vec![1e-4, 1e-3, 1e-2, 1e-1, 1.0]);
        assert_eq!(log_ticks(0.15, 3.0, 6), vec![0.2, 0.5, 1.0, 2.0]);
        assert_eq!(log_labels(&[1e-4, 0.1, 1.0]), ["10⁻⁴", "10⁻¹", "10⁰"]);
        assert_eq!(log_labels(&[0.01, 0.1, 1.0]), ["0.01", "0.1", "1"]);
        assert_eq!(
            log_labels(&[2e-5, 1e-4, 5e-4]),
            ["2×10⁻⁵", "10⁻⁴", "5×10⁻⁴"]
        );
    }
}
