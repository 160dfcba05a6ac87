#![doc = include_str!("../README.md")]

pub mod accuracy;
pub mod algorithm;
pub mod atlas;
pub mod bench;
pub mod csv;
pub mod engine;
pub mod error;
pub mod export;
pub mod indices;
pub mod interrupt;
pub mod mapper;
pub mod model;
pub mod paper;
pub mod robot;
pub mod simulate;
pub mod slice;
pub mod testing;
pub mod track;
pub mod values;

pub use error::{Error, Result};
