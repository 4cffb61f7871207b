//! The joint accelerations of a floating planar chain on a planar base
//! ([`Model::floating_planar_chain`], [`Model::floating_planar_base`]: the paper's UAV
//! with either arm) from its mass matrix, for one to three links: what RK4's lean calls
//! (`aba_joint_accelerations_into`) take there instead of the articulated-body passes,
//! with two or three links (`aba::by_mass_matrix`: with one, the articulated passes
//! measured 3 % faster).
//!
//! Everything is written in the base's axes, relabelled `(K, K+1, K+2)` so that local
//! axis 0 is the joints' common axis (a cyclic relabelling keeps cross products). Every
//! link then turns about axis 0 through its joint's origin `o_i`, in the plane through the
//! base's origin (`o_{i,0} = 0`), by the sum `θ_i` of the joint angles up to it, and its
//! inertia about the base's origin has no product between axis 0 and the plane. So:
//! - the mass matrix splits: the base's out-of-plane velocities `(ω_1, ω_2, v_0)` couple
//!   with nothing but each other (a 3×3 system of the whole body's inertia, solved in
//!   closed form as a rigid body's block), and the
//!   base's in-plane ones `(ω_0, v_1, v_2)` with the joints; that 3 + n system is solved
//!   by its Schur complement on the joints, with the base's 3×3 block (a planar rigid
//!   body: its mass, first moment and inertia about axis 0) inverted in closed form;
//! - its entries come from the subtrees' composite planar inertias (mass, first moment,
//!   inertia about axis 0), sums over the links;
//! - the bias `C(q, q̇) + g` is Newton–Euler in base axes: each body's velocity is the
//!   base's plus its joints' `S_j q̇_j` (three additions a link), and its force
//!   `I A⁰ + V ×* I V − f_ext` depends on no other body's, so the links' forces are
//!   independent of each other and summed tip to root.
//!
//! Against the articulated-body passes (three chains of dependent operations over the
//! links: velocities root to tip, inertias and biases tip to root, accelerations root to
//! tip), the work here is as much but its chains are short: what waits on what is the
//! composite sums, three divisions and the small solves, which the core's window overlaps
//! with the links' forces (issue 6, `BENCHMARKS.md`). The results agree with `aba` to
//! rounding (tested at 1e-12), not bit for bit.
#![allow(non_snake_case)]

use super::planar::PlanarInertia;
use super::{
    inverse_spd3, rotate_sym2, solve_spd3, sym3_mul, world_gravity_offset, SMALLEST_INVERTIBLE,
};
use crate::data::Data;
use crate::model::Model;
use crate::spatial::{Force, Inertia};

/// A spatial vector in local axes: angular `(0, 1, 2)`, then linear `(0, 1, 2)`.
type Local6 = [f64; 6];

impl PlanarInertia {
    /// `I x = (Ī ω + h × v, m v + ω × h)`.
    #[inline(always)]
    fn mul(&self, [w0, w1, w2, v0, v1, v2]: &Local6) -> Local6 {
        let Self {
            m,
            h1,
            h2,
            i00,
            i11,
            i12,
            i22,
        } = *self;
        [
            i00 * w0 + (h1 * v2 - h2 * v1),
            (i11 * w1 + i12 * w2) + h2 * v0,
            (i12 * w1 + i22 * w2) - h1 * v0,
            m * v0 + (w1 * h2 - w2 * h1),
            m * v1 - w0 * h2,
            m * v2 + w0 * h1,
        ]
    }
}

/// `a × b` of 3-vectors.
#[inline(always)]
fn cross([a0, a1, a2]: [f64; 3], [b0, b1, b2]: [f64; 3]) -> [f64; 3] {
    [a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0]
}

/// `V ×* F = (ω × n + v × f, ω × f)`.
#[inline(always)]
fn cross_force(V: &Local6, F: &Local6) -> Local6 {
    let (w, v) = ([V[0], V[1], V[2]], [V[3], V[4], V[5]]);
    let (n, f) = ([F[0], F[1], F[2]], [F[3], F[4], F[5]]);
    let (wn, vf, wf) = (cross(w, n), cross(v, f), cross(w, f));
    [
        wn[0] + vf[0],
        wn[1] + vf[1],
        wn[2] + vf[2],
        wf[0],
        wf[1],
        wf[2],
    ]
}

