//! `global` (docs/tracking.md#global): the best configurations over the whole path, for planar
//! arms.
//!
//! 1. **Self-motion sets.** At every path sample, the first n − 2 joints run over a grid of
//!    G values each, −180° + i·360°/G; the last two joints put the hand on the sample by the
//!    closed-form inverse kinematics of a 2-link arm ([`two_link_ik`]), both elbow branches.
//!    A grid cell and a branch is a *state*; where the sample is out of the last two links'
//!    reach, the state is invalid.
//! 2. **One dense batch.** Every valid state of every sample is evaluated by the planar CPU twin
//!    of the map engine ([`crate::run::eval::planar_closed_form`], f64, all cores). The GPU
//!    engine samples affine slices of configuration space, and inverse kinematics is not
//!    affine, so it cannot take this batch.
//! 3. **Dynamic programming.** [`optimum`] maximises Σ w over the samples among the sequences
//!    of states in which no joint moves more than `max_step` between consecutive samples
//!    (angles compared modulo 360°). The grid spacing is at most `max_step`, so the redundant
//!    joints can move by whole cells.
//! 4. **Refinement by the gradient.** Each sample's state is improved by null-space gradient
//!    ascent on its self-motion set ([`refine`]), no joint leaving the state by more than one
//!    grid spacing; a sample whose refined configuration would break `max_step` with a
//!    neighbour is moved back towards its grid state until it does not.

use super::hand::{Hand, max_change};
use super::objective::Objective;
use super::path::HandPath;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::model::planar::Robot;
use crate::run::Job;
use crate::run::eval::planar_closed_form;
use crate::run::gradient::Gradient;
use crate::slice::Slice;
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// The most configurations one `global` run evaluates (samples × states).
pub const MAX_CONFIGS: usize = 1 << 27;

/// Slack of angle comparisons, rad.
const SLACK: f64 = 1e-9;

/// The grid of the redundant joints.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Grid {
    /// Number of joints on the grid, n − 2.
    pub redundant: usize,
    /// Values per joint, G.
    pub steps: usize,
    /// 360°/G, rad.
    pub spacing: f64,
    /// Cells a redundant joint may move between samples: ⌊max_step / spacing⌋.
    pub window: usize,
}

impl Grid {
    /// The grid of an n-joint arm for `max_step` (rad): G = ⌈360°/max_step⌉ values per joint
    /// unless `steps` is given, which must keep the spacing within `max_step`.
    pub fn new(n: usize, max_step: f64, steps: Option<usize>) -> Result<Grid> {
        let fewest = (TAU / max_step - 1e-9).ceil() as usize;
        let steps = match steps {
            None => fewest,
            Some(g) if g >= fewest.max(2) => g,
            Some(g) => {
                return Err(Error::Argument(format!(
                    "--grid {g}: {:.4}° between grid values is more than --max-step {}°, so the \
                     redundant joints could never move from one value to the next; use at least \
                     {}",
                    360.0 / g as f64,
                    max_step.to_degrees(),
                    fewest.max(2)
                )));
            }
        };
        let spacing = TAU / steps as f64;
        Ok(Grid {
            redundant: n - 2,
            steps,
            spacing,
            window: ((max_step + SLACK) / spacing).floor() as usize,
        })
    }

    /// Grid cells, Gⁿ⁻².
    pub fn cells(&self) -> usize {
        self.steps.pow(self.redundant as u32)
    }

    /// States per sample: cells × 2 branches.
    pub fn states(&self) -> usize {
        2 * self.cells()
    }

    /// Value i of a grid joint, rad.
    pub fn value(&self, i: usize) -> f64 {
        -PI + i as f64 * self.spacing
    }

    /// The grid index of every redundant joint of a cell (C order, q₁ first).
    pub fn unravel(&self, cell: usize) -> Vec<usize> {
        let mut idx = vec![0; self.redundant];
        let mut rest = cell;
        for a in (0..self.redundant).rev() {
            idx[a] = rest % self.steps;
            rest /= self.steps;
        }
        idx
    }

