//! [`aba`](super::aba) for a floating base carrying one planar chain
//! ([`Model::floating_planar_chain`]): the paper's UAV with either arm, or alone (a chain
//! of no links).
//!
//! The same three passes, with what the structure fixes taken out of them (issue 6):
//! - every joint is revolute about the same coordinate axis `K` of frames that are not
//!   rotated in their parents, so every link, and the base, share the local axes
//!   `(K, K+1, K+2)` (a cyclic relabelling, which keeps cross products);
//! - a link's articulated inertia is two 3×3 symmetric blocks, over the in-plane
//!   coordinates `(ω_0, v_1, v_2)` and the out-of-plane `(ω_1, ω_2, v_0)` (see
//!   [`Model::planar_axis`]): 12 entries instead of 21, and the rigid part is read from
//!   the body's inertia where it is added, not written to a 6×6 matrix first;
//! - what a link hands to its parent is carried in registers down the chain, not
//!   accumulated into the parent's 6×6 matrix; only the base's is one, and not even it
//!   when the base is planar too ([`Model::floating_planar_base`]): its acceleration is
//!   then two 3×3 solves.
//!
//! Each joint's step is the planar kernel's (`aba/planar.rs`, shared with the tree
//! passes); the rigid inertias are added in another order, so the results agree with the
//! tree passes to rounding (tested at 1e-13), not bit for bit. `data.IA` of the links is
//! not set (nor the base's, on a planar base).
#![allow(non_snake_case)]

use super::planar::{
    add_handed_inertia, hand_to_parent, pivot_column, InPlane, OutOfPlane, PlanarInertia,
};
use super::{
    axis_inv_act, axis_velocity, bias_force, free_joint_acceleration_of, pivot, solve_spd3,
    world_gravity_offset, write_inertia_upper,
};
use crate::data::Data;
use crate::model::joint::{sin_cos, AngleAnchor};
use crate::model::{Body, Joint, Model};
use crate::spatial::{coordinate_rotation, Force, Inertia, Motion, RotationKind, Transform};
use nalgebra::{DVector, Matrix6, Vector3, Vector6};

/// The per-body slices of the model and of `Data` that the passes read and write, each
/// of the body count, taken once a call: sliced in each pass, their lengths (and base
/// pointers) were loaded and checked again in each, as the passes' stores could alias
/// `Data`'s vectors for all the compiler knows.
struct Links<'a> {
    joints: &'a [Joint],
    bodies: &'a [Body],
    f_ext: &'a [Force],
    X_parent: &'a mut [Transform],
    rotation: &'a mut [RotationKind],
    v: &'a mut [Motion],
    c: &'a mut [Motion],
    pA: &'a mut [Vector6<f64>],
    U: &'a mut [Vector6<f64>],
    D: &'a mut [f64],
    u: &'a mut [f64],
    rows: &'a mut [[f64; 4]],
    a: &'a mut [Motion],
    anchors: &'a mut [AngleAnchor],
    anchor_now: &'a mut bool,
}

/// `Links` of `model` and `data`, with `data`'s base inertia and `ddq` beside them: `NB`
/// bodies when it is not 0 (the model's count, which the caller checked), so that the
/// slices' length is a constant the passes' loops unroll by.
#[inline(always)]
fn split<'a, const NB: usize>(
    model: &'a Model,
    data: &'a mut Data,
) -> (Links<'a>, &'a mut Matrix6<f64>, &'a mut DVector<f64>) {
    let nb = if NB == 0 { model.body_count() } else { NB };
    let links = Links {
        joints: &model.joints[..nb],
        bodies: &model.bodies[..nb],
        f_ext: &data.f_ext[..nb],
        X_parent: &mut data.X_parent[..nb],
        rotation: &mut data.rotation[..nb],
        v: &mut data.v[..nb],
        c: &mut data.c[..nb],
        pA: &mut data.pA[..nb],
        U: &mut data.U[..nb],
        D: &mut data.D[..nb],
        u: &mut data.u[..nb],
        rows: &mut data.acceleration_row[..nb],
        a: &mut data.a[..nb],
        anchors: &mut data.angle_anchor[..nb],
        anchor_now: &mut data.anchor_next_call,
    };
    (links, &mut data.IA[0], &mut data.ddq)
}

