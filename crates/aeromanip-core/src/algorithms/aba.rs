//! Articulated-body algorithm: forward dynamics `q̈ = M⁻¹(τ − h)` in O(n).
//!
//! Three passes in body axes. What makes it fast (issue 6, see `BENCHMARKS.md`):
//! - the first pass fuses the joint transforms, velocities, rigid-body inertias and bias
//!   forces (and skips world poses: `aba` sets `data.X_parent`, not `data.X_world`);
//! - a joint about (or along) a coordinate axis has `S = e_k`, so `U = IA S` is a column
//!   of `IA`, `D` a diagonal entry and `Sᵀ pA` one component: no 6×6 product;
//! - the articulated inertia handed to the parent is rotated about that axis only (two
//!   rows and columns mix) when the joint frame is not rotated in its parent, and shifted
//!   by three cross products per block instead of dense 6×6 congruences; that kernel
//!   keeps its 15 entries in scalars and accumulates the upper triangle of the parent's
//!   (symmetric) inertia only (see `Data::IA`);
//! - a joint whose subtree is planar about its axis ([`Model::planar_axis`]: both of the
//!   paper's arms) skips the couplings between in-plane and out-of-plane motion, which
//!   are exactly zero there: nine entries instead of fifteen, equal results (`==`);
//! - a floating base carrying one planar chain ([`Model::floating_planar_chain`]: the
//!   paper's UAV with either arm, or alone) takes dedicated passes (`aba/floating_chain.rs`) that
//!   carry each link's articulated inertia as its two 3×3 blocks, in registers, and
//!   give each joint's acceleration as one dot product with its parent's
//!   (`Data::acceleration_row`: no transform nor division waits in the last pass);
//! - RK4's lean calls on such a chain of two or three links on a planar base (the
//!   paper's 3-DOF arm) take no articulated passes at all: the joint accelerations come
//!   from the mass matrix in the base's axes (`aba/mass_matrix_chain.rs`), whose
//!   operations wait on each other in shorter chains;
//! - a floating base solves `IA a = τ − pA` for its acceleration (no `IA a'` product);
//! - the floating base's 6×6 system is solved by its 3×3 blocks (`solve_spd6`), or, when
//!   the base of a floating planar chain is planar too ([`Model::floating_planar_base`]:
//!   the paper's UAV), as two 3×3 systems, in-plane and out-of-plane.
#![allow(non_snake_case)]

use super::world_gravity_offset;
use crate::data::Data;
use crate::model::{Joint, JointKind, Model};
use crate::spatial::{sym3_cofactors, Force, Inertia, Motion, RotationKind};
use nalgebra::{DVector, Matrix6, Vector3, Vector6};

mod floating_chain;
mod mass_matrix_chain;
mod planar;

/// Accelerations produced by generalised forces `tau` at `(q, v)`, with gravity and
/// `data.f_ext`. Writes `data.ddq` and returns it; `data.a` holds the body accelerations,
/// `data.v` the velocities and `data.X_parent` the joint transforms (`data.X_world` is
/// not updated: call `forward_kinematics` for world poses). On a floating planar chain
/// `data.IA` is set for the base alone (the links' blocks never leave registers), and
/// not even for it when the base is planar too ([`Model::floating_planar_base`]).
///
/// Returns `None` when an articulated inertia is singular (a massless end body), which a
/// validated model never has.
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
) -> Option<&'d DVector<f64>> {
    aba_of::<true>(model, data, q, v, tau, None)?;
    Some(&data.ddq)
}

/// [`aba`] for callers that read `q̈` alone (RK4 of `FreeDynamics`): on a floating planar
/// chain ([`Model::floating_planar_chain`]) the links' accelerations `data.a[1..]` are
/// not written (the last pass carries only the in-plane part of each, which the next
/// joint's `q̈` reads) when its base is planar too ([`Model::floating_planar_base`]),
/// nor the links' `data.rotation`, `data.U`, `data.D` and `data.u`, which nothing after
/// reads (their stores were ≈ 1.7 % of `step/fd_rk4_arm3`'s instructions); otherwise it
/// is `aba`. The same `q̈` as `aba`, bit for bit (up to the sign of a zero:
/// `aba` adds a +0 the lean pass leaves out), but where the joints' angles are anchored
/// (`Data::anchor_angles_at_next_call`, RK4's first stage): calls after the anchoring one
/// find their `sin_cos` from the anchors, within an ulp of 1 of `aba`'s. A floating
/// planar chain of two or three links on a planar base (`by_mass_matrix`) takes the
/// mass-matrix form instead: the same `q̈` to rounding (tested at 1e-12 of `aba`'s),
/// and nothing of `data` written but `data.ddq` and the anchors.
pub(crate) fn aba_joint_accelerations<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
) -> Option<&'d DVector<f64>> {
    if model.floating_planar_chain().is_none() || !model.floating_planar_base() {
        // The tree passes and a general base's 6×6 solve write `data.ddq` themselves.
        return aba(model, data, q, v, tau);
    }
    // Through `aba_joint_accelerations_into`, so that the lean passes have one caller
    // and stay inlined (out of line, up to ≈ 50 instructions a call on `fd_rk4_uav`), into
    // `data.ddq` moved out for the call: a move of its pointer, and the empty vector
    // left in its place allocates nothing.
    let mut ddq = std::mem::replace(&mut data.ddq, DVector::zeros(0));
    let solved = aba_joint_accelerations_into(model, data, q, v, tau, ddq.as_mut_slice());
    data.ddq = ddq;
    solved.map(|()| &data.ddq)
}

/// [`aba_joint_accelerations`] writing `q̈` into `ddq` (nv) instead of `data.ddq`, which
/// on a floating planar chain is then not set (but for a non-planar base's entries, which
/// its 6×6 solve writes first): RK4's `FreeDynamics` hands its stage buffer, and a copy
/// of `q̈` (a `memcpy` call per stage) is saved. Other models copy `data.ddq`. Always
/// the lean passes on a floating planar chain, whatever its base, but for two or three
/// links on a planar base, which take the mass-matrix form (`by_mass_matrix`).
pub(crate) fn aba_joint_accelerations_into(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    ddq: &mut [f64],
) -> Option<()> {
    aba_of::<false>(model, data, q, v, tau, Some(ddq))
}

