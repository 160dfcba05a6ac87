#![doc = include_str!("../README.md")]

pub mod accuracy;
pub mod bench;
pub mod csv;
pub mod dynamics;
pub mod engine;
pub mod error;
pub mod export;
pub mod indices;
pub mod interrupt;
pub mod kinematics;
pub mod mapper;
pub mod paper;
pub mod robot;
pub mod simulate;
pub mod slice;
pub mod testing;

pub use error::{Error, Result};
