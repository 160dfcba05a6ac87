//! The constants of a chain and a job in the spatial kernel's precision ([`ChainParams`]), the
//! twin of `struct Chain` in `shaders/spatial.wgsl` and of its `override` constants, computed
//! once per job in f64; and what the spatial closed form refuses ([`check`]).

use super::MAX_ROWS;
use crate::engine::cpu::common::family;
use crate::engine::cpu::lanes::Scalar;
use crate::engine::{Job, Needs};
use crate::error::{Error, Result};
use crate::indices::{IndexOptions, Kind, Measure, Quantity, RankRule};
use crate::model::{HandAxes, JointKind, MAX_JOINTS, Model, Task};
use nalgebra::{Isometry3, Rotation3, UnitQuaternion, Vector3};

/// The constants of an arm and a job in the kernel's precision: the twin of the shader's
/// `Chain` buffer. Index i is joint i (0-based), which moves body i; link j (1-based) is body
/// j − 1, whose point is joint j + 1's origin (the hand for j = n).
#[derive(Debug, Clone)]
pub struct ChainParams<S> {
    /// Number of joints.
    pub n: usize,
    /// Rows of the hand's task Jacobian: 3 (`position`) or 6 (`pose`).
    pub rows: usize,
    /// The task's generic rank.
    pub task_rank: usize,
    /// Bit i: joint i is prismatic.
    pub prismatic: u32,
    /// Joint i's frame at qᵢ = 0 in joint i − 1's aligned frame (the world for i = 0): rotation,
    /// row-major.
    pub rot: [[S; 9]; MAX_JOINTS],
    /// The same placement's translation.
    pub shift: [[S; 3]; MAX_JOINTS],
    /// The hand in the last joint's aligned frame.
    pub tip: [S; 3],
    /// Body i's centre of mass in joint i's aligned frame.
    pub com: [[S; 3]; MAX_JOINTS],
    /// Body i's inertia about its centre of mass in joint i's aligned frame: xx, yy, zz, xy, xz, yz.
    pub inertia: [[S; 6]; MAX_JOINTS],
    /// W_l: the mass of bodies l…n−1.
    pub total: [S; MAX_JOINTS],
    /// m_l / W_l (0 where W_l = 0): how far body l pulls the composite's centre of mass.
    pub share: [S; MAX_JOINTS],
    /// W_{l+1} m_l / W_l: the reduced mass of the parallel-axis term when body l joins.
    pub reduced: [S; MAX_JOINTS],
    /// Generic ranks by [`family`] (Λⱼ, Λᵏⱼ, Jⱼ, Jⱼ M⁻¹; at link n, the task Jacobian's),
    /// then by link − 1: read by [`ChainParams::rank_of`].
    pub ranks: [[u32; MAX_JOINTS]; 4],
    /// What each link needs.
    pub needs: Needs,
    /// Which rows of a pose task the hand's own indices take: 0 the task's, 1 the linear three,
    /// 2 the angular three (`HAND_AXES` in the shader).
    pub hand_axes: u32,
    /// aⱼ times the DRMSI volume's constant for link j's rank (4/3 π s³, π s² or 2 s).
    pub drmsi_coef: [S; MAX_JOINTS],
    /// Joint i's armature, added to Mᵢᵢ.
    pub armature: [S; MAX_JOINTS],
    /// Unit direction u of `reach_j(u)`.
    pub reach_dir: [S; 3],
    /// Whether joint i is within its limits is tested on its position in model units here
    /// (lower, upper; ±∞ for none).
    pub limits: [[f64; 2]; MAX_JOINTS],
}