/// [`aba`], writing the links' accelerations on a floating planar chain only when
/// `BODY_ACCELERATIONS` (the tree passes always write them), and `q̈` into `out` when
/// given (`data.ddq` otherwise).
#[inline(always)]
fn aba_of<const BODY_ACCELERATIONS: bool>(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    out: Option<&mut [f64]>,
) -> Option<()> {
    match model.floating_planar_chain() {
        Some(0) => floating_chain_of::<0, BODY_ACCELERATIONS>(model, data, q, v, tau, out),
        Some(1) => floating_chain_of::<1, BODY_ACCELERATIONS>(model, data, q, v, tau, out),
        Some(_) => floating_chain_of::<2, BODY_ACCELERATIONS>(model, data, q, v, tau, out),
        None => {
            first_pass::<true>(model, data, q, v);
            backward_pass(model, data, tau)?;
            acceleration_pass(model, data, tau)?;
            if let Some(out) = out {
                out.copy_from_slice(data.ddq.as_slice());
            }
            Some(())
        }
    }
}

/// The floating-chain passes about axis `K` for the model's body count: a base with one
/// to three links gets passes of that count fixed when compiled (`floating_chain::aba`'s
/// `NB`), whose loops unroll (`step/fd_rk4_arm3` and `fd_rk4_arm1` 2 % faster,
/// `dynamics/aba_arm3` 4 %: seventeenth session), other counts the passes that loop over
/// any count (`NB = 0`). The base alone stays there: compiled for its count it ran 3 %
/// slower on `step/fd_rk4_uav`, in fewer instructions.
#[inline(always)]
fn floating_chain_of<const K: usize, const BODY_ACCELERATIONS: bool>(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    mut out: Option<&mut [f64]>,
) -> Option<()> {
    use floating_chain::aba as chain;
    if let (false, true, Some(ddq)) = (BODY_ACCELERATIONS, by_mass_matrix(model), &mut out) {
        use mass_matrix_chain::joint_accelerations as solved_by_mass_matrix;
        match model.body_count() {
            3 => return solved_by_mass_matrix::<K, 3>(model, data, q, v, tau, ddq),
            4 => return solved_by_mass_matrix::<K, 4>(model, data, q, v, tau, ddq),
            _ => {}
        }
    }
    match model.body_count() {
        2 => chain::<K, BODY_ACCELERATIONS, 2>(model, data, q, v, tau, out),
        3 => chain::<K, BODY_ACCELERATIONS, 3>(model, data, q, v, tau, out),
        4 => chain::<K, BODY_ACCELERATIONS, 4>(model, data, q, v, tau, out),
        _ => chain::<K, BODY_ACCELERATIONS, 0>(model, data, q, v, tau, out),
    }
}

/// True when the lean calls (`aba_joint_accelerations`) take the mass-matrix form
/// (`aba/mass_matrix_chain.rs`) on `model`: a floating planar chain on a planar base
/// with two or three links. Measured against the lean articulated passes it replaces:
/// `step/fd_rk4_arm3` −26 %; with one link (`step/fd_rk4_arm1`, which it also solves,
/// tested) +3 % in time for 2 % fewer instructions, so a lone link keeps the articulated
/// passes (twenty-first session, `BENCHMARKS.md`).
pub(crate) fn by_mass_matrix(model: &Model) -> bool {
    model.floating_planar_base() && (3..=4).contains(&model.body_count())
}

/// Bias force `v ×f I v − f_ext` of a body moving with `v`, as a 6-vector.
#[inline(always)]
fn bias_force(v: &Motion, I: &Inertia, f_ext: &Force) -> Vector6<f64> {
    let b = v.cross_force(&I.mul_motion(v)) - *f_ext;
    Vector6::new(
        b.torque.x, b.torque.y, b.torque.z, b.force.x, b.force.y, b.force.z,
    )
}

/// Root to leaves: joint transforms, body velocities, velocity-product accelerations
/// `c = v ×m S q̇`, rigid-body inertias and bias forces `pA = v ×f I v − f_ext`. The
/// inertias go to `IA` as 6×6 matrices when `MATRIX`, else to `composite` (hybrid
/// dynamics, which keeps rigid subtrees as composite inertias).
pub(super) fn first_pass<const MATRIX: bool>(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    let nb = model.body_count();
    let (X_parent, rotation, vel, c, IA, composite, pA, f_ext) = (
        &mut data.X_parent[..nb],
        &mut data.rotation[..nb],
        &mut data.v[..nb],
        &mut data.c[..nb],
        &mut data.IA[..nb],
        &mut data.composite[..nb],
        &mut data.pA[..nb],
        &data.f_ext[..nb],
    );
    for (i, (joint, body)) in model.joints.iter().zip(&model.bodies).enumerate() {
        let (X, kind) = joint.parent_transform_and_rotation(q);
        X_parent[i] = X;
        rotation[i] = kind;
        let X = &X_parent[i];
        // A root's velocity is its joint's, and v ×m v = 0.
        let (vi, ci) = match body.parent {
            Some(p) => match kind {
                RotationKind::Axis { k, c, s } => {
                    let qd = v[joint.v_index];
                    match k {
                        0 => axis_velocity::<0>(c, s, &X.translation, &vel[p], qd),
                        1 => axis_velocity::<1>(c, s, &X.translation, &vel[p], qd),
                        _ => axis_velocity::<2>(c, s, &X.translation, &vel[p], qd),
                    }
                }
                _ => {
                    let vJ = joint.motion(v);
                    let vi = X.inv_act_motion(&vel[p]) + vJ;
                    (vi, vi.cross_motion(&vJ))
                }
            },
            None => (joint.motion(v), Motion::zero()),
        };
        vel[i] = vi;
        c[i] = ci;
        let I = &body.inertia;
        if MATRIX {
            write_inertia_upper(I, &mut IA[i]);
        } else {
            composite[i] = *I;
        }
        pA[i] = bias_force(&vi, I, &f_ext[i]);
    }
}

/// Writes the upper triangle of the 6×6 matrix of `I` into `out`: all that the backward
/// pass reads (see `Data::IA`).
#[inline(always)]
fn write_inertia_upper(I: &Inertia, out: &mut Matrix6<f64>) {
    let m = I.mass;
    let Io = I.inertia_origin();
    let mc = I.com * m;
    for c in 0..3 {
        for r in 0..=c {
            out[(r, c)] = Io[(r, c)];
            out[(r + 3, c + 3)] = if r == c { m } else { 0.0 };
        }
    }
    // m [c]× in the upper-right block.
    let mC = [[0.0, -mc.z, mc.y], [mc.z, 0.0, -mc.x], [-mc.y, mc.x, 0.0]];
    for (r, row) in mC.iter().enumerate() {
        for (c, x) in row.iter().enumerate() {
            out[(r, c + 3)] = *x;
        }
    }
}