/// `a + b − c`, componentwise.
#[inline(always)]
fn add_sub(a: &Local6, b: &Local6, c: &Local6) -> Local6 {
    std::array::from_fn(|k| (a[k] + b[k]) - c[k])
}

/// The 3-vector `x` (global index order) in local axes.
#[inline(always)]
fn local3<const K: usize>(x: &[f64]) -> [f64; 3] {
    [x[K], x[(K + 1) % 3], x[(K + 2) % 3]]
}

/// A body's external wrench (its own axes, at its origin) in the base's local axes: its
/// axes turned by `(c, s)` about axis 0, its origin at `(0, o1, o2)`.
#[inline(always)]
fn wrench_in_base<const K: usize>(f: &Force, (c, s): (f64, f64), [o1, o2]: [f64; 2]) -> Local6 {
    let turn = |[x0, x1, x2]: [f64; 3]| [x0, c * x1 - s * x2, s * x1 + c * x2];
    let n = turn(local3::<K>(f.torque.as_slice()));
    let [f0, f1, f2] = turn(local3::<K>(f.force.as_slice()));
    // n + o × f.
    [
        n[0] + (o1 * f2 - o2 * f1),
        n[1] + o2 * f0,
        n[2] - o1 * f0,
        f0,
        f1,
        f2,
    ]
}

/// A body's inertia in the base's local axes: its axes turned by `(c, s)` about axis 0,
/// its origin at `(0, o1, o2)` (`Model::planar_axis`).
#[inline(always)]
fn link_inertia<const K: usize>(
    I: &Inertia,
    (c, s): (f64, f64),
    [o1, o2]: [f64; 2],
) -> PlanarInertia {
    let (g0, g1, g2) = (K, (K + 1) % 3, (K + 2) % 3);
    let (l1, l2) = (I.com[g1], I.com[g2]);
    let com = (o1 + (c * l1 - s * l2), o2 + (s * l1 + c * l2));
    let Ic = &I.inertia_com;
    let j = rotate_sym2(
        c,
        s,
        Ic[(g1, g1)],
        Ic[(g1.min(g2), g1.max(g2))],
        Ic[(g2, g2)],
    );
    PlanarInertia::at(I.mass, com, Ic[(g0, g0)], j)
}

/// A body's pose and motion in the base's local axes (the base is body 0): its axes
/// turned by `(c, s)` about axis 0, its origin at `(0, o1, o2)`, its velocity `V` and its
/// acceleration `A⁰` at `q̈ = 0` (gravity's offset and the velocity products). Found
/// root to tip for every body before any force, which depends on its own body's alone,
/// each array built by `array::from_fn` (nothing written twice). Measured on the way
/// (`step/fd_rk4_arm3`, twenty-first session): each body's motion and force in one loop,
/// ≈ 12 100 instructions; one array per component over the bodies, ≈ 11 000 (790 ns);
/// arrays of these written into after a first fill, ≈ 10 460 (690 ns); built by
/// `from_fn`, ≈ 10 200 (640 ns).
#[derive(Clone, Copy)]
struct BodyMotion {
    turn: (f64, f64),
    o: [f64; 2],
    V: Local6,
    A: Local6,
}

