//! What `drmap explore` computes, on the existing paths: one map in memory as the very bytes of
//! the NPY file `drmap map` writes for the same job ([`map_npy`]), and everything the page shows
//! at one configuration ([`point`]): `drmap eval`'s columns and values, the arm's joint origins
//! and hand, every link's DRME and the hand's dynamic manipulability ellipsoid.

use crate::algorithm::Frames;
use crate::engine::{Backend, Job};
use crate::error::{Error, Result};
use crate::export::map::MapMeta;
use crate::geometry::Ellipsoid;
use crate::indices::{IndexOptions, Kind, Workspace};
use crate::model::Model;
use crate::run::eval::{Columns, Evaluation};
use crate::run::map::compute_map;
use crate::run::select::{BackendChoice, BackendSpec};
use crate::values::{OwnedBlock, Precision};
use nalgebra::{DVector, Vector3};

/// One map as `drmap map` would write it: its NPY file's bytes and its map.json.
#[derive(Debug, Clone)]
pub struct MapBytes {
    /// The whole NPY file: header, then the values in C order.
    pub npy: Vec<u8>,
    /// What map.json says of it (`write_s` is 0: nothing was written).
    pub meta: MapMeta,
    /// The values as computed, C order.
    pub map: OwnedBlock,
}

impl MapBytes {
    /// The values as f64, C order (for pictures; a map's answer does without them).
    pub fn values(&self) -> Vec<f64> {
        match &self.map {
            OwnedBlock::F32(v) => v.iter().map(|&x| f64::from(x)).collect(),
            OwnedBlock::F64(v) => v.clone(),
        }
    }
}

/// Computes the one map of `job` with `backend` and returns the bytes `drmap map` writes into
/// its NPY file for the same job: the writer's own header ([`crate::export::npy::header`]) and
/// the values as they lie in memory, which is what [`crate::export::npy::NpyStream`] appends.
/// A job of several maps is refused (the page shows one at a time).
pub fn map_npy(backend: &mut dyn Backend, job: &Job) -> Result<MapBytes> {
    if job.quantities.len() != 1 {
        let names: Vec<String> = job.quantities.iter().map(|q| q.name()).collect();
        return Err(Error::Argument(format!(
            "one map at a time: this job has {} ({}); name one index and one link",
            names.len(),
            names.join(", ")
        )));
    }
    let mut computed = compute_map(backend, job, None, &mut |_, _| Ok(()))?;
    let shape: Vec<u64> = job.slice.dims().iter().map(|&d| d as u64).collect();
    let map = computed.maps.swap_remove(0);
    let mut npy = crate::export::npy::header(computed.meta.precision, &shape);
    match &map {
        OwnedBlock::F32(v) => npy.extend_from_slice(bytemuck::cast_slice(v)),
        OwnedBlock::F64(v) => npy.extend_from_slice(bytemuck::cast_slice(v)),
    }
    Ok(MapBytes {
        npy,
        meta: computed.meta,
        map,
    })
}

/// The backends a server has opened, kept: a GPU's pipelines are built once, not for every map.
#[derive(Default)]
pub struct Backends {
    opened: Vec<((BackendChoice, Precision), Box<dyn Backend>)>,
}

impl Backends {
    /// No backend opened yet.
    pub fn new() -> Backends {
        Backends::default()
    }

    /// [`map_npy`] of `job` on the backend of `spec` (opened the first time, kept after), and
    /// what it said on the way (why `auto` took the CPU, a fallback mid-map). A backend whose
    /// device failed is opened afresh the next time.
    pub fn map(&mut self, spec: &BackendSpec, job: &Job) -> Result<(MapBytes, Vec<String>)> {
        let key = (spec.choice, spec.precision);
        let mut notes = Vec::new();
        let k = match self.opened.iter().position(|(k, _)| *k == key) {
            Some(k) => k,
            None => {
                let backend = spec.open(job, &mut |note| notes.push(note))?;
                self.opened.push((key, backend));
                self.opened.len() - 1
            }
        };
        let backend = &mut self.opened[k].1;
        match map_npy(backend.as_mut(), job) {
            Ok(bytes) => {
                notes.extend(backend.fell_back());
                Ok((bytes, notes))
            }
            Err(e) => {
                if matches!(e, Error::Device(_)) {
                    self.opened.remove(k);
                }
                Err(e)
            }
        }
    }
}