/// Forward dynamics of a floating planar chain about axis `K`; writes what `aba` does,
/// but for the links' accelerations `data.a[1..]`, rotation kinds and pivots
/// (`data.rotation`, `data.U`, `data.D`, `data.u`) unless `BODY_ACCELERATIONS`
/// (`aba_joint_accelerations`), and for `data.ddq` when `q̈` goes to `out` (only without
/// `BODY_ACCELERATIONS`: `aba_joint_accelerations_into`). `NB` is the model's body count,
/// fixed when compiled, or 0 for any count.
pub(super) fn aba<const K: usize, const BODY_ACCELERATIONS: bool, const NB: usize>(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    out: Option<&mut [f64]>,
) -> Option<()> {
    // The passes below are `#[inline(always)]`: each has two callers (the two
    // `BODY_ACCELERATIONS`), and out of line they cost ≈ 190 instructions a call more
    // (arguments, spills), as measured on `dynamics/aba_arm3`.
    let planar_base = model.floating_planar_base();
    base_first_pass(model, data, q, v, !planar_base);
    let (mut l, IA0, data_ddq) = split::<NB>(model, data);
    links_first_pass::<K, BODY_ACCELERATIONS>(&mut l, q, v);
    // The base's axes are the first joint's.
    let handed = links_backward_pass::<K, BODY_ACCELERATIONS>(&mut l, tau)?;
    // X⁻¹ of gravity's offset, which has no angular part: `Rᵀ` of its linear part alone
    // (`inv_act_motion` would rotate the zeros and shift by `p × 0` as well).
    let a_world = world_gravity_offset(&model.gravity);
    let R = &l.X_parent[0].rotation;
    let a_free = Motion::new(Vector3::zeros(), R.tr_mul(&a_world.linear));
    let iv = l.joints[0].v_index;
    if BODY_ACCELERATIONS {
        // `aba`: the base's q̈ into `data.ddq` where it is solved, as before `out` was
        // added (returned and written here instead, `aba` measured 5 % slower: another
        // pairing of its scalar operations).
        if planar_base {
            let ddq = planar_base_acceleration::<K>(&mut l, &handed, &a_free, tau)?;
            data_ddq.rows_mut(iv, 6).copy_from(&ddq);
        } else {
            add_handed_inertia::<K>(&handed, IA0);
            free_joint_acceleration_of(IA0, &l.pA[0], data_ddq, &mut l.a[0], iv, &a_free, tau)?;
        }
        links_acceleration_pass::<K>(&mut l, data_ddq);
        return Some(());
    }
    let base_ddq = if planar_base {
        planar_base_acceleration::<K>(&mut l, &handed, &a_free, tau)?
    } else {
        add_handed_inertia::<K>(&handed, IA0);
        free_joint_acceleration_of(IA0, &l.pA[0], data_ddq, &mut l.a[0], iv, &a_free, tau)?;
        data_ddq.fixed_rows::<6>(iv).into_owned()
    };
    let out = match out {
        Some(out) => out,
        None => data_ddq.as_mut_slice(),
    };
    joint_accelerations_pass::<K>(&l, (iv, &base_ddq), out);
    Some(())
}

/// The base: its pose, velocity, rigid inertia (as the 6×6 matrix the base solves with,
/// when `matrix`) and bias force — the general first pass's root case, written out: that
/// pass run for body 0 alone (`first_pass_of(1, …)`) measured 3–5 % slower on
/// `step/fd_rk4_arm3`. The base's joint is free (`Model::floating_planar_chain`), so its
/// transform and velocity are read without the dispatch on the joint's kind (the calls
/// `parent_transform` and `motion` were ≈ 100 of this pass's ≈ 310 instructions).
fn base_first_pass(model: &Model, data: &mut Data, q: &[f64], v: &[f64], matrix: bool) {
    let (joint, body) = (&model.joints[0], &model.bodies[0]);
    data.X_parent[0] = joint.free_parent_transform(q);
    data.rotation[0] = RotationKind::General;
    let iv = joint.v_index;
    let v0 = Motion::from_slice(&v[iv..iv + 6]);
    data.v[0] = v0;
    data.c[0] = Motion::zero();
    if matrix {
        write_inertia_upper(&body.inertia, &mut data.IA[0]);
    }
    data.pA[0] = bias_force(&v0, &body.inertia, &data.f_ext[0]);
}

