//! `drmap bench`: the backends' throughput over growing maps, against the machine's limits.
//!
//! - [`mod@measure`] ([`measure()`]): every backend warmed up, then timed on every shape,
//!   computing alone and as `drmap map` makes the map, and the fits of time against size
//!   ([`Report`]);
//! - [`shapes`]: what is measured, the paper maps, a 3-axis cube and the spatial shapes
//!   ([`SpatialShape`]);
//! - [`machine`]: the machine's limits (a measured peak of fused multiply-adds), peak memory,
//!   a least-squares fit;
//! - [`count`]: the kernel's operation count, counted by running the CPU twin on [`Counted`]
//!   numbers.
//!
//! Unlike the other analyses it reaches into the engines themselves: what it measures is them.

pub mod count;
pub mod machine;
pub mod measure;
pub mod shapes;

pub use count::{Counted, operations_per_configuration};
pub use machine::{fma_peak_f32, linear_fit, peak_rss, reset_peak_rss};
pub use measure::{BenchOptions, Fit, Report, Row, Shapes, Step, WarmUp, measure};
pub use shapes::{SPATIAL_SHAPES, SpatialShape, cube_job, paper_job};