    /// The cells within `window` of `cell` along every redundant joint (wrapping around).
    fn neighbours(&self, cell: usize) -> Vec<usize> {
        let idx = self.unravel(cell);
        let g = self.steps;
        let per_axis: Vec<usize> = if 2 * self.window + 1 >= g {
            (0..g).collect()
        } else {
            (0..=2 * self.window).collect()
        };
        let mut out = vec![0usize];
        for a in 0..self.redundant {
            let mut next = Vec::with_capacity(out.len() * per_axis.len());
            for &c in &out {
                for &o in &per_axis {
                    let i = if 2 * self.window + 1 >= g {
                        o
                    } else {
                        (idx[a] + g + o - self.window) % g
                    };
                    next.push(c * g + i);
                }
            }
            out = next;
        }
        out
    }
}

/// a − b wrapped into [−π, π].
pub fn wrapped(a: f64, b: f64) -> f64 {
    let d = a - b;
    d - TAU * (d / TAU).round()
}

/// The largest joint change between two configurations, angles compared modulo 2π.
pub fn max_wrapped_change(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| wrapped(*x, *y).abs())
        .fold(0.0, f64::max)
}

/// The last two joints of a planar arm that put its hand at (y, z) given the others (`lead`,
/// rad): both elbow branches, [q_{n−1} with q_n ≥ 0, with q_n ≤ 0], `None` out of the last two
/// links' reach. Angles in (−π, π].
pub fn two_link_ik(robot: &Robot, lead: &[f64], target: [f64; 2]) -> [Option<[f64; 2]>; 2] {
    let n = robot.n();
    let (mut y, mut z, mut theta) = (0.0, 0.0, 0.0);
    for i in 0..n - 2 {
        theta += lead[i];
        y -= robot.links[i].length * theta.sin();
        z += robot.links[i].length * theta.cos();
    }
    let (a, b) = (robot.links[n - 2].length, robot.links[n - 1].length);
    let (dy, dz) = (target[0] - y, target[1] - z);
    let c = (dy * dy + dz * dz - a * a - b * b) / (2.0 * a * b);
    if c.is_nan() || c.abs() > 1.0 + 1e-12 || (dy == 0.0 && dz == 0.0) {
        return [None, None];
    }
    let elbow = c.clamp(-1.0, 1.0).acos();
    let phi = (-dy).atan2(dz);
    [elbow, -elbow].map(|qn| {
        let psi = (b * qn.sin()).atan2(a + b * qn.cos());
        Some([wrapped(phi - psi - theta, 0.0), qn])
    })
}

/// The states of one path sample: every state's configuration (n values, NaN where invalid)
/// and objective (NaN where invalid or undefined).
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    /// states × n joint values, rad.
    pub q: Vec<f64>,
    /// The objective of each state.
    pub w: Vec<f64>,
}

impl Layer {
    /// Number of joints.
    fn n(&self) -> usize {
        self.q.len() / self.w.len()
    }

    /// The configuration of state `s`.
    pub fn config(&self, s: usize) -> &[f64] {
        let n = self.n();
        &self.q[s * n..(s + 1) * n]
    }

    /// Whether state `s` can be on the path.
    pub fn valid(&self, s: usize) -> bool {
        self.w[s].is_finite()
    }
}

/// The configurations of every state of a sample at `target` (y, z); w left NaN.
pub fn states(robot: &Robot, grid: &Grid, target: [f64; 2]) -> Layer {
    let n = robot.n();
    let mut q = vec![f64::NAN; grid.states() * n];
    for cell in 0..grid.cells() {
        let lead: Vec<f64> = grid.unravel(cell).iter().map(|&i| grid.value(i)).collect();
        for (b, solution) in two_link_ik(robot, &lead, target).into_iter().enumerate() {
            if let Some(last) = solution {
                let s = 2 * cell + b;
                q[s * n..s * n + n - 2].copy_from_slice(&lead);
                q[s * n + n - 2..s * n + n].copy_from_slice(&last);
            }
        }
    }
    Layer {
        w: vec![f64::NAN; grid.states()],
        q,
    }
}

/// Fills in w of every valid state of `layers` on the planar CPU twin, one dense batch (in
/// parallel chunks) of all their configurations.
pub fn evaluate(job: &Job, layers: &mut [Layer]) -> Result<usize> {
    let mut configs: Vec<(usize, usize)> = Vec::new();
    for (k, layer) in layers.iter().enumerate() {
        for s in 0..layer.w.len() {
            if layer.config(s)[0].is_finite() {
                configs.push((k, s));
            }
        }
    }
    let values: Vec<f64> = configs
        .par_chunks(1 << 14)
        .map(|chunk| {
            let qs: Vec<Vec<f64>> = chunk
                .iter()
                .map(|&(k, s)| layers[k].config(s).to_vec())
                .collect();
            planar_closed_form(job, &qs)
        })
        .collect::<Result<Vec<Vec<f64>>>>()?
        .concat();
    for (&(k, s), &w) in configs.iter().zip(&values) {
        layers[k].w[s] = w;
    }
    Ok(configs.len())
}