/// Root to tip: joint transforms, velocities, velocity-product accelerations and rigid
/// bias forces of the links, and their rotation kinds when `KINDS` (`aba`); without them
/// (the lean passes) the joints' `sin_cos` come from the anchors (`link_sin_cos`).
#[inline(always)] // see `aba`
fn links_first_pass<const K: usize, const KINDS: bool>(l: &mut Links<'_>, q: &[f64], v: &[f64]) {
    // Every slice of the body count, so that indexing by a body needs no bounds check.
    let nb = l.joints.len();
    let (joints, bodies, f_ext) = (l.joints, l.bodies, l.f_ext);
    let anchors = &mut l.anchors[..nb];
    // Plain `aba` (`KINDS`) leaves the flag to the lean call it is meant for; the base
    // alone has no joint to anchor (its flag is left set, and read by nothing).
    let anchor_now = !KINDS && nb > 1 && std::mem::take(l.anchor_now);
    let (X_parent, rotation) = (&mut l.X_parent[..nb], &mut l.rotation[..nb]);
    let (vel, acc_c, pA) = (&mut l.v[..nb], &mut l.c[..nb], &mut l.pA[..nb]);
    for i in 1..nb {
        let (joint, body) = (&joints[i], &bodies[i]);
        let (s, c) = link_sin_cos::<KINDS>(&mut anchors[i], anchor_now, q[joint.q_index]);
        let p = joint.placement.translation;
        X_parent[i] = Transform {
            rotation: coordinate_rotation(K, c, s),
            translation: p,
        };
        if KINDS {
            rotation[i] = RotationKind::Axis { k: K, c, s };
        }
        let (vi, ci) = axis_velocity::<K>(c, s, &p, &vel[i - 1], v[joint.v_index]);
        vel[i] = vi;
        acc_c[i] = ci;
        pA[i] = bias_force(&vi, &body.inertia, &f_ext[i]);
    }
}

/// `(sin, cos)` of a joint's angle: `aba`'s (`EXACT`) from [`sin_cos`] as always; the
/// lean passes' from the joint's anchor, set here first when `anchor_now` (RK4's first
/// stage), so that the later stages skip the range reduction, the table and the
/// quadrant (≈ 28 of `sin_cos`'s ≈ 67 instructions, and half its chain at the head of
/// the link's: `step/fd_rk4_arm3` −3 % in time, −1.5 % in instructions, twentieth
/// session). Plain `aba` never reads the anchors: its results are a function of its
/// arguments alone.
#[inline(always)]
fn link_sin_cos<const EXACT: bool>(
    anchor: &mut AngleAnchor,
    anchor_now: bool,
    q: f64,
) -> (f64, f64) {
    if EXACT {
        sin_cos(q)
    } else {
        anchor.sin_cos_anchoring(anchor_now, q)
    }
}

/// The two blocks of a link's rigid inertia at its origin, in local axes. Its centre of
/// mass has no component along the joint axis, nor its rotational inertia a product
/// between the axis and the plane (`Model::planar_axis`).
#[inline(always)]
fn rigid_blocks<const K: usize>(I: &Inertia) -> (InPlane, OutOfPlane) {
    let (g0, g1, g2) = (K, (K + 1) % 3, (K + 2) % 3);
    let Ic = &I.inertia_com;
    // The upper triangle's product, as the tree passes read it (`Inertia` is symmetric to
    // the builder's tolerance, not bit for bit).
    let j = (Ic[(g1, g1)], Ic[(g1.min(g2), g1.max(g2))], Ic[(g2, g2)]);
    PlanarInertia::at(I.mass, (I.com[g1], I.com[g2]), Ic[(g0, g0)], j).blocks()
}

/// Tip to root: each link's articulated inertia (its rigid blocks plus what its child
/// handed it), the joint's `U`, `D`, `u` (stored when `PIVOTS`), its acceleration row,
/// and what it hands its parent: the bias is added
/// to the parent's `pA` at once (carried down the chain in registers, its six values
/// were spilled), the inertia's blocks are carried. Returns the blocks the first link
/// hands the base, whose `pA` then has the first link's bias.
#[inline(always)] // see `aba`
fn links_backward_pass<const K: usize, const PIVOTS: bool>(
    l: &mut Links<'_>,
    tau: &[f64],
) -> Option<(InPlane, OutOfPlane)> {
    let (g1, g2) = ((K + 1) % 3, (K + 2) % 3);
    let nb = l.joints.len();
    let (joints, bodies) = (l.joints, l.bodies);
    let (X_parent, acc_c) = (&l.X_parent[..nb], &l.c[..nb]);
    let (pAs, Us) = (&mut l.pA[..nb], &mut l.U[..nb]);
    let (Ds, us) = (&mut l.D[..nb], &mut l.u[..nb]);
    let rows = &mut l.rows[..nb];
    let mut from_child = (InPlane::default(), OutOfPlane::default());
    for i in (1..nb).rev() {
        let (rp, ro) = rigid_blocks::<K>(&bodies[i].inertia);
        let (P, O) = (rp + from_child.0, ro + from_child.1);
        // The child's bias is in already (a leaf's is its rigid one).
        let pA = &pAs[i];
        let (t, ci, p) = (
            tau[joints[i].v_index],
            &acc_c[i],
            &joints[i].placement.translation,
        );
        let (D, Dinv, u) = pivot(P.ww, pA[K], t)?;
        if PIVOTS {
            (Us[i], Ds[i], us[i]) = (pivot_column::<K>(&P), D, u);
        }
        let R = &X_parent[i].rotation;
        let (c, s) = (R[(g1, g1)], R[(g2, g1)]);
        rows[i] = acceleration_row::<K>(&P, (c, s), p, ci, (Dinv, u));
        let h = hand_to_parent::<K>(&P, &O, pA, ci, t, (Dinv, u), (c, s), p);
        for (x, f) in pAs[i - 1].iter_mut().zip(&h.f) {
            *x += f;
        }
        from_child = (h.p, h.o);
    }
    Some(from_child)
}

