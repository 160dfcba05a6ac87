//! Progress and Ctrl-C while the crate computes without the interpreter.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::time::{Duration, Instant};

use crate::errors::py_err;

/// How often, at most, a computation takes the interpreter back for progress and Ctrl-C.
const TICK: Duration = Duration::from_millis(100);

/// Progress and Ctrl-C while the crate computes without the interpreter: every [`TICK`] (and at
/// the end) it takes the interpreter back, runs Python's signal handlers (so Ctrl-C raises
/// `KeyboardInterrupt` here) and reports (done, total) to a callback or a tqdm bar. A Python
/// exception from either stops the computation and is kept, to be raised once it has stopped.
pub struct Watch {
    report: Report,
    last: Instant,
    shown: u64,
    error: Option<PyErr>,
}

/// Where progress goes.
enum Report {
    /// Nowhere.
    Silent,
    /// `callback(done, total)`.
    Callback(Py<PyAny>),
    /// A `tqdm.auto.tqdm` bar.
    Bar(Py<PyAny>),
}

impl Watch {
    /// `progress`: None (the default) or True for a tqdm bar where tqdm is installed (drawn once
    /// a run lasts more than a second; by default only for runs of at least `bar_from` steps),
    /// False for none, or a callable taking (done, total). `unit` names the steps.
    pub fn new(
        py: Python<'_>,
        progress: Option<&Bound<'_, PyAny>>,
        total: u64,
        bar_from: u64,
        desc: &str,
        unit: &str,
    ) -> PyResult<Watch> {
        let bar = match progress {
            None => total >= bar_from,
            Some(p) if p.is_callable() => false,
            Some(p) => p.is_truthy()?,
        };
        let report = match progress {
            Some(p) if p.is_callable() => Report::Callback(p.clone().unbind()),
            _ if bar => match py.import("tqdm.auto") {
                Ok(tqdm) => Report::Bar(tqdm_bar(py, &tqdm, total, desc, unit)?),
                Err(_) => Report::Silent,
            },
            _ => Report::Silent,
        };
        Ok(Watch {
            report,
            last: Instant::now(),
            shown: 0,
            error: None,
        })
    }

    /// Called by the computation after each step; an `Err` stops it.
    pub fn tick(&mut self, done: u64, total: u64) -> drmap::Result<()> {
        if done < total && self.last.elapsed() < TICK {
            return Ok(());
        }
        self.last = Instant::now();
        Python::attach(|py| {
            let reported = py.check_signals().and_then(|()| match &self.report {
                Report::Silent => Ok(()),
                Report::Callback(f) => f.call1(py, (done, total)).map(drop),
                Report::Bar(bar) => {
                    let step = done.saturating_sub(self.shown);
                    self.shown = done;
                    bar.call_method1(py, "update", (step,)).map(drop)
                }
            });
            reported.map_err(|e| {
                self.error = Some(e);
                drmap::Error::Interrupted
            })
        })
    }

    /// The run's outcome as Python sees it: the kept exception first, then the crate's error.
    /// Closes the bar.
    pub fn finish<T>(self, py: Python<'_>, result: drmap::Result<T>) -> PyResult<T> {
        if let Report::Bar(bar) = &self.report {
            bar.call_method0(py, "close")?;
        }
        match (self.error, result) {
            (Some(e), _) => Err(e),
            (None, r) => r.map_err(py_err),
        }
    }
}

/// A `tqdm.auto.tqdm` bar of `total` steps, drawn once the run lasts more than a second and
/// gone when it closes.
fn tqdm_bar(
    py: Python<'_>,
    tqdm: &Bound<'_, PyModule>,
    total: u64,
    desc: &str,
    unit: &str,
) -> PyResult<Py<PyAny>> {
    let kwargs = PyDict::new(py);
    kwargs.set_item("total", total)?;
    kwargs.set_item("desc", desc)?;
    kwargs.set_item("unit", unit)?;
    kwargs.set_item("unit_scale", true)?;
    kwargs.set_item("delay", 1.0)?;
    kwargs.set_item("leave", false)?;
    Ok(tqdm.getattr("tqdm")?.call((), Some(&kwargs))?.unbind())
}