/// The sequence of states, one per sample, that maximises Σ w with no joint moving more than
/// `max_step` (rad, modulo 2π) between consecutive samples, and that sum; `Err(k)` where no such
/// sequence reaches sample k (0-based).
pub fn optimum(
    grid: &Grid,
    layers: &[Layer],
    max_step: f64,
) -> std::result::Result<(Vec<usize>, f64), usize> {
    let states = grid.states();
    let n = grid.redundant + 2;
    let start: Vec<f64> = (0..states)
        .map(|s| {
            if layers[0].valid(s) {
                layers[0].w[s]
            } else {
                f64::NEG_INFINITY
            }
        })
        .collect();
    if start.iter().all(|x| *x == f64::NEG_INFINITY) {
        return Err(0);
    }
    let mut score = start;
    let mut back: Vec<Vec<u32>> = Vec::with_capacity(layers.len());
    for (k, layer) in layers.iter().enumerate().skip(1) {
        let before = &layers[k - 1];
        let (next, from): (Vec<f64>, Vec<u32>) = (0..states)
            .into_par_iter()
            .map(|s| {
                if !layer.valid(s) {
                    return (f64::NEG_INFINITY, u32::MAX);
                }
                let q = layer.config(s);
                let mut best = (f64::NEG_INFINITY, u32::MAX);
                for cell in grid.neighbours(s / 2) {
                    for p in [2 * cell, 2 * cell + 1] {
                        if score[p] <= best.0 {
                            continue;
                        }
                        let qp = before.config(p);
                        if wrapped(q[n - 2], qp[n - 2]).abs() <= max_step + SLACK
                            && wrapped(q[n - 1], qp[n - 1]).abs() <= max_step + SLACK
                        {
                            best = (score[p], p as u32);
                        }
                    }
                }
                (best.0 + layer.w[s], best.1)
            })
            .unzip();
        if next.iter().all(|x| *x == f64::NEG_INFINITY) {
            return Err(k);
        }
        score = next;
        back.push(from);
    }
    let (mut s, total) = score
        .iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |best, (s, &v)| {
            if v > best.1 { (s, v) } else { best }
        });
    let mut path = vec![s];
    for from in back.iter().rev() {
        s = from[s] as usize;
        path.push(s);
    }
    path.reverse();
    Ok((path, total))
}

/// Null-space gradient ascent from `start` on the self-motion set of `target`, no joint moving
/// more than `radius` from `start`: steps along (I − J⁺J)∇w, each put back on the target by
/// Newton's correction and kept only if it raises w.
pub fn refine(
    hand: &Hand,
    grad: &Gradient,
    start: &[f64],
    target: &nalgebra::Vector3<f64>,
    radius: f64,
) -> Vec<f64> {
    let mut q = start.to_vec();
    let mut w = grad.value(&q);
    if !w.is_finite() {
        return q;
    }
    let mut reach = radius / 4.0;
    for _ in 0..60 {
        let (_, g) = grad.value_and_gradient(&q);
        let (jac, _) = hand.jacobian(&q);
        let d = hand.null_projector(&jac, &hand.pinv(&jac)) * nalgebra::DVector::from_vec(g);
        let top = d.amax();
        if !(top.is_finite() && top > 0.0) {
            break;
        }
        let mut step = reach.min(radius) / top;
        let mut moved = false;
        for _ in 0..16 {
            let trial: Vec<f64> = q.iter().zip(d.iter()).map(|(a, b)| a + step * b).collect();
            let (trial, _, ok) = hand.correct(&trial, target);
            if ok && max_change(&trial, start) <= radius {
                let wt = grad.value(&trial);
                if wt > w {
                    let gained = wt - w;
                    q = trial;
                    w = wt;
                    moved = gained > 1e-13 * w.abs();
                    reach = 2.0 * step * top;
                    break;
                }
            }
            step *= 0.5;
        }
        if !moved {
            break;
        }
    }
    q
}