/// `[k, e_0, e_1, e_2]` of `Data::acceleration_row` for the joint about axis `K` with
/// in-plane block `P`, `X_parent = (R_K(q), p)` (`c = cos q`, `s = sin q`),
/// velocity-product acceleration `ci` and pivot `(1 / D, u)`.
///
/// With `U = (D, 0, 0 | 0, w)` (local axes, `w = (P.wv1, P.wv2)`), the body's
/// acceleration before its joint's is `X⁻¹ a_p + c`: its angular component along the
/// axis is `α_0` (`c` has none), and its in-plane linear part is `Rᵀ l + c_lin` with
/// `l = (a_1 − p_2 α_0, a_2 + p_1 α_0)` (`p_0 = 0`). So
/// `Uᵀ a = D α_0 + (R w) · l + w · c_lin`, and `q̈ = (u − Uᵀ a) / D` is
/// `k − e · (α_0, a_1, a_2)` with `k = (u − w · c_lin) / D`, `(e_1, e_2) = R w / D` and
/// `e_0 = 1 + p_1 e_2 − p_2 e_1`. Measured: `step/fd_rk4_arm3` 6 % faster than the
/// transform, product and division per link it replaces (thirteenth session).
#[inline(always)]
fn acceleration_row<const K: usize>(
    P: &InPlane,
    (c, s): (f64, f64),
    p: &nalgebra::Vector3<f64>,
    ci: &Motion,
    (Dinv, u): (f64, f64),
) -> [f64; 4] {
    let (g1, g2) = ((K + 1) % 3, (K + 2) % 3);
    let (w1, w2) = (P.wv1, P.wv2);
    let (e1, e2) = ((c * w1 - s * w2) * Dinv, (s * w1 + c * w2) * Dinv);
    let k = (u - (w1 * ci.linear[g1] + w2 * ci.linear[g2])) * Dinv;
    [k, 1.0 + (p[g1] * e2 - p[g2] * e1), e1, e2]
}

/// The acceleration of a planar base ([`Model::floating_planar_base`]) whose first link
/// hands it the inertia blocks `handed` (and has added its bias to `data.pA[0]`), as
/// [`free_joint_acceleration`] gives it, from the two 3×3 blocks of its articulated
/// inertia: the in-plane system over `(ω_0, v_1, v_2)` and the out-of-plane over
/// `(ω_1, ω_2, v_0)` (local axes) are solved apart. `a_free` is the base's parent-side
/// acceleration (gravity's offset). Writes the base's acceleration to `data.a[0]` and
/// returns its `q̈`; `data.IA[0]` is not set.
#[inline(always)] // see `aba`
fn planar_base_acceleration<const K: usize>(
    l: &mut Links<'_>,
    handed: &(InPlane, OutOfPlane),
    a_free: &Motion,
    tau: &[f64],
) -> Option<Vector6<f64>> {
    let (g0, g1, g2) = (K, (K + 1) % 3, (K + 2) % 3);
    let (rp, ro) = rigid_blocks::<K>(&l.bodies[0].inertia);
    let (P, O) = (rp + handed.0, ro + handed.1);
    let pA = &l.pA[0];
    let iv = l.joints[0].v_index;
    let rhs = |k: usize| tau[iv + k] - pA[k];
    let in_plane = [P.ww, P.wv1, P.wv2, P.v11, P.v12, P.v22];
    let [w0, v1, v2] = solve_spd3(in_plane, [rhs(g0), rhs(3 + g1), rhs(3 + g2)])?;
    let out_of_plane = [O.w11, O.w12, O.w1v, O.w22, O.w2v, O.vv];
    let [w1, w2, v0] = solve_spd3(out_of_plane, [rhs(g1), rhs(g2), rhs(3 + g0)])?;
    let mut a = Motion::zero();
    (a.angular[g0], a.angular[g1], a.angular[g2]) = (w0, w1, w2);
    (a.linear[g0], a.linear[g1], a.linear[g2]) = (v0, v1, v2);
    let ddq = (a - *a_free).to_vector();
    l.a[0] = a;
    Some(ddq)
}

