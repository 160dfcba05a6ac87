//! What a reproduction found: the content of `summary.json` ([`Summary`]) and, as a table of
//! the paper's reported values beside drmap's, `summary.md` ([`Summary::markdown`]).

use super::{argmax, fmt_deg, inertia_of};
use crate::error::Result;
use crate::export::pictures::{Figure, sig};
use crate::run::BackendInfo;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// One peak of the table: where the paper puts it and where drmap finds it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeakRow {
    /// `paper` or `paper-rod`.
    pub preset: String,
    /// `drmm_2` or `rmm_2`.
    pub map: String,
    /// The grid it was found on, e.g. "1° (179 × 179)".
    pub grid: String,
    /// The paper's reported (q2, q4), degrees; `None` where the paper reports nothing.
    pub paper_at: Option<[f64; 2]>,
    /// drmap's (q2, q4) of the largest value, degrees.
    pub at: [f64; 2],
    /// The largest value.
    pub value: f64,
    /// Its unit.
    pub unit: String,
    /// Whether drmap's peak is the paper's (`None` where the paper reports nothing).
    pub matches_paper: Option<bool>,
}

/// The Fig. 6 / Fig. 7 comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PushSummary {
    /// q4, degrees.
    pub q4: f64,
    /// The q2 of the simulations, degrees.
    pub q2: Vec<f64>,
    /// z displacement of link 2's tip after `duration`, m, per q2.
    pub tip_dz: Vec<f64>,
    /// `reach_2(z)` at rest, m s⁻² per N m, per q2 (from the Fig. 7 map).
    pub reach: Vec<f64>,
    /// The largest hand drift over the run, m, per q2.
    pub hand_drift: Vec<f64>,
    /// Pearson correlation of `tip_dz` and `reach`.
    pub pearson: f64,
    /// The largest hand drift over all runs and samples, m.
    pub max_hand_drift: f64,
    /// The same comparison at the earlier instants of [`super::Pushes::horizons`], in time order.
    pub horizons: Vec<Horizon>,
    /// Simulated time, s.
    pub duration: f64,
    /// RK4 step, s.
    pub dt: f64,
}

/// The Fig. 6 displacements at one instant of the pushes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Horizon {
    /// Time since the start of the push, s.
    pub t: f64,
    /// z displacement of link 2's tip at `t`, m, per q2.
    pub tip_dz: Vec<f64>,
    /// Pearson correlation of `tip_dz` with (DRME)z.
    pub pearson: f64,
}

/// Seconds spent.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PaperTimings {
    /// Computing and writing the maps.
    pub maps_s: f64,
    /// The Fig. 6 simulations.
    pub simulate_s: f64,
    /// Drawing and writing the pictures.
    pub plots_s: f64,
    /// Everything.
    pub total_s: f64,
}

/// What a reproduction found: the content of `summary.json` (and, as a table, `summary.md`).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// drmap's version.
    pub drmap_version: String,
    /// The backend that computed the maps.
    pub backend: BackendInfo,
    /// Samples per axis of the Fig. 5 heatmaps.
    pub resolution: usize,
    /// The peaks of DRMM₂ and RMM₂ on the 1° grid, both presets.
    pub peaks: Vec<PeakRow>,
    /// Fig. 6 against Fig. 7.
    pub push: PushSummary,
    /// The pictures, in the order written.
    pub figures: Vec<Figure>,
    /// The map folders (NPY + map.json), relative to the output folder.
    pub maps: Vec<String>,
    /// Other data files (CSV), relative to the output folder.
    pub data: Vec<String>,
    /// Where the time went.
    pub timings: PaperTimings,
}

impl Summary {
    /// The summary as a Markdown document: the table of reported against reproduced values,
    /// the run's settings and the files.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        self.write_introduction(&mut s);
        for p in &self.peaks {
            write_peak_row(&mut s, p);
        }
        self.push.write_rows(&mut s);
        self.write_files(&mut s);
        s
    }

    /// The title, the arm and the run's settings, and the table's header.
    fn write_introduction(&self, s: &mut String) {
        let b = &self.backend;
        let _ = writeln!(s, "# drmap paper: the seed paper's §3 reproduced\n");
        let _ = writeln!(
            s,
            "4-link arm, l = 0.3 m, m = 1 kg, com = 0.15 m, friction 2 N m s/rad; slice q1 = −q2/2, \
             q3 = −(q2+q4)/2. Maps on **{}** ({}, {}); peaks on the paper's 1° grid (179 × 179), \
             heatmaps at {r} × {r}.\n",
            b.backend,
            b.adapter,
            b.precision.name(),
            r = self.resolution
        );
        let _ = writeln!(s, "| quantity | paper | drmap | agrees |");
        let _ = writeln!(s, "|---|---|---|---|");
    }
    /// The time spent, the figures and the data files.
    fn write_files(&self, s: &mut String) {
        let t = &self.timings;
        let _ = writeln!(
            s,
            "\nTime: {:.2} s in all ({:.2} s maps, {:.2} s simulations, {:.2} s pictures).\n",
            t.total_s, t.maps_s, t.simulate_s, t.plots_s
        );
        let _ = writeln!(s, "## Figures\n");
        crate::analysis::report::write_figures(s, &self.figures);
        let _ = writeln!(s, "\n## Data\n");
        for m in &self.maps {
            let _ = writeln!(s, "- `{m}/`: NPY maps with map.json");
        }
        for d in &self.data {
            let _ = writeln!(s, "- `{d}`");
        }
    }
}

