//! Hybrid dynamics: some coordinates have prescribed accelerations (an arm following its
//! trajectory), the others are free (the floating base); solve for both the free
//! accelerations and the forces the prescribed coordinates need.
//!
//! Featherstone's hybrid articulated-body algorithm (RBDA §9.2), in O(n): in the backward
//! pass a prescribed one-DOF joint is rigid with a known acceleration, so its body's
//! articulated inertia reaches the parent unprojected and its bias gains `IA (c + S q̈)`;
//! a free joint is projected as in ABA. At a floating base the 6×6 system
//! `IA (a' + q̈) + pA = τ` is split into its free and prescribed rows. The forward pass
//! gives every acceleration, and each prescribed joint's force `Sᵀ (IA a + pA)`.
//!
//! A subtree whose joints are all prescribed moves as one rigid body with a known
//! acceleration, so its articulated inertia *is* its composite rigid-body inertia: it is
//! kept as an [`Inertia`](crate::spatial::Inertia) in `data.composite` (10 numbers, cheap
//! to transform) and only bodies with a free joint below them carry a 6×6 `data.IA`. For
//! an arm that follows its trajectory on a floating base (the coupled model) no 6×6
//! transform remains.
//!
//! (Before issue 6 this was one RNEA with `q̈_F = 0`, one CRBA and a Cholesky
//! factorisation of `M_FF`: the same equations, about 3× the work. That version is
//! kept in `benches/baseline/` for A/B timing.)
#![allow(non_snake_case)]

use super::aba::{
    add_subspace, add_to_parent, first_pass, ldlt_solve, revolute_axis_to_parent, subspace_vector,
};
use super::world_gravity_offset;
use crate::data::Data;
use crate::model::{JointKind, Model};
use crate::spatial::{Force, Motion, RotationKind};
use nalgebra::{Matrix6, Vector6};

/// Bodies whose `data.IA` holds a 6×6 articulated part (a free joint in their subtree),
/// one bit each; models over 128 bodies keep one for every body.
struct Articulated {
    bits: u128,
    all: bool,
}

impl Articulated {
    fn new(body_count: usize) -> Self {
        Self {
            bits: 0,
            all: body_count > 128,
        }
    }
    #[inline]
    fn get(&self, i: usize) -> bool {
        self.all || (self.bits >> i) & 1 == 1
    }
    #[inline]
    fn set(&mut self, i: usize) {
        if !self.all {
            self.bits |= 1 << i;
        }
    }
}

/// Solves hybrid dynamics at `(q, v)`. `prescribed[k]` marks coordinate k of `v` as
/// prescribed with acceleration `accel[k]`; the free ones take their force `tau[k]`.
/// Writes `data.ddq` (every acceleration) and `data.tau` (every force: the given ones on
/// free coordinates, the required ones on prescribed ones), `data.v`, `data.a` and
/// `data.X_parent` as `aba` does, and `data.composite[i]` for every body whose subtree
/// is rigid (prescribed joints only). `None` if the free part of the mass matrix is
/// singular.
pub fn hybrid_dynamics(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    accel: &[f64],
    prescribed: &[bool],
) -> Option<()> {
    hybrid::<true>(model, data, q, v, tau, accel, prescribed)
}

/// [`hybrid_dynamics`] without the forces of the prescribed coordinates: writes
/// `data.ddq` only (`data.tau` and the accelerations `data.a` of bodies in rigid
/// subtrees are left stale). What an integrator needs, and cheaper: a rigid arm on a
/// floating base needs no pass from the base to its tip.
pub fn hybrid_accelerations(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    accel: &[f64],
    prescribed: &[bool],
) -> Option<()> {
    hybrid::<false>(model, data, q, v, tau, accel, prescribed)
}

fn hybrid<const FORCES: bool>(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    accel: &[f64],
    prescribed: &[bool],
) -> Option<()> {
    first_pass::<false>(model, data, q, v);
    let mut articulated = Articulated::new(model.body_count());
    if articulated.all {
        data.IA.iter_mut().for_each(|m| m.fill(0.0));
    }
    backward_pass(model, data, tau, accel, prescribed, &mut articulated)?;
    forward_pass::<FORCES>(model, data, tau, accel, prescribed, &articulated)
}

