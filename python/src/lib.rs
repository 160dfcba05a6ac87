//! The compiled half of the Python package `drmap` (README.md#python): the crate's arms, indices,
//! maps and simulations, numpy in and out. Every check and computation is the crate's own
//! (`drmap::run::select`, `drmap::run::eval`, `drmap::run::plan`, `drmap::run::arm`,
//! `drmap::analysis::simulate`); these files only turn Python's arguments into the crate's
//! descriptions and its results into numpy arrays. The interpreter is released while the crate
//! computes; it is taken back, at most every 0.1 s, to report progress and to notice Ctrl-C.
//!
//! One file per exposed class or method group: [`arm`] the `Arm` class (loading, properties,
//! and the declaration of every method), [`eval`], [`map`] (with the `Map` class) and
//! [`simulate`] the bodies of its computations; [`convert`] the arguments and arrays,
//! [`progress`] the progress bar and Ctrl-C, [`errors`] the exceptions. This file only
//! registers the module.

mod arm;
mod convert;
mod errors;
mod eval;
mod explore;
mod inspect;
mod map;
mod progress;
mod simulate;

use pyo3::prelude::*;

/// Dynamic Reconfiguration Manipulability maps and indices of redundant robot arms (planar, and
/// spatial from URDF), numpy in and out: the compiled half of the package `drmap`.
#[pymodule]
mod _drmap {
    #[pymodule_export]
    use super::arm::Arm;
    #[pymodule_export]
    use super::explore::explore;
    #[pymodule_export]
    use super::map::Map;

    use pyo3::prelude::*;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        // The built-in arms `Arm.preset` knows.
        m.add("PRESETS", drmap::load::preset_names())
    }
}
