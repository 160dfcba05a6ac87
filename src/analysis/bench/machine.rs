//! The machine's limits and what a run costs it: a measured peak of fused multiply-adds
//! ([`fma_peak_f32`]), peak memory ([`peak_rss`]), and a least-squares fit of time against size
//! ([`linear_fit`]).

use crate::engine::cpu::lanes::{LANES, Pack, Real};
use rayon::prelude::*;
use std::time::Instant;

/// Measured peak of f32 fused multiply-adds per second on all rayon threads: each thread runs
/// 16 independent chains of [`LANES`]-wide FMAs, enough to keep the vector units busy.
pub fn fma_peak_f32(seconds: f64) -> f64 {
    const CHAINS: usize = 16;
    let threads = rayon::current_num_threads();
    let per_thread: Vec<f64> = (0..threads)
        .into_par_iter()
        .map(|_| {
            let mut acc = [Pack::<f32>::splat(1.0); CHAINS];
            let a = Pack::splat(std::hint::black_box(0.999_999f32));
            let b = Pack::splat(std::hint::black_box(1e-7f32));
            let mut iterations = 0u64;
            let start = Instant::now();
            while start.elapsed().as_secs_f64() < seconds {
                for _ in 0..1_000 {
                    for _ in 0..64 {
                        for x in acc.iter_mut() {
                            *x = x.mul_add(a, b);
                        }
                    }
                    // keeps the compiler from folding the chains
                    acc = std::hint::black_box(acc);
                }
                iterations += 64_000;
            }
            std::hint::black_box(&acc);
            (iterations * (CHAINS * LANES) as u64) as f64 / start.elapsed().as_secs_f64()
        })
        .collect();
    per_thread.iter().sum()
}

/// Resets the peak resident set size of this process (Linux: `5` into /proc/self/clear_refs).
pub fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Peak resident set size of this process since start or the last reset, bytes (Linux).
pub fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Least-squares line y = a + b x with its coefficient of determination: (a, b, R²).
pub fn linear_fit(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let syy: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    let b = sxy / sxx;
    let r2 = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        1.0
    };
    (my - b * mx, b, r2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_recovers_a_line() {
        let x = [1.0, 2.0, 4.0, 8.0];
        let y: Vec<f64> = x.iter().map(|v| 0.5 + 3.0 * v).collect();
        let (a, b, r2) = linear_fit(&x, &y);
        assert!((a - 0.5).abs() < 1e-12 && (b - 3.0).abs() < 1e-12 && (r2 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn peak_rss_is_read() {
        assert!(peak_rss().is_some_and(|b| b > 1 << 20));
    }
}