/// Root to tip, given the base's acceleration: each joint's `q̈ = (u − Uᵀ a') / D`, from
/// its acceleration row (`acceleration_row`), and link acceleration.
#[inline(always)] // see `aba`
fn links_acceleration_pass<const K: usize>(l: &mut Links<'_>, ddq: &mut DVector<f64>) {
    let (g0, g1, g2) = (K, (K + 1) % 3, (K + 2) % 3);
    let nb = l.joints.len();
    let (joints, X_parent, acc_c) = (l.joints, &l.X_parent[..nb], &l.c[..nb]);
    let (rows, acc) = (&l.rows[..nb], &mut l.a[..nb]);
    for i in 1..nb {
        let X = &X_parent[i];
        let (c, s) = (X.rotation[(g1, g1)], X.rotation[(g2, g1)]);
        let ap = &acc[i - 1];
        let [k, e0, e1, e2] = rows[i];
        let qdd = k - (e0 * ap.angular[g0] + e1 * ap.linear[g1] + e2 * ap.linear[g2]);
        let mut ai = axis_inv_act::<K>(c, s, &X.translation, ap) + acc_c[i];
        ddq[joints[i].v_index] = qdd;
        ai.angular[g0] += qdd;
        acc[i] = ai;
    }
}

/// [`links_acceleration_pass`] for the joints' accelerations alone: a joint's `q̈` reads
/// its parent's in-plane components `(α_0, a_1, a_2)` only (`acceleration_row`), so only
/// those are carried down the chain, in registers, and `data.a` of the links is not
/// written. The same operations on those components as the full pass, without the
/// out-of-plane ones nobody reads: the same `q̈`, bit for bit (the full pass adds `c`'s
/// zero axial component to `α_0`, which could only turn a −0 into a +0).
/// Writes the base's `q̈` (`base_ddq` at `iv`) and the joints' into `ddq`.
#[inline(always)] // see `aba`
fn joint_accelerations_pass<const K: usize>(
    l: &Links<'_>,
    (iv, base_ddq): (usize, &Vector6<f64>),
    ddq: &mut [f64],
) {
    ddq[iv..iv + 6].copy_from_slice(base_ddq.as_slice());
    let (g0, g1, g2) = (K, (K + 1) % 3, (K + 2) % 3);
    let nb = l.joints.len();
    let (joints, X_parent, acc_c) = (l.joints, &l.X_parent[..nb], &l.c[..nb]);
    let rows = &l.rows[..nb];
    let base = &l.a[0];
    let mut a = [base.angular[g0], base.linear[g1], base.linear[g2]];
    for i in 1..nb {
        let [k, e0, e1, e2] = rows[i];
        let qdd = k - (e0 * a[0] + e1 * a[1] + e2 * a[2]);
        ddq[joints[i].v_index] = qdd;
        a = in_plane_acceleration::<K>(&X_parent[i], &acc_c[i], a, qdd);
    }
}

/// The in-plane components `(α_0, a_1, a_2)` of the acceleration `X⁻¹ a_p + c + e_K q̈`
/// of a link about axis `K` with `X_parent = X`, from its parent's `a_p`: as
/// `axis_inv_act` gives them (`p_0 = 0`, so `p × α` has `p_2 α_0` and `−p_1 α_0` in the
/// plane), and `c` has no component along the axis.
#[inline(always)]
fn in_plane_acceleration<const K: usize>(
    X: &Transform,
    c_i: &Motion,
    [alpha0, a1, a2]: [f64; 3],
    qdd: f64,
) -> [f64; 3] {
    let (g1, g2) = ((K + 1) % 3, (K + 2) % 3);
    let (c, s) = (X.rotation[(g1, g1)], X.rotation[(g2, g1)]);
    let p = &X.translation;
    let (x1, x2) = (a1 - p[g2] * alpha0, a2 + p[g1] * alpha0);
    let (y1, y2) = (c * x1 + s * x2, c * x2 - s * x1);
    [alpha0 + qdd, y1 + c_i.linear[g1], y2 + c_i.linear[g2]]
}

