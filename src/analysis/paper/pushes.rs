//! Fig. 6, the pushes ([`fig6_pushes`]): the paper's §3.2 experiment simulated along q2 at
//! the chosen q4, the rise of link 2's tip beside Fig. 7's (DRME)z, written as `fig6_fig7.csv`.

use super::maps::PaperMaps;
use super::summary::{Horizon, PushSummary};
use super::{PaperOptions, Pushes, paper_config, pearson};
use crate::algorithm::Frames;
use crate::analysis::simulate::{Policy, simulate};
use crate::error::Result;
use crate::export::atomic::write_bytes;
use crate::model::Model;
use crate::model::planar::Robot;
use nalgebra::{DVector, Vector3};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// Fig. 6, the pushes: one `drm-push` run from rest every `opts.pushes.step` degrees of q2 at
/// q4 = `opts.q4` (in parallel), the rise of link 2's tip after `opts.pushes.duration` and at
/// each of its `horizons`, the hand's drift, and their correlation with Fig. 7's (DRME)z.
pub(super) fn fig6_pushes(opts: &PaperOptions, maps: &PaperMaps) -> Result<PushSummary> {
    let mut q2s = Vec::new();
    let mut q2 = 1.0;
    while q2 <= 179.0 + 1e-9 {
        q2s.push(q2);
        q2 += opts.pushes.step;
    }
    let robot = Robot::preset("paper")?.model()?;
    let mut times = opts.pushes.horizons.clone();
    times.sort_by(f64::total_cmp);
    times.push(opts.pushes.duration);
    let runs: Vec<(Vec<f64>, f64)> = q2s
        .par_iter()
        .map(|&q2| push_run(&robot, q2, opts, &times))
        .collect::<Result<_>>()?;
    let (reach_axis, reach_values) = (&maps.reach_axis, &maps.reach_values);
    let reach_at = |q2: f64| {
        // the Fig. 7 sample at q2 (the 1° grid holds every whole degree, and the runs are whole
        // degrees apart from 1°)
        let k = ((q2 - reach_axis.from) / reach_axis.spacing()).round() as usize;
        reach_values[k.min(reach_values.len() - 1)]
    };
    let reach: Vec<f64> = q2s.iter().map(|&q| reach_at(q)).collect();
    let dz_at = |k: usize| -> Vec<f64> { runs.iter().map(|r| r.0[k]).collect() };
    let tip_dz = dz_at(times.len() - 1);
    let horizons = (0..times.len() - 1)
        .map(|k| {
            let tip_dz = dz_at(k);
            Horizon {
                t: times[k],
                pearson: pearson(&tip_dz, &reach),
                tip_dz,
            }
        })
        .collect();
    let hand_drift: Vec<f64> = runs.iter().map(|r| r.1).collect();
    Ok(PushSummary {
        q4: opts.q4,
        pearson: pearson(&tip_dz, &reach),
        max_hand_drift: hand_drift.iter().copied().fold(0.0, f64::max),
        horizons,
        q2: q2s,
        tip_dz,
        reach,
        hand_drift,
        duration: opts.pushes.duration,
        dt: opts.pushes.dt,
    })
}

/// The Fig. 6 / Fig. 7 numbers as `fig6_fig7.csv`: q2, the tip's rise, (DRME)z, the hand's drift.
pub(super) fn write_fig6_csv(out: &Path, push: &PushSummary) -> Result<()> {
    let mut csv = String::from("q2_deg,tip2_dz_m,reach_2_z,hand_drift_m\n");
    for k in 0..push.q2.len() {
        let _ = writeln!(
            csv,
            "{},{:e},{:e},{:e}",
            push.q2[k], push.tip_dz[k], push.reach[k], push.hand_drift[k]
        );
    }
    write_bytes(&out.join("fig6_fig7.csv"), csv.as_bytes())
}

/// One Fig. 6 run from rest at (q2, q4): the z rise of link 2's tip at each of `times` (the
/// sample nearest to each) and the largest distance of the hand from where it started, in m.
fn push_run(model: &Model, q2: f64, opts: &PaperOptions, times: &[f64]) -> Result<(Vec<f64>, f64)> {
    crate::interrupt::check()?;
    let q0 = paper_config(q2, opts.q4);
    let policy = Policy::DrmPush {
        link: 2,
        dir: Vector3::z(),
        hand_acc: DVector::zeros(3),
    };
    let Pushes { duration, dt, .. } = opts.pushes;
    let traj = simulate(model, &q0, &[0.0; 4], policy, duration, dt)?;
    let start = Frames::new(model, &q0);
    let mut drift: f64 = 0.0;
    for s in &traj.samples {
        let frames = Frames::new(model, &s.state.q);
        drift = drift.max((frames.point(model, 4) - start.point(model, 4)).norm());
    }
    let dz = times
        .iter()
        .map(|&t| {
            let s = traj
                .samples
                .iter()
                .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
                .expect("a trajectory has its initial sample");
            Frames::new(model, &s.state.q).point(model, 2).z - start.point(model, 2).z
        })
        .collect();
    Ok((dz, drift))
}