/// What `global` did, for its report.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GlobalReport {
    /// The grid of the redundant joints.
    pub grid: Grid,
    /// Configurations evaluated in the batch.
    pub evaluated: usize,
    /// Mean w along the path of the dynamic programme (grid states).
    pub grid_mean: f64,
    /// Mean w after the refinement.
    pub refined_mean: f64,
    /// The largest joint change the refinement made, rad.
    pub largest_change: f64,
    /// Samples moved back towards their grid state to keep `max_step`.
    pub held_back: usize,
}

/// Unwraps a sequence of configurations so that no joint jumps by more than π between samples.
fn unwrap(qs: &mut [Vec<f64>]) {
    for k in 1..qs.len() {
        let (before, rest) = qs.split_at_mut(k);
        let prev = &before[k - 1];
        for (x, p) in rest[0].iter_mut().zip(prev) {
            *x = p + wrapped(*x, *p);
        }
    }
}

/// `global` on a planar arm: its own start, the best grid sequence under `max_step` (rad),
/// refined by the gradient. Returns q at every sample and the report.
///
/// The steps, in order: the grid (`grid_for`), every sample's states evaluated in one batch
/// (`evaluated_layers`), the best sequence of states ([`optimum`]), each sample refined
/// ([`refine`]), then held back where the refinement broke `max_step` (`hold_back`).
pub fn global(
    model: &Model,
    objective: &Objective,
    hand: &Hand,
    grad: &Gradient,
    path: &HandPath,
    max_step: f64,
    steps: Option<usize>,
) -> Result<(Vec<Vec<f64>>, GlobalReport)> {
    let (robot, grid) = grid_for(model, path, max_step, steps)?;
    let (layers, evaluated) = evaluated_layers(model, &robot, objective, &grid, path)?;
    let (best, _) = optimum(&grid, &layers, max_step).map_err(|k| {
        Error::Argument(format!(
            "--method global: no sequence of grid states reaches {} without a joint moving more \
             than --max-step {}° between samples; raise --max-step or sample the path more \
             finely",
            path.describe(k),
            max_step.to_degrees()
        ))
    })?;
    let mut on_grid: Vec<Vec<f64>> = best
        .iter()
        .zip(&layers)
        .map(|(&s, layer)| layer.config(s).to_vec())
        .collect();
    unwrap(&mut on_grid);
    let grid_w: Vec<f64> = best.iter().zip(&layers).map(|(&s, l)| l.w[s]).collect();
    let refined: Vec<Vec<f64>> = on_grid
        .par_iter()
        .zip(&path.points)
        .map(|(q, p)| refine(hand, grad, q, p, grid.spacing))
        .collect();
    let (q, held_back) = hold_back(hand, path, &on_grid, &refined, max_step);
    let refined_w: Vec<f64> = q.iter().map(|x| grad.value(x)).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let report = GlobalReport {
        grid,
        evaluated,
        grid_mean: mean(&grid_w),
        refined_mean: mean(&refined_w),
        largest_change: q
            .iter()
            .zip(&on_grid)
            .map(|(a, b)| max_change(a, b))
            .fold(0.0, f64::max),
        held_back,
    };
    Ok((q, report))
}

/// The planar arm and the grid of its redundant joints, refused where the arm is spatial or
/// the batch would exceed [`MAX_CONFIGS`].
fn grid_for(
    model: &Model,
    path: &HandPath,
    max_step: f64,
    steps: Option<usize>,
) -> Result<(Robot, Grid)> {
    let robot = model.as_planar().ok_or_else(|| {
        Error::Argument(format!(
            "--method global searches the self-motion sets of planar arms; '{}' is spatial (use \
             pinv or gradient)",
            model.name
        ))
    })?;
    let grid = Grid::new(model.n(), max_step, steps)?;
    let total = grid.states().saturating_mul(path.len());
    if total > MAX_CONFIGS {
        return Err(Error::Argument(format!(
            "--method global: {} samples × {} states ({} grid values for each of {} redundant \
             joints, 2 elbow branches) = {total} configurations, more than {MAX_CONFIGS}; raise \
             --max-step or sample the path more coarsely",
            path.len(),
            grid.states(),
            grid.steps,
            grid.redundant
        )));
    }
    Ok((robot, grid))
}

