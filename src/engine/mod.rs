//! Map engines: what to compute over a slice ([`Job`]), how it is cut into tiles, and the
//! backends that compute it — the WGSL shader ([`gpu`]), its CPU twin ([`cpu`]) and the
//! literal f64 reference ([`mod@reference`]).

pub mod cpu;
pub mod fallback;
pub mod gpu;
pub mod reference;

use crate::error::{Error, Result};
use crate::indices::{IndexOptions, Measure, RankRule};
pub use crate::indices::{Kind, Quantity};
use crate::model::Model;
use crate::model::planar::Robot;
use crate::slice::{MAX_AXES, Slice};
pub use crate::values::{Block, OwnedBlock, Precision, TileData};

/// Everything a backend needs to compute a map. Built by [`Job::builder`].
#[derive(Debug, Clone)]
pub struct Job {
    /// The arm.
    pub model: Model,
    /// The arm as a planar arm, where it is one: what the planar fast path (shader and twin) takes.
    pub planar: Option<Robot>,
    /// Where in configuration space.
    pub slice: Slice,
    /// The maps, in output order.
    pub quantities: Vec<Quantity>,
    /// Rank rule, DRMSI weights and scale.
    pub opts: IndexOptions,
    /// Unit direction u (x, y, z) of `reach_j(u)`.
    pub reach_dir: [f64; 3],
    /// Whether cells outside the joint limits are computed (else NaN).
    pub ignore_limits: bool,
    /// What the quantities ask of each link, derived once here for every backend.
    pub needs: Needs,
}

/// The parts of a [`Job`], with defaults: the DRMM of every link that has one, the default
/// options, reach along +z.
#[derive(Debug, Clone)]
pub struct JobBuilder {
    model: Model,
    slice: Slice,
    quantities: Option<Vec<Quantity>>,
    opts: IndexOptions,
    reach_dir: [f64; 3],
    ignore_limits: bool,
}

impl JobBuilder {
    /// Whether cells outside the joint limits are computed (default: NaN there).
    pub fn ignore_limits(mut self, ignore: bool) -> Self {
        self.ignore_limits = ignore;
        self
    }

    /// The maps to compute, in output order.
    pub fn quantities(mut self, quantities: Vec<Quantity>) -> Self {
        self.quantities = Some(quantities);
        self
    }

    /// Rank rule, DRMSI weights and scale.
    pub fn options(mut self, opts: IndexOptions) -> Self {
        self.opts = opts;
        self
    }

    /// The direction u (x, y, z) of `reach_j(u)`; normalised by [`JobBuilder::build`].
    pub fn reach_dir(mut self, dir: [f64; 3]) -> Self {
        self.reach_dir = dir;
        self
    }

    /// The job, checked: the slice fits the arm, DRMSI weights match n − 1, the direction is
    /// non-zero, every map exists on this arm and is asked for once.
    pub fn build(self) -> Result<Job> {
        let JobBuilder {
            model,
            slice,
            quantities,
            opts,
            reach_dir,
            ignore_limits,
        } = self;
        let n = model.n();
        let ranks = model.ranks().for_axes(opts.hand_axes);
        let quantities = match quantities {
            Some(q) => q,
            None => Quantity::select(&ranks, &[Kind::Drmm], &[])?,
        };
        if slice.n != n {
            return Err(Error::Slice(format!(
                "the slice is for {} joints, the arm has {n}",
                slice.n
            )));
        }
        opts.check_weights(n)?;
        opts.check_hand_axes(model.task)?;
        let norm = reach_dir.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(Error::Argument(format!(
                "reach direction {reach_dir:?} is not a non-zero finite vector"
            )));
        }
        if quantities.is_empty() {
            return Err(Error::Argument("no index selected".into()));
        }
        if let Some((k, q)) = quantities
            .iter()
            .enumerate()
            .find(|(k, q)| quantities[..*k].contains(q))
        {
            return Err(Error::Argument(format!(
                "{} is requested twice (as maps {} and {})",
                q.name(),
                quantities.iter().position(|p| p == q).unwrap_or(0) + 1,
                k + 1
            )));
        }
        if let Some(q) = quantities
            .iter()
            .find(|q| q.kind == Kind::Drmsi && q.link != 0)
        {
            return Err(Error::Argument(format!(
                "drmsi is a whole-arm index (link 0), not of link {}",
                q.link
            )));
        }
        if let Some(q) = quantities
            .iter()
            .find(|q| q.kind.per_link() && !ranks.has(q.kind, q.link))
        {
            return Err(Error::Argument(ranks.why_not(q.kind, q.link)));
        }
        // The planar fast paths know no joint limits: a limited arm maps on the reference.
        let limited = !ignore_limits && model.joints.iter().any(|j| j.limits.is_some());
        Ok(Job {
            planar: model.as_planar().filter(|_| !limited),
            needs: Needs::new(n, &quantities),
            model,
            slice,
            quantities,
            opts,
            reach_dir: reach_dir.map(|x| x / norm),
            ignore_limits,
        })
    }
}

