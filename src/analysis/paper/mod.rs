//! Reproducing the seed paper (§3, Figs. 2, 5–8) in one call: the maps, the simulations, the
//! figures and a table of the paper's reported values beside drmap's ([`reproduce`], the
//! `drmap paper` command).
//!
//! What is reproduced, with the paper's arm (docs/conventions.md#presets) on its slice
//! (docs/conventions.md#slices):
//! - Fig. 5: DRMM and RMM of link 2 over q2, q4 ∈ 1…179°, drawn at a chosen resolution with the
//!   peaks of the paper's own 1° grid marked, for the inertia presets `paper` (I = m l²/3, which
//!   reproduces the paper's peaks) and `paper-rod` (I = m l²/12, whose DRMM peak moves).
//! - Fig. 7: the paper's "(DRME)z", `reach_2(z)`, against q2 at q4 = 130°.
//! - Fig. 6: how far link 2's tip rises in 0.2 s under the paper's §3.2 push (policy `drm-push`:
//!   hand acceleration 0, the unit null-space torque that pushes the tip hardest along +z),
//!   against q2 at q4 = 130°, beside Fig. 7 and with their Pearson correlation.
//! - Fig. 8: the arm at q4 = 130° and several q2 with the DRMEs of links 1–3 at their tips.
//! - Fig. 2: the dynamic manipulability ellipses (DMEs) beside the DRMEs of one configuration.
//!
//! The output folder holds `fig5_paper.png`, `fig5_paper-rod.png`, `fig7_drme_z.png`,
//! `fig6_displacement.png`, `fig6_vs_fig7.png`, `fig8_drme.png`, `fig2_dme_drme.png`, the Fig. 6/7
//! numbers as `fig6_fig7.csv`, `summary.md` and `summary.json` ([`Summary`]), and the maps as
//! NPY + `map.json` (docs/outputs.md#mapjson) under `maps/` (`paper`, `paper-1deg`, `paper-rod`,
//! `paper-rod-1deg`, `fig7-reach`), so they can be reused. [`map_pictures`] draws any map folder
//! (it is also what `drmap map --png` uses).
//!
//! Choices where the paper is silent: the pushes last 0.2 s from rest with RK4 steps of 1 ms,
//! one every 2° of q2 (1°, 3°, …, 179°); Fig. 2 is drawn at the DRMM peak; ellipses are drawn at
//! a round scale stated in the title. (DRME)z is an instantaneous acceleration, so it predicts the
//! rise of short pushes exactly (Δz = ½ (DRME)z t²; Pearson r ≈ 0.9999 after 0.02 s) and long ones
//! less well: after 0.2 s the tip has risen up to ~50 mm, the arm has changed shape and at small
//! q2 link 2's tip meets the edge of its workspace (links 1 and 2 aligned), and r ≈ 0.73. Both
//! are reported ([`PushSummary::pearson`], [`PushSummary::horizons`]).

mod arms;
mod maps;
mod pictures;
mod pushes;
mod summary;

pub use crate::export::pictures::{Figure, MapPictureOptions, map_pictures, read_map, unit_of};
pub use summary::{Horizon, PaperTimings, PeakRow, PushSummary, Summary};

use crate::error::{Error, Result};
use crate::export::pictures::sig;
use crate::export::plot::Colormap;
use crate::run::Backend;
use crate::slice::Slice;
use std::path::Path;
use std::time::Instant;

/// The DRMM peak of link 2 on the paper's 1° grid, as the paper reports it (q2, q4), degrees.
pub const PAPER_DRMM_PEAK: [f64; 2] = [118.0, 141.0];
/// The RMM peak of link 2 on the 1° grid, as the paper reports it (q2, q4), degrees.
pub const PAPER_RMM_PEAK: [f64; 2] = [90.0, 90.0];
/// Samples per axis of the paper's own grid (1…179° in 1° steps).
pub const PAPER_GRID: usize = 179;
/// The largest `resolution` accepted (4096² cells × 4 maps stay below 1 GiB in f32).
pub const MAX_RESOLUTION: usize = 4096;

/// What to reproduce, and how finely.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperOptions {
    /// Samples per axis of the Fig. 5 maps and heatmaps (the 1° grid is computed as well).
    pub resolution: usize,
    /// q4 of Figs. 6–8, degrees (the paper's 130°).
    pub q4: f64,
    /// The simulations of Fig. 6.
    pub pushes: Pushes,
    /// The q2 of the Fig. 8 drawings, degrees.
    pub arm_q2: Vec<f64>,
    /// The colour map of the heatmaps.
    pub colormap: Colormap,
}

/// The simulations of Fig. 6: where along q2 they start, how long they run and what they record.
#[derive(Debug, Clone, PartialEq)]
pub struct Pushes {
    /// Spacing along q2, whole degrees (q2 = 1°, 1° + step, … ≤ 179°, all on the 1° grid of
    /// Fig. 7).
    pub step: f64,
    /// Duration of each, s.
    pub duration: f64,
    /// Integration step (RK4), s.
    pub dt: f64,
    /// Earlier instants (s, below `duration`) at which the displacements are also taken, to show
    /// how the correlation with the instantaneous (DRME)z fades as the arm moves.
    pub horizons: Vec<f64>,
}