#[cfg(test)]
mod tests {
    use super::super::{
        aba, aba_joint_accelerations, aba_joint_accelerations_into, by_mass_matrix,
    };
    use crate::algorithms::test_models::{
        builder_with_base, random_inputs, random_planar_chain, random_planar_chain_on_planar_base,
        random_planar_inertia, s1000_arm3, s1000_with_arm, Rng,
    };
    use crate::data::Data;
    use crate::model::{JointKind, JointLimits, Model};
    use crate::spatial::Transform;
    use nalgebra::Vector3;

    /// A link: its parent, joint and placement.
    type Link = (Option<usize>, JointKind, Transform);

    /// A link about x hanging from `parent`, offset in the plane.
    fn link(parent: Option<usize>) -> Link {
        let offset = Vector3::new(0.0, 0.2, -0.1);
        (
            parent,
            JointKind::Revolute { axis: Vector3::x() },
            Transform::from_translation(offset),
        )
    }

    /// A floating base (or none) carrying `links`, the last one's centre of mass `off` off
    /// the plane.
    fn model(floating: bool, links: &[Link], off: f64) -> Model {
        let mut rng = Rng::new(5);
        let (mut b, _) = builder_with_base("m".into(), floating, &mut rng);
        for (j, (parent, kind, placement)) in links.iter().enumerate() {
            let mut inertia = random_planar_inertia(&mut rng, 0);
            if j + 1 == links.len() {
                inertia.com.x = off;
            }
            let (body, joint) = (format!("b{j}"), format!("j{j}"));
            let limits = JointLimits::unlimited();
            b.add_body(
                &body,
                *parent,
                &joint,
                kind.clone(),
                *placement,
                inertia,
                limits,
            )
            .unwrap();
        }
        b.build().unwrap()
    }

    #[test]
    fn floating_planar_chain_is_exactly_a_free_root_and_a_planar_chain() {
        assert_eq!(s1000_arm3().floating_planar_chain(), Some(0));
        let arm1 = s1000_with_arm("urdf/arm_1dof.urdf");
        assert_eq!(arm1.floating_planar_chain(), Some(0));
        for k in 0..3 {
            assert_eq!(
                random_planar_chain(9, 3, k).floating_planar_chain(),
                Some(k)
            );
        }
        let chain = || vec![link(Some(0)), link(Some(1)), link(Some(2))];
        assert_eq!(model(true, &chain(), 0.0).floating_planar_chain(), Some(0));
        let classified = |links: Vec<_>, off: f64| model(true, &links, off).floating_planar_chain();
        // The base alone (its inertia not planar: a lone planar one is a chain of no links,
        // below); a fixed base; two branches; a centre of mass 1e-12 off the plane.
        assert_eq!(classified(vec![], 0.0), None);
        let fixed = [link(None), link(Some(0)), link(Some(1))];
        assert_eq!(model(false, &fixed, 0.0).floating_planar_chain(), None);
        assert_eq!(
            classified(vec![link(Some(0)), link(Some(1)), link(Some(1))], 0.0),
            None
        );
        assert_eq!(classified(chain(), 1e-12), None);
        // The first joint about y, about −x, along x (prismatic), rotated in the base, or
        // offset 1e-9 along its axis.
        let first_link_changed = |change: &dyn Fn(&mut Link)| {
            let mut links = chain();
            change(&mut links[0]);
            classified(links, 0.0)
        };
        let axis = |a: Vector3<f64>| {
            move |l: &mut (_, JointKind, _)| l.1 = JointKind::Revolute { axis: a }
        };
        assert_eq!(first_link_changed(&axis(Vector3::y())), None);
        assert_eq!(first_link_changed(&axis(-Vector3::x())), None);
        assert_eq!(
            first_link_changed(&|l| l.1 = JointKind::Prismatic { axis: Vector3::x() }),
            None
        );
        let turned = Transform {
            rotation: crate::spatial::coordinate_rotation(0, 0.6f64.cos(), 0.6f64.sin()),
            translation: Vector3::new(0.0, 0.2, -0.1),
        };
        assert_eq!(first_link_changed(&|l| l.2 = turned), None);
        assert_eq!(first_link_changed(&|l| l.2.translation.x = 1e-9), None);
    }