/// `R_Kᵀ x` for the rotation about coordinate axis K with cosine `c` and sine `s`.
#[inline(always)]
fn rotate_back<const K: usize>(c: f64, s: f64, x: &Vector3<f64>) -> Vector3<f64> {
    let (i1, i2) = ((K + 1) % 3, (K + 2) % 3);
    let mut y = *x;
    y[i1] = c * x[i1] + s * x[i2];
    y[i2] = c * x[i2] - s * x[i1];
    y
}

/// `X⁻¹ m` for `X = (R_K, p)`: re-expresses a parent motion in the child.
#[inline(always)]
pub(super) fn axis_inv_act<const K: usize>(c: f64, s: f64, p: &Vector3<f64>, m: &Motion) -> Motion {
    Motion {
        angular: rotate_back::<K>(c, s, &m.angular),
        linear: rotate_back::<K>(c, s, &(m.linear - p.cross(&m.angular))),
    }
}

/// Velocity `X⁻¹ v_p + e_K q̇` of a body on a revolute joint about axis K, and its
/// velocity-product acceleration `v ×m e_K q̇` (two components of each cross product).
#[inline(always)]
fn axis_velocity<const K: usize>(
    c: f64,
    s: f64,
    p: &Vector3<f64>,
    v_parent: &Motion,
    qd: f64,
) -> (Motion, Motion) {
    let (i1, i2) = ((K + 1) % 3, (K + 2) % 3);
    let mut vi = axis_inv_act::<K>(c, s, p, v_parent);
    vi.angular[K] += qd;
    // x × e_K = (x[i2]) e_i1 − (x[i1]) e_i2.
    let mut ci = Motion::zero();
    ci.angular[i1] = vi.angular[i2] * qd;
    ci.angular[i2] = -vi.angular[i1] * qd;
    ci.linear[i1] = vi.linear[i2] * qd;
    ci.linear[i2] = -vi.linear[i1] * qd;
    (vi, ci)
}

/// Adds body i's articulated inertia `Ia` and bias `pa` (body-i axes) to its parent's.
#[inline]
pub(super) fn add_to_parent(
    data: &mut Data,
    i: usize,
    p: usize,
    Ia: &Matrix6<f64>,
    pa: &Vector6<f64>,
) {
    let (X, kind) = (&data.X_parent[i], data.rotation[i]);
    X.add_act_inertia_matrix(kind, Ia, &mut data.IA[p]);
    let f = X.act_force_kind(kind, &Force::from_vector(pa));
    let pp = &mut data.pA[p];
    pp[0] += f.torque.x;
    pp[1] += f.torque.y;
    pp[2] += f.torque.z;
    pp[3] += f.force.x;
    pp[4] += f.force.y;
    pp[5] += f.force.z;
}

/// `S` of a one-DOF joint as a 6-vector.
#[inline]
pub(super) fn subspace_vector(joint: &Joint) -> Vector6<f64> {
    joint.subspace().expect("one-DOF joint").to_vector()
}

/// Leaves to root: articulated inertias, projected onto each parent.
fn backward_pass(model: &Model, data: &mut Data, tau: &[f64]) -> Option<()> {
    for i in (0..model.body_count()).rev() {
        let joint = &model.joints[i];
        if let JointKind::Free = joint.kind {
            continue;
        }
        let t = tau[joint.v_index];
        if let Some(p) = model.bodies[i].parent {
            if let RotationKind::Axis { k, c, s } = data.rotation[i] {
                // The common case, written out: a revolute joint about a coordinate axis.
                let (lo, hi) = data.IA.split_at_mut(i);
                let (plo, phi) = data.pA.split_at_mut(i);
                let X = &data.X_parent[i];
                let (IAi, pAi, ci) = (&hi[0], &phi[0], &data.c[i]);
                let (IAp, pAp) = (&mut lo[p], &mut plo[p]);
                // Each kernel for each axis, monomorphised: the axis is a constant in it.
                macro_rules! kernel {
                    ($f:ident, $k:literal) => {
                        $f::<$k>(IAi, pAi, ci, t, c, s, &X.translation, IAp, pAp)
                    };
                }
                let (U, D, u) = match (k, model.planar_axis(i) == Some(k)) {
                    (0, true) => kernel!(planar_revolute_to_parent, 0),
                    (1, true) => kernel!(planar_revolute_to_parent, 1),
                    (_, true) => kernel!(planar_revolute_to_parent, 2),
                    (0, false) => kernel!(revolute_axis_to_parent, 0),
                    (1, false) => kernel!(revolute_axis_to_parent, 1),
                    (_, false) => kernel!(revolute_axis_to_parent, 2),
                }?;
                data.U[i] = U;
                data.D[i] = D;
                data.u[i] = u;
                continue;
            }
        }
        // The kernel above accumulates upper triangles; what follows reads both.
        data.IA[i].fill_lower_triangle_with_upper_triangle();
        let IAi = &data.IA[i];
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
        if let Some(p) = model.bodies[i].parent {
            let Dinv = 1.0 / D;
            let mut Ia = *IAi;
            Ia.ger(-Dinv, &U, &U, 1.0);
            let pa = data.pA[i] + Ia * data.c[i].to_vector() + U * (u * Dinv);
            add_to_parent(data, i, p, &Ia, &pa);
        }
    }
    Some(())
}

