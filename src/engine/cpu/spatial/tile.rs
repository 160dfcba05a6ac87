//! The spatial twin's tile loop, the twin of the shader's `main` and `joint_values`: the
//! joints' positions per configuration from per-axis tables ([`JointTables`]), the joint-limit
//! test, and [`super::evaluate`] over packs of configurations in parallel.

use super::{ChainParams, JointValues, Scratch, evaluate_into};
use crate::engine::cpu::common::{CHUNK, chunks};
use crate::engine::cpu::lanes::{Lanes, Wide};
use crate::engine::cpu::subnormal::FlushSubnormals;
use crate::engine::{GridIndex, Job, Tile};
use crate::model::MAX_JOINTS;
use rayon::prelude::*;

/// Per axis and sample, each joint's share of its position: (cos, sin, value), the value in
/// user units (degrees or metres) for the limit test, cos and sin of the share in radians for
/// revolute joints. Joint i's position is the sum over axes, its cos and sin the complex
/// product (the constant folded into axis 0).
pub struct JointTables {
    /// `[offset[a] + k · joints + i]`: cos and sin of joint i's share of sample k of axis a (in
    /// radians, the constant in axis 0's), and the share gain · value in user units.
    table: Vec<[f64; 3]>,
    offset: [usize; 3],
    joints: usize,
}

/// Joint i's position so far: cos, sin, and its user-unit sum without the constant.
type Share = (f64, f64, f64);

impl JointTables {
    /// The tables of a job's slice.
    pub fn new(job: &Job) -> JointTables {
        let slice = &job.slice;
        let mut table = Vec::new();
        let mut offset = [0; 3];
        for (a, axis) in slice.axes.iter().enumerate() {
            offset[a] = table.len();
            for k in 0..axis.steps {
                let u = axis.value(k);
                for (i, joint) in slice.joints.iter().enumerate() {
                    let term = u * joint.gain[a];
                    let part = joint.gain[a] * u + if a == 0 { joint.constant } else { 0.0 };
                    let (s, c) = job.model.joints[i].from_user(part).sin_cos();
                    table.push([c, s, term]);
                }
            }
        }
        JointTables {
            table,
            offset,
            joints: slice.joints.len(),
        }
    }

    /// `share` with joint i's share of sample k of axis a added: turned by its angle, and its
    /// term added to the sum in axis order, as [`crate::slice::Slice::user_config`] sums it.
    #[inline(always)]
    fn add(&self, (co, si, sum): Share, a: usize, k: usize, i: usize) -> Share {
        let [tc, ts, term] = self.table[self.offset[a] + k * self.joints + i];
        (co * tc - si * ts, si * tc + co * ts, sum + term)
    }
}

/// Chains of at most this many joints run in arrays of this size (the rest in arrays of
/// [`MAX_JOINTS`]): 7, the most joints of the arms users map most (6 and 7).
pub const BUCKET: usize = 7;

/// Computes the configurations of `tile` into `out` (quantity after quantity), in parallel: in
/// arrays of [`BUCKET`] for a chain of that many joints or fewer, of [`MAX_JOINTS`] for any
/// other; each instance reads the number of joints at run time, its loops over the joints
/// masked past it. Two instances a precision, not one per chain length: the library's build
/// compiles each in about 6 s on two cores. Against instances of exactly 6 and 7 joints, the
/// maps of 7-joint arms run 0.96–1.01× the instructions and those of 6-joint arms 1.09–1.13×
/// (README.md#the-closed-form, `scripts/kernel-instructions.sh`).
pub fn compute_tile<T: Wide>(
    job: &Job,
    params: &ChainParams<T>,
    tables: &JointTables,
    tile: Tile,
    out: &mut [T],
) {
    if params.n <= BUCKET {
        compute_tile_n::<T, BUCKET>(job, params, tables, tile, out)
    } else {
        compute_tile_n::<T, MAX_JOINTS>(job, params, tables, tile, out)
    }
}

/// [`compute_tile`] in arrays of N ≥ n joints.
fn compute_tile_n<T: Wide, const N: usize>(
    job: &Job,
    params: &ChainParams<T>,
    tables: &JointTables,
    tile: Tile,
    out: &mut [T],
) {
    let slice = &job.slice;
    let n = params.n;
    let last = slice.axes.len() - 1;
    // Axis 0's table holds the joints' constants, so where it is the only axis every joint
    // takes its entry.
    let moved_by_last: [bool; N] =
        std::array::from_fn(|i| i < n && (last == 0 || slice.joints[i].gain[last] != 0.0));
    let model = &job.model;
    let check_limits = !job.ignore_limits && model.joints.iter().any(|j| j.limits.is_some());
    chunks(out, tile.len)
        .into_par_iter()
        .enumerate()
        .for_each(|(chunk, mut planes)| {
            let _flush = FlushSubnormals::on_this_thread();
            let first = chunk * CHUNK;
            let count = planes[0].len();
            let mut grid = GridIndex::new(slice, tile.start + first as u64);
            let width = <T::Pack as Lanes>::WIDTH;
            let mut q = JointValues::<T::Pack>::default();
            // Each joint's share of the axes before the last (cos, sin, user-unit sum) in the
            // grid row of the current lane: computed at the chunk's first lane and wherever a
            // lane starts a row (the grid moves on in C order).
            let mut row: [Share; N] = [(1.0, 0.0, 0.0); N];
            let mut first_lane = true;
            let mut scratch = Scratch::<T::Pack, N>::new();
            for base in (0..count).step_by(width) {
                let valid = width.min(count - base);
                let mut outside = [false; 64];
                for lane in 0..valid {
                    let idx = grid.idx;
                    if first_lane || idx[last] == 0 {
                        first_lane = false;
                        for (i, share) in row.iter_mut().enumerate().take(n) {
                            *share =
                                (0..last).fold((1.0, 0.0, 0.0), |s, a| tables.add(s, a, idx[a], i));
                        }
                    }
                    for i in 0..n {
                        // A joint the last axis does not move keeps its row's share (its entry
                        // there is cos 0 = 1, sin 0 = 0 and 0, unless the constant is in it).
                        let (co, si, sum) = if moved_by_last[i] {
                            tables.add(row[i], last, idx[last], i)
                        } else {
                            row[i]
                        };
                        let joint = &model.joints[i];
                        let value = joint.from_user(slice.joints[i].constant + sum);
                        if check_limits {
                            let [lo, hi] = params.limits[i];
                            outside[lane] |= !(value >= lo && value <= hi);
                        }
                        q.cos[i].set_lane(lane, T::of(co));
                        q.sin[i].set_lane(lane, T::of(si));
                        q.disp[i].set_lane(lane, T::of(value));
                    }
                    grid.advance(1);
                }
                evaluate_into::<T::Pack, N>(params, &q, n, &mut scratch);
                let res = &scratch.res;
                for (k, &qty) in job.quantities.iter().enumerate() {
                    let v = res.get(qty);
                    for lane in 0..valid {
                        planes[k][base + lane] = if outside[lane] { T::NAN } else { v.lane(lane) };
                    }
                }
            }
        });
}