/// A rotation taking +z to the unit vector `axis`.
fn aligning(axis: &Vector3<f64>) -> Rotation3<f64> {
    UnitQuaternion::rotation_between(&Vector3::z(), axis)
        .map(|q| q.to_rotation_matrix())
        // Only −z has no shortest rotation: half a turn about x.
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

impl<S: Scalar> ChainParams<S> {
    /// Link jj + 1's generic rank of a product kind's family (`rank_of` in the shader).
    #[inline(always)]
    pub fn rank_of(&self, kind: Kind, jj: usize) -> u32 {
        self.ranks[family(kind)][jj]
    }

    /// The constants of a job.
    pub fn new(job: &Job) -> Result<ChainParams<S>> {
        let params = ChainParams::for_model(&job.model, &job.quantities, &job.opts, job.reach_dir)?;
        check(job)?;
        Ok(params)
    }

    /// The constants of `quantities` on `model` (what a single evaluation needs; no slice).
    pub fn for_model(
        model: &Model,
        quantities: &[Quantity],
        opts: &IndexOptions,
        reach_dir: [f64; 3],
    ) -> Result<ChainParams<S>> {
        supported(model, quantities, opts)?;
        let n = model.n();
        let zero = S::default();
        let mut p = ChainParams {
            n,
            rows: model.task.rows(),
            task_rank: model.ranks().task,
            prismatic: 0,
            rot: [[zero; 9]; MAX_JOINTS],
            shift: [[zero; 3]; MAX_JOINTS],
            tip: [zero; 3],
            com: [[zero; 3]; MAX_JOINTS],
            inertia: [[zero; 6]; MAX_JOINTS],
            total: [zero; MAX_JOINTS],
            share: [zero; MAX_JOINTS],
            reduced: [zero; MAX_JOINTS],
            ranks: [[0; MAX_JOINTS]; 4],
            needs: Needs::new(n, quantities),
            hand_axes: opts.hand_axes.code(),
            drmsi_coef: [zero; MAX_JOINTS],
            armature: [zero; MAX_JOINTS],
            reach_dir: reach_dir.map(S::of),
            limits: [[f64::NEG_INFINITY, f64::INFINITY]; MAX_JOINTS],
        };
        // In f64 once per job: the placements between aligned frames, the bodies in them.
        let mut previous = Rotation3::identity();
        for (i, joint) in model.joints.iter().enumerate() {
            let align = aligning(&joint.axis.into_inner());
            let placement: Isometry3<f64> = joint.placement;
            let rot = previous.inverse() * placement.rotation.to_rotation_matrix() * align;
            let shift = previous.inverse() * placement.translation.vector;
            for r in 0..3 {
                for c in 0..3 {
                    p.rot[i][3 * r + c] = S::of(rot[(r, c)]);
                }
                p.shift[i][r] = S::of(shift[r]);
            }
            if joint.kind == JointKind::Prismatic {
                p.prismatic |= 1 << i;
            }
            let body = model.bodies[i];
            let com = align.inverse() * body.com;
            let inertia = align.matrix().transpose() * body.rot * align.matrix();
            p.com[i] = [com.x, com.y, com.z].map(S::of);
            p.inertia[i] = [
                inertia[(0, 0)],
                inertia[(1, 1)],
                inertia[(2, 2)],
                inertia[(0, 1)],
                inertia[(0, 2)],
                inertia[(1, 2)],
            ]
            .map(S::of);
            if let Some(l) = joint.limits {
                p.limits[i] = l;
            }
            p.armature[i] = S::of(joint.armature);
            previous = align;
        }
        let tip = previous.inverse() * model.tip.translation.vector;
        p.tip = [tip.x, tip.y, tip.z].map(S::of);
        let mut outer = 0.0;
        for l in (0..n).rev() {
            let m = model.bodies[l].mass;
            let total = outer + m;
            p.total[l] = S::of(total);
            if total > 0.0 {
                p.share[l] = S::of(m / total);
                p.reduced[l] = S::of(outer * m / total);
            }
            outer = total;
        }
        let ranks = model.ranks().for_axes(opts.hand_axes);
        // in the order of `family`
        let by_family = [&ranks.drmm, &ranks.rmm, &ranks.manip, &ranks.dynmanip];
        for (out, of_family) in p.ranks.iter_mut().zip(by_family) {
            for (o, &r) in out.iter_mut().zip(of_family) {
                *o = r as u32;
            }
        }
        use std::f64::consts::PI;
        let s = opts.scale;
        for j in 1..n {
            let coef = match ranks.drmm[j - 1] {
                3 => 4.0 / 3.0 * PI * s * s * s,
                2 => PI * s * s,
                1 => 2.0 * s,
                _ => 0.0,
            };
            p.drmsi_coef[j - 1] = S::of(opts.weight(j) * coef);
        }
        Ok(p)
    }

    /// Whether joint i is prismatic.
    #[inline(always)]
    pub(super) fn is_prismatic(&self, i: usize) -> bool {
        self.prismatic >> i & 1 == 1
    }
}

/// Whether the spatial closed form computes `q` on `model`: not the hand's manip or dynmanip of a
/// whole pose task below rank 6, nor the hand's minsv or invcond of a whole pose task's six rows
/// (`--axes trans|rot` takes three rows, which it computes).
pub fn computes(model: &Model, q: Quantity, opts: &IndexOptions) -> bool {
    let whole_pose = model.task == Task::Pose && opts.hand_axes == HandAxes::All;
    let hand = matches!(q.kind.family(), Kind::Manip | Kind::Dynmanip) && q.link == model.n();
    !(whole_pose && hand && (model.ranks().task < MAX_ROWS || q.kind.measure() != Measure::Product))
}

/// Refuses what the spatial closed form does not compute: the numerical rank rule, and what
/// [`computes`] says no to (the manipulability of a 6-row task whose generic rank is below 6,
/// whose product of singular values would need every subset of the task's rows; the minsv and
/// invcond of a pose task's six rows).
fn supported(model: &Model, quantities: &[Quantity], opts: &IndexOptions) -> Result<()> {
    if let RankRule::Numerical { .. } = opts.rank {
        return Err(Error::Argument(
            "the numerical rank rule is computed by the reference backend only (--backend reference)"
                .into(),
        ));
    }
    let ranks = model.ranks();
    if let Some(q) = quantities.iter().find(|&&q| !computes(model, q, opts)) {
        return Err(Error::Argument(if q.kind.measure() == Measure::Product {
            format!(
                "{}: the pose task of '{}' has generic rank {} < 6, whose product of singular \
                 values the closed form does not compute (use --backend reference)",
                q.name(),
                model.name,
                ranks.task
            )
        } else {
            format!(
                "{}: the smallest singular value of a pose task's six rows has no closed form \
                 on the fast paths (use --backend reference, or --axes trans or rot)",
                q.name()
            )
        }));
    }
    Ok(())
}

/// Checks that the spatial fast path can compute this job.
pub fn check(job: &Job) -> Result<()> {
    supported(&job.model, &job.quantities, &job.opts)
}