/// One backward-pass step for a revolute joint about coordinate axis `K` whose frame is
/// not rotated in its parent, so `X_PC = (R_K(q), p)` with `c = cos q`, `s = sin q`.
/// Returns `(U, D, u)` and adds the body's articulated inertia and bias to its parent's.
///
/// Reads and accumulates the **upper triangle** of the symmetric articulated inertias
/// only (see `Data::IA`), and expects `ci` to have no component along `K` (as
/// `axis_velocity` makes it).
///
/// Written in the joint's axes `(K, K+1, K+2)`, a cyclic relabelling of `(x, y, z)` that
/// keeps cross products, so the joint axis is local axis 0 and `R` mixes axes 1 and 2.
/// With `S = e_0`, `U` is column 0 of `IA` and `Ia = IA − U Uᵀ / D` has a zero row and
/// column 0: 15 entries (`a` 2×2, `b` 2×3, `d` 3×3 symmetric), kept in scalars, which
/// are rotated (two rows and columns mix) and shifted by `p` with cross products.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn revolute_axis_to_parent<const K: usize>(
    IAi: &Matrix6<f64>,
    pAi: &Vector6<f64>,
    ci: &Motion,
    tau: f64,
    c: f64,
    s: f64,
    p: &Vector3<f64>,
    IAp: &mut Matrix6<f64>,
    pAp: &mut Vector6<f64>,
) -> Option<(Vector6<f64>, f64, f64)> {
    // Global index of local axis 0, 1, 2.
    let (g0, g1, g2) = (K, (K + 1) % 3, (K + 2) % 3);
    let up = |r: usize, col: usize| IAi[(r.min(col), r.max(col))];
    // U = IA e_0 = (D, u1, u2 | v0, v1, v2).
    let (D, Dinv, u) = pivot(IAi[(g0, g0)], pAi[g0], tau)?;
    let (u1, u2) = (up(g0, g1), up(g0, g2));
    let (v0, v1, v2) = (IAi[(g0, 3 + g0)], IAi[(g0, 3 + g1)], IAi[(g0, 3 + g2)]);
    let (w1, w2) = (u1 * Dinv, u2 * Dinv);
    let (x0, x1, x2) = (v0 * Dinv, v1 * Dinv, v2 * Dinv);
    // Ia = IA − U Uᵀ / D: angular a (rows 1, 2), coupling b (rows 1, 2), linear d.
    let (a11, a12, a22) = (
        up(g1, g1) - u1 * w1,
        up(g1, g2) - u1 * w2,
        up(g2, g2) - u2 * w2,
    );
    let (b10, b11, b12) = (
        IAi[(g1, 3 + g0)] - u1 * x0,
        IAi[(g1, 3 + g1)] - u1 * x1,
        IAi[(g1, 3 + g2)] - u1 * x2,
    );
    let (b20, b21, b22) = (
        IAi[(g2, 3 + g0)] - u2 * x0,
        IAi[(g2, 3 + g1)] - u2 * x1,
        IAi[(g2, 3 + g2)] - u2 * x2,
    );
    let (d00, d01, d02) = (
        up(3 + g0, 3 + g0) - v0 * x0,
        up(3 + g0, 3 + g1) - v0 * x1,
        up(3 + g0, 3 + g2) - v0 * x2,
    );
    let (d11, d12, d22) = (
        up(3 + g1, 3 + g1) - v1 * x1,
        up(3 + g1, 3 + g2) - v1 * x2,
        up(3 + g2, 3 + g2) - v2 * x2,
    );

    // pa = pA + Ia c + U u / D, with c = (0, cw1, cw2 | 0, cv1, cv2). Row 0 is
    // pA_0 + D u / D = τ.
    let (cw1, cw2) = (ci.angular[g1], ci.angular[g2]);
    let (cv1, cv2) = (ci.linear[g1], ci.linear[g2]);
    let uD = u * Dinv;
    let n0 = tau;
    let n1 = pAi[g1] + a11 * cw1 + a12 * cw2 + b11 * cv1 + b12 * cv2 + u1 * uD;
    let n2 = pAi[g2] + a12 * cw1 + a22 * cw2 + b21 * cv1 + b22 * cv2 + u2 * uD;
    let f0 = pAi[3 + g0] + b10 * cw1 + b20 * cw2 + d01 * cv1 + d02 * cv2 + v0 * uD;
    let f1 = pAi[3 + g1] + b11 * cw1 + b21 * cw2 + d11 * cv1 + d12 * cv2 + v1 * uD;
    let f2 = pAi[3 + g2] + b12 * cw1 + b22 * cw2 + d12 * cv1 + d22 * cv2 + v2 * uD;

    // Rotate by R (R e_1 = c e_1 + s e_2, R e_2 = −s e_1 + c e_2): rows and columns
    // 1, 2 mix; row and column 0 stay.
    let rot = |x: f64, y: f64| (c * x - s * y, s * x + c * y);
    let (a11, a12, a22) = rotate_sym2(c, s, a11, a12, a22);
    // b: rows 1, 2 mix in every column, then columns 1, 2 in both rows.
    let (b10, b20) = rot(b10, b20);
    let (r11, r21) = rot(b11, b21);
    let (r12, r22) = rot(b12, b22);
    let (b11, b12) = rot(r11, r12);
    let (b21, b22) = rot(r21, r22);
    let (d01, d02) = rot(d01, d02);
    let (d11, d12, d22) = rotate_sym2(c, s, d11, d12, d22);
    let (n1, n2) = rot(n1, n2);
    let (f1, f2) = rot(f1, f2);

    // Shift by p (P = [p]×): b₂ = b + P d, a₂ = a + P bᵀ − b₂ P (symmetric, upper part).
    let (p0, p1, p2) = (p[g0], p[g1], p[g2]);
    let cross =
        |y0: f64, y1: f64, y2: f64| (p1 * y2 - p2 * y1, p2 * y0 - p0 * y2, p0 * y1 - p1 * y0);
    // Column l of P d is p × (column l of d); row 0 of b is zero.
    let (e00, e10, e20) = cross(d00, d01, d02);
    let (e01, e11, e21) = cross(d01, d11, d12);
    let (e02, e12, e22) = cross(d02, d12, d22);
    let (s00, s01, s02) = (e00, e01, e02);
    let (s10, s11, s12) = (b10 + e10, b11 + e11, b12 + e12);
    let (s20, s21, s22) = (b20 + e20, b21 + e21, b22 + e22);
    // Column r of P bᵀ is p × (row r of b); entry (r, l) of b₂ P is (row r of b₂ × p)_l,
    // that is −(p × row r of b₂)_l, so a₂ = a + f + g below.
    let (f01, f11, _) = cross(b10, b11, b12);
    let (f02, f12, f22) = cross(b20, b21, b22);
    let (g00, g01, g02) = cross(s00, s01, s02);
    let (_, g11, g12) = cross(s10, s11, s12);
    let (_, _, g22) = cross(s20, s21, s22);
    let add = |M: &mut Matrix6<f64>, r: usize, col: usize, x: f64| {
        M[(r.min(col), r.max(col))] += x;
    };
    add(IAp, g0, g0, g00);
    add(IAp, g0, g1, g01 + f01);
    add(IAp, g0, g2, g02 + f02);
    add(IAp, g1, g1, a11 + f11 + g11);
    add(IAp, g1, g2, a12 + f12 + g12);
    add(IAp, g2, g2, a22 + f22 + g22);
    for (r, (x0, x1, x2)) in [
        (g0, (s00, s01, s02)),
        (g1, (s10, s11, s12)),
        (g2, (s20, s21, s22)),
    ] {
        IAp[(r, 3 + g0)] += x0;
        IAp[(r, 3 + g1)] += x1;
        IAp[(r, 3 + g2)] += x2;
    }
    add(IAp, 3 + g0, 3 + g0, d00);
    add(IAp, 3 + g0, 3 + g1, d01);
    add(IAp, 3 + g0, 3 + g2, d02);
    add(IAp, 3 + g1, 3 + g1, d11);
    add(IAp, 3 + g1, 3 + g2, d12);
    add(IAp, 3 + g2, 3 + g2, d22);

    // pA_p += X* pa: f' = R f, n' = R n + p × f'.
    let (t0, t1, t2) = cross(f0, f1, f2);
    pAp[g0] += n0 + t0;
    pAp[g1] += n1 + t1;
    pAp[g2] += n2 + t2;
    pAp[3 + g0] += f0;
    pAp[3 + g1] += f1;
    pAp[3 + g2] += f2;

    let mut U = Vector6::zeros();
    (U[g0], U[g1], U[g2]) = (D, u1, u2);
    (U[3 + g0], U[3 + g1], U[3 + g2]) = (v0, v1, v2);
    Some((U, D, u))
}