/// Leaves to root: composite inertias of rigid subtrees, articulated inertias above free
/// joints.
fn backward_pass(
    model: &Model,
    data: &mut Data,
    tau: &[f64],
    accel: &[f64],
    prescribed: &[bool],
    art: &mut Articulated,
) -> Option<()> {
    for i in (0..model.body_count()).rev() {
        let joint = &model.joints[i];
        let parent = model.bodies[i].parent;
        let iv = joint.v_index;
        let rigid = !matches!(joint.kind, JointKind::Free) && prescribed[iv] && !art.get(i);
        if rigid {
            // Rigid subtree moving with known q̈: pa = pA + Ic (c + S q̈) into the parent.
            if let Some(p) = parent {
                let ac = add_subspace(joint, data.c[i], accel[iv]);
                let X = &data.X_parent[i];
                let pa = Force::from_vector(&data.pA[i]) + data.composite[i].mul_motion(&ac);
                let kind = data.rotation[i];
                let f = X.act_force_kind(kind, &pa);
                let in_parent = data.composite[i].transformed_kind(X, kind);
                data.composite[p] = data.composite[p].plus(&in_parent);
                add_force(&mut data.pA[p], &f);
            }
            continue;
        }
        // A floating base is solved in the forward pass.
        if let JointKind::Free = joint.kind {
            continue;
        }
        // Articulated: the full 6×6 of the body and its subtree.
        let mut IAi = data.composite[i].to_matrix();
        if art.get(i) {
            // The axis kernel accumulates upper triangles only.
            data.IA[i].fill_lower_triangle_with_upper_triangle();
            IAi += data.IA[i];
        }
        data.IA[i] = IAi;
        if let Some(p) = parent {
            if !art.get(p) {
                data.IA[p].fill(0.0);
                art.set(p);
            }
        }
        if prescribed[iv] {
            if let Some(p) = parent {
                let ac = add_subspace(joint, data.c[i], accel[iv]);
                let pa = data.pA[i] + IAi * ac.to_vector();
                add_to_parent(data, i, p, &IAi, &pa);
            }
            continue;
        }
        let t = tau[iv];
        if let Some(p) = parent {
            if let RotationKind::Axis { k, c, s } = data.rotation[i] {
                let (lo, hi) = data.IA.split_at_mut(i);
                let (plo, phi) = data.pA.split_at_mut(i);
                let pos = &data.X_parent[i].translation;
                let (IAi, pAi, ci) = (&hi[0], &phi[0], &data.c[i]);
                let (IAp, pAp) = (&mut lo[p], &mut plo[p]);
                let (U, D, u) = match k {
                    0 => revolute_axis_to_parent::<0>(IAi, pAi, ci, t, c, s, pos, IAp, pAp),
                    1 => revolute_axis_to_parent::<1>(IAi, pAi, ci, t, c, s, pos, IAp, pAp),
                    _ => revolute_axis_to_parent::<2>(IAi, pAi, ci, t, c, s, pos, IAp, pAp),
                }?;
                data.U[i] = U;
                data.D[i] = D;
                data.u[i] = u;
                continue;
            }
        }
        let (U, D, u) = match joint.subspace_index() {
            Some(k) => (IAi.column(k).into_owned(), IAi[(k, k)], t - data.pA[i][k]),
            None => {
                let S = subspace_vector(joint);
                let U = IAi * S;
                (U, S.dot(&U), t - S.dot(&data.pA[i]))
            }
        };
        if D <= 0.0 || !D.is_finite() {
            return None;
        }
        data.U[i] = U;
        data.D[i] = D;
        data.u[i] = u;
        if let Some(p) = parent {
            let Dinv = 1.0 / D;
            let mut Ia = IAi;
            Ia.ger(-Dinv, &U, &U, 1.0);
            let pa = data.pA[i] + Ia * data.c[i].to_vector() + U * (u * Dinv);
            add_to_parent(data, i, p, &Ia, &pa);
        }
    }
    Some(())
}

#[inline]
fn add_force(pA: &mut Vector6<f64>, f: &Force) {
    pA[0] += f.torque.x;
    pA[1] += f.torque.y;
    pA[2] += f.torque.z;
    pA[3] += f.force.x;
    pA[4] += f.force.y;
    pA[5] += f.force.z;
}

