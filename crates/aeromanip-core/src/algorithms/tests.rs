//! Cross-checks of the algorithms against each other: CRBA against RNEA columns, ABA
//! against `M⁻¹(τ − h)`, RNEA of ABA's result against τ, hybrid dynamics against both.
#![allow(non_snake_case)]

use super::test_models::{
    random_axis_tree, random_mixed_planar_tree, random_planar_chain,
    random_planar_chain_on_planar_base, random_planar_tree, random_state, random_tree, s1000_arm3,
    Rng,
};
use super::*;
use crate::data::Data;
use crate::model::Model;
use crate::spatial::Force;
use nalgebra::{DMatrix, DVector, Vector3};

fn models() -> Vec<Model> {
    let mut m = vec![s1000_arm3()];
    for seed in 1..6 {
        m.push(random_tree(seed, 2 + seed as usize, true));
        m.push(random_tree(100 + seed, 1 + seed as usize, false));
        // Coordinate axes and unrotated placements: the specialised kernels.
        m.push(random_axis_tree(200 + seed, 3 + 2 * seed as usize, true));
        m.push(random_axis_tree(300 + seed, 2 + 2 * seed as usize, false));
        // Planar arms (the planar kernel of `aba`), about each axis.
        m.push(random_planar_tree(
            400 + seed,
            3 + seed as usize,
            true,
            seed as usize % 3,
        ));
        m.push(random_planar_tree(
            450 + seed,
            2 + seed as usize,
            false,
            seed as usize % 3,
        ));
        m.push(random_mixed_planar_tree(
            470 + seed,
            4 + 2 * seed as usize,
            true,
        ));
        // A floating base carrying a planar chain (the chain passes of `aba`).
        m.push(random_planar_chain(
            490 + seed,
            seed as usize,
            seed as usize % 3,
        ));
        m.push(random_planar_chain_on_planar_base(
            510 + seed,
            seed as usize,
            (seed as usize + 1) % 3,
        ));
    }
    m
}

fn set_random_external_forces(data: &mut Data, rng: &mut Rng) {
    for f in data.f_ext.iter_mut() {
        *f = Force::new(rng.vector3(1.0), rng.vector3(5.0));
    }
}

#[test]
fn crba_columns_equal_rnea_differences() {
    let mut rng = Rng::new(7);
    for model in models() {
        let mut data = Data::new(&model);
        let (q, v, _) = random_state(&model, &mut rng);
        let zero = vec![0.0; model.nv];
        let h = rnea(&model, &mut data, &q, &v, &zero).clone();
        let M = crba(&model, &mut data, &q).clone();
        for k in 0..model.nv {
            let mut e = zero.clone();
            e[k] = 1.0;
            let col = rnea(&model, &mut data, &q, &v, &e) - &h;
            let err = (col - M.column(k)).amax();
            assert!(err < 1e-10, "{}: column {k} differs by {err:e}", model.name);
        }
        assert!((&M - M.transpose()).amax() < 1e-12);
    }
}

#[test]
fn aba_equals_mass_matrix_solve_and_rnea_inverts_it() {
    let mut rng = Rng::new(11);
    for model in models() {
        let mut data = Data::new(&model);
        let (q, v, _) = random_state(&model, &mut rng);
        set_random_external_forces(&mut data, &mut rng);
        let tau: Vec<f64> = (0..model.nv).map(|_| rng.uniform(-3.0, 3.0)).collect();
        let zero = vec![0.0; model.nv];
        let h = rnea(&model, &mut data, &q, &v, &zero).clone();
        let M = crba(&model, &mut data, &q).clone();
        let expected = M
            .clone()
            .cholesky()
            .unwrap()
            .solve(&(DVector::from_vec(tau.clone()) - h));
        let ddq = aba(&model, &mut data, &q, &v, &tau).unwrap().clone();
        let scale = 1.0 + expected.amax();
        assert!(
            (&ddq - &expected).amax() < 1e-10 * scale,
            "{}: aba vs M⁻¹(τ−h)",
            model.name
        );
        let back = rnea(&model, &mut data, &q, &v, ddq.as_slice()).clone();
        assert!(
            (back - DVector::from_vec(tau)).amax() < 1e-10 * scale,
            "{}: rnea(aba) ≠ τ",
            model.name
        );
    }
}