/// [`revolute_axis_to_parent`] for a joint whose subtree is planar about its axis
/// ([`Model::planar_axis`]): the step on the two blocks of `IA` that such a subtree
/// couples (`aba/planar.rs`), 9 entries of `Ia` instead of 15, with the general kernel's
/// results (`==`; a zero's sign may differ).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn planar_revolute_to_parent<const K: usize>(
    IAi: &Matrix6<f64>,
    pAi: &Vector6<f64>,
    ci: &Motion,
    tau: f64,
    c: f64,
    s: f64,
    p: &Vector3<f64>,
    IAp: &mut Matrix6<f64>,
    pAp: &mut Vector6<f64>,
) -> Option<(Vector6<f64>, f64, f64)> {
    let (P, O) = planar::blocks_of::<K>(IAi);
    let (D, Dinv, u) = pivot(P.ww, pAi[K], tau)?;
    let handed = planar::hand_to_parent::<K>(&P, &O, pAi, ci, tau, (Dinv, u), (c, s), p);
    planar::add_handed::<K>(&handed, IAp, pAp);
    Some((planar::pivot_column::<K>(&P), D, u))
}

/// The pivot of a joint about a coordinate axis, `S = e_k`: `D = IA[k, k]`, `1 / D` and
/// `u = τ − pA[k]`, given `IA[k, k]` and `pA[k]`; `None` unless `D` is positive and
/// finite.
#[inline(always)]
fn pivot(D: f64, pA_k: f64, tau: f64) -> Option<(f64, f64, f64)> {
    let Dinv = 1.0 / D;
    positive_finite(D, Dinv).then_some((D, Dinv, tau - pA_k))
}

/// `d > 0 && d.is_finite()` given `dinv = 1 / d` (`1 / ∞ = 0`), in two float
/// comparisons: the library test compiles to some thirty integer instructions here.
#[inline(always)]
fn positive_finite(d: f64, dinv: f64) -> bool {
    d > 0.0 && dinv > 0.0
}

/// `R M Rᵀ` of the symmetric 2×2 `M = [[m11, m12], [m12, m22]]` and the rotation by
/// the angle with cosine `c` and sine `s`, as `(m11, m12, m22)`. By the double angle:
/// the trace is invariant, and the traceless part turns by 2θ.
#[inline(always)]
fn rotate_sym2(c: f64, s: f64, m11: f64, m12: f64, m22: f64) -> (f64, f64, f64) {
    let (c2, s2) = (c * c - s * s, 2.0 * c * s);
    let (sum, half_dif) = (m11 + m22, 0.5 * (m11 - m22));
    let r11 = 0.5 * sum + half_dif * c2 - m12 * s2;
    (r11, half_dif * s2 + m12 * c2, sum - r11)
}

/// Root to leaves: accelerations.
fn acceleration_pass(model: &Model, data: &mut Data, tau: &[f64]) -> Option<()> {
    let a_world = world_gravity_offset(&model.gravity);
    for (i, (joint, body)) in model.joints.iter().zip(&model.bodies).enumerate() {
        let iv = joint.v_index;
        if let (Some(p), RotationKind::Axis { k, c, s }) = (body.parent, data.rotation[i]) {
            let pos = &data.X_parent[i].translation;
            let mut ai = match k {
                0 => axis_inv_act::<0>(c, s, pos, &data.a[p]),
                1 => axis_inv_act::<1>(c, s, pos, &data.a[p]),
                _ => axis_inv_act::<2>(c, s, pos, &data.a[p]),
            } + data.c[i];
            let U = &data.U[i];
            let Ua = U[0] * ai.angular.x
                + U[1] * ai.angular.y
                + U[2] * ai.angular.z
                + U[3] * ai.linear.x
                + U[4] * ai.linear.y
                + U[5] * ai.linear.z;
            let qdd = (data.u[i] - Ua) / data.D[i];
            data.ddq[iv] = qdd;
            ai.angular[k] += qdd;
            data.a[i] = ai;
            continue;
        }
        let a_parent = body.parent.map_or(a_world, |p| data.a[p]);
        let ai = data.X_parent[i].inv_act_motion(&a_parent) + data.c[i];
        match &joint.kind {
            JointKind::Free => free_joint_acceleration(data, i, iv, &ai, tau)?,
            _ => {
                let Ua = data.U[i].fixed_rows::<3>(0).dot(&ai.angular)
                    + data.U[i].fixed_rows::<3>(3).dot(&ai.linear);
                let qdd = (data.u[i] - Ua) / data.D[i];
                data.ddq[iv] = qdd;
                data.a[i] = add_subspace(joint, ai, qdd);
            }
        }
    }
    Some(())
}

