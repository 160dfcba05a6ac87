//! The rigid-body algorithms on the chain [`crate::model::Model`], each a free function in a
//! file named after it, in f64 (the reference of everything else):
//!
//! - [`kinematics`]: every body's frame, joint axis and origin at q ([`Frames`]), and the
//!   velocities and accelerations of a motion (q, q̇, q̈) ([`Motion`]);
//! - [`jacobian`]: point, angular and task Jacobians, and the velocity-product term J̇q̇;
//! - [`crba`](fn@crba): the joint-space inertia matrix M(q) by the composite-rigid-body algorithm;
//! - [`rnea`](fn@rnea): inverse dynamics by recursive Newton–Euler, and from it h(q, q̇) and g(q);
//! - [`forward`]: q̈ = M⁻¹(τ − h − g − Dq̇), the energy, and the RK4 step.
//!
//! Everything is expressed in the world (base) frame.

pub mod checks;
pub mod crba;
pub mod forward;
pub mod jacobian;
pub mod kinematics;
pub mod ranks;
pub mod rnea;
pub mod svd;
pub mod workspace;

pub use checks::{check_mass_matrix, draw_configs, sample_configs, singular_inertia};
pub use crba::crba;
pub use forward::{State, energy, forward_dynamics, rk4_step};
pub use jacobian::{
    angular_jacobian, link_jacobian, point_bias, point_jacobian, task_bias, task_jacobian,
};
pub use kinematics::{Frames, Motion};
pub use ranks::generic_ranks;
pub use rnea::{coriolis, damping, gravity, rnea};
pub use workspace::Workspace;

#[cfg(test)]
mod tests;