impl Job {
    /// A job of `model` over `slice`, to be completed by the builder's methods.
    pub fn builder(model: Model, slice: Slice) -> JobBuilder {
        JobBuilder {
            model,
            slice,
            quantities: None,
            opts: IndexOptions::default(),
            reach_dir: [0.0, 0.0, 1.0],
            ignore_limits: false,
        }
    }

    /// The planar arm the planar fast paths (`shaders/planar.wgsl` and its twin) compute, or an
    /// error saying why this job has none: the cpu and gpu backends compute every other job on
    /// the spatial kernels.
    pub fn planar(&self) -> Result<&Robot> {
        self.planar.as_ref().ok_or_else(|| {
            let why = if self.model.as_planar().is_some() {
                "its joint limits are tested (the planar kernels know none)"
            } else {
                "it is a spatial arm"
            };
            Error::Argument(format!(
                "'{}' has no planar fast path: {why}; the cpu and gpu backends compute it on \
                 the spatial kernels",
                self.model.name
            ))
        })
    }

    /// Number of configurations.
    pub fn len(&self) -> u64 {
        self.slice.len()
    }

    /// Whether there is nothing to compute.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A contiguous range of flat (C-order) configuration indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tile {
    /// First flat index.
    pub start: u64,
    /// Number of configurations.
    pub len: usize,
}

/// Cuts `total` configurations into tiles of at most `tile_len`.
pub fn tiles(total: u64, tile_len: usize) -> Vec<Tile> {
    let tile_len = tile_len.max(1) as u64;
    (0..total.div_ceil(tile_len))
        .map(|t| {
            let start = t * tile_len;
            Tile {
                start,
                len: (total - start).min(tile_len) as usize,
            }
        })
        .collect()
}

/// A grid index walking a slice in C order: unravelled once from a flat index, then moved on
/// with carries, never divided again. The CPU twins iterate with it; the shaders add an
/// invocation's offset to its tile's start (unravelled here) the same way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GridIndex {
    /// The index along each axis (axes the slice does not have stay 0).
    pub idx: [usize; MAX_AXES],
    dims: [usize; MAX_AXES],
    axes: usize,
}

impl GridIndex {
    /// The grid index of flat index `flat` of `slice`.
    pub fn new(slice: &Slice, flat: u64) -> GridIndex {
        let mut dims = [1; MAX_AXES];
        for (a, axis) in slice.axes.iter().enumerate() {
            dims[a] = axis.steps;
        }
        GridIndex {
            idx: slice.unravel(flat),
            dims,
            axes: slice.axes.len(),
        }
    }

    /// Samples along each of the slice's axes.
    pub fn dims(&self) -> &[usize] {
        &self.dims[..self.axes]
    }

    /// The last axis (along which consecutive flat indices lie).
    pub fn last(&self) -> usize {
        self.axes - 1
    }

    /// Moves `by` cells on in C order.
    pub fn advance(&mut self, by: usize) {
        let last = self.last();
        self.idx[last] += by;
        for a in (1..=last).rev() {
            while self.idx[a] >= self.dims[a] {
                self.idx[a] -= self.dims[a];
                self.idx[a - 1] += 1;
            }
        }
    }
}

/// What a backend is, for metadata and messages.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BackendInfo {
    /// `gpu`, `cpu` or `reference`.
    pub backend: String,
    /// The adapter (GPU name and API) or the CPU and its threads.
    pub adapter: String,
    /// The precision it computes in.
    pub precision: Precision,
}

