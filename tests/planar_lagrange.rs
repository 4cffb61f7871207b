//! The 3D multibody model of the S1000 with the 1-DOF arm, restricted to the y–z plane,
//! against the planar Lagrange equations derived by hand in `common/planar_1dof.rs`
//! (checked symbolically by `common/planar_1dof_derivation.py`).
#![allow(non_snake_case)]

mod common;

use aeromanip_core::algorithms::{
    aba, crba, forward_kinematics_velocity, kinetic_energy, potential_energy,
    reaction_wrench_on_parent, rnea,
};
use aeromanip_core::data::Data;
use aeromanip_core::model::{BaseKind, Model, ModelBuilder, UrdfSource};
use aeromanip_core::spatial::Transform;
use common::planar_1dof as planar;
use nalgebra::{DMatrix, Matrix3, Vector3, Vector4};

const TOL: f64 = 1e-10;

fn asset(path: &str) -> String {
    format!("{}/assets/{path}", env!("CARGO_MANIFEST_DIR"))
}

fn s1000_arm1() -> Model {
    let body = UrdfSource::from_file(asset("urdf/s1000_body.urdf")).unwrap();
    let arm = UrdfSource::from_file(asset("urdf/arm_1dof.urdf")).unwrap();
    let mut b = ModelBuilder::from_urdf(&body, BaseKind::Floating).unwrap();
    b.attach_urdf(
        &arm,
        0,
        Transform::from_translation(Vector3::new(0.0, 0.0, -0.12)),
    )
    .unwrap();
    b.build().unwrap()
}

fn params(model: &Model) -> planar::Params {
    let link = &model.bodies()[1].inertia;
    planar::Params {
        m_u: model.bodies()[0].inertia.mass,
        i_x: model.bodies()[0].inertia.inertia_com[(0, 0)],
        m_a: link.mass,
        i_a: link.inertia_com[(0, 0)],
        d: 0.12,
        c: -link.com.z,
        g: -model.gravity.z,
    }
}

fn roll(phi: f64) -> Matrix3<f64> {
    *nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), phi).matrix()
}

/// Planar (y, z, φ, θ) and rates → 3D `q` and `v` (body-frame base twist).
fn to_3d(qp: &Vector4<f64>, qdp: &Vector4<f64>) -> (Vec<f64>, Vec<f64>) {
    let (h_s, h_c) = (0.5 * qp[2]).sin_cos();
    let q = vec![0.0, qp[0], qp[1], h_s, 0.0, 0.0, h_c, qp[3]];
    let v_B = roll(qp[2]).transpose() * Vector3::new(0.0, qdp[0], qdp[1]);
    let v = vec![qdp[2], 0.0, 0.0, v_B.x, v_B.y, v_B.z, qdp[3]];
    (q, v)
}

/// Planar accelerations → 3D `v̇`: `d/dt v_B = Rᵀ p̈ − ω × v_B`.
fn accel_to_3d(qp: &Vector4<f64>, qdp: &Vector4<f64>, qddp: &Vector4<f64>) -> Vec<f64> {
    let (_, v) = to_3d(qp, qdp);
    let w = Vector3::new(qdp[2], 0.0, 0.0);
    let v_B = Vector3::new(v[3], v[4], v[5]);
    let dv_B = roll(qp[2]).transpose() * Vector3::new(0.0, qddp[0], qddp[1]) - w.cross(&v_B);
    vec![qddp[2], 0.0, 0.0, dv_B.x, dv_B.y, dv_B.z, qddp[3]]
}

/// The velocity map J with `v_3d = J q̇_planar`.
fn velocity_map(qp: &Vector4<f64>) -> DMatrix<f64> {
    let Rt = roll(qp[2]).transpose();
    let mut J = DMatrix::zeros(7, 4);
    for r in 0..3 {
        J[(3 + r, 0)] = Rt[(r, 1)];
        J[(3 + r, 1)] = Rt[(r, 2)];
    }
    J[(0, 2)] = 1.0;
    J[(6, 3)] = 1.0;
    J
}

fn random_planar_states(n: usize) -> Vec<(Vector4<f64>, Vector4<f64>, Vector4<f64>)> {
    let mut s = 0x5EEDu64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..n)
        .map(|_| {
            let q = Vector4::new(next(), next(), 0.8 * next(), 1.5 * next());
            let qd = Vector4::new(next(), next(), 2.0 * next(), 2.0 * next());
            let qdd = Vector4::new(3.0 * next(), 3.0 * next(), 5.0 * next(), 5.0 * next());
            (q, qd, qdd)
        })
        .collect()
}

