//! Articulated-body algorithm: forward dynamics `q̈ = M⁻¹(τ − h)` in O(n).
//!
//! Three passes in body axes. What makes it fast (issue 6, see `BENCHMARKS.md`):
//! - the first pass fuses the joint transforms, velocities, rigid-body inertias and bias
//!   forces (and skips world poses: `aba` sets `data.X_parent`, not `data.X_world`);
//! - a joint about (or along) a coordinate axis has `S = e_k`, so `U = IA S` is a column
//!   of `IA`, `D` a diagonal entry and `Sᵀ pA` one component: no 6×6 product;
//! - the articulated inertia handed to the parent is rotated about that axis only (two
//!   rows and columns mix) when the joint frame is not rotated in its parent, and shifted
//!   by three cross products per block instead of dense 6×6 congruences;
//! - the floating base's 6×6 system is solved by an unrolled LDLᵀ (no square roots).
#![allow(non_snake_case)]

use super::world_gravity_offset;
use crate::data::Data;
use crate::model::{Joint, JointKind, Model};
use crate::spatial::{Motion, RotationKind, Transform};
use nalgebra::{DVector, Matrix6, Vector3, Vector6};

/// Accelerations produced by generalised forces `tau` at `(q, v)`, with gravity and
/// `data.f_ext`. Writes `data.ddq` and returns it; `data.a` holds the body accelerations,
/// `data.v` the velocities and `data.X_parent` the joint transforms (`data.X_world` is
/// not updated: call `forward_kinematics` for world poses).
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
    first_pass::<true>(model, data, q, v);
    backward_pass(model, data, tau)?;
    acceleration_pass(model, data, tau)?;
    Some(&data.ddq)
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
        let X = joint.parent_transform(q);
        // A root's velocity is its joint's, and v ×m v = 0.
        let kind = match body.parent {
            Some(_) => rotation_kind(joint, &X),
            None => RotationKind::General,
        };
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
        X_parent[i] = X;
        rotation[i] = kind;
        vel[i] = vi;
        c[i] = ci;
        let I = &body.inertia;
        if MATRIX {
            I.write_matrix(&mut IA[i]);
        } else {
            composite[i] = *I;
        }
        let b = vi.cross_force(&I.mul_motion(&vi)) - f_ext[i];
        pA[i] = Vector6::new(
            b.torque.x, b.torque.y, b.torque.z, b.force.x, b.force.y, b.force.z,
        );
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