/// An ellipsoid as the page draws it: centre, unit axes and semi-axes (largest first).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Shape {
    /// Link (1-based; n for the hand).
    pub link: usize,
    /// Centre relative to the point it is drawn at, m s⁻² (0 at rest with hand acceleration 0).
    pub centre: [f64; 3],
    /// Unit directions of the semi-axes, world axes.
    pub axes: [[f64; 3]; 3],
    /// Semi-axes, m s⁻² per N m of null-space torque (largest first).
    pub semi_axes: [f64; 3],
    /// The point it belongs to (link j's point, or the hand), m.
    pub at: [f64; 3],
}

impl Shape {
    fn of(link: usize, e: &Ellipsoid, at: Vector3<f64>) -> Shape {
        Shape {
            link,
            centre: e.centre.into(),
            axes: e.axes.map(Into::into),
            semi_axes: e.semi_axes,
            at: at.into(),
        }
    }
}

/// Everything the page shows at one configuration.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Point {
    /// The configuration, degrees or metres, q1 first.
    pub q: Vec<f64>,
    /// `drmap eval`'s columns for this arm.
    pub columns: Vec<String>,
    /// Their values (NaN where undefined; `within_limits` as 1 or 0).
    pub values: Vec<f64>,
    /// The arm as drawn: the base (where it is not joint 1's origin), joint 1's origin, every
    /// link point p₁…pₙ₋₁ (the origin of the next joint), the hand last; m.
    pub skeleton: Vec<[f64; 3]>,
    /// The hand's frame: its rotation's columns (the hand's x, y, z axes in the world).
    pub hand_axes: [[f64; 3]; 3],
    /// Whether the hand's task is singular here (the DRMEs are then undefined and left out).
    pub hand_singular: bool,
    /// The DRME of every link that has one, at rest with hand acceleration 0 (paper Eq. 13).
    pub drmes: Vec<Shape>,
    /// The hand's dynamic manipulability ellipsoid (Jₙ M⁻¹ of its point, paper Eq. 8), on the
    /// DRMEs' scale and unit.
    pub hand_dme: Option<Shape>,
}