#[test]
fn mass_matrix_matches_planar_lagrange() {
    let model = s1000_arm1();
    let p = params(&model);
    let mut data = Data::new(&model);
    for (qp, qdp, _) in random_planar_states(20) {
        let (q, _) = to_3d(&qp, &qdp);
        let J = velocity_map(&qp);
        let M = crba(&model, &mut data, &q).clone();
        let reduced = J.transpose() * M * &J;
        let expected = planar::mass_matrix(&p, &qp);
        for r in 0..4 {
            for c in 0..4 {
                assert!(
                    (reduced[(r, c)] - expected[(r, c)]).abs() < TOL,
                    "M[{r},{c}] at q = {qp:?}"
                );
            }
        }
    }
}

#[test]
fn inverse_dynamics_matches_planar_equations_and_reaction_wrench() {
    let model = s1000_arm1();
    let p = params(&model);
    let mut data = Data::new(&model);
    for (qp, qdp, qddp) in random_planar_states(20) {
        let (q, v) = to_3d(&qp, &qdp);
        let a = accel_to_3d(&qp, &qdp, &qddp);
        let tau = rnea(&model, &mut data, &q, &v, &a).clone();
        // Generalised forces by power equivalence: Q_yz = R f_B, Q_φ = n_x, Q_θ = τ_joint.
        let f_W = roll(qp[2]) * Vector3::new(tau[3], tau[4], tau[5]);
        let Q = Vector4::new(f_W.y, f_W.z, tau[0], tau[6]);
        let expected = planar::mass_matrix(&p, &qp) * qddp + planar::bias(&p, &qp, &qdp);
        assert!(
            (Q - expected).amax() < TOL,
            "M q̈ + b: {Q:?} vs {expected:?}"
        );
        // Out-of-plane components vanish.
        assert!(tau[1].abs() < TOL && tau[2].abs() < TOL && tau[3].abs() < TOL);
        assert!((tau[6] - planar::joint_torque_required(&p, &qp, &qdp, &qddp)).abs() < TOL);
        // The wrench the arm exerts on the UAV, about the UAV CoM.
        let w = reaction_wrench_on_parent(&model, &data, 1);
        let f_on_uav = roll(qp[2]) * w.force;
        let (fy, fz, tx) = planar::reaction_on_uav(&p, &qp, &qdp, &qddp);
        assert!(
            (f_on_uav.y - fy).abs() < TOL && (f_on_uav.z - fz).abs() < TOL,
            "reaction force"
        );
        assert!(
            (w.torque.x - tx).abs() < TOL,
            "reaction torque {} vs {tx}",
            w.torque.x
        );
        assert!(f_on_uav.x.abs() < TOL && w.torque.y.abs() < TOL && w.torque.z.abs() < TOL);
    }
}

#[test]
fn forward_dynamics_matches_planar_solution_under_thrust_and_torques() {
    let model = s1000_arm1();
    let p = params(&model);
    let mut data = Data::new(&model);
    for (k, (qp, qdp, _)) in random_planar_states(20).into_iter().enumerate() {
        let (u1, u2, tau_arm) = (90.0 + k as f64, 0.3 * k as f64 - 2.0, 0.1 * k as f64 - 1.0);
        let (q, v) = to_3d(&qp, &qdp);
        let tau = [u2, 0.0, 0.0, 0.0, 0.0, u1, tau_arm];
        let ddq = aba(&model, &mut data, &q, &v, &tau).unwrap().clone();
        let Q = planar::generalized_forces(&p, &qp, u1, u2, tau_arm);
        let expected = planar::mass_matrix(&p, &qp)
            .lu()
            .solve(&(Q - planar::bias(&p, &qp, &qdp)))
            .unwrap();
        // Back to world accelerations: p̈ = R (v̇_B + ω × v_B).
        let w = Vector3::new(v[0], 0.0, 0.0);
        let v_B = Vector3::new(v[3], v[4], v[5]);
        let p_dd = roll(qp[2]) * (Vector3::new(ddq[3], ddq[4], ddq[5]) + w.cross(&v_B));
        let got = Vector4::new(p_dd.y, p_dd.z, ddq[0], ddq[6]);
        assert!((got - expected).amax() < TOL, "{got:?} vs {expected:?}");
        assert!(ddq[1].abs() < TOL && ddq[2].abs() < TOL && p_dd.x.abs() < TOL);
    }
}

#[test]
fn energies_match_planar_expressions() {
    let model = s1000_arm1();
    let p = params(&model);
    let mut data = Data::new(&model);
    for (qp, qdp, _) in random_planar_states(10) {
        let (q, v) = to_3d(&qp, &qdp);
        forward_kinematics_velocity(&model, &mut data, &q, &v);
        assert!(
            (kinetic_energy(&model, &data) - planar::kinetic_energy(&p, &qp, &qdp)).abs() < TOL
        );
        assert!((potential_energy(&model, &data) - planar::potential_energy(&p, &qp)).abs() < TOL);
    }
}