/// Root to tip: the links' angles in the base (anchored in `data.angle_anchor[i]`),
/// joint origins, velocities `V_i = V_{i−1} + S_i q̇_i` and accelerations
/// `A_i = A_{i−1} + V_{i−1} × S_i q̇_i`, from the base's `nu` and `a_free`, given the
/// joints' `(q, q̇)`.
#[inline(always)]
fn motions<const K: usize, const NB: usize>(
    model: &Model,
    data: &mut Data,
    (q, v): (&[f64], &[f64]),
    nu: Local6,
    a_free: Local6,
) -> [BodyMotion; NB] {
    let (g1, g2) = ((K + 1) % 3, (K + 2) % 3);
    let joints = &model.joints[..NB];
    let anchors = &mut data.angle_anchor[..NB];
    let anchor_now = std::mem::take(&mut data.anchor_next_call);
    let mut theta = 0.0;
    let mut m = BodyMotion {
        turn: (1.0, 0.0),
        o: [0.0; 2],
        V: nu,
        A: a_free,
    };
    // `from_fn` calls its closure in order of the index: each link from its parent.
    std::array::from_fn(|i| {
        if i == 0 {
            return m;
        }
        let (c, s) = m.turn;
        let p = &joints[i].placement.translation;
        let (p1, p2) = (p[g1], p[g2]);
        let [o1, o2] = [m.o[0] + (c * p1 - s * p2), m.o[1] + (s * p1 + c * p2)];
        theta += q[i - 1];
        let (s, c) = anchors[i].sin_cos_anchoring(anchor_now, theta);
        // S_i = (e_0 | o_i × e_0) = (1, 0, 0 | 0, o_2, −o_1); A gains V_{i−1} × S_i q̇.
        let qd = v[i - 1];
        let [w0, w1, w2, _, u1, u2] = m.V;
        let c_i = [
            0.0,
            w2 * qd,
            -w1 * qd,
            -(w1 * o1 + w2 * o2) * qd,
            (w0 * o1 + u2) * qd,
            (w0 * o2 - u1) * qd,
        ];
        m.A = std::array::from_fn(|k| m.A[k] + c_i[k]);
        (m.V[0], m.V[4], m.V[5]) = (w0 + qd, u1 + qd * o2, u2 - qd * o1);
        (m.turn, m.o) = ((c, s), [o1, o2]);
        m
    })
}

/// Each body's inertia about the base's origin and its force `I A⁰ + V ×* I V − f_ext`,
/// in local axes (independent of each other's).
#[inline(always)]
fn forces<const K: usize, const NB: usize>(
    model: &Model,
    f_ext: &[Force],
    m: &[BodyMotion; NB],
) -> [(PlanarInertia, Local6); NB] {
    let (bodies, f_ext) = (&model.bodies[..NB], &f_ext[..NB]);
    std::array::from_fn(|b| {
        let (turn, o) = (m[b].turn, m[b].o);
        let I = link_inertia::<K>(&bodies[b].inertia, turn, o);
        let fe = wrench_in_base::<K>(&f_ext[b], turn, o);
        let (V, A) = (&m[b].V, &m[b].A);
        (I, add_sub(&I.mul(A), &cross_force(V, &I.mul(V)), &fe))
    })
}

/// What the links give the solve: per link, its joint's origin `o` and the column `B`
/// of the mass matrix between the base's in-plane velocities and its joint; the joints'
/// bias `β` (with gravity); and the whole body's inertia and bias force.
struct Assembled<const NB: usize> {
    o: [[f64; 2]; NB],
    B: [[f64; 3]; NB],
    beta: [f64; NB],
    whole: PlanarInertia,
    force: Local6,
}

/// The links' poses, velocities and forces root to tip, and their sums tip to root: the
/// mass matrix's entries with the joints and the bias (`Assembled`).
#[inline(always)]
fn assemble<const K: usize, const NB: usize>(
    model: &Model,
    data: &mut Data,
    joints: (&[f64], &[f64]),
    nu: Local6,
    a_free: Local6,
) -> Assembled<NB> {
    let m = motions::<K, NB>(model, data, joints, nu, a_free);
    let bodies = forces::<K, NB>(model, &data.f_ext, &m);
    let o = m.map(|b| b.o);
    // Tip to root: the subtree's force and composite planar inertia at each joint.
    let (mut B, mut beta) = ([[0.0; 3]; NB], [0.0; NB]);
    let mut sub = PlanarInertia::default();
    let mut F = [0.0; 6];
    for k in (1..NB).rev() {
        let (I, force) = &bodies[k];
        F = std::array::from_fn(|r| F[r] + force[r]);
        sub = sub + *I;
        let [o1, o2] = o[k];
        // I_sub S_k, in-plane rows; its other rows are 0.
        B[k] = [
            sub.i00 - (sub.h1 * o1 + sub.h2 * o2),
            sub.m * o2 - sub.h2,
            sub.h1 - sub.m * o1,
        ];
        beta[k] = F[0] + (o2 * F[4] - o1 * F[5]);
    }
    Assembled {
        o,
        B,
        beta,
        whole: sub + bodies[0].0,
        force: std::array::from_fn(|r| F[r] + bodies[0].1[r]),
    }
}