/// One row of the table: a peak of DRMM₂ or RMM₂ on the 1° grid, the paper's and drmap's.
fn write_peak_row(s: &mut String, p: &PeakRow) {
    let inertia = inertia_of(&p.preset);
    let name = if p.map.starts_with("drmm") {
        "DRMM₂"
    } else {
        "RMM₂"
    };
    let paper = p.paper_at.map_or_else(
        || {
            if p.preset == "paper-rod" && p.map.starts_with("drmm") {
                "— (about (144°, 149°): docs/conventions.md#presets)".to_string()
            } else {
                "—".to_string()
            }
        },
        |[a, c]| format!("({a}°, {c}°)"),
    );
    let agrees = match p.matches_paper {
        Some(true) => "yes",
        Some(false) => "**no**",
        None => "—",
    };
    let _ = writeln!(
        s,
        "| {name} peak (q2, q4), `{}` ({inertia}) | {paper} | ({}°, {}°), {} = {} {} | {agrees} |",
        p.preset,
        fmt_deg(p.at[0]),
        fmt_deg(p.at[1]),
        name,
        sig(p.value, 4),
        p.unit
    );
}

impl PushSummary {
    /// The rows of the table on Figs. 6 and 7: the correlation after each push duration, where
    /// each curve peaks, and the hand's drift.
    fn write_rows(&self, s: &mut String) {
        // Fig. 6: the paper says only that the rise of link 2's tip "shows a trend similar" to
        // (DRME)z; it gives no number to pass or fail. What was measured: r after each push
        // duration, and where each curve peaks.
        let curves: Vec<(f64, &[f64], f64)> = self
            .horizons
            .iter()
            .map(|h| (h.t, h.tip_dz.as_slice(), h.pearson))
            .chain(std::iter::once((
                self.duration,
                self.tip_dz.as_slice(),
                self.pearson,
            )))
            .collect();
        let q2_at = |k: usize| fmt_deg(self.q2.get(k).copied().unwrap_or(f64::NAN));
        let rs: Vec<String> = curves
            .iter()
            .map(|(t, _, r)| format!("{t} s: {r:.4}"))
            .collect();
        let _ = writeln!(
            s,
            "| Fig. 6 vs Fig. 7 at q4 = {}°, {} runs: Pearson r of Δz(tip 2) after each push duration and (DRME)z | \"shows a trend similar\" (no number) | {} | — |",
            fmt_deg(self.q4),
            self.q2.len(),
            rs.join(", ")
        );
        let (kr, r) = argmax(&self.reach);
        let peaks: Vec<String> = curves
            .iter()
            .map(|(t, dz, _)| {
                let (k, v) = argmax(dz);
                format!("Δz after {t} s: {}° ({:.3} mm)", q2_at(k), v * 1e3)
            })
            .collect();
        let _ = writeln!(
            s,
            "| where each curve peaks (q2) | — | (DRME)z: {}° ({} m s⁻² per N m); {} | — |",
            q2_at(kr),
            sig(r, 4),
            peaks.join("; ")
        );
        let _ = writeln!(
            s,
            "| largest hand drift during the pushes ({} s, dt = {} s) | 0 (hand acceleration 0) | {:.3e} m | {} |",
            self.duration,
            self.dt,
            self.max_hand_drift,
            if self.max_hand_drift < 1e-6 {
                "yes (< 1e-6 m)"
            } else {
                "**no**"
            }
        );
    }
}

/// The summary: its total time, then `summary.md` and `summary.json` in `out`.
pub(super) fn write_summary(out: &Path, mut summary: Summary, start: Instant) -> Result<Summary> {
    summary.timings.total_s = start.elapsed().as_secs_f64();
    crate::analysis::report::write_summary(out, &summary.markdown(), &summary)?;
    Ok(summary)
}