/// How joint `joint`'s transform `X` rotates, for the articulated-inertia congruence.
#[inline]
pub(super) fn rotation_kind(joint: &Joint, X: &Transform) -> RotationKind {
    if !joint.placement_is_unrotated() {
        return RotationKind::General;
    }
    match &joint.kind {
        JointKind::Prismatic { .. } => RotationKind::Identity,
        JointKind::Revolute { .. } => match joint.subspace_index() {
            // R = R_k(q): its (i1, i1) entry is cos q and its (i2, i1) entry sin q.
            Some(k) => {
                let (i1, i2) = ((k + 1) % 3, (k + 2) % 3);
                RotationKind::Axis {
                    k,
                    c: X.rotation[(i1, i1)],
                    s: X.rotation[(i2, i1)],
                }
            }
            None => RotationKind::General,
        },
        JointKind::Free => RotationKind::General,
    }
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
    let f = X.act_force_kind(kind, &crate::spatial::Force::from_vector(pa));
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
                let (U, D, u) = match k {
                    0 => revolute_axis_to_parent::<0>(
                        IAi,
                        pAi,
                        ci,
                        t,
                        c,
                        s,
                        &X.translation,
                        IAp,
                        pAp,
                    ),
                    1 => revolute_axis_to_parent::<1>(
                        IAi,
                        pAi,
                        ci,
                        t,
                        c,
                        s,
                        &X.translation,
                        IAp,
                        pAp,
                    ),
                    _ => revolute_axis_to_parent::<2>(
                        IAi,
                        pAi,
                        ci,
                        t,
                        c,
                        s,
                        &X.translation,
                        IAp,
                        pAp,
                    ),
                }?;
                data.U[i] = U;
                data.D[i] = D;
                data.u[i] = u;
                continue;
            }
        }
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
/// With `S = e_K`, `U` is column K of `IA`, and `Ia = IA − U Uᵀ / D` has a zero row and
/// column K: its angular block is a 2×2 on the other two axes (i1, i2), its coupling
/// block has a zero row K. Only those 15 entries are formed, rotated about K (two rows
/// and columns mix) and shifted by `p` with cross products.
#[inline(always)]
#[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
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
    let (i1, i2) = ((K + 1) % 3, (K + 2) % 3);
    let U: Vector6<f64> = IAi.column(K).into_owned();
    let D = U[K];
    if D <= 0.0 || !D.is_finite() {
        return None;
    }
    let u = tau - pAi[K];
    let Dinv = 1.0 / D;
    let W = U * Dinv;
    // Ia = IA − U Wᵀ: angular 2×2 on (i1, i2), coupling rows i1, i2, linear block.
    let (a11, a12, a22) = (
        IAi[(i1, i1)] - U[i1] * W[i1],
        IAi[(i1, i2)] - U[i1] * W[i2],
        IAi[(i2, i2)] - U[i2] * W[i2],
    );
    let mut b1 = [0.0; 3];
    let mut b2 = [0.0; 3];
    let mut d = [[0.0; 3]; 3];
    for j in 0..3 {
        b1[j] = IAi[(i1, 3 + j)] - U[i1] * W[3 + j];
        b2[j] = IAi[(i2, 3 + j)] - U[i2] * W[3 + j];
        for l in 0..3 {
            d[j][l] = IAi[(3 + j, 3 + l)] - U[3 + j] * W[3 + l];
        }
    }
    // pa = pA + Ia c + U u / D (row K of Ia c is zero).
    let (cw, cv) = (&ci.angular, &ci.linear);
    let uD = u * Dinv;
    let mut pa = [0.0; 6];
    pa[K] = pAi[K] + U[K] * uD;
    pa[i1] = pAi[i1]
        + a11 * cw[i1]
        + a12 * cw[i2]
        + b1[0] * cv[0]
        + b1[1] * cv[1]
        + b1[2] * cv[2]
        + U[i1] * uD;
    pa[i2] = pAi[i2]
        + a12 * cw[i1]
        + a22 * cw[i2]
        + b2[0] * cv[0]
        + b2[1] * cv[1]
        + b2[2] * cv[2]
        + U[i2] * uD;
    for j in 0..3 {
        pa[3 + j] = pAi[3 + j]
            + b1[j] * cw[i1]
            + b2[j] * cw[i2]
            + d[j][0] * cv[0]
            + d[j][1] * cv[1]
            + d[j][2] * cv[2]
            + U[3 + j] * uD;
    }

    // Rotate by R = R_K: R e_i1 = c e_i1 + s e_i2, R e_i2 = −s e_i1 + c e_i2.
    // Angular block: R₂ A R₂ᵀ on (i1, i2).
    let (m11, m12) = (c * a11 - s * a12, c * a12 - s * a22);
    let (m21, m22) = (s * a11 + c * a12, s * a12 + c * a22);
    let mut ar = [[0.0; 3]; 3];
    ar[i1][i1] = c * m11 - s * m12;
    ar[i1][i2] = s * m11 + c * m12;
    ar[i2][i1] = ar[i1][i2];
    ar[i2][i2] = s * m21 + c * m22;
    // Coupling block R b Rᵀ: rows i1, i2 mix, then columns i1, i2.
    let mut br = [[0.0; 3]; 3];
    for j in 0..3 {
        br[i1][j] = c * b1[j] - s * b2[j];
        br[i2][j] = s * b1[j] + c * b2[j];
    }
    for r in [i1, i2] {
        let (x, y) = (br[r][i1], br[r][i2]);
        br[r][i1] = c * x - s * y;
        br[r][i2] = s * x + c * y;
    }
    // Linear block R d Rᵀ.
    for col in 0..3 {
        let (x, y) = (d[i1][col], d[i2][col]);
        d[i1][col] = c * x - s * y;
        d[i2][col] = s * x + c * y;
    }
    for row in 0..3 {
        let (x, y) = (d[row][i1], d[row][i2]);
        d[row][i1] = c * x - s * y;
        d[row][i2] = s * x + c * y;
    }
    // Shift by p (P = [p]×): b₂ = b + P d, a₂ = a + F + Fᵀ − P d P with F = P bᵀ.
    let cross = |m: [f64; 3]| {
        [
            p.y * m[2] - p.z * m[1],
            p.z * m[0] - p.x * m[2],
            p.x * m[1] - p.y * m[0],
        ]
    };
    // E = P d (column l is p × d[:, l]); E P row r is E[r, :] × p.
    let mut E = [[0.0; 3]; 3];
    for l in 0..3 {
        let e = cross([d[0][l], d[1][l], d[2][l]]);
        for r in 0..3 {
            E[r][l] = e[r];
        }
    }
    let mut bs = br;
    for r in 0..3 {
        for l in 0..3 {
            bs[r][l] += E[r][l];
        }
    }
    // F = P bᵀ: column r is p × (row r of b); row K of b is zero.
    let mut F = [[0.0; 3]; 3];
    for r in [i1, i2] {
        let f = cross(br[r]);
        for q in 0..3 {
            F[q][r] = f[q];
        }
    }
    let EP = |r: usize, col: usize| -> f64 {
        let m = E[r];
        match col {
            0 => m[1] * p.z - m[2] * p.y,
            1 => m[2] * p.x - m[0] * p.z,
            _ => m[0] * p.y - m[1] * p.x,
        }
    };
    for r in 0..3 {
        for col in r..3 {
            let a2 = ar[r][col] + F[r][col] + F[col][r] - EP(r, col);
            IAp[(r, col)] += a2;
            if col != r {
                IAp[(col, r)] += a2;
            }
        }
    }
    for r in 0..3 {
        for l in 0..3 {
            IAp[(r, 3 + l)] += bs[r][l];
            IAp[(3 + l, r)] += bs[r][l];
        }
    }
    for r in 0..3 {
        for l in r..3 {
            IAp[(3 + r, 3 + l)] += d[r][l];
            if l != r {
                IAp[(3 + l, 3 + r)] += d[r][l];
            }
        }
    }
    // pA_p += X* pa: f' = R f, n' = R n + p × f'.
    let rot = |x: [f64; 3]| {
        let mut y = x;
        y[i1] = c * x[i1] - s * x[i2];
        y[i2] = s * x[i1] + c * x[i2];
        y
    };
    let n = rot([pa[0], pa[1], pa[2]]);
    let f = rot([pa[3], pa[4], pa[5]]);
    let pf = cross(f);
    for j in 0..3 {
        pAp[j] += n[j] + pf[j];
        pAp[3 + j] += f[j];
    }
    Some((U, D, u))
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
            JointKind::Free => {
                // IA (a' + q̈) + pA = τ: solve the 6×6 articulated system at the root.
                let a_vec = ai.to_vector();
                let rhs =
                    Vector6::from_column_slice(&tau[iv..iv + 6]) - data.pA[i] - data.IA[i] * a_vec;
                let qdd = solve_spd6(&data.IA[i], &rhs)?;
                data.ddq.rows_mut(iv, 6).copy_from(&qdd);
                data.a[i] = Motion::from_vector(&(a_vec + qdd));
            }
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