/// `(ω_1, ω_2, v_0)` of `[[I_11, I_12, h_2], [I_12, I_22, −h_1], [h_2, −h_1, m]] x = r` for
/// the whole body's inertia `W` (`mu = 1 / m`): `v_0 = (r_2 − h_2 ω_1 + h_1 ω_2) / m`
/// leaves the 2×2 system of the rotational inertia about the centre of mass. `None`
/// unless that is positive definite with a determinant in range (and `mu > 0`).
#[inline(always)]
fn out_of_plane_closed_form(
    W: &PlanarInertia,
    mu: f64,
    [r0, r1, r2]: [f64; 3],
) -> Option<[f64; 3]> {
    let (h1, h2) = (W.h1, W.h2);
    let (a, b, d) = (
        W.i11 - mu * (h2 * h2),
        W.i12 + mu * (h1 * h2),
        W.i22 - mu * (h1 * h1),
    );
    let (y1, y2) = (r0 - mu * (h2 * r2), r1 + mu * (h1 * r2));
    let det = a * d - b * b;
    let inv = 1.0 / det;
    if !(a > 0.0 && det >= SMALLEST_INVERTIBLE && inv > 0.0 && mu > 0.0) {
        return None;
    }
    let (w1, w2) = ((d * y1 - b * y2) * inv, (a * y2 - b * y1) * inv);
    Some([w1, w2, (r2 - (h2 * w1 - h1 * w2)) * mu])
}

