//! Map engines: what to compute over a slice ([`Job`]), how it is cut into tiles, and the
//! backends that compute it — the WGSL shader ([`gpu`]), its CPU twin ([`cpu`]) and the
//! literal f64 reference ([`mod@reference`]).

pub mod cpu;
pub mod gpu;
pub mod lanes;
pub mod reference;

use crate::error::{Error, Result};
use crate::indices::{IndexOptions, RankRule, generic_rank};
use crate::robot::{MAX_LINKS, Robot};
use crate::slice::{MAX_AXES, Slice};

/// A family of indices (SPEC §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// `drmm_j`, links 1…n−1.
    Drmm,
    /// `rmm_j`, links 1…n−1.
    Rmm,
    /// `drmsi`, the whole arm.
    Drmsi,
    /// `manip_j`, links 1…n.
    Manip,
    /// `dynmanip_j`, links 1…n.
    Dynmanip,
    /// `reach_j(u)`, links 1…n−1.
    Reach,
}

impl Kind {
    /// Every kind, in output order.
    pub const ALL: [Kind; 6] = [
        Kind::Drmm,
        Kind::Rmm,
        Kind::Drmsi,
        Kind::Manip,
        Kind::Dynmanip,
        Kind::Reach,
    ];

    /// The name used on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Drmm => "drmm",
            Kind::Rmm => "rmm",
            Kind::Drmsi => "drmsi",
            Kind::Manip => "manip",
            Kind::Dynmanip => "dynmanip",
            Kind::Reach => "reach",
        }
    }

    /// Parses a kind name.
    pub fn parse(name: &str) -> Result<Kind> {
        Kind::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| {
                Error::Argument(format!(
                    "unknown index '{name}' (known: drmm, rmm, drmsi, manip, dynmanip, reach)"
                ))
            })
    }

    /// The links this kind exists for on an n-link arm (empty range for `drmsi`'s "whole arm").
    pub fn links(self, n: usize) -> std::ops::RangeInclusive<usize> {
        match self {
            Kind::Drmm | Kind::Rmm | Kind::Reach => 1..=n - 1,
            Kind::Manip | Kind::Dynmanip => 1..=n,
            Kind::Drmsi => 0..=0,
        }
    }
}

/// One output map: a kind and a link (0 for `drmsi`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Quantity {
    /// The index.
    pub kind: Kind,
    /// The link, 1-based; 0 for the whole-arm `drmsi`.
    pub link: usize,
}

impl Quantity {
    /// `drmm_2`, `drmsi`, ….
    pub fn name(&self) -> String {
        match self.kind {
            Kind::Drmsi => "drmsi".into(),
            k => format!("{}_{}", k.name(), self.link),
        }
    }

    /// The quantities of `kinds` for `links` (all links of each kind where `links` is empty).
    pub fn select(n: usize, kinds: &[Kind], links: &[usize]) -> Result<Vec<Quantity>> {
        let mut out = Vec::new();
        for (k, &kind) in kinds.iter().enumerate() {
            if kinds[..k].contains(&kind) {
                continue;
            }
            if kind == Kind::Drmsi {
                out.push(Quantity { kind, link: 0 });
                continue;
            }
            let range = kind.links(n);
            let mut chosen: Vec<usize> = if links.is_empty() {
                range.clone().collect()
            } else {
                links
                    .iter()
                    .copied()
                    .filter(|l| range.contains(l))
                    .collect()
            };
            chosen.sort_unstable();
            chosen.dedup();
            if chosen.is_empty() {
                return Err(Error::Argument(format!(
                    "{} exists for links {}…{} of this {n}-link arm, none of {links:?}",
                    kind.name(),
                    range.start(),
                    range.end()
                )));
            }
            out.extend(chosen.into_iter().map(|link| Quantity { kind, link }));
        }
        if let Some(&bad) = links.iter().find(|&&l| l == 0 || l > n) {
            return Err(Error::Argument(format!(
                "link {bad} does not exist: the arm has links 1…{n}"
            )));
        }
        Ok(out)
    }
}

/// Floating-point precision of a computation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// 32-bit floats.
    F32,
    /// 64-bit floats.
    F64,
}

impl Precision {
    /// `f32` or `f64`.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }

    /// Bytes per value.
    pub fn bytes(self) -> usize {
        match self {
            Precision::F32 => 4,
            Precision::F64 => 8,
        }
    }
}

/// Everything a backend needs to compute a map.
#[derive(Debug, Clone)]
pub struct Job {
    /// The arm.
    pub robot: Robot,
    /// Where in configuration space.
    pub slice: Slice,
    /// The maps, in output order.
    pub quantities: Vec<Quantity>,
    /// Rank rule, DRMSI weights and scale.
    pub opts: IndexOptions,
    /// Unit direction u (y, z) of `reach_j(u)`.
    pub reach_dir: [f64; 2],
}