/// Where a backend hands each tile it computed, in order (the `sink` of [`Backend::run`]); a
/// sink may keep a lent buffer ([`TileData::Lent`]).
pub type Sink<'a> = dyn FnMut(Tile, TileData<'_>) -> Result<()> + 'a;

/// A way of computing maps.
pub trait Backend {
    /// What it is.
    fn info(&self) -> BackendInfo;

    /// A good tile length for this job (configurations per tile).
    fn tile_len(&self, job: &Job) -> usize;

    /// Seconds the last [`Backend::run`] spent copying results back from a device (GPU only).
    fn readback_seconds(&self) -> Option<f64> {
        None
    }

    /// Seconds the last [`Backend::run`] spent in the kernel alone, as the device's own clock
    /// measured it (GPUs with timestamp queries only).
    fn kernel_seconds(&self) -> Option<f64> {
        None
    }

    /// Which backend computed which flat indices in the last [`Backend::run`], where more than
    /// one may have ([`fallback::Fallback`]).
    fn sources(&self) -> Option<Vec<fallback::TileSource>> {
        None
    }

    /// One line saying that the last run fell back to another backend, and why.
    fn fell_back(&self) -> Option<String> {
        None
    }

    /// Computes `tiles` of `job` in order, handing each to `sink` as soon as it is ready.
    fn run(
        &mut self,
        job: &Job,
        tiles: &[Tile],
        sink: &mut dyn FnMut(Tile, TileData<'_>) -> Result<()>,
    ) -> Result<()>;
}

/// Runs a whole job in memory: one dense f64 vector per quantity (for tests, checks and small maps).
pub fn collect(backend: &mut dyn Backend, job: &Job) -> Result<Vec<Vec<f64>>> {
    let total = job.len();
    let mut maps = vec![Vec::with_capacity(total as usize); job.quantities.len()];
    let tiles = tiles(total, backend.tile_len(job));
    backend.run(job, &tiles, &mut |tile, data| {
        for (q, map) in maps.iter_mut().enumerate() {
            map.extend((0..tile.len).map(|c| data.get(q, tile.len, c)));
        }
        Ok(())
    })?;
    Ok(maps)
}

/// What a job's quantities ask of each link, as bitmasks (bit j−1 for link j): derived once
/// when the job is built ([`Job::needs`]) and read by every backend — the CPU twins' tests, the
/// shaders' `override` constants.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Needs {
    /// Link j needs Yⱼ of the dynamic problem (drmm, drmsi or reach).
    pub y_dyn: u32,
    /// Link j needs Yⱼ of the kinematic problem (rmm).
    pub y_kin: u32,
    /// manip_j.
    pub manip: u32,
    /// dynmanip_j.
    pub dynmanip: u32,
    /// Per kind, in [`Kind::ALL`] order ([`Needs::requested`]): link j is requested (`drmsi`:
    /// bit 0).
    pub requested: [u32; Kind::ALL.len()],
    /// Per product (drmm, rmm, manip, dynmanip: `cpu::common::family`): link j needs σ_min or
    /// σ_min/σ_max of its singular values.
    pub spread: [u32; 4],
}

impl Needs {
    /// The needs of `quantities` on an arm of `n` links.
    pub fn new(n: usize, quantities: &[Quantity]) -> Needs {
        let mut needs = Needs::default();
        for q in quantities {
            let bit = 1u32 << q.link.saturating_sub(1);
            needs.requested[kind_index(q.kind)] |= bit;
            if q.kind.measure() != Measure::Product {
                needs.spread[cpu::common::family(q.kind)] |= bit;
            }
            match q.kind.family() {
                Kind::Drmm | Kind::Reach => needs.y_dyn |= bit,
                Kind::Drmsi => needs.y_dyn |= (1 << (n - 1)) - 1,
                Kind::Rmm => needs.y_kin |= bit,
                Kind::Manip => needs.manip |= bit,
                _ => needs.dynmanip |= bit,
            }
        }
        needs
    }

    /// The needs of a job (derived when it was built).
    pub fn of(job: &Job) -> Needs {
        job.needs
    }