/// Every sample's states with the objective at each, evaluated in one batch, and how many
/// were evaluated; refused where a sample has no valid state.
fn evaluated_layers(
    model: &Model,
    robot: &Robot,
    objective: &Objective,
    grid: &Grid,
    path: &HandPath,
) -> Result<(Vec<Layer>, usize)> {
    let job = Job::builder(
        model.clone(),
        Slice::parse(model.n(), &["q1=0:0:1".into()], &[])?,
    )
    .quantities(vec![objective.quantity])
    .options(objective.opts.clone())
    .build()?;
    let mut layers: Vec<Layer> = path
        .points
        .par_iter()
        .map(|p| states(robot, grid, [p.y, p.z]))
        .collect();
    let evaluated = evaluate(&job, &mut layers)?;
    if let Some(k) = (0..layers.len()).find(|&k| !(0..grid.states()).any(|s| layers[k].valid(s))) {
        return Err(Error::Argument(format!(
            "the arm cannot put its hand on {} at ({}, {}) m on any of its {} grid states \
             (out of reach, or reachable only where the index is undefined)",
            path.describe(k),
            path.points[k].y,
            path.points[k].z,
            grid.states()
        )));
    }
    Ok((layers, evaluated))
}

/// Keeps `max_step` between the `refined` samples: moves each offending pair back towards its
/// grid state (`on_grid`), halving its share of the refinement, until none offends. Returns the
/// configurations and how many samples were held back.
fn hold_back(
    hand: &Hand,
    path: &HandPath,
    on_grid: &[Vec<f64>],
    refined: &[Vec<f64>],
    max_step: f64,
) -> (Vec<Vec<f64>>, usize) {
    let mut share = vec![1.0f64; refined.len()];
    let mut q = refined.to_vec();
    let mut held = vec![false; q.len()];
    for _ in 0..64 {
        let bad: Vec<usize> = (1..q.len())
            .filter(|&k| max_change(&q[k], &q[k - 1]) > max_step + SLACK)
            .collect();
        if bad.is_empty() {
            break;
        }
        for k in bad {
            for j in [k - 1, k] {
                held[j] = true;
                share[j] = if share[j] < 1e-3 { 0.0 } else { share[j] / 2.0 };
                let blend: Vec<f64> = on_grid[j]
                    .iter()
                    .zip(&refined[j])
                    .map(|(a, b)| a + share[j] * (b - a))
                    .collect();
                let (x, _, ok) = hand.correct(&blend, &path.points[j]);
                q[j] = if ok && share[j] > 0.0 {
                    x
                } else {
                    on_grid[j].clone()
                };
            }
        }
    }
    (q, held.iter().filter(|&&h| h).count())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_link_ik_puts_the_hand_on_the_target_on_both_branches() {
        let robot = Robot::preset("paper").unwrap();
        let model = robot.model().unwrap();
        let hand = Hand::new(&model);
        let mut hits = 0;
        for (a, b) in [(0.3, -0.7), (-2.0, 1.0), (3.0, 3.0)] {
            for target in [[0.1, 0.5], [-0.3, 0.2], [0.4, -0.4]] {
                for (k, s) in two_link_ik(&robot, &[a, b], target).iter().enumerate() {
                    let Some([q3, q4]) = s else { continue };
                    hits += 1;
                    let p = hand.position(&[a, b, *q3, *q4]);
                    assert!((p.y - target[0]).abs() < 1e-12 && (p.z - target[1]).abs() < 1e-12);
                    assert!(if k == 0 { *q4 >= 0.0 } else { *q4 <= 0.0 });
                }
            }
        }
        assert!(hits >= 8, "{hits}");
        // out of the last two links' reach
        assert_eq!(two_link_ik(&robot, &[0.0, 0.0], [0.0, 1.3]), [None, None]);
    }

    #[test]
    fn the_grid_moves_by_whole_cells_within_the_step() {
        let g = Grid::new(4, 2f64.to_radians(), None).unwrap();
        assert_eq!((g.steps, g.window, g.states()), (180, 1, 2 * 180 * 180));
        assert!((g.spacing - 2f64.to_radians()).abs() < 1e-15);
        let near = g.neighbours(0);
        assert_eq!(near.len(), 9);
        // cell 0 is (0, 0): its neighbours wrap to 179
        assert!(near.contains(&(179 * 180 + 179)) && near.contains(&1));
        assert!(Grid::new(4, 2f64.to_radians(), Some(100)).is_err());
        let fine = Grid::new(4, 2f64.to_radians(), Some(360)).unwrap();
        assert_eq!(fine.window, 2);
    }
}