#[test]
fn hybrid_dynamics_reproduces_rnea_torque_and_aba_base_acceleration() {
    let mut rng = Rng::new(13);
    for model in models().into_iter().filter(|m| m.has_floating_base()) {
        let mut data = Data::new(&model);
        let (q, v, accel) = random_state(&model, &mut rng);
        let prescribed: Vec<bool> = (0..model.nv).map(|k| k >= 6).collect();
        let base_wrench: Vec<f64> = (0..model.nv)
            .map(|k| if k < 6 { rng.uniform(-5.0, 5.0) } else { 0.0 })
            .collect();
        hybrid_dynamics(&model, &mut data, &q, &v, &base_wrench, &accel, &prescribed).unwrap();
        let (ddq, tau) = (data.ddq.clone(), data.tau.clone());
        for k in 6..model.nv {
            assert_eq!(ddq[k], accel[k]);
        }
        // RNEA of the full motion needs exactly the given base wrench and hybrid's torques.
        let need = rnea(&model, &mut data, &q, &v, ddq.as_slice()).clone();
        assert!(
            (&need - &tau).amax() < 1e-9,
            "{}: hybrid torque vs rnea",
            model.name
        );
        for k in 0..6 {
            assert!((need[k] - base_wrench[k]).abs() < 1e-9);
        }
        // ABA driven by those torques gives the same base acceleration.
        let fd = aba(&model, &mut data, &q, &v, tau.as_slice())
            .unwrap()
            .clone();
        assert!((fd - ddq).amax() < 1e-9, "{}: hybrid vs aba", model.name);
    }
}

#[test]
fn momentum_rate_equals_external_wrench_without_gravity() {
    // d/dt h = Σ external wrenches (world axes) when gravity is off: a check of RNEA's
    // bias terms independent of the mass matrix.
    let mut rng = Rng::new(17);
    let mut model = s1000_arm3();
    model.gravity = Vector3::zeros();
    let mut data = Data::new(&model);
    let (q, v, _) = random_state(&model, &mut rng);
    let tau = vec![0.0; model.nv];
    let ddq = aba(&model, &mut data, &q, &v, &tau).unwrap().clone();
    // Finite difference of world momentum along the motion.
    let h = 1e-6;
    let mom = |qs: &[f64], vs: &[f64], data: &mut Data| {
        forward_kinematics_velocity(&model, data, qs, vs);
        momentum(&model, data).to_vector()
    };
    let mut qp = vec![0.0; model.nq];
    let mut qm = vec![0.0; model.nq];
    let step: Vec<f64> = v.iter().map(|x| x * h).collect();
    let back: Vec<f64> = v.iter().map(|x| -x * h).collect();
    tangent_retract(&model, &q, &v, &step, &mut qp);
    tangent_retract(&model, &q, &v, &back, &mut qm);
    let vp: Vec<f64> = v.iter().zip(ddq.iter()).map(|(a, b)| a + h * b).collect();
    let vm: Vec<f64> = v.iter().zip(ddq.iter()).map(|(a, b)| a - h * b).collect();
    let rate = (mom(&qp, &vp, &mut data) - mom(&qm, &vm, &mut data)) / (2.0 * h);
    assert!(rate.amax() < 1e-6, "momentum rate {rate:?}");
}

/// `q ⊕ dq` with the free joint's translation given in body axes (as `v` is).
fn tangent_retract(model: &Model, q: &[f64], _v: &[f64], dq_body: &[f64], out: &mut [f64]) {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q);
    let R = data.X_world[0].rotation;
    let mut theta = dq_body.to_vec();
    let p = R * Vector3::new(dq_body[3], dq_body[4], dq_body[5]);
    theta[3..6].copy_from_slice(p.as_slice());
    crate::integrator::retract(model, q, &theta, out);
}

#[test]
fn reaction_wrench_balances_the_subtree() {
    // The wrench body i's subtree exerts on its parent equals minus the rate of the
    // subtree's momentum plus its weight and external wrenches (Newton–Euler of the subtree).
    let mut rng = Rng::new(19);
    let model = s1000_arm3();
    let mut data = Data::new(&model);
    let (q, v, a) = random_state(&model, &mut rng);
    rnea(&model, &mut data, &q, &v, &a);
    let arm_root = 1;
    let on_parent = reaction_wrench_on_parent(&model, &data, arm_root);
    // Sum over the subtree of (I a + v × I v − m g) in the parent (base) frame.
    let mut need = Force::zero();
    for i in 0..model.body_count() {
        if model.is_in_subtree(arm_root, i) {
            let b = &model.bodies[i];
            // data.a already includes the gravity offset.
            let fi = b.inertia.mul_motion(&data.a[i])
                + data.v[i].cross_force(&b.inertia.mul_motion(&data.v[i]));
            let X_0i = data.X_world[0].inverse().compose(&data.X_world[i]);
            need += X_0i.act_force(&fi);
        }
    }
    assert!((on_parent + need).to_vector().amax() < 1e-10);
}

#[test]
fn crba_matches_dense_inertia_sum_for_single_body() {
    let model = random_tree(3, 1, true);
    let mut data = Data::new(&model);
    let mut rng = Rng::new(5);
    let (q, _, _) = random_state(&model, &mut rng);
    let M = crba(&model, &mut data, &q).clone();
    let expected: DMatrix<f64> =
        DMatrix::from_iterator(6, 6, model.bodies[0].inertia.to_matrix().iter().copied());
    assert!((M - expected).amax() < 1e-14);
}
