//! The workspace of one configuration that every index shares (Pinocchio's `Data`): frames, M,
//! M⁻¹, the task Jacobian, the two null-space projectors and the reconfiguration matrices Λⱼ.

use super::svd::{pinv_of_rank, singular_values};
use super::{Frames, crba, link_jacobian, singular_inertia, task_jacobian};
use crate::error::Result;
use crate::model::Model;
use nalgebra::DMatrix;
use std::cell::OnceCell;

/// Relative threshold on σ_r/σ₁ of Jₙ M⁻¹ (r: the task's generic rank) under which the hand
/// counts as singular and the reconfiguration indices as undefined (NaN) in f64.
pub const HAND_SINGULAR_F64: f64 = 64.0 * f64::EPSILON;

/// The quantities of one configuration that every index shares: the workspace of the reference.
pub struct Workspace<'a> {
    /// The arm.
    pub model: &'a Model,
    /// The frames at q.
    pub frames: Frames,
    /// M(q).
    pub m: DMatrix<f64>,
    /// M⁻¹, literally.
    pub m_inv: DMatrix<f64>,
    task: DMatrix<f64>,
    /// The task's generic rank: how many singular values its pseudo-inverses keep.
    task_rank: usize,
    /// The two null-space projectors, made on first use and shared by every link.
    null_dynamic: OnceCell<DMatrix<f64>>,
    null_kinematic: OnceCell<DMatrix<f64>>,
}

impl<'a> Workspace<'a> {
    /// Kinematics and the inertia matrix at q (rad or m); an error where M is singular.
    pub fn new(model: &'a Model, q: &[f64]) -> Result<Workspace<'a>> {
        Workspace::with_task_rank(model, q, model.ranks().task)
    }

    /// [`Workspace::new`] with the task's rank given (what the rank rule itself needs, before
    /// the model's ranks exist).
    pub fn with_task_rank(model: &'a Model, q: &[f64], task_rank: usize) -> Result<Workspace<'a>> {
        let frames = Frames::new(model, q);
        let m = crba(model, &frames);
        let m_inv = m
            .clone()
            .cholesky()
            .map(|c| c.inverse())
            .ok_or_else(|| singular_inertia(model))?;
        let task = task_jacobian(model, &frames);
        Ok(Workspace {
            model,
            frames,
            m,
            m_inv,
            task,
            task_rank,
            null_dynamic: OnceCell::new(),
            null_kinematic: OnceCell::new(),
        })
    }

    /// Jⱼ (3×n): the Jacobian of link j's point; j = n is the hand's position.
    pub fn jacobian(&self, j: usize) -> DMatrix<f64> {
        link_jacobian(self.model, &self.frames, j)
    }

    /// Jₙ, the hand's task Jacobian (3 or 6 rows).
    pub fn task(&self) -> &DMatrix<f64> {
        &self.task
    }

    /// (Jₙ M⁻¹)⁺ with the task's generic rank.
    pub fn dynamic_task_pinv(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let a = &self.task * &self.m_inv;
        let p = pinv_of_rank(&a, self.task_rank);
        (a, p)
    }

    /// I − (Jₙ M⁻¹)⁺ (Jₙ M⁻¹): the projector onto the torques that leave the hand's task
    /// acceleration alone.
    pub fn null_projector(&self) -> &DMatrix<f64> {
        self.null_dynamic.get_or_init(|| {
            let (a, p) = self.dynamic_task_pinv();
            let n = self.model.n();
            DMatrix::identity(n, n) - p * a
        })
    }

    /// Λⱼ = Jⱼ M⁻¹ [I − (Jₙ M⁻¹)⁺ Jₙ M⁻¹]  (paper Eq. 15).
    pub fn lambda(&self, j: usize) -> DMatrix<f64> {
        self.jacobian(j) * &self.m_inv * self.null_projector()
    }

    /// Λᵏⱼ = Jⱼ [I − Jₙ⁺ Jₙ]: the kinematic reconfiguration matrix (M = I).
    pub fn lambda_kinematic(&self, j: usize) -> DMatrix<f64> {
        let projector = self.null_kinematic.get_or_init(|| {
            let n = self.model.n();
            let p = pinv_of_rank(&self.task, self.task_rank);
            DMatrix::identity(n, n) - p * &self.task
        });
        self.jacobian(j) * projector
    }

    /// Whether Jₙ M⁻¹ has lost rank (the stretched arm): the reconfiguration indices are NaN there.
    pub fn hand_singular(&self) -> bool {
        let r = self.task_rank;
        let s = singular_values(&(&self.task * &self.m_inv));
        r == 0 || s.get(r - 1).is_none_or(|&x| x <= HAND_SINGULAR_F64 * s[0])
    }
}
