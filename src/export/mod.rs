//! Writing results: atomic files, NPY maps with their JSON description, CSV, pictures.

pub mod atomic;