/// `drmap eval`'s values at `q` (degrees or metres, q1 first) with `opts` and reach direction
/// `dir`, and the arm, its DRMEs and the hand's DME there.
pub fn point(model: &Model, q: &[f64], opts: &IndexOptions, dir: &Vector3<f64>) -> Result<Point> {
    let n = model.n();
    let qm = model.checked_from_user("q", q)?;
    let columns = Columns::of(model);
    let evaluation = Evaluation {
        model,
        columns: &columns,
        opts,
        dir: *dir,
    };
    let values = evaluation.values(&[q]).pop().expect("one row")?;
    let frames = Frames::new(model, &qm);
    let mut skeleton: Vec<[f64; 3]> = Vec::with_capacity(n + 2);
    if frames.origin(0).norm() > 1e-9 {
        skeleton.push([0.0; 3]);
    }
    skeleton.extend(frames.skeleton(model).into_iter().map(<[f64; 3]>::from));
    let rotation = frames.hand.rotation.to_rotation_matrix();
    let hand_axes = [0, 1, 2].map(|k| rotation.matrix().column(k).into_owned().into());
    let hand_singular = Workspace::new(model, &qm)?.hand_singular();
    let mut drmes = Vec::new();
    if !hand_singular {
        let rest = vec![0.0; n];
        let hand_acc = DVector::zeros(model.task.rows());
        for j in model.ranks().links(Kind::Drmm) {
            let e = crate::indices::drme(model, &qm, &rest, &hand_acc, j)?;
            drmes.push(Shape::of(j, &e, frames.point(model, j)));
        }
    }
    let dme = crate::indices::dme(model, &qm, n)?;
    Ok(Point {
        q: q.to_vec(),
        columns: columns.header(),
        values,
        skeleton,
        hand_axes,
        hand_singular,
        drmes,
        hand_dme: Some(Shape::of(n, &dme, frames.point(model, n))),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::cpu::CpuBackend;
    use crate::run::map::run_map;
    use crate::run::select::JobSpec;
    use crate::testing::preset;
    use crate::values::Precision;

    fn job(arm: &str, axes: &[&str], set: &[&str], link: usize) -> Job {
        let model = preset(arm);
        JobSpec {
            axes: axes.iter().map(|s| s.to_string()).collect(),
            set: set.iter().map(|s| s.to_string()).collect(),
            links: vec![link],
            ..JobSpec::default()
        }
        .job(model)
        .unwrap()
    }

    #[test]
    fn the_bytes_are_the_npy_file_drmap_map_writes() {
        let dir = tempfile::tempdir().unwrap();
        for (job, precision) in [
            (
                job("paper", &["q2=1:179:23", "q4=-30:150:17"], &["q1=-q2/2"], 2),
                Precision::F32,
            ),
            (
                job("panda", &["q2=-90:90:9", "q4=-170:-10:11"], &["q6=90"], 3),
                Precision::F64,
            ),
        ] {
            let mut cpu = CpuBackend { precision };
            let meta = run_map(&mut cpu, &job, dir.path(), None, &mut |_, _| {}).unwrap();
            let file = std::fs::read(dir.path().join(&meta.maps[0].file)).unwrap();
            let got = map_npy(&mut cpu, &job).unwrap();
            assert!(got.npy == file, "{}", meta.maps[0].name);
            assert_eq!(got.meta.maps, meta.maps);
            assert_eq!(got.values().len() as u64, job.len());
        }
    }

    #[test]
    fn several_maps_are_refused() {
        let model = preset("paper");
        let job = JobSpec {
            axes: vec!["q2=1:179:5".into()],
            ..JobSpec::default()
        }
        .job(model)
        .unwrap();
        let e = map_npy(
            &mut CpuBackend {
                precision: Precision::F32,
            },
            &job,
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("one map at a time"), "{e}");
    }

    #[test]
    fn a_point_is_evals_row_and_the_drmes_span_the_reconfiguration_matrix() {
        let model = preset("paper");
        let q = [-59.0, 118.0, -129.5, 141.0];
        let opts = IndexOptions::default();
        let dir = Vector3::z();
        let p = point(&model, &q, &opts, &dir).unwrap();
        let columns = Columns::of(&model);
        let evaluation = Evaluation {
            model: &model,
            columns: &columns,
            opts: &opts,
            dir,
        };
        let row = evaluation.values(&[&q]).pop().unwrap().unwrap();
        assert_eq!(p.columns, columns.header());
        assert_eq!(p.values, row);
        // joint 1 at the origin, three link points, the hand: 4 links of 0.3 m
        assert_eq!(p.skeleton.len(), 5);
        for pair in p.skeleton.windows(2) {
            let d = Vector3::from(pair[1]) - Vector3::from(pair[0]);
            assert!((d.norm() - 0.3).abs() < 1e-12);
        }
        // drmm_j is the product of the DRME's two semi-axes (planar: the third is 0)
        assert_eq!(p.drmes.len(), 3);
        for e in &p.drmes {
            let k = p
                .columns
                .iter()
                .position(|c| *c == format!("drmm_{}", e.link));
            let drmm = p.values[k.unwrap()];
            let r = model.ranks().drmm[e.link - 1];
            let product: f64 = e.semi_axes[..r].iter().product();
            assert!(
                (product - drmm).abs() <= 1e-9 * drmm.abs(),
                "{product} {drmm}"
            );
            assert!(e.semi_axes[2].abs() < 1e-9 && e.centre == [0.0; 3]);
        }
        let e = point(&model, &[1.0, 2.0], &opts, &dir).unwrap_err();
        assert!(e.to_string().starts_with("q has 2 values"), "{e}");
    }
}
