//! What an atlas found: the content of `summary.json` ([`Summary`]) and, as a document,
//! `summary.md` ([`Summary::markdown`]).

use super::home::Configuration;
use super::pages::LinkAtlas;
use super::sensitivity::Sensitivities;
use crate::export::pictures::{Figure, sig};
use crate::run::BackendInfo;
use serde::Serialize;
use std::fmt::Write as _;

/// Where the time went, seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct AtlasTimings {
    /// The sensitivity estimate.
    pub sensitivity_s: f64,
    /// Every map, computing and writing.
    pub maps_s: f64,
    /// Of that, the engines' own time (`compute_s` of each map.json).
    pub compute_s: f64,
    /// The pictures.
    pub pictures_s: f64,
    /// The whole atlas.
    pub total_s: f64,
}

/// What `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// drmap's version.
    pub drmap_version: String,
    /// The arm, as map.json describes it.
    pub robot: serde_json::Value,
    /// Who computed the maps.
    pub backend: BackendInfo,
    /// Samples per axis of each map.
    pub steps: usize,
    /// The home configuration, and whether it is the middle of the ranges or was given.
    pub home: Configuration,
    /// `middle of each joint's range` or `given (--at)`.
    pub home_is: String,
    /// Whether the hand is singular at home (then no DRME is drawn there).
    pub home_hand_singular: bool,
    /// The sensitivity estimate.
    pub sensitivity: Sensitivities,
    /// One entry per link that has a DRMM.
    pub links: Vec<LinkAtlas>,
    /// Metres of drawing per m s⁻²/(N m) of the DRMEs in every picture of the arm.
    pub drme_scale: f64,
    /// The pictures, in order.
    pub figures: Vec<Figure>,
    /// Where the time went.
    pub timings: AtlasTimings,
}

impl Summary {
    /// The summary as Markdown: the arm and home, the method, one row per link, the pictures
    /// and the timings.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        self.write_introduction(&mut s);
        self.write_links(&mut s);
        self.write_notes(&mut s);
        self.write_pictures_and_timings(&mut s);
        s
    }

    /// The title, the run's settings, the home and how the pairs were chosen.
    fn write_introduction(&self, s: &mut String) {
        let name = self.robot["name"].as_str().unwrap_or("arm");
        let _ = writeln!(s, "# Atlas of `{name}`\n");
        let task = self.robot["task"].as_str().unwrap_or("position");
        let _ = writeln!(
            s,
            "drmap {}, {} task. Maps of {} × {} samples on {} ({}, {}).\n",
            self.drmap_version,
            task,
            self.steps,
            self.steps,
            self.backend.backend,
            self.backend.adapter,
            self.backend.precision.name()
        );
        let _ = writeln!(
            s,
            "**Home** ({}): {}{}.\n",
            self.home_is,
            self.home.text,
            if self.home_hand_singular {
                " — the hand is singular there (the arm stretched), so no DRMM or DRME is \
                 defined at home"
            } else {
                ""
            }
        );
        let _ = writeln!(
            s,
            "**Pairs.** Each link's map is over the two joints its DRMM depends on most: the \
             sensitivity of drmm_j to joint k is the {} ({} of {} samples well conditioned, seed \
             {:#x}). The other joints stay at home.\n",
            self.sensitivity.method,
            self.sensitivity.well_conditioned,
            self.sensitivity.samples,
            self.sensitivity.seed
        );
    }

    /// The table of links, one row each, and how to read it.
    fn write_links(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "| link | rank | pair | sensitivities (q1…q{}) | peak | at | hand σ_r/σ₁ there | drmm at \
             home | map |",
            self.home.q.len()
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
        for l in &self.links {
            write_link_row(s, l);
        }
        let _ = writeln!(
            s,
            "\nSensitivities are given relative to the link's largest (÷ that value, in the \
             DRMM's unit); the pair's are bold. Angles in degrees, prismatic \
             joints in metres. The hand's σ_r/σ₁ at a peak (r the task's rank) near 0 says that \
             the peak lies beside a singularity of the hand, where the DRMM changes fast and \
             is undefined on the singularity itself.\n"
        );
    }

    /// A line per link that shares its point with another or whose map is zero to rounding.
    fn write_notes(&self, s: &mut String) {
        for l in &self.links {
            if let Some(other) = l.same_point_as {
                let _ = writeln!(
                    s,
                    "- Link {}'s point is link {other}'s (two joint origins coincide): the same \
                     DRMM and DRME.",
                    l.link
                );
            }
            if l.degenerate {
                let _ = writeln!(
                    s,
                    "- Link {}'s map is zero to rounding (its peak is below 10⁻⁶ of its median \
                     {} over random configurations): at this home a joint held still keeps the \
                     link's point from moving in the null space. Give another home with `--at`.",
                    l.link,
                    sig(
                        self.sensitivity
                            .links
                            .iter()
                            .find(|x| x.link == l.link)
                            .map_or(f64::NAN, |x| x.median),
                        3
                    )
                );
            }
        }
        if self
            .links
            .iter()
            .any(|l| l.same_point_as.is_some() || l.degenerate)
        {
            let _ = writeln!(s);
        }
    }

    /// The list of pictures and the timings.
    fn write_pictures_and_timings(&self, s: &mut String) {
        let _ = writeln!(s, "## Pictures\n");
        crate::analysis::report::write_figures(s, &self.figures);
        let t = &self.timings;
        let _ = writeln!(
            s,
            "\n## Timings\n\nsensitivities {:.2} s, maps {:.2} s (engine {:.2} s), pictures {:.2} s, \
             total {:.2} s.",
            t.sensitivity_s, t.maps_s, t.compute_s, t.pictures_s, t.total_s
        );
    }
}

/// One link's row: its pair, its sensitivities relative to the largest (the pair's bold), the
/// peak and where, the hand's condition there, the DRMM at home and the map's folder.
fn write_link_row(s: &mut String, l: &LinkAtlas) {
    let top = l.sensitivity.iter().copied().fold(0.0, f64::max);
    let sens = l
        .sensitivity
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let text = if top > 0.0 {
                format!("{:.2}", v / top)
            } else {
                "0".into()
            };
            if l.pair.contains(&k) {
                format!("**{text}**")
            } else {
                text
            }
        })
        .collect::<Vec<_>>()
        .join(" ");
    let (peak, at, condition) = match &l.peak {
        Some(p) => (
            format!("{} {}", sig(p.value, 4), l.unit),
            p.text.clone(),
            sig(p.hand_condition, 2),
        ),
        None => ("—".into(), "no finite cell".into(), "—".into()),
    };
    let _ = writeln!(
        s,
        "| {} | {} | {} × {} | {sens} (÷ {}) | {peak} | {at} | {condition} | {} | `{}/` |",
        l.link,
        l.rank,
        l.pair_names[0],
        l.pair_names[1],
        sig(top, 3),
        if l.at_home.is_finite() {
            sig(l.at_home, 4)
        } else {
            "NaN".into()
        },
        l.map
    );
}