/// The acceleration of body `i` on a free joint (velocity index `iv`) whose parent-side
/// acceleration is `a'`: `IA a + pA = τ` with `a = a' + q̈`, so the 6×6 articulated
/// system is solved for `a` (no `IA a'` product) and `q̈ = a − a'`. Sets `data.a[i]` and
/// the joint's `data.ddq`; `None` when `IA` is not positive definite.
#[inline(always)]
pub(super) fn free_joint_acceleration(
    data: &mut Data,
    i: usize,
    iv: usize,
    a_parent_side: &Motion,
    tau: &[f64],
) -> Option<()> {
    let (IA, pA, a) = (&data.IA[i], &data.pA[i], &mut data.a[i]);
    free_joint_acceleration_of(IA, pA, &mut data.ddq, a, iv, a_parent_side, tau)
}

/// [`free_joint_acceleration`] of the body with articulated inertia `IA` and bias `pA`,
/// writing its acceleration to `a`.
#[inline(always)]
pub(super) fn free_joint_acceleration_of(
    IA: &Matrix6<f64>,
    pA: &Vector6<f64>,
    ddq: &mut DVector<f64>,
    a_out: &mut Motion,
    iv: usize,
    a_parent_side: &Motion,
    tau: &[f64],
) -> Option<()> {
    let rhs = Vector6::from_column_slice(&tau[iv..iv + 6]) - pA;
    let a = solve_spd6(IA, &rhs)?;
    ddq.rows_mut(iv, 6)
        .copy_from(&(a - a_parent_side.to_vector()));
    *a_out = Motion::from_vector(&a);
    Some(())
}

/// `a + S q̈` for a one-DOF joint.
#[inline]
pub(super) fn add_subspace(joint: &Joint, mut a: Motion, qdd: f64) -> Motion {
    match joint.subspace_index() {
        Some(k) if k < 3 => a.angular[k] += qdd,
        Some(k) => a.linear[k - 3] += qdd,
        None => a += joint.subspace().expect("one-DOF joint") * qdd,
    }
    a
}

/// The inverse of a symmetric 3×3 matrix `[[a, b, c], [b, d, e], [c, e, f]]` (given as
/// `[a, b, c, d, e, f]`) by its cofactors, in the same order; `None` unless it is
/// positive definite (its leading minors `a`, `ad − b²` and `det` positive and finite).
/// A determinant out of range (an inertia near 1e±100: the determinant is its cube) is
/// taken again on the matrix scaled by a power of two near its largest diagonal entry;
/// scaling by a power of two is exact, so both give the same bits where both work.
#[inline(always)]
fn inverse_spd3(m: [f64; 6]) -> Option<[f64; 6]> {
    inverse_spd3_scaled(m, 1.0).or_else(|| {
        let scale = reciprocal_power_of_two(m[0].max(m[3]).max(m[5]));
        inverse_spd3_scaled(m, scale)
    })
}

/// The least positive `x` whose reciprocal is finite: `1 / 2⁻¹⁰²⁴` is `2¹⁰²⁴`, which
/// overflows, and `1 / x` of the next number up rounds to below `f64::MAX`'s half-ulp
/// bound.
const SMALLEST_INVERTIBLE: f64 = f64::from_bits(0x0004_0000_0000_0001);

/// [`inverse_spd3`] of `m` scaled by `scale`, scaled back.
#[inline(always)]
fn inverse_spd3_scaled(m: [f64; 6], scale: f64) -> Option<[f64; 6]> {
    let scaled = m.map(|x| x * scale);
    let (cofactors, det) = sym3_cofactors(scaled);
    let inv = 1.0 / det;
    // `det > 0`, `inv > 0` and `inv` finite, as `det ≥ SMALLEST_INVERTIBLE` and `inv > 0`
    // (which rules out `det = ∞`): tested on `inv` alone, `inv > 0 && inv.is_finite()`
    // (or `inv < ∞`) becomes a class test of its bits, some thirty integer instructions.
    let definite = scaled[0] > 0.0 && cofactors[5] > 0.0 && det >= SMALLEST_INVERTIBLE && inv > 0.0;
    let s = inv * scale;
    definite.then_some(cofactors.map(|c| c * s))
}

/// `2⁻ᵉ` for `x = 1.f × 2ᵉ`, positive and normal; 1 for anything else (left to the
/// caller's checks).
#[inline(always)]
fn reciprocal_power_of_two(x: f64) -> f64 {
    let exponent = ((x.to_bits() >> 52) & 0x7ff) as i64 - 1023;
    if x > 0.0 && (-1022..=1022).contains(&exponent) {
        f64::from_bits(((1023 - exponent) as u64) << 52)
    } else {
        1.0
    }
}

/// `S x` for the symmetric `S` of [`inverse_spd3`]'s layout.
#[inline(always)]
fn sym3_mul([a, b, c, d, e, f]: &[f64; 6], x: [f64; 3]) -> [f64; 3] {
    [
        a * x[0] + b * x[1] + c * x[2],
        b * x[0] + d * x[1] + e * x[2],
        c * x[0] + e * x[1] + f * x[2],
    ]
}

/// Solves `A x = b` for a symmetric positive-definite 3×3 `A` in [`inverse_spd3`]'s
/// layout; `None` unless `A` is positive definite.
#[inline(always)]
pub(super) fn solve_spd3(A: [f64; 6], b: [f64; 3]) -> Option<[f64; 3]> {
    Some(sym3_mul(&inverse_spd3(A)?, b))
}

