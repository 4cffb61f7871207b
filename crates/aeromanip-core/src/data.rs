//! [`Data`]: the preallocated workspace of the algorithms, one per model.
//!
//! Grouped by what each field depends on, as MuJoCo's `mjData`: every field says which
//! function sets it and its size. Nothing here is resized after [`Data::new`], so the
//! algorithms allocate nothing.
#![allow(non_snake_case)]

use crate::model::joint::AngleAnchor;
use crate::model::Model;
use crate::spatial::{Force, Inertia, Motion, RotationKind, Transform};
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

/// Workspace of the dynamics algorithms for one [`Model`].
#[derive(Clone, Debug)]
pub struct Data {
    // ---- inputs -------------------------------------------------------------------
    /// External wrench on each body, in body axes about the body origin; read by
    /// `rnea`, `aba` and `hybrid_dynamics`. Zero after `new`; the caller sets it.
    pub f_ext: Vec<Force>,

    // ---- position dependent ---------------------------------------------------------
    /// Pose of body i in its parent (the world for roots), `X_λi`; set by
    /// `forward_kinematics` (one per body).
    pub X_parent: Vec<Transform>,
    /// How the rotation of `X_parent[i]` is structured ([`crate::model::Joint::rotation_kind`]:
    /// a rotation about a coordinate axis, with its cosine and sine), so later passes skip
    /// the test; set with `X_parent` by `aba` and `hybrid_dynamics` (one per body).
    pub rotation: Vec<RotationKind>,
    /// Pose of body i in the world, `X_Wi`; set by `forward_kinematics` (one per body).
    pub X_world: Vec<Transform>,
    /// Composite inertia of the subtree of body i in body i's frame; set by `crba`.
    pub composite: Vec<Inertia>,
    /// Joint-space mass matrix (nv × nv, both triangles); set by `crba`.
    pub M: DMatrix<f64>,

    // ---- velocity dependent ---------------------------------------------------------
    /// Spatial velocity of body i in body axes; set by `forward_kinematics_velocity`,
    /// `rnea`, `aba` (one per body).
    pub v: Vec<Motion>,
    /// Spatial acceleration of body i in body axes, offset by −gravity (Featherstone's
    /// trick) in `rnea`; the true acceleration in `aba` (one per body).
    pub a: Vec<Motion>,
    /// Wrench the joint of body i transmits from its parent into body i's subtree, in
    /// body-i axes; set by `rnea` (one per body).
    pub f: Vec<Force>,

    // ---- articulated-body workspace (aba) -------------------------------------------
    /// Articulated-body inertia of body i (6 × 6, body axes); set by `aba`. Symmetric,
    /// and only its **upper triangle** (row ≤ column) is kept up to date: the
    /// backward-pass kernels accumulate it alone, and the lower triangle is filled in
    /// only where a pass reads it (`fill_lower_triangle_with_upper_triangle` gives the
    /// full matrix). On a floating planar chain (`Model::floating_planar_chain`) `aba`
    /// sets the base's alone, and not even it when the base is planar too
    /// (`Model::floating_planar_base`).
    pub IA: Vec<Matrix6<f64>>,
    /// Articulated bias force of body i; set by `aba`.
    pub pA: Vec<Vector6<f64>>,
    /// `IA S` of one-DOF joint i; set by `aba`.
    pub U: Vec<Vector6<f64>>,
    /// `Sᵀ IA S` of one-DOF joint i; set by `aba`.
    pub D: Vec<f64>,
    /// `τ − Sᵀ pA` of one-DOF joint i; set by `aba`.
    pub u: Vec<f64>,
    /// Velocity-product acceleration `v ×m S q̇` of body i; set by `aba`.
    pub c: Vec<Motion>,
    /// On a floating planar chain (`Model::floating_planar_chain`), joint i's
    /// acceleration as an affine function of its parent's, `q̈ = k − e · (α_0, a_1, a_2)`
    /// with the parent's acceleration in the parent's axes (local indices), as
    /// `[k, e_0, e_1, e_2]`: `(u − Uᵀ (X⁻¹ a_p + c)) / D` with the transform and `1 / D`
    /// folded in, so the acceleration pass waits on one dot product per link, not on a
    /// transform and a division; set by `aba`.
    pub(crate) acceleration_row: Vec<[f64; 4]>,
    /// Joint i's angle where the lean passes of a floating planar chain last anchored it
    /// (`anchor_angles_at_next_call`), with its sine and cosine; `AngleAnchor::NONE`
    /// until then. Those passes find the `sin_cos` of angles near it from it. The
    /// mass-matrix form of those calls (two or three links on a planar base) anchors
    /// link i's angle in the base instead: the sum of the joint angles up to it.
    pub(crate) angle_anchor: Vec<AngleAnchor>,
    /// Whether the next call of those passes sets `angle_anchor`.
    pub(crate) anchor_next_call: bool,

    // ---- outputs and scratch ----------------------------------------------------------
    /// Generalised forces (nv); set by `rnea`, and by `hybrid_dynamics` (the full τ).
    pub tau: DVector<f64>,
    /// Generalised accelerations (nv); set by `aba` and `hybrid_dynamics`.
    pub ddq: DVector<f64>,
}

impl Data {
    /// Allocates every buffer for `model`.
    pub fn new(model: &Model) -> Self {
        let nb = model.body_count();
        let nv = model.nv;
        Self {
            f_ext: vec![Force::zero(); nb],
            X_parent: vec![Transform::identity(); nb],
            rotation: vec![RotationKind::General; nb],
            X_world: vec![Transform::identity(); nb],
            composite: vec![Inertia::zero(); nb],
            M: DMatrix::zeros(nv, nv),
            v: vec![Motion::zero(); nb],
            a: vec![Motion::zero(); nb],
            f: vec![Force::zero(); nb],
            IA: vec![Matrix6::zeros(); nb],
            pA: vec![Vector6::zeros(); nb],
            U: vec![Vector6::zeros(); nb],
            D: vec![0.0; nb],
            u: vec![0.0; nb],
            c: vec![Motion::zero(); nb],
            acceleration_row: vec![[0.0; 4]; nb],
            angle_anchor: vec![AngleAnchor::NONE; nb],
            anchor_next_call: false,
            tau: DVector::zeros(nv),
            ddq: DVector::zeros(nv),
        }
    }

    /// Has the next call of the lean passes of a floating planar chain
    /// (`aba_joint_accelerations`) anchor the joints' angles where it finds them, for the
    /// calls after it to find their `sin_cos` from (RK4's first stage, then the others:
    /// `Dynamics::begin_step`). Results within an ulp or so of those without anchors,
    /// whatever the anchors (`AngleAnchor::sin_cos`), and the same bits for the same
    /// sequence of calls.
    pub(crate) fn anchor_angles_at_next_call(&mut self) {
        self.anchor_next_call = true;
    }

    /// Sets every external wrench to zero.
    pub fn clear_external_forces(&mut self) {
        self.f_ext.iter_mut().for_each(|f| *f = Force::zero());
    }
}