/// Root to leaves: free accelerations, and prescribed forces when `FORCES`.
fn forward_pass<const FORCES: bool>(
    model: &Model,
    data: &mut Data,
    tau: &[f64],
    accel: &[f64],
    prescribed: &[bool],
    art: &Articulated,
) -> Option<()> {
    let a_world = world_gravity_offset(&model.gravity);
    for (i, (joint, body)) in model.joints.iter().zip(&model.bodies).enumerate() {
        let iv = joint.v_index;
        // In a rigid subtree nothing below depends on this body's acceleration but the
        // prescribed forces.
        if !FORCES && !art.get(i) && !matches!(joint.kind, JointKind::Free) && prescribed[iv] {
            data.ddq[iv] = accel[iv];
            continue;
        }
        let a_parent = body.parent.map_or(a_world, |p| data.a[p]);
        let ai = data.X_parent[i].inv_act_motion(&a_parent) + data.c[i];
        match &joint.kind {
            JointKind::Free if !art.get(i) && !prescribed[iv..iv + 6].contains(&true) => {
                // A rigid subtree on a free base: Ic (a' + q̈) + pA = τ in closed form.
                let f = Force::from_slice(&tau[iv..iv + 6]) - Force::from_vector(&data.pA[i]);
                let a = data.composite[i].solve_motion(&f)?;
                let qdd = a - ai;
                qdd.write_to(&mut data.ddq.as_mut_slice()[iv..iv + 6]);
                data.tau.as_mut_slice()[iv..iv + 6].copy_from_slice(&tau[iv..iv + 6]);
                data.a[i] = a;
            }
            JointKind::Free => {
                let mut IA = data.composite[i].to_matrix();
                if art.get(i) {
                    data.IA[i].fill_lower_triangle_with_upper_triangle();
                    IA += data.IA[i];
                }
                data.IA[i] = IA;
                let qdd = free_joint(
                    &data.IA[i],
                    &data.pA[i],
                    &ai.to_vector(),
                    &tau[iv..iv + 6],
                    &accel[iv..iv + 6],
                    &prescribed[iv..iv + 6],
                )?;
                let a = ai.to_vector() + qdd;
                // τ = IA a + pA on every row (the free rows reproduce the given τ).
                let f = data.IA[i] * a + data.pA[i];
                for k in 0..6 {
                    data.ddq[iv + k] = qdd[k];
                    data.tau[iv + k] = if prescribed[iv + k] {
                        f[k]
                    } else {
                        tau[iv + k]
                    };
                }
                data.a[i] = Motion::from_vector(&a);
            }
            _ if prescribed[iv] => {
                let a = add_subspace(joint, ai, accel[iv]);
                data.ddq[iv] = accel[iv];
                data.tau[iv] = if art.get(i) {
                    let f = data.IA[i] * a.to_vector() + data.pA[i];
                    match joint.subspace_index() {
                        Some(k) => f[k],
                        None => subspace_vector(joint).dot(&f),
                    }
                } else {
                    let f = data.composite[i].mul_motion(&a) + Force::from_vector(&data.pA[i]);
                    match &joint.kind {
                        JointKind::Revolute { axis } => axis.dot(&f.torque),
                        JointKind::Prismatic { axis } => axis.dot(&f.force),
                        JointKind::Free => unreachable!("handled above"),
                    }
                };
                data.a[i] = a;
            }
            _ => {
                let Ua = data.U[i].fixed_rows::<3>(0).dot(&ai.angular)
                    + data.U[i].fixed_rows::<3>(3).dot(&ai.linear);
                let qdd = (data.u[i] - Ua) / data.D[i];
                data.ddq[iv] = qdd;
                data.tau[iv] = tau[iv];
                data.a[i] = add_subspace(joint, ai, qdd);
            }
        }
    }
    Some(())
}