/// Solves `A x = b` for a symmetric positive-definite 6×6 `A` (its lower triangle is
/// read) by an LDLᵀ factorisation with constant loop bounds, so that it unrolls into
/// straight-line code; `None` when a pivot is not positive and finite.
#[inline]
#[allow(clippy::needless_range_loop)]
pub(super) fn solve_spd6(A: &Matrix6<f64>, b: &Vector6<f64>) -> Option<Vector6<f64>> {
    // L[i][j] (i > j) and the pivots d; Ld[i][j] = L[i][j] d[j].
    let mut L = [[0.0f64; 6]; 6];
    let mut Ld = [[0.0f64; 6]; 6];
    let mut dinv = [0.0f64; 6];
    for j in 0..6 {
        let mut d = A[(j, j)];
        for k in 0..6 {
            if k < j {
                d -= Ld[j][k] * L[j][k];
            }
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        dinv[j] = 1.0 / d;
        for i in 0..6 {
            if i > j {
                let mut s = A[(i, j)];
                for k in 0..6 {
                    if k < j {
                        s -= L[i][k] * Ld[j][k];
                    }
                }
                Ld[i][j] = s;
                L[i][j] = s * dinv[j];
            }
        }
    }
    let mut x = [b[0], b[1], b[2], b[3], b[4], b[5]];
    for i in 0..6 {
        for k in 0..6 {
            if k < i {
                x[i] -= L[i][k] * x[k];
            }
        }
    }
    for i in (0..6).rev() {
        x[i] *= dinv[i];
        for k in 0..6 {
            if k > i {
                x[i] -= L[k][i] * x[k];
            }
        }
    }
    Some(Vector6::new(x[0], x[1], x[2], x[3], x[4], x[5]))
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
    use crate::algorithms::test_models::{random_state, random_tree, Rng};
    use crate::algorithms::{crba, forward_kinematics};

    #[test]
    fn ldlt_matches_cholesky_and_rejects_indefinite() {
        let model = random_tree(9, 4, true);
        let mut data = Data::new(&model);
        let (q, _, _) = random_state(&model, &mut Rng::new(3));
        let M = crba(&model, &mut data, &q).clone();
        let A: Matrix6<f64> = M.fixed_view::<6, 6>(0, 0).into_owned();
        let b = Vector6::new(1.0, -2.0, 0.5, 3.0, -1.0, 0.25);
        let x = solve_spd6(&A, &b).unwrap();
        let expected = A.cholesky().unwrap().solve(&b);
        assert!((x - expected).amax() < 1e-12 * (1.0 + expected.amax()));
        let mut bad = A;
        bad[(4, 4)] = -1.0;
        assert!(solve_spd6(&bad, &b).is_none());
    }

    #[test]
    fn parent_transform_matches_placement_times_joint_transform() {
        for seed in 0..4 {
            let model = random_tree(20 + seed, 5, seed % 2 == 0);
            let (q, _, _) = random_state(&model, &mut Rng::new(seed));
            let mut data = Data::new(&model);
            forward_kinematics(&model, &mut data, &q);
            for j in &model.joints {
                let a = j.parent_transform(&q);
                let b = j.placement.compose(&j.motion_transform(&q));
                assert!(
                    (a.rotation - b.rotation).amax() < 1e-15
                        && (a.translation - b.translation).amax() < 1e-15
                );
            }
        }
    }
}