/// Solves `A x = b` for a symmetric positive-definite 6×6 `A` (its upper triangle is
/// read) by its 3×3 blocks `[[P, Q], [Qᵀ, R]]`: `R⁻¹` and the inverse of the Schur
/// complement `S = P − Q R⁻¹ Qᵀ` by cofactors, then `x_a = S⁻¹ (b_a − Q R⁻¹ b_l)` and
/// `x_l = R⁻¹ (b_l − Qᵀ x_a)`. Two divisions where an LDLᵀ has six in a chain, and
/// straight-line code: `step/fd_rk4_uav` 15 % and `step/fd_rk4_arm3` 2 % faster than
/// with the LDLᵀ it replaced, for a little more work (issue 6, seventh session; those
/// models' bases now take `solve_spd3` twice, as planar bases). `None` when `A` is not
/// positive definite (`R` and `S` both are exactly when `A` is).
#[inline]
pub(super) fn solve_spd6(A: &Matrix6<f64>, b: &Vector6<f64>) -> Option<Vector6<f64>> {
    let R = [
        A[(3, 3)],
        A[(3, 4)],
        A[(3, 5)],
        A[(4, 4)],
        A[(4, 5)],
        A[(5, 5)],
    ];
    let Ri = inverse_spd3(R)?;
    let Q = |r: usize| [A[(r, 3)], A[(r, 4)], A[(r, 5)]];
    // Rows of Q R⁻¹ (R⁻¹ symmetric: row r of Q R⁻¹ is R⁻¹ times row r of Q).
    let (Q0, Q1, Q2) = (Q(0), Q(1), Q(2));
    let (K0, K1, K2) = (sym3_mul(&Ri, Q0), sym3_mul(&Ri, Q1), sym3_mul(&Ri, Q2));
    let dot = |x: [f64; 3], y: [f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let S = [
        A[(0, 0)] - dot(K0, Q0),
        A[(0, 1)] - dot(K0, Q1),
        A[(0, 2)] - dot(K0, Q2),
        A[(1, 1)] - dot(K1, Q1),
        A[(1, 2)] - dot(K1, Q2),
        A[(2, 2)] - dot(K2, Q2),
    ];
    let Si = inverse_spd3(S)?;
    let bl = [b[3], b[4], b[5]];
    let y = [b[0] - dot(K0, bl), b[1] - dot(K1, bl), b[2] - dot(K2, bl)];
    let xa = sym3_mul(&Si, y);
    let r = [
        bl[0] - (Q0[0] * xa[0] + Q1[0] * xa[1] + Q2[0] * xa[2]),
        bl[1] - (Q0[1] * xa[0] + Q1[1] * xa[1] + Q2[1] * xa[2]),
        bl[2] - (Q0[2] * xa[0] + Q1[2] * xa[1] + Q2[2] * xa[2]),
    ];
    let xl = sym3_mul(&Ri, r);
    Some(Vector6::new(xa[0], xa[1], xa[2], xl[0], xl[1], xl[2]))
}

/// In-place LDLᵀ of the leading `n × n` block of the column-major `a` (`a[col][row]`,
/// lower triangle read) and solve of `x`; `None` when a pivot is not positive and finite.
#[inline]
#[allow(clippy::needless_range_loop)]
pub(super) fn ldlt_solve<const N: usize>(
    a: &mut [[f64; N]; N],
    n: usize,
    x: &mut [f64; N],
) -> Option<()> {
    // a[j][i] (i > j) becomes L_ij, a[j][j] the pivot d_j.
    let mut dinv = [0.0; N];
    for j in 0..n {
        // w_k = L_jk d_k for k < j.
        let mut w = [0.0; N];
        let mut d = a[j][j];
        for k in 0..j {
            w[k] = a[k][j] * a[k][k];
            d -= w[k] * a[k][j];
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        a[j][j] = d;
        dinv[j] = 1.0 / d;
        for i in j + 1..n {
            let mut s = a[j][i];
            for k in 0..j {
                s -= a[k][i] * w[k];
            }
            a[j][i] = s * dinv[j];
        }
    }
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= a[k][i] * x[k];
        }
        x[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = x[i] * dinv[i];
        for k in i + 1..n {
            s -= a[i][k] * x[k];
        }
        x[i] = s;
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::crba;
    use crate::algorithms::test_models::{
        add_revolute, builder_with_base, random_axis_tree, random_inputs, random_mixed_planar_tree,
        random_planar_inertia, random_planar_tree, random_state, random_tree, s1000_arm3,
        s1000_with_arm, Rng,
    };

    /// The planar kernel drops only terms that are exactly zero, and computes the others in
    /// the general kernel's order: the accelerations are the general kernel's, bit for bit
    /// (`==`: a zero's sign may differ). The reference against `M⁻¹(τ − h)` is in
    /// `algorithms/tests.rs`, whose models include these.
    #[test]
    fn planar_kernel_gives_the_general_kernels_accelerations() {
        let mut models = vec![s1000_arm3(), s1000_with_arm("urdf/arm_1dof.urdf")];
        for seed in 0..6 {
            let (n, floating, k) = (3 + seed as usize, seed % 2 == 0, (seed % 3) as usize);
            models.push(random_planar_tree(500 + seed, n, floating, k));
            models.push(random_mixed_planar_tree(550 + seed, 2 * n, floating));
        }
        let mut rng = Rng::new(17);
        for model in models {
            // The tree passes with the planar kernel (the chain passes have their tests).
            let model = model.without_floating_planar_chain();
            let planar = (0..model.body_count()).filter(|&i| model.planar_axis(i).is_some());
            assert!(planar.count() >= 1, "{}: nothing planar", model.name);
            let general = model.clone().without_planar_kernels();
            let (mut data, mut reference) = (Data::new(&model), Data::new(&general));
            for _ in 0..3 {
                let (q, v, tau) = random_inputs(&model, &mut rng, &mut data, &mut reference);
                let ddq = aba(&model, &mut data, &q, &v, &tau).unwrap().clone();
                let expected = aba(&general, &mut reference, &q, &v, &tau).unwrap();
                assert!(ddq == *expected, "{}: {ddq} vs {expected}", model.name);
            }
        }
    }

    /// A chain on a floating base, each joint revolute about `axes[i]`, offset along it by
    /// `along[i]`, its body's centre of mass off the plane by `off[i]`.
    fn chain(axes: &[usize], along: &[f64], off: &[f64]) -> crate::model::Model {
        let mut rng = Rng::new(3);
        let (mut b, _) = builder_with_base("chain".into(), true, &mut rng);
        for (i, &k) in axes.iter().enumerate() {
            let (mut axis, mut offset) = (Vector3::zeros(), Vector3::new(0.1, -0.2, 0.15));
            axis[k] = 1.0;
            offset[k] = along[i];
            let mut inertia = random_planar_inertia(&mut rng, k);
            inertia.com[k] = off[i];
            add_revolute(&mut b, i, Some(i), axis, offset, inertia);
        }
        b.build().unwrap()
    }

    /// The classification is exact and follows the subtree: a body is planar only with
    /// everything below it.
    #[test]
    fn planar_axis_marks_exactly_the_planar_subtrees() {
        let axes = |m: &crate::model::Model| -> Vec<Option<usize>> {
            (0..m.body_count()).map(|i| m.planar_axis(i)).collect()
        };
        let arm3 = s1000_arm3();
        assert_eq!(axes(&arm3), [None, Some(0), Some(0), Some(0)]);
        let (x, y) = (Some(0), Some(1));
        assert_eq!(
            axes(&chain(&[0, 0, 0], &[0.0; 3], &[0.0; 3])),
            [None, x, x, x]
        );
        // The leaf's centre of mass off the plane by 1e-12: the whole chain is not planar.
        let off = chain(&[0, 0, 0], &[0.0; 3], &[0.0, 0.0, 1e-12]);
        assert_eq!(axes(&off), [None; 4]);
        // The middle joint offset along its axis: it and the joint above are not planar,
        // the leaf is.
        let along = chain(&[0, 0, 0], &[0.0, 1e-9, 0.0], &[0.0; 3]);
        assert_eq!(axes(&along), [None, None, None, x]);
        // A leaf about another axis: planar itself, its parents not.
        let turned = chain(&[0, 0, 1], &[0.0; 3], &[0.0; 3]);
        assert_eq!(axes(&turned), [None, None, None, y]);
    }

    #[test]
    fn smallest_invertible_is_the_least_number_with_a_finite_reciprocal() {
        let x = super::SMALLEST_INVERTIBLE;
        assert!((1.0 / x).is_finite());
        assert_eq!(1.0 / f64::from_bits(x.to_bits() - 1), f64::INFINITY);
        // Its check accepts exactly what `det > 0`, `1 / det > 0` and finite did.
        let old = |d: f64| d > 0.0 && 1.0 / d > 0.0 && (1.0 / d).is_finite();
        let new = |d: f64| d >= x && 1.0 / d > 0.0;
        for d in [
            0.0,
            -0.0,
            x,
            -x,
            1e-310,
            1e-300,
            1.0,
            f64::MAX,
            f64::INFINITY,
            f64::NAN,
            f64::NEG_INFINITY,
            f64::from_bits(x.to_bits() - 1),
            f64::from_bits(1),
        ] {
            assert_eq!(new(d), old(d), "{d:e}");
        }
    }

    #[test]
    fn spd6_solve_matches_cholesky_and_rejects_what_is_not_positive_definite() {
        let b = Vector6::new(1.0, -2.0, 0.5, 3.0, -1.0, 0.25);
        for seed in 0..6 {
            let model = random_tree(9 + seed, 4, true);
            let mut data = Data::new(&model);
            let (q, _, _) = random_state(&model, &mut Rng::new(3 + seed));
            let M = crba(&model, &mut data, &q).clone();
            let A: Matrix6<f64> = M.fixed_view::<6, 6>(0, 0).into_owned();
            let x = solve_spd6(&A, &b).unwrap();
            let expected = A.cholesky().unwrap().solve(&b);
            assert!((x - expected).amax() < 1e-12 * (1.0 + expected.amax()));
            // Only the upper triangle is read.
            let mut upper = A;
            upper.fill_lower_triangle(f64::NAN, 1);
            assert_eq!(solve_spd6(&upper, &b), Some(x));
        }
        let spd = Matrix6::from_diagonal(&Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0));
        let changed = |r: usize, c: usize, x: f64| {
            let mut A = spd;
            (A[(r, c)], A[(c, r)]) = (x, x);
            solve_spd6(&A, &b)
        };
        assert!(changed(4, 4, -1.0).is_none(), "R indefinite, det(R) < 0");
        assert!(changed(1, 1, -1.0).is_none(), "S indefinite");
        assert!(
            changed(0, 3, 3.0).is_none(),
            "blocks definite, A not (S < 0)"
        );
        // Leading minors a and ad − b² positive, det negative: the determinant's check.
        assert!(changed(5, 5, -1.0).is_none(), "R: det < 0 alone");
        assert!(changed(2, 2, -1.0).is_none(), "S: det < 0 alone");
        assert!(changed(5, 5, f64::INFINITY).is_none());
        assert!(changed(2, 4, f64::NAN).is_none());
        // Two negative eigenvalues of R: det(R) > 0 all the same.
        let mut two = spd;
        (two[(3, 3)], two[(4, 4)]) = (-1.0, -1.0);
        assert!(solve_spd6(&two, &b).is_none());
        // Any scale (a 1e-120 or 1e120 kg body): the determinant neither underflows nor
        // overflows; x = b / diag as for the unscaled matrix.
        for scale in [1e-120, 1e120] {
            let A = spd * scale;
            let x = solve_spd6(&A, &b).expect("positive definite at any scale");
            for k in 0..6 {
                let exact = b[k] / A[(k, k)];
                assert!((x[k] - exact).abs() <= 1e-15 * exact.abs(), "{scale}: {x}");
            }
        }
        let mut first_two = spd;
        (first_two[(4, 4)], first_two[(5, 5)]) = (-1.0, -1.0);
        assert!(solve_spd6(&first_two, &b).is_none());
    }

    #[test]
    fn parent_transform_matches_placement_times_joint_transform() {
        for seed in 0..4 {
            let floating = seed % 2 == 0;
            for model in [
                random_tree(20 + seed, 5, floating),
                random_axis_tree(30 + seed, 6, floating),
            ] {
                let (q, _, _) = random_state(&model, &mut Rng::new(seed));
                for j in &model.joints {
                    let a = j.parent_transform(&q);
                    let b = j.placement.compose(&j.motion_transform(&q));
                    assert!(
                        (a.rotation - b.rotation).amax() < 1e-15
                            && (a.translation - b.translation).amax() < 1e-15
                    );
                    // The fused form is the two calls, bit for bit, and an axis kind's
                    // cosine and sine rebuild the rotation.
                    let (X, kind) = j.parent_transform_and_rotation(&q);
                    assert_eq!((X.rotation, X.translation), (a.rotation, a.translation));
                    assert_eq!(kind, j.rotation_kind(&a));
                    if let RotationKind::Axis { k, c, s } = kind {
                        assert_eq!(crate::spatial::coordinate_rotation(k, c, s), a.rotation);
                    }
                }
            }
        }
    }
}
