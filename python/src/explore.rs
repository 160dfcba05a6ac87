//! `drmap.explore(arm, …)`: the page of `drmap explore` served from a notebook. The server is
//! the crate's own (`drmap::explore`); it runs on a thread of its own, without the interpreter,
//! until the process ends, and this returns its URL at once.

use crate::arm::Arm;
use crate::convert::{assignments, axis_range, precision as parse_precision, text};
use crate::errors::{py_err, value_error};
use drmap::explore::{ArmOrigin, ExploreOptions, Explorer, MAX_CELLS};
use drmap::run::select::{BackendChoice, BackendSpec, JobSpec};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::net::IpAddr;

/// Serves `drmap explore`'s page for `arm` on a local HTTP server, on a thread of its own, and
/// returns its URL (`http://127.0.0.1:PORT/`). `axes` ({joint: (from, to, steps)}, two of them)
/// and `set` ({joint: value or expression}) give the starting slice (default: as
/// `drmap explore` chooses it), `index` and `link` the starting map, `backend` and `precision`
/// how maps are computed; `bind` (loopback unless told), `port` (0: a free one) and
/// `max_cells` (the largest map served, 2²² cells by default) as for `drmap explore`; `open`
/// opens it in the default browser. The server lives until the interpreter exits. The arm's
/// task is its own (load it with `task="pose"` to explore the pose task). Raises ValueError for
/// a bad view, with the command line's message.
#[pyfunction]
#[pyo3(signature = (arm, *, axes=None, set=None, index="drmm", link=None, backend="auto", precision="f32", bind="127.0.0.1", port=0, max_cells=MAX_CELLS, open=false))]
#[allow(clippy::too_many_arguments)]
pub fn explore(
    arm: &Arm,
    axes: Option<&Bound<'_, PyAny>>,
    set: Option<&Bound<'_, PyAny>>,
    index: &str,
    link: Option<usize>,
    backend: &str,
    precision: &str,
    bind: &str,
    port: u16,
    max_cells: u64,
    open: bool,
) -> PyResult<String> {
    let mut job = JobSpec {
        index: vec![index.to_string()],
        links: link.into_iter().collect(),
        ..JobSpec::default()
    };
    if let Some(axes) = axes {
        let d = axes.cast::<PyDict>().map_err(|_| {
            value_error(
                "axes: expected a dict {joint: (from, to, steps)}, e.g. {\"q2\": (1, 179, 179)}",
            )
        })?;
        for (k, v) in d.iter() {
            job.axes.push(format!("{}={}", text(&k)?, axis_range(&v)?));
        }
    }
    if let Some(set) = set {
        job.set = assignments(set, "set", "{joint: expression}")?
            .into_iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
    }
    if max_cells == 0 {
        return Err(value_error("max_cells 0: expected at least one cell"));
    }
    let options = ExploreOptions {
        job,
        backend: BackendSpec {
            choice: BackendChoice::parse(backend).map_err(py_err)?,
            precision: parse_precision(precision)?,
            adapter: None,
        },
        max_cells,
    };
    let bind: IpAddr = bind.parse().map_err(|_| {
        value_error(format!(
            "bind '{bind}': expected an IP address, e.g. 127.0.0.1"
        ))
    })?;
    let explorer = Explorer::new(ArmOrigin::Model(arm.model.clone()), options).map_err(py_err)?;
    let (listener, url) = Explorer::bind(bind, port).map_err(py_err)?;
    std::thread::Builder::new()
        .name(format!("drmap-explore {url}"))
        .spawn(move || {
            if let Err(e) = explorer.serve(listener, &|| false) {
                eprintln!("drmap.explore: {e}");
            }
        })
        .map_err(|e| value_error(format!("cannot start the server's thread: {e}")))?;
    if open {
        let _ = open_browser(&url);
    }
    Ok(url)
}

/// Opens `url` with Python's `webbrowser` module.
fn open_browser(url: &str) -> PyResult<()> {
    Python::attach(|py| {
        py.import("webbrowser")?.call_method1("open", (url,))?;
        Ok(())
    })
}
