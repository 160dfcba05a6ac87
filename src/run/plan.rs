//! A map computed in memory, from its spec to its values: the checked job and the part of it
//! (a shard) that one call computes, the backend opened for it, and what the command line would
//! have printed on the way (which backend `auto` chose, a fallback). What Python's `Arm.map`
//! runs; `drmap map` writes the same values into files with [`super::map::run_map`].

use super::map::{MapValues, compute_map};
use super::select::{BackendSpec, JobSpec};
use crate::engine::Job;
use crate::error::Result;
use crate::export::map::Shard;
use crate::model::Model;

/// A map to compute: the job and, for a shard, the part of its grid.
pub struct MapPlan {
    job: Job,
    shard: Option<Shard>,
}

impl MapPlan {
    /// The job of `spec` on `model`, checked, and its part `shard` ("K/N", 1-based) if given.
    pub fn new(model: Model, spec: &JobSpec, shard: Option<&str>) -> Result<MapPlan> {
        let job = spec.job(model)?;
        let shard = shard.map(|s| Shard::parse(s, job.len())).transpose()?;
        Ok(MapPlan { job, shard })
    }

    /// The cells computed: the grid's, or the shard's.
    pub fn cells(&self) -> u64 {
        self.shard.map_or(self.job.len(), |s| s.len)
    }

    /// The shape of every map: the grid's (axes in the order given), or the shard's cells.
    pub fn shape(&self) -> Vec<usize> {
        match self.shard {
            Some(s) => vec![s.len as usize],
            None => self.job.slice.dims(),
        }
    }

    /// The maps' names (`drmm_2`, …), in the job's order.
    pub fn names(&self) -> Vec<String> {
        self.job.quantities.iter().map(|q| q.name()).collect()
    }

    /// Each axis' name and sample values (degrees or metres), in the order of the dimensions.
    pub fn axes(&self) -> Vec<(String, Vec<f64>)> {
        self.job
            .slice
            .axes
            .iter()
            .map(|a| (a.name(), (0..a.steps).map(|k| a.value(k)).collect()))
            .collect()
    }

    /// Opens the backend of `backend` and computes the map into memory ([`compute_map`]).
    /// `note` receives what the command line would print (why `auto` took the CPU, a fallback
    /// mid-map); `progress(done, total)` is called after every tile, and an error it returns
    /// stops the map.
    pub fn compute(
        &self,
        backend: &BackendSpec,
        note: &mut dyn FnMut(String),
        progress: &mut dyn FnMut(u64, u64) -> Result<()>,
    ) -> Result<MapValues> {
        let mut opened = backend.open(&self.job, note)?;
        let values = compute_map(opened.as_mut(), &self.job, self.shard, progress)?;
        if let Some(line) = opened.fell_back() {
            note(line);
        }
        Ok(values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::select::BackendChoice;
    use crate::values::{OwnedBlock, Precision};

    #[test]
    fn a_shard_of_a_plan_holds_its_part_of_the_grid_and_the_same_values() {
        let model = crate::testing::preset("paper");
        let spec = JobSpec {
            axes: vec!["q2=1:179:4".into(), "q4=1:179:3".into()],
            ..JobSpec::default()
        };
        let whole = MapPlan::new(model.clone(), &spec, None).unwrap();
        assert_eq!((whole.cells(), whole.shape()), (12, vec![4, 3]));
        assert_eq!(whole.names(), ["drmm_1", "drmm_2", "drmm_3"]);
        let axes = whole.axes();
        assert_eq!(axes[0].0, "q2");
        assert_eq!(
            axes[0].1,
            [1.0, 60.333333333333336, 119.66666666666667, 179.0]
        );
        let part = MapPlan::new(model.clone(), &spec, Some("2/3")).unwrap();
        assert_eq!((part.cells(), part.shape()), (4, vec![4]));
        assert!(MapPlan::new(model, &spec, Some("4/3")).is_err());
        let reference = BackendSpec {
            choice: BackendChoice::Reference,
            precision: Precision::F64,
            adapter: None,
        };
        let values = |plan: &MapPlan| -> Vec<f64> {
            let mut ticks = 0;
            let v = plan
                .compute(&reference, &mut |_| {}, &mut |_, _| {
                    ticks += 1;
                    Ok(())
                })
                .unwrap();
            assert!(ticks > 0);
            match &v.maps[1] {
                OwnedBlock::F64(v) => v.clone(),
                OwnedBlock::F32(_) => panic!("the reference computes in f64"),
            }
        };
        let (all, second) = (values(&whole), values(&part));
        assert_eq!(all.len(), 12);
        assert_eq!(
            second.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            all[4..8].iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
    }
}