impl Job {
    /// A job, checked: the slice fits the arm, DRMSI weights match n − 1, the direction is non-zero.
    pub fn new(
        robot: Robot,
        slice: Slice,
        quantities: Vec<Quantity>,
        opts: IndexOptions,
        reach_dir: [f64; 2],
    ) -> Result<Job> {
        let n = robot.n();
        if slice.n != n {
            return Err(Error::Slice(format!(
                "the slice is for {} joints, the robot has {n}",
                slice.n
            )));
        }
        if let Some(w) = &opts.weights
            && w.len() != n - 1
        {
            return Err(Error::Argument(format!(
                "{} DRMSI weights given, the arm has {} intermediate links",
                w.len(),
                n - 1
            )));
        }
        let norm = reach_dir[0].hypot(reach_dir[1]);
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
            .find(|q| q.kind != Kind::Drmsi && !q.kind.links(n).contains(&q.link))
        {
            return Err(Error::Argument(format!(
                "{} does not exist on a {n}-link arm",
                q.name()
            )));
        }
        Ok(Job {
            robot,
            slice,
            quantities,
            opts,
            reach_dir: [reach_dir[0] / norm, reach_dir[1] / norm],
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

/// The values of one tile, planar: quantity `q`'s values are `[q * tile.len .. (q + 1) * tile.len]`.
#[derive(Debug, Clone, Copy)]
pub enum TileData<'a> {
    /// Computed in f32.
    F32(&'a [f32]),
    /// Computed in f64.
    F64(&'a [f64]),
}

impl TileData<'_> {
    /// Value `c` of quantity `q` as f64, for a tile of `len` configurations.
    pub fn get(&self, q: usize, len: usize, c: usize) -> f64 {
        match self {
            TileData::F32(v) => v[q * len + c] as f64,
            TileData::F64(v) => v[q * len + c],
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

/// Which links need which intermediate results: derived once from a job's quantities.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Needs {
    /// Bit j−1: link j needs Yⱼ of the dynamic problem (drmm, drmsi or reach).
    pub y_dyn: u32,
    /// Bit j−1: link j needs Yⱼ of the kinematic problem (rmm).
    pub y_kin: u32,
    /// Bit j−1: manip_j.
    pub manip: u32,
    /// Bit j−1: dynmanip_j.
    pub dynmanip: u32,
}

impl Needs {
    /// The needs of a job.
    pub fn of(job: &Job) -> Needs {
        let n = job.robot.n();
        let mut needs = Needs::default();
        for q in &job.quantities {
            let bit = 1u32 << q.link.saturating_sub(1);
            match q.kind {
                Kind::Drmm | Kind::Reach => needs.y_dyn |= bit,
                Kind::Drmsi => needs.y_dyn |= (1 << (n - 1)) - 1,
                Kind::Rmm => needs.y_kin |= bit,
                Kind::Manip => needs.manip |= bit,
                Kind::Dynmanip => needs.dynmanip |= bit,
            }
        }
        needs
    }
}

/// The generic rank rⱼ of every link, as the CPU twin uses it (the shader computes the same
/// min(2, j, n − j, n − 2) from its constants).
pub fn ranks(n: usize) -> [u32; MAX_LINKS] {
    let mut r = [0; MAX_LINKS];
    for j in 1..n {
        r[j - 1] = generic_rank(n, j) as u32;
    }
    r
}

/// Checks that a fast (closed-form) backend can compute this job.
pub fn check_closed_form(job: &Job) -> Result<()> {
    if let RankRule::Numerical { .. } = job.opts.rank {
        return Err(Error::Argument(
            "the numerical rank rule is computed by the reference backend only (--backend reference)"
                .into(),
        ));
    }
    Ok(())
}

/// Per-axis tables of cos and sin of each absolute link angle's share (SPEC §5's shared
/// trigonometry): θᵢ = Cᵢ + Σₐ Gᵢₐ uₐ, so (cos θᵢ, sin θᵢ) is the complex product over axes of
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

    #[test]
    fn each_map_is_requested_once() {
        let q = Quantity::select(4, &[Kind::Drmm, Kind::Drmsi, Kind::Drmm], &[2, 2]).unwrap();
        assert_eq!(
            q.iter().map(Quantity::name).collect::<Vec<_>>(),
            ["drmm_2", "drmsi"]
        );
        let robot = Robot::preset("paper").unwrap();
        let twice = vec![q[0], q[1], q[0]];
        let e = Job::new(
            robot,
            crate::slice::Slice::paper(3),
            twice,
            IndexOptions::default(),
            [0.0, 1.0],
        )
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
        let e = Job::new(
            Robot::preset("paper").unwrap(),
            crate::slice::Slice::paper(3),
            vec![of_link],
            IndexOptions::default(),
            [0.0, 1.0],
        )
        .unwrap_err();
        assert!(e.to_string().contains("whole-arm index"), "{e}");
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
        let q = Quantity::select(4, &[Kind::Drmm, Kind::Drmsi, Kind::Manip], &[4, 2, 2]).unwrap();
        let names: Vec<String> = q.iter().map(Quantity::name).collect();
        assert_eq!(names, ["drmm_2", "drmsi", "manip_2", "manip_4"]);
        assert!(Quantity::select(4, &[Kind::Drmm], &[4]).is_err());
        assert!(Quantity::select(4, &[Kind::Manip], &[9]).is_err());
        assert!(Kind::parse("drmx").is_err());
    }
}