/// Accelerations `q̈` of a floating base from `IA (a' + q̈) + pA = τ` with the rows
/// marked `prescribed` known (`q̈ = accel` there) and the others' `τ` given.
#[allow(clippy::needless_range_loop)]
fn free_joint(
    IA: &Matrix6<f64>,
    pA: &Vector6<f64>,
    a0: &Vector6<f64>,
    tau: &[f64],
    accel: &[f64],
    prescribed: &[bool],
) -> Option<Vector6<f64>> {
    let mut qdd = Vector6::zeros();
    for k in 0..6 {
        if prescribed[k] {
            qdd[k] = accel[k];
        }
    }
    // r = τ − pA − IA (a' + q̈_P) on the free rows; solve IA_FF q̈_F = r_F.
    let r = Vector6::from_column_slice(tau) - pA - IA * (a0 + qdd);
    let mut free = [0usize; 6];
    let mut n = 0;
    for k in 0..6 {
        if !prescribed[k] {
            free[n] = k;
            n += 1;
        }
    }
    if n == 6 {
        return super::aba::solve_spd6(IA, &r);
    }
    let mut a = [[0.0; 6]; 6];
    let mut x = [0.0; 6];
    for c in 0..n {
        x[c] = r[free[c]];
        for rr in 0..n {
            a[c][rr] = IA[(free[rr], free[c])];
        }
    }
    ldlt_solve::<6>(&mut a, n, &mut x)?;
    for c in 0..n {
        qdd[free[c]] = x[c];
    }
    Some(qdd)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::rnea;
    use crate::algorithms::test_models::{
        random_axis_tree, random_state, random_tree, s1000_arm3, Rng,
    };

    /// The S1000 with its 3-DOF arm and `count` pairs of random trees (general joints;
    /// mostly coordinate-axis joints), alternately floating and fixed.
    fn test_models(seed: u64, count: u64) -> Vec<Model> {
        let mut models = vec![s1000_arm3()];
        for k in 0..count {
            let (n, floating) = (3 + k as usize, k % 2 == 0);
            models.push(random_tree(seed + k, n, floating));
            models.push(random_axis_tree(seed + 20 + k, n + 1, floating));
        }
        models
    }

    /// Every pattern of prescribed coordinates, on floating and fixed-base trees: RNEA of
    /// the returned accelerations needs exactly the returned forces, which equal the
    /// given ones on free coordinates; prescribed accelerations are returned unchanged.
    #[test]
    fn mixed_prescribed_patterns_agree_with_inverse_dynamics() {
        let mut rng = Rng::new(23);
        for model in &test_models(40, 6) {
            for trial in 0..12 {
                let mut data = Data::new(model);
                let (q, v, accel) = random_state(model, &mut rng);
                let tau: Vec<f64> = (0..model.nv).map(|_| rng.uniform(-3.0, 3.0)).collect();
                let prescribed: Vec<bool> =
                    (0..model.nv).map(|_| rng.uniform(0.0, 1.0) < 0.5).collect();
                hybrid_dynamics(model, &mut data, &q, &v, &tau, &accel, &prescribed).unwrap();
                let (ddq, out) = (data.ddq.clone(), data.tau.clone());
                let need = rnea(model, &mut data, &q, &v, ddq.as_slice()).clone();
                let scale = 1.0 + ddq.amax() + out.amax();
                for k in 0..model.nv {
                    assert!(
                        (need[k] - out[k]).abs() < 1e-10 * scale,
                        "{} trial {trial}: coordinate {k}",
                        model.name
                    );
                    if prescribed[k] {
                        assert_eq!(ddq[k], accel[k]);
                    } else {
                        assert_eq!(out[k], tau[k]);
                    }
                }
            }
        }
    }

    /// Skipping the prescribed forces changes no acceleration, bit for bit.
    #[test]
    fn accelerations_only_equal_the_full_solve() {
        let mut rng = Rng::new(31);
        for model in &test_models(60, 4) {
            for trial in 0..8 {
                let (q, v, accel) = random_state(model, &mut rng);
                let tau: Vec<f64> = (0..model.nv).map(|_| rng.uniform(-3.0, 3.0)).collect();
                // Trial 0: the coupled model's pattern (base free, every joint prescribed).
                let prescribed: Vec<bool> = (0..model.nv)
                    .map(|k| match trial {
                        0 => k >= 6 || !model.has_floating_base(),
                        _ => rng.uniform(0.0, 1.0) < 0.5,
                    })
                    .collect();
                let (mut full, mut fast) = (Data::new(model), Data::new(model));
                hybrid_dynamics(model, &mut full, &q, &v, &tau, &accel, &prescribed).unwrap();
                hybrid_accelerations(model, &mut fast, &q, &v, &tau, &accel, &prescribed).unwrap();
                assert_eq!(full.ddq, fast.ddq, "{} trial {trial}", model.name);
            }
        }
    }
}