    #[test]
    fn floating_planar_base_is_a_chain_base_with_an_inertia_in_the_plane() {
        assert!(s1000_arm3().floating_planar_base());
        assert!(s1000_with_arm("urdf/arm_1dof.urdf").floating_planar_base());
        for k in 0..3 {
            assert!(random_planar_chain_on_planar_base(9, 3, k).floating_planar_base());
            // A general base inertia (centre of mass and products off the plane).
            assert!(!random_planar_chain(9, 3, k).floating_planar_base());
        }
        // Planar bases, each changed by one entry: the centre of mass 1e-12 off the
        // plane, a product of inertia between the axis and the plane; no chain at all.
        let rebuilt = |change: &dyn Fn(&mut crate::spatial::Inertia)| {
            let mut b = crate::model::ModelBuilder::new("m");
            let mut rng = Rng::new(3);
            let mut base = random_planar_inertia(&mut rng, 0);
            change(&mut base);
            let free = JointKind::Free;
            b.add_body(
                "base",
                None,
                "free",
                free,
                Transform::identity(),
                base,
                JointLimits::unlimited(),
            )
            .unwrap();
            let (parent, kind, placement) = link(Some(0));
            let inertia = random_planar_inertia(&mut rng, 0);
            b.add_body(
                "b0",
                parent,
                "j0",
                kind,
                placement,
                inertia,
                JointLimits::unlimited(),
            )
            .unwrap();
            b.build().unwrap().floating_planar_base()
        };
        assert!(rebuilt(&|_| {}));
        assert!(!rebuilt(&|I| I.com.x = 1e-12));
        for (r, c) in [(0, 1), (0, 2)] {
            assert!(!rebuilt(&|I| {
                I.inertia_com[(r, c)] = 1e-9;
                I.inertia_com[(c, r)] = 1e-9;
            }));
        }
        let products_in_the_plane = |I: &mut crate::spatial::Inertia| {
            I.inertia_com[(1, 2)] += 1e-5;
            I.inertia_com[(2, 1)] += 1e-5;
        };
        assert!(rebuilt(&products_in_the_plane));
        assert!(!model(true, &[], 0.0).floating_planar_base());
        // A free body alone is a chain of no links when its inertia is planar: about the
        // first such axis (the S1000's diagonal inertia is planar about each).
        let uav = crate::algorithms::test_models::s1000_alone();
        assert_eq!(uav.floating_planar_chain(), Some(0));
        assert!(uav.floating_planar_base());
        for k in 0..3 {
            let lone = random_planar_chain_on_planar_base(4, 0, k);
            assert_eq!(lone.floating_planar_chain(), Some(k));
            assert!(lone.floating_planar_base());
        }
    }

    /// The passes compiled for a body count give what the passes for any count give, bit
    /// for bit (`q̈` and the bodies' accelerations), for every count dispatched to them,
    /// both kinds of base and every axis, with and without the bodies' accelerations.
    #[test]
    fn passes_for_a_fixed_body_count_match_those_for_any_count_bit_for_bit() {
        fn check<const K: usize, const NB: usize>(seed: u64) {
            let links = NB - 1;
            let models = [
                random_planar_chain(seed, links, K),
                random_planar_chain_on_planar_base(seed + 1, links, K),
            ];
            let mut rng = Rng::new(seed);
            for model in models {
                assert_eq!(model.body_count(), NB);
                let (mut fixed, mut any) = (Data::new(&model), Data::new(&model));
                for _ in 0..3 {
                    let (q, v, tau) = random_inputs(&model, &mut rng, &mut fixed, &mut any);
                    let bits = |d: &Data| {
                        let a =
                            d.a.iter()
                                .flat_map(|a| a.to_vector().map(f64::to_bits).data.0[0]);
                        (d.ddq.map(f64::to_bits), a.collect::<Vec<u64>>())
                    };
                    super::aba::<K, true, NB>(&model, &mut fixed, &q, &v, &tau, None).unwrap();
                    super::aba::<K, true, 0>(&model, &mut any, &q, &v, &tau, None).unwrap();
                    assert_eq!(bits(&fixed), bits(&any), "{} bodies about {K}", NB);
                    let (mut lean_fixed, mut lean_any) = (vec![0.0; model.nv], vec![0.0; model.nv]);
                    let out = Some(lean_fixed.as_mut_slice());
                    super::aba::<K, false, NB>(&model, &mut fixed, &q, &v, &tau, out).unwrap();
                    let out = Some(lean_any.as_mut_slice());
                    super::aba::<K, false, 0>(&model, &mut any, &q, &v, &tau, out).unwrap();
                    let b = |x: &[f64]| x.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(b(&lean_fixed), b(&lean_any), "{} bodies about {K}", NB);
                }
            }
        }
        check::<0, 2>(810);
        check::<0, 3>(820);
        check::<0, 4>(830);
        check::<1, 2>(840);
        check::<1, 3>(850);
        check::<1, 4>(860);
        check::<2, 2>(870);
        check::<2, 3>(880);
        check::<2, 4>(890);
    }

