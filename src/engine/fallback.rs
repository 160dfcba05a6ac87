//! A GPU that goes away mid-map: [`Fallback`] runs a job on its first backend and, if that one
//! reports a lost device, finishes the remaining tiles on its second (the CPU fast path), keeping
//! a record of which tiles came from where for `map.json`.

use super::{Backend, BackendInfo, Job, Sink, Tile};
use crate::error::{Error, Result};

pub use crate::values::TileSource;

/// A backend with a second to finish on when the first loses its device.
pub struct Fallback {
    first: Box<dyn Backend>,
    second: Box<dyn Backend>,
    sources: Vec<TileSource>,
    fell_back: Option<String>,
}

impl Fallback {
    /// `first`, and `second` for the tiles after a lost device.
    pub fn new(first: Box<dyn Backend>, second: Box<dyn Backend>) -> Fallback {
        Fallback {
            first,
            second,
            sources: Vec::new(),
            fell_back: None,
        }
    }
}

/// Appends the run of `tiles` computed by `info` to `sources`.
fn record(sources: &mut Vec<TileSource>, info: &BackendInfo, tiles: &[Tile]) {
    if let (Some(a), Some(b)) = (tiles.first(), tiles.last()) {
        sources.push(TileSource {
            backend: info.backend.clone(),
            adapter: info.adapter.clone(),
            from: a.start,
            to: b.start + b.len as u64,
        });
    }
}

impl Backend for Fallback {
    fn info(&self) -> BackendInfo {
        self.first.info()
    }

    fn tile_len(&self, job: &Job) -> usize {
        self.first.tile_len(job)
    }

    fn readback_seconds(&self) -> Option<f64> {
        self.first.readback_seconds()
    }

    fn kernel_seconds(&self) -> Option<f64> {
        self.first.kernel_seconds()
    }

    fn sources(&self) -> Option<Vec<TileSource>> {
        Some(self.sources.clone())
    }

    fn fell_back(&self) -> Option<String> {
        self.fell_back.clone()
    }

    fn run(&mut self, job: &Job, tiles: &[Tile], sink: &mut Sink<'_>) -> Result<()> {
        self.sources.clear();
        self.fell_back = None;
        let (mut delivered, mut sink_failed) = (0, false);
        let result = self.first.run(job, tiles, &mut |tile, data| {
            let r = sink(tile, data);
            match r {
                Ok(()) => delivered += 1,
                Err(_) => sink_failed = true,
            }
            r
        });
        let (first, second) = (self.first.info(), self.second.info());
        record(&mut self.sources, &first, &tiles[..delivered]);
        match result {
            Ok(()) => Ok(()),
            // The device went away (not the writer, not an interrupt): the CPU finishes.
            Err(Error::Device(why)) if !sink_failed => {
                let rest = &tiles[delivered..];
                self.fell_back = Some(format!(
                    "the GPU ({}) was lost after {delivered} of {} tiles ({why}); the remaining {} \
                     tiles were computed on the {} fast path ({})",
                    first.adapter,
                    tiles.len(),
                    rest.len(),
                    second.backend,
                    second.adapter
                ));
                self.second.run(job, rest, sink)?;
                record(&mut self.sources, &second, rest);
                Ok(())
            }
            Err(e) => Err(e),
        }
    }
}