impl Default for PaperOptions {
    fn default() -> PaperOptions {
        PaperOptions {
            resolution: 512,
            q4: 130.0,
            pushes: Pushes {
                step: 2.0,
                duration: 0.2,
                dt: 1e-3,
                horizons: vec![0.02, 0.05, 0.1],
            },
            arm_q2: vec![30.0, 60.0, 90.0, 118.0, 150.0],
            colormap: Colormap::Viridis,
        }
    }
}

impl PaperOptions {
    /// Checks the options, naming the one that is wrong.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(Error::Argument(m));
        if !(2..=MAX_RESOLUTION).contains(&self.resolution) {
            return bad(format!(
                "resolution {}: expected 2…{MAX_RESOLUTION} samples per axis",
                self.resolution
            ));
        }
        if !(self.q4.is_finite() && self.q4 > 0.0 && self.q4 < 180.0) {
            return bad(format!("q4 = {}°: expected 0° < q4 < 180°", self.q4));
        }
        self.pushes.validate()?;
        if self.arm_q2.is_empty() || self.arm_q2.iter().any(|q| !q.is_finite()) {
            return bad("the Fig. 8 configurations need at least one finite q2".into());
        }
        Ok(())
    }
}

impl Pushes {
    /// Checks the settings, naming the one that is wrong.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(Error::Argument(m));
        if !(self.step >= 1.0 && self.step <= 178.0 && self.step.fract() == 0.0) {
            return bad(format!(
                "simulation spacing {}°: expected a whole number of degrees, 1…178, so that \
                 every run sits on the 1° grid of Fig. 7",
                self.step
            ));
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return bad(format!(
                "duration {} s: expected a positive time",
                self.duration
            ));
        }
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= self.duration) {
            return bad(format!(
                "dt {} s: expected 0 < dt ≤ the duration {} s",
                self.dt, self.duration
            ));
        }
        if let Some(h) = self
            .horizons
            .iter()
            .find(|&&h| !(h.is_finite() && h >= self.dt && h < self.duration))
        {
            return bad(format!(
                "horizon {h} s: expected dt ≤ horizon < the duration {} s",
                self.duration
            ));
        }
        Ok(())
    }
}

/// Where in the run we are, for progress messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Computing the maps of Figs. 5 and 7.
    Maps,
    /// Simulating the pushes of Fig. 6.
    Simulate,
    /// Drawing the figures.
    Plots,
}

/// The slice of Figs. 6–8: q2 = 1:179:`steps` at fixed `q4`, q1 = −q2/2, q3 = −(q2+q4)/2.
pub fn line_slice(q4: f64, steps: usize) -> Result<Slice> {
    Slice::parse(
        4,
        &[format!("q2=1:179:{steps}")],
        &[
            "q1=-q2/2".into(),
            format!("q3=-(q2+{q4})/2"),
            format!("q4={q4}"),
        ],
    )
}

/// The paper's configuration (rad) at (q2, q4) in degrees: [−q2/2, q2, −(q2+q4)/2, q4].
pub fn paper_config(q2: f64, q4: f64) -> [f64; 4] {
    [-q2 / 2.0, q2, -(q2 + q4) / 2.0, q4].map(f64::to_radians)
}

/// Pearson's correlation coefficient of two equally long series (NaN if either is constant).
pub fn pearson(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "series of different lengths");
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let (dx, dy) = (x - ma, y - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    sab / (saa * sbb).sqrt()
}

/// Reproduces the paper into `out` (created if missing) with `backend` computing the maps;
/// `progress` hears of each stage as it starts. Every file is written atomically.
///
/// The steps, in order: the maps of Figs. 5 and 7 (`maps::fig5_fig7_maps`), the table of
/// peaks (`maps::peak_table`), the Fig. 6 pushes (`pushes::fig6_pushes`, written as
/// `fig6_fig7.csv`), the pictures (`pictures::pictures`) and the summary
/// (`summary::write_summary`).
pub fn reproduce(
    backend: &mut dyn Backend,
    opts: &PaperOptions,
    out: &Path,
    progress: &mut dyn FnMut(Stage),
) -> Result<Summary> {
    opts.validate()?;
    let start = Instant::now();
    crate::export::atomic::create_folder(out)?;
    let info = backend.info();

    progress(Stage::Maps);
    let t = Instant::now();
    let maps = maps::fig5_fig7_maps(backend, opts, out)?;
    let maps_s = t.elapsed().as_secs_f64();
    let peaks = maps::peak_table(&maps.grid)?;

    progress(Stage::Simulate);
    let t = Instant::now();
    let push = pushes::fig6_pushes(opts, &maps)?;
    let simulate_s = t.elapsed().as_secs_f64();
    pushes::write_fig6_csv(out, &push)?;

    progress(Stage::Plots);
    let t = Instant::now();
    let figures = pictures::pictures(opts, out, &maps, &peaks, &push)?;
    let plots_s = t.elapsed().as_secs_f64();

    let summary = Summary {
        drmap_version: env!("CARGO_PKG_VERSION").into(),
        backend: info,
        resolution: opts.resolution,
        peaks,
        push,
        figures,
        maps: maps.folders,
        data: vec!["fig6_fig7.csv".into()],
        timings: PaperTimings {
            maps_s,
            simulate_s,
            plots_s,
            total_s: 0.0,
        },
    };
    summary::write_summary(out, summary, start)
}