    /// Against the tree passes with the planar kernel and with the general kernels, with
    /// external wrenches on every body: accelerations (joints and bodies), velocities,
    /// transforms, the joints' pivots and the articulated bias forces.
    #[test]
    fn chain_passes_agree_with_the_tree_passes() {
        let mut models = vec![s1000_arm3(), s1000_with_arm("urdf/arm_1dof.urdf")];
        models.push(crate::algorithms::test_models::s1000_alone());
        for k in 0..3 {
            models.push(random_planar_chain_on_planar_base(740 + k as u64, 0, k));
        }
        for seed in 0..6 {
            let (links, k) = (1 + seed as usize, (seed % 3) as usize);
            models.push(random_planar_chain(700 + seed, links, k));
            models.push(random_planar_chain_on_planar_base(720 + seed, links, k));
        }
        let mut rng = Rng::new(23);
        for model in models {
            assert!(model.floating_planar_chain().is_some(), "{}", model.name);
            // The planar base's two 3×3 solves against the 6×6 solve as well.
            let planar_base = model.floating_planar_base();
            let references = [
                model.clone().without_floating_planar_chain(),
                model.clone().without_planar_kernels(),
                model.clone().without_floating_planar_base(),
            ];
            for reference in references.into_iter().take(if planar_base { 3 } else { 2 }) {
                let (mut data, mut expected) = (Data::new(&model), Data::new(&reference));
                for _ in 0..4 {
                    let (q, v, tau) = random_inputs(&model, &mut rng, &mut data, &mut expected);
                    let mut ddq_only = data.clone();
                    let ddq = aba(&model, &mut data, &q, &v, &tau).unwrap().clone();
                    let want = aba(&reference, &mut expected, &q, &v, &tau).unwrap();
                    // Without the links' accelerations: the same q̈, bit for bit, where the
                    // lean call takes these passes (the mass-matrix form's is tested
                    // against `aba` in its own module).
                    let lean = aba_joint_accelerations(&model, &mut ddq_only, &q, &v, &tau);
                    let bits = |x: &nalgebra::DVector<f64>| x.map(f64::to_bits);
                    let lean_here = !by_mass_matrix(&model);
                    let lean = lean.unwrap().clone();
                    let near = |x: &[f64]| {
                        let gap = x.iter().zip(ddq.iter()).map(|(a, b)| (a - b).abs());
                        gap.fold(0.0, f64::max) < 1e-12 * (1.0 + ddq.amax())
                    };
                    if lean_here {
                        assert_eq!(bits(&lean), bits(&ddq), "{}", model.name);
                    } else {
                        assert!(near(lean.as_slice()), "{}: {lean} vs {ddq}", model.name);
                    }
                    // Into a caller's buffer (RK4's): the same bits again.
                    let mut into = vec![0.0; model.nv];
                    aba_joint_accelerations_into(&model, &mut ddq_only, &q, &v, &tau, &mut into)
                        .unwrap();
                    assert!(near(&into), "{}: {into:?} vs {ddq}", model.name);
                    let into: Vec<u64> = into.iter().map(|x| x.to_bits()).collect();
                    if lean_here {
                        assert_eq!(into, bits(&ddq).as_slice(), "{}", model.name);
                    }
                    let scale = 1.0 + want.amax();
                    assert!(
                        (&ddq - want).amax() < 1e-13 * scale,
                        "{}: {ddq} vs {want}",
                        model.name
                    );
                    for (i, (a, b)) in data.a.iter().zip(&expected.a).enumerate() {
                        let d = (a.to_vector() - b.to_vector()).amax();
                        assert!(d < 1e-13 * scale, "{}: a[{i}] off by {d}", model.name);
                    }
                    assert_eq!(data.v, expected.v);
                    assert_eq!(data.X_parent, expected.X_parent);
                    assert_eq!(data.rotation, expected.rotation);
                    // The joints' pivots and the articulated bias forces.
                    for i in 1..model.body_count() {
                        let close = |a: f64, b: f64| (a - b).abs() <= 1e-13 * (1.0 + b.abs());
                        let (U, W) = (&data.U[i], &expected.U[i]);
                        assert!((U - W).amax() <= 1e-13 * (1.0 + W.amax()), "U[{i}]");
                        assert!(close(data.D[i], expected.D[i]), "D[{i}]");
                        assert!(close(data.u[i], expected.u[i]), "u[{i}]");
                    }
                    for (i, (a, b)) in data.pA.iter().zip(&expected.pA).enumerate() {
                        assert!((a - b).amax() <= 1e-13 * (1.0 + b.amax()), "pA[{i}]");
                    }
                }
            }
        }
    }
}
