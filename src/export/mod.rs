//! Writing results: atomic files, NPY maps with their JSON description, CSV, pictures.

pub mod atomic;
pub mod csv;
pub mod direct;
pub mod map;
pub mod merge;
pub mod npy;
pub mod pictures;
pub mod plot;