/// The presets of Fig. 5, from the one preset list: the planar arms, the paper's inertia
/// (`paper`) and the uniform rod's (`paper-rod`).
fn presets() -> Vec<&'static str> {
    crate::load::presets::planar_names()
}

/// The moment of inertia of a preset of Fig. 5, as the titles write it.
fn inertia_of(preset: &str) -> &'static str {
    if preset == "paper-rod" {
        "I = m l²/12"
    } else {
        "I = m l²/3"
    }
}

/// The index (first) and value of the largest finite value; (0, NaN) if none is finite.
pub(crate) fn argmax(v: &[f64]) -> (usize, f64) {
    v.iter()
        .copied()
        .enumerate()
        .filter(|(_, x)| x.is_finite())
        .fold((0, f64::NAN), |(k, m), (i, x)| {
            if m.is_nan() || x > m { (i, x) } else { (k, m) }
        })
}

/// Degrees without a needless fraction: `118`, `90.5`.
pub(crate) fn fmt_deg(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{}", v.round())
    } else {
        sig(v, 6)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::indices::Ranks;

    #[test]
    fn pearson_of_lines_and_noise() {
        let a = [1.0, 2.0, 3.0, 4.0];
        assert!((pearson(&a, &[2.0, 4.0, 6.0, 8.0]) - 1.0).abs() < 1e-15);
        assert!((pearson(&a, &[8.0, 6.0, 4.0, 2.0]) + 1.0).abs() < 1e-15);
        assert!(pearson(&a, &[1.0, 1.0, 1.0, 1.0]).is_nan());
        // a symmetric bump is uncorrelated with the ramp under it
        assert!(pearson(&[-2.0, -1.0, 1.0, 2.0], &[1.0, 3.0, 3.0, 1.0]).abs() < 1e-15);
    }

    #[test]
    fn line_slice_is_the_paper_slice_at_fixed_q4() {
        let s = line_slice(130.0, 179).unwrap();
        for flat in [0u64, 89, 117, 178] {
            let q2 = s.coords(flat)[0];
            let q = s.config(flat);
            let expected = paper_config(q2, 130.0);
            for i in 0..4 {
                assert!((q[i] - expected[i]).abs() < 1e-12, "{flat} {i}");
            }
        }
        assert_eq!(s.coords(117), [118.0]);
    }

    #[test]
    fn units_carry_the_rank() {
        assert_eq!(unit_of("drmm_2", &Ranks::planar(4)), "(m s⁻²/(N m))²");
        assert_eq!(unit_of("drmm_1", &Ranks::planar(4)), "m s⁻²/(N m)");
        assert_eq!(unit_of("rmm_2", &Ranks::planar(4)), "m²");
        assert_eq!(unit_of("manip_1", &Ranks::planar(4)), "m");
        assert_eq!(unit_of("drmsi", &Ranks::planar(4)), "");
    }

    #[test]
    fn invalid_options_are_refused() {
        let ok = PaperOptions::default();
        assert!(ok.validate().is_ok());
        for (bad, what) in [
            (
                PaperOptions {
                    resolution: 1,
                    ..ok.clone()
                },
                "resolution",
            ),
            (
                PaperOptions {
                    q4: 180.0,
                    ..ok.clone()
                },
                "q4",
            ),
            (
                PaperOptions {
                    pushes: Pushes {
                        dt: 0.0,
                        ..ok.pushes.clone()
                    },
                    ..ok.clone()
                },
                "dt",
            ),
            (
                PaperOptions {
                    pushes: Pushes {
                        step: 2.5,
                        ..ok.pushes.clone()
                    },
                    ..ok.clone()
                },
                "simulation spacing 2.5°",
            ),
            (
                PaperOptions {
                    pushes: Pushes {
                        horizons: vec![0.05, 0.2],
                        ..ok.pushes.clone()
                    },
                    ..ok.clone()
                },
                "horizon 0.2 s",
            ),
            (
                PaperOptions {
                    arm_q2: vec![],
                    ..ok.clone()
                },
                "Fig. 8",
            ),
        ] {
            let e = bad.validate().unwrap_err().to_string();
            assert!(e.contains(what), "{e}");
        }
    }
}
