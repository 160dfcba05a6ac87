//! What several integration tests share (each test crate compiles this module and uses part of
//! it, hence the allowance).
#![allow(dead_code)]

use drmap::engine::Job;
use drmap::indices::{IndexOptions, Kind, Measure, Quantity};
use drmap::model::{HandAxes, Model, Task};
use drmap::slice::Slice;
use rand::Rng;
use std::path::Path;

/// Every quantity the arm has, on every link that has it, less what only the reference
/// computes: the hand's manip and dynmanip under a pose task below rank 6, and the hand's
/// minsv and invcond under any pose task (six rows).
pub fn fast_path_quantities(model: &Model) -> Vec<Quantity> {
    let ranks = model.ranks();
    let mut q: Vec<Quantity> = Kind::ALL
        .iter()
        .filter_map(|&k| Quantity::select(ranks, &[k], &[]).ok())
        .flatten()
        .collect();
    if model.task == Task::Pose {
        q.retain(|q| {
            let hand =
                matches!(q.kind.family(), Kind::Manip | Kind::Dynmanip) && q.link == model.n();
            !(hand && (ranks.task < 6 || q.kind.measure() != Measure::Product))
        });
    }
    q
}

/// The hand's manip and dynmanip and their minsv and invcond, of the rows `hand_axes` takes;
/// None where that part has rank 0.
pub fn hand_menu(model: &Model, hand_axes: HandAxes) -> Option<Vec<Quantity>> {
    let n = model.n();
    if model.ranks().for_axes(hand_axes).manip[n - 1] == 0 {
        return None;
    }
    let kinds = [Kind::Manip, Kind::Dynmanip].into_iter().flat_map(|k| {
        [
            k,
            Kind::of(k, Measure::Minsv),
            Kind::of(k, Measure::Invcond),
        ]
    });
    Some(kinds.map(|kind| Quantity { kind, link: n }).collect())
}

/// The job of `quantities` (a [`hand_menu`]) on `slice`, the hand's indices of the rows
/// `hand_axes` takes.
pub fn hand_axes_job(
    model: &Model,
    slice: Slice,
    quantities: Vec<Quantity>,
    hand_axes: HandAxes,
) -> Job {
    Job::builder(model.clone(), slice)
        .quantities(quantities)
        .options(IndexOptions {
            hand_axes,
            ..IndexOptions::default()
        })
        .build()
        .unwrap()
}

/// A slice over `axes` random joints (1…3), the ranges a little wider than the limits so that
/// some cells fall outside, the other joints at random constants or expressions of the first
/// axis (tests/chain.rs and tests/doc_figures.rs draw the same slices from the same seeds).
pub fn random_slice(rng: &mut impl Rng, model: &Model, axes: usize, steps: usize) -> Slice {
    let n = model.n();
    let mut joints: Vec<usize> = (1..=n).collect();
    for i in (1..n).rev() {
        joints.swap(i, rng.random_range(0..=i));
    }
    let swept = &joints[..axes];
    let spec = swept
        .iter()
        .map(|&k| {
            let j = &model.joints[k - 1];
            let [lo, hi] = j.sample_range();
            let (lo, hi) = (j.to_user(lo) * 1.1, j.to_user(hi) * 1.1);
            format!("q{k}={lo}:{hi}:{steps}")
        })
        .collect::<Vec<_>>();
    let set = joints[axes..]
        .iter()
        .map(|&k| {
            let j = &model.joints[k - 1];
            let [lo, hi] = j.sample_range();
            let v = j.to_user(rng.random_range(lo..hi)) * 0.8;
            if rng.random_bool(0.3) {
                format!("q{k}={v}+0.25*q{}", swept[0])
            } else {
                format!("q{k}={v}")
            }
        })
        .collect::<Vec<_>>();
    Slice::parse(n, &spec, &set).unwrap()
}

/// Runs drmap with `args` and `--out out`, and asserts a refusal: exit status 1 and one line of
/// standard error that starts `Error:`. Returns that standard error, for the caller's own
/// checks (what it names, that nothing was written).
pub fn refusal(args: &[&str], out: &Path) -> String {
    let output = assert_cmd::Command::cargo_bin("drmap")
        .unwrap()
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
    assert!(
        stderr.starts_with("Error:") && stderr.trim_end().lines().count() == 1,
        "{args:?}: {stderr}"
    );
    stderr
}