/// `q̈` of a floating planar chain on a planar base with `NB − 1` links (1 to 3) about
/// axis `K`, into `ddq` (nv; the base's six entries are its acceleration, as `aba`
/// gives it). Reads `data.f_ext`, sets `data.angle_anchor` when anchoring
/// (`Data::anchor_angles_at_next_call`, whose flag it clears) and writes nothing else of
/// `data`. `None` when the mass matrix is not positive definite (a validated model's
/// always is).
pub(super) fn joint_accelerations<const K: usize, const NB: usize>(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    ddq: &mut [f64],
) -> Option<()> {
    const { assert!(NB >= 2 && NB <= 4) };
    // A floating planar chain's layout is fixed by its structure (a free root, then a
    // chain of one-DOF joints, numbered in order): the base's 7 and 6 entries first, then
    // one of each per link.
    debug_assert!(model.joints[1].q_index == 7 && model.joints[1].v_index == 6);
    let links = NB - 1;
    let (qj, vj, tj) = (&q[7..7 + links], &v[6..6 + links], &tau[6..6 + links]);
    let (g0, g1, g2) = (K, (K + 1) % 3, (K + 2) % 3);
    let base = &model.joints[0];
    // Gravity as the base's acceleration `(0, Rᵀ (−g))` (its axes, local order).
    let up = base.free_rotation_tr_mul(q, &world_gravity_offset(&model.gravity).linear);
    let a_free = [0.0, 0.0, 0.0, up[g0], up[g1], up[g2]];
    let vb = &v[..6];
    let nu = [vb[g0], vb[g1], vb[g2], vb[3 + g0], vb[3 + g1], vb[3 + g2]];
    let Assembled {
        o,
        B,
        beta,
        whole: W,
        force,
    } = assemble::<K, NB>(model, data, (qj, vj), nu, a_free);
    let tb = &tau[..6];
    let r = |k: usize, f: f64| tb[k] - f;
    let mu = 1.0 / W.m;
    // Out of the plane: the whole body's inertia over (ω_1, ω_2, v_0), a rigid body's
    // block again: `v_0` eliminated, the 2×2 inertia about the centre of mass is left
    // (`solve_spd3` where its determinant is out of range).
    let rhs = [r(g1, force[1]), r(g2, force[2]), r(3 + g0, force[3])];
    let [w1, w2, v0] = match out_of_plane_closed_form(&W, mu, rhs) {
        Some(x) => x,
        None => solve_spd3([W.i11, W.i12, W.h2, W.i22, -W.h1, W.m], rhs)?,
    };
    // In the plane, A = [[J, −h_2, h_1], [−h_2, m, 0], [h_1, 0, m]] over (ω_0, v_1, v_2):
    // A⁻¹ y by eliminating v first, which leaves J less m |c|², the inertia about the
    // centre of mass.
    let about_com = W.i00 - mu * (W.h1 * W.h1 + W.h2 * W.h2);
    let jinv = 1.0 / about_com;
    // `about_com` positive with a finite reciprocal (as `inverse_spd3` tests its
    // determinant), so that a subnormal one is refused, not turned into an infinite q̈.
    if !(about_com >= SMALLEST_INVERTIBLE && jinv > 0.0 && mu > 0.0) {
        return None;
    }
    let solve_A = |[y0, y1, y2]: [f64; 3]| {
        let w = (y0 + mu * (W.h2 * y1 - W.h1 * y2)) * jinv;
        [w, (y1 + W.h2 * w) * mu, (y2 - W.h1 * w) * mu]
    };
    let rb = [r(g0, force[0]), r(3 + g1, force[4]), r(3 + g2, force[5])];
    let dot = |x: &[f64; 3], y: &[f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let Ainv_B: [[f64; 3]; NB] =
        std::array::from_fn(|k| if k == 0 { [0.0; 3] } else { solve_A(B[k]) });
    // The joints' Schur complement M_qq − Bᵀ A⁻¹ B, padded to 3×3 by a diagonal of its
    // first entry (so that `inverse_spd3`'s rescaling of a tiny or huge matrix scales by
    // the joints' own size); M_qq[j][k] = S_jᵀ I_sub(k) S_k for j ≤ k.
    let mut S = [0.0; 6];
    let mut z = [0.0; 3];
    let entry = |j: usize, k: usize| {
        let [o1, o2] = o[j];
        let Mjk = B[k][0] + (o2 * B[k][1] - o1 * B[k][2]);
        Mjk - dot(&B[j], &Ainv_B[k])
    };
    const SLOT: [[usize; 3]; 3] = [[0, 1, 2], [1, 3, 4], [2, 4, 5]];
    for j in 1..NB {
        for k in j..NB {
            S[SLOT[j - 1][k - 1]] = entry(j, k);
        }
        z[j - 1] = (tj[j - 1] - beta[j]) - dot(&Ainv_B[j], &rb);
    }
    for j in links..3 {
        S[SLOT[j][j]] = S[0];
    }
    let qdd = sym3_mul(&inverse_spd3(S)?, z);
    let mut x = solve_A(rb);
    for k in 1..NB {
        for (xr, kr) in x.iter_mut().zip(&Ainv_B[k]) {
            *xr -= kr * qdd[k - 1];
        }
    }
    let (out, joint_out) = ddq[..6 + links].split_at_mut(6);
    (out[g0], out[g1], out[g2]) = (x[0], w1, w2);
    (out[3 + g0], out[3 + g1], out[3 + g2]) = (v0, x[1], x[2]);
    joint_out.copy_from_slice(&qdd[..links]);
    Some(())
}

#[cfg(test)]
mod tests {
    use super::super::aba;
    use crate::algorithms::test_models::{
        random_inputs, random_planar_chain_on_planar_base, s1000_arm3, s1000_with_arm, Rng,
    };
    use crate::data::Data;

    /// `q̈` against `aba`'s on the paper's arms and random chains of 1 to 3 links about
    /// each axis, with external wrenches on every body, at random states.
    #[test]
    fn joint_accelerations_agree_with_aba() {
        let mut models = vec![s1000_arm3(), s1000_with_arm("urdf/arm_1dof.urdf")];
        for k in 0..3 {
            for links in 1..=3 {
                let seed = 900 + 10 * k as u64 + links as u64;
                models.push(random_planar_chain_on_planar_base(seed, links, k));
            }
        }
        let mut rng = Rng::new(31);
        for model in models {
            let (mut data, mut expected) = (Data::new(&model), Data::new(&model));
            for _ in 0..6 {
                let (q, v, tau) = random_inputs(&model, &mut rng, &mut data, &mut expected);
                let want = aba(&model, &mut expected, &q, &v, &tau).unwrap();
                let mut got = vec![0.0; model.nv];
                let solved = match model.floating_planar_chain() {
                    Some(0) => dispatch::<0>(&model, &mut data, &q, &v, &tau, &mut got),
                    Some(1) => dispatch::<1>(&model, &mut data, &q, &v, &tau, &mut got),
                    _ => dispatch::<2>(&model, &mut data, &q, &v, &tau, &mut got),
                };
                assert!(solved.is_some(), "{}", model.name);
                let scale = 1.0 + want.amax();
                let gap = got.iter().zip(want.iter()).map(|(a, b)| (a - b).abs());
                let gap = gap.fold(0.0, f64::max);
                assert!(gap < 1e-12 * scale, "{}: {got:?} vs {want}", model.name);
            }
        }
    }

    /// Links a hundred and sixty orders of magnitude lighter than the base: the joints'
    /// 2×2 Schur complement's determinant is below `inverse_spd3`'s range, whose rescaled
    /// retry then scales by the joints' own size (the padding is their first entry, not 1)
    /// and solves as `aba` does. And a NaN joint angle is refused, not returned.
    #[test]
    fn tiny_links_solve_and_a_nan_angle_is_refused() {
        let mut model = random_planar_chain_on_planar_base(950, 2, 1);
        for body in &mut model.bodies[1..] {
            body.inertia.mass *= 1e-160;
            body.inertia.inertia_com *= 1e-160;
        }
        let mut rng = Rng::new(4);
        let (mut data, mut expected) = (Data::new(&model), Data::new(&model));
        let (mut q, v, mut tau) = random_inputs(&model, &mut rng, &mut data, &mut expected);
        data.clear_external_forces();
        expected.clear_external_forces();
        tau[6..].iter_mut().for_each(|t| *t *= 1e-160);
        let want = aba(&model, &mut expected, &q, &v, &tau).unwrap();
        let mut got = vec![0.0; model.nv];
        dispatch::<1>(&model, &mut data, &q, &v, &tau, &mut got).unwrap();
        for (a, b) in got.iter().zip(want.iter()) {
            assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{got:?} vs {want}");
        }
        q[7] = f64::NAN;
        assert!(dispatch::<1>(&model, &mut data, &q, &v, &tau, &mut got).is_none());
    }

    /// The out-of-plane closed form solves what `solve_spd3` solves, and leaves to it a
    /// system whose determinant is out of range (an inertia of 1e-160 of the S1000's).
    #[test]
    fn the_out_of_plane_closed_form_is_the_3x3_solve_within_its_range() {
        let W = super::PlanarInertia {
            m: 8.3,
            h1: 0.4,
            h2: -0.7,
            i00: 0.9,
            i11: 0.5,
            i12: 0.03,
            i22: 0.45,
        };
        let r = [0.3, -1.2, 80.0];
        let want = super::solve_spd3([W.i11, W.i12, W.h2, W.i22, -W.h1, W.m], r).unwrap();
        let got = super::out_of_plane_closed_form(&W, 1.0 / W.m, r).unwrap();
        for (a, b) in got.iter().zip(&want) {
            assert!(
                (a - b).abs() <= 1e-13 * (1.0 + b.abs()),
                "{got:?} vs {want:?}"
            );
        }
        let s = 1e-160;
        let tiny = super::PlanarInertia {
            m: W.m * s,
            h1: W.h1 * s,
            h2: W.h2 * s,
            i00: W.i00 * s,
            i11: W.i11 * s,
            i12: W.i12 * s,
            i22: W.i22 * s,
        };
        assert!(super::out_of_plane_closed_form(&tiny, 1.0 / tiny.m, r).is_none());
    }

    fn dispatch<const K: usize>(
        model: &crate::model::Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Option<()> {
        match model.body_count() {
            2 => super::joint_accelerations::<K, 2>(model, data, q, v, tau, out),
            3 => super::joint_accelerations::<K, 3>(model, data, q, v, tau, out),
            _ => super::joint_accelerations::<K, 4>(model, data, q, v, tau, out),
        }
    }
}