    /// Bit j−1: (kind, link j) is requested (`drmsi`: bit 0).
    pub fn requested(&self, kind: Kind) -> u32 {
        self.requested[kind_index(kind)]
    }

    /// Whether link jj + 1 needs σ_min or σ_min/σ_max of `product`'s singular values.
    #[inline(always)]
    pub fn spread(&self, product: Kind, jj: usize) -> bool {
        self.spread[cpu::common::family(product)] >> jj & 1 == 1
    }
}

/// The position of `kind` in [`Kind::ALL`] (the shaders' `KIND_*` codes).
pub fn kind_index(kind: Kind) -> usize {
    Kind::ALL
        .iter()
        .position(|&k| k == kind)
        .expect("every kind is in Kind::ALL")
}

/// Checks that a fast (closed-form) backend can compute this job.
pub fn check_closed_form(job: &Job) -> Result<()> {
    job.planar()?;
    if let RankRule::Numerical { .. } = job.opts.rank {
        return Err(Error::Argument(
            "the numerical rank rule is computed by the reference backend only (--backend reference)"
                .into(),
        ));
    }
    Ok(())
}

/// Per-axis tables of cos and sin of each absolute link angle's share (the shared
/// trigonometry of docs/closed-form.md#planar-arms): θᵢ = Cᵢ + Σₐ Gᵢₐ uₐ, so (cos θᵢ, sin θᵢ) is the complex product over axes of
/// `table[offset[a] + k·n + i]`, the constant Cᵢ folded into axis 0. Computed in f64.
#[derive(Debug, Clone)]
pub struct TrigTables {
    /// (cos, sin) pairs, axis after axis, sample after sample, link after link.
    pub table: Vec<[f64; 2]>,
    /// Where each axis' block starts in `table`.
    pub offset: [usize; MAX_AXES],
}

/// The absolute link angles of a slice as affine forms of its axes, in degrees:
/// θᵢ = Cᵢ + Σₐ Gᵢₐ uₐ, as (Cᵢ, Gᵢ) for each link i.
pub fn link_angles(slice: &Slice) -> Vec<(f64, [f64; MAX_AXES])> {
    // θᵢ = Σ_{k ≤ i} q_k: accumulate the affine forms of the relative angles.
    let (mut c, mut g) = (0.0, [0.0; MAX_AXES]);
    slice
        .joints
        .iter()
        .map(|joint| {
            c += joint.constant;
            for a in 0..MAX_AXES {
                g[a] += joint.gain[a];
            }
            (c, g)
        })
        .collect()
}

impl TrigTables {
    /// The tables of a slice for an n-link arm.
    pub fn new(slice: &Slice) -> TrigTables {
        let n = slice.n;
        let mut table = Vec::new();
        let mut offset = [0; MAX_AXES];
        let (constant, gain): (Vec<f64>, Vec<[f64; MAX_AXES]>) =
            link_angles(slice).into_iter().unzip();
        for (a, axis) in slice.axes.iter().enumerate() {
            offset[a] = table.len();
            for k in 0..axis.steps {
                let u = axis.value(k);
                for i in 0..n {
                    let deg = gain[i][a] * u + if a == 0 { constant[i] } else { 0.0 };
                    let (s, c) = deg.to_radians().sin_cos();
                    table.push([c, s]);
                }
            }
        }
        for a in slice.axes.len()..MAX_AXES {
            offset[a] = table.len();
        }
        TrigTables { table, offset }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::indices::Ranks;

    fn paper() -> Model {
        Model::planar(&Robot::preset("paper").unwrap()).unwrap()
    }

    #[test]
    fn each_map_is_requested_once() {
        let ranks = Ranks::planar(4);
        let q = Quantity::select(&ranks, &[Kind::Drmm, Kind::Drmsi, Kind::Drmm], &[2, 2]).unwrap();
        assert_eq!(
            q.iter().map(Quantity::name).collect::<Vec<_>>(),
            ["drmm_2", "drmsi"]
        );
        let twice = vec![q[0], q[1], q[0]];
        let e = Job::builder(paper(), Slice::paper(3))
            .quantities(twice)
            .build()
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("drmm_2 is requested twice (as maps 1 and 3)"),
            "{e}"
        );
        let of_link = Quantity {
            kind: Kind::Drmsi,
            link: 1,
        };
        let e = Job::builder(paper(), Slice::paper(3))
            .quantities(vec![of_link])
            .build()
            .unwrap_err();
        assert!(e.to_string().contains("whole-arm index"), "{e}");
        let job = Job::builder(paper(), Slice::paper(3)).build().unwrap();
        assert_eq!(job.reach_dir, [0.0, 0.0, 1.0]);
        assert_eq!(job.planar.as_ref().map(Robot::n), Some(4));
    }

    #[test]
    fn a_grid_index_walks_the_slice_as_unravel_does() {
        let slice = Slice::parse(
            4,
            &[
                "q2=1:179:5".into(),
                "q4=-30:60:1".into(),
                "q3=0:10:3".into(),
            ],
            &[],
        )
        .unwrap();
        for start in [0, 1, 4, 7, 14] {
            for by in [1, 2, 3, 8] {
                let mut grid = GridIndex::new(&slice, start);
                let mut flat = start;
                while flat < slice.len() {
                    assert_eq!(grid.idx, slice.unravel(flat), "from {start} by {by}");
                    grid.advance(by);
                    flat += by as u64;
                }
            }
        }
        assert_eq!(GridIndex::new(&slice, 0).dims(), [5, 1, 3]);
    }

    #[test]
    fn needs_are_the_requested_bits_and_what_they_need() {
        let ranks = Ranks::planar(4);
        let q = Quantity::select(&ranks, &[Kind::Reach, Kind::Drmsi, Kind::Rmm], &[2, 3]).unwrap();
        let job = Job::builder(paper(), Slice::paper(3))
            .quantities(q)
            .build()
            .unwrap();
        let needs = Needs::of(&job);
        assert_eq!(needs.requested(Kind::Reach), 0b110);
        assert_eq!(needs.requested(Kind::Drmsi), 0b1);
        assert_eq!(needs.requested(Kind::Drmm), 0);
        // drmsi needs Yⱼ of every link 1…n−1, reach of links 2 and 3.
        assert_eq!(needs.y_dyn, 0b111);
        assert_eq!(needs.y_kin, 0b110);
        assert_eq!((needs.manip, needs.dynmanip), (0, 0));
    }

    #[test]
    fn tiles_cover_everything_once() {
        let t = tiles(10, 4);
        assert_eq!(t.iter().map(|t| t.len).collect::<Vec<_>>(), [4, 4, 2]);
        assert_eq!(t[2].start, 8);
        assert!(tiles(0, 4).is_empty());
    }

    #[test]
    fn trig_tables_rebuild_the_absolute_angles() {
        let slice = Slice::parse(
            4,
            &[
                "q2=1:179:5".into(),
                "q4=-30:60:4".into(),
                "q3=0:10:3".into(),
            ],
            &["q1=-q2/2+7".into()],
        )
        .unwrap();
        let tables = TrigTables::new(&slice);
        for flat in 0..slice.len() {
            let idx = slice.unravel(flat);
            let q = slice.config(flat);
            let mut theta = 0.0;
            for i in 0..4 {
                theta += q[i];
                let (mut c, mut s) = (1.0, 0.0);
                for a in 0..3 {
                    let [tc, ts] = tables.table[tables.offset[a] + idx[a] * 4 + i];
                    (c, s) = (c * tc - s * ts, s * tc + c * ts);
                }
                assert!((c - theta.cos()).abs() < 1e-14 && (s - theta.sin()).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn selection_names_and_refusals() {
        let ranks = Ranks::planar(4);
        let q =
            Quantity::select(&ranks, &[Kind::Drmm, Kind::Drmsi, Kind::Manip], &[4, 2, 2]).unwrap();
        let names: Vec<String> = q.iter().map(Quantity::name).collect();
        assert_eq!(names, ["drmm_2", "drmsi", "manip_2", "manip_4"]);
        assert!(Quantity::select(&ranks, &[Kind::Drmm], &[4]).is_err());
        assert!(Quantity::select(&ranks, &[Kind::Manip], &[9]).is_err());
        assert!(Kind::parse("drmx").is_err());
    }
}
