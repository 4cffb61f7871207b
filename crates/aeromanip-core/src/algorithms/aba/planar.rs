//! The backward-pass step of a revolute joint whose subtree is planar about its axis
//! ([`Model::planar_axis`](crate::model::Model::planar_axis)), on the two blocks of its
//! articulated inertia: shared by the tree passes (`planar_revolute_to_parent`, which
//! reads and accumulates 6×6 matrices) and the floating-chain passes (which carry the
//! blocks down the chain).
//!
//! In the joint's local axes `(K, K+1, K+2)` (a cyclic relabelling, which keeps cross
//! products; local axis 0 is the joint axis) the in-plane coordinates `(ω_0, v_1, v_2)`
//! and the out-of-plane `(ω_1, ω_2, v_0)` never couple in such a subtree's articulated
//! inertia, and the joint offset `p` has no component along the axis. So
//! `U = (D, 0, 0 | 0, v1, v2)`, `Ia`'s out-of-plane block is `IA`'s untouched and its
//! in-plane block keeps its `(v_1, v_2)` part: the general axis kernel
//! (`revolute_axis_to_parent`) with its products by exact zeros dropped, the rest in its
//! order, so its results (`==`; a zero's sign may differ).
#![allow(non_snake_case)]

use super::rotate_sym2;
use crate::spatial::Motion;
use nalgebra::{Matrix6, Vector3, Vector6};
use std::ops::Add;

/// The in-plane block of an articulated inertia, over `(ω_0, v_1, v_2)` in local axes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct InPlane {
    pub ww: f64,
    pub wv1: f64,
    pub wv2: f64,
    pub v11: f64,
    pub v12: f64,
    pub v22: f64,
}

/// The out-of-plane block, over `(ω_1, ω_2, v_0)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct OutOfPlane {
    pub w11: f64,
    pub w12: f64,
    pub w22: f64,
    pub w1v: f64,
    pub w2v: f64,
    pub vv: f64,
}

impl Add for InPlane {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Self {
            ww: self.ww + b.ww,
            wv1: self.wv1 + b.wv1,
            wv2: self.wv2 + b.wv2,
            v11: self.v11 + b.v11,
            v12: self.v12 + b.v12,
            v22: self.v22 + b.v22,
        }
    }
}

impl Add for OutOfPlane {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Self {
            w11: self.w11 + b.w11,
            w12: self.w12 + b.w12,
            w22: self.w22 + b.w22,
            w1v: self.w1v + b.w1v,
            w2v: self.w2v + b.w2v,
            vv: self.vv + b.vv,
        }
    }
}

/// A rigid body's inertia about an origin in the plane, in local axes, for a body whose
/// centre of mass lies in the plane and whose rotational inertia has no product between
/// axis 0 and the plane: mass, first moment `h = m c` (`h_0 = 0`) and rotational inertia
/// `Ī` about the origin (`Ī_01 = Ī_02 = 0`). The floating chain's passes take its two
/// blocks (`blocks`); its mass-matrix form sums it over subtrees.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct PlanarInertia {
    pub m: f64,
    pub h1: f64,
    pub h2: f64,
    pub i00: f64,
    pub i11: f64,
    pub i12: f64,
    pub i22: f64,
}

impl PlanarInertia {
    /// The inertia of a body of mass `m` whose centre of mass is at `(c1, c2)` and whose
    /// rotational inertia about it is `i_c00` about axis 0 and `(j11, j12, j22)` in the
    /// plane's axes: `Ī = I_c + m (|c|² 1 − c cᵀ)`.
    #[inline(always)]
    pub fn at(m: f64, (c1, c2): (f64, f64), i_c00: f64, (j11, j12, j22): (f64, f64, f64)) -> Self {
        let (h1, h2) = (m * c1, m * c2);
        Self {
            m,
            h1,
            h2,
            i00: i_c00 + (h1 * c1 + h2 * c2),
            i11: j11 + h2 * c2,
            i12: j12 - h1 * c2,
            i22: j22 + h1 * c1,
        }
    }

    /// The in-plane and out-of-plane blocks of the spatial inertia: `Ī` and the coupling
    /// `[h]×` (`m [c]×`), split by [`InPlane`] and [`OutOfPlane`].
    #[inline(always)]
    pub fn blocks(&self) -> (InPlane, OutOfPlane) {
        let Self {
            m,
            h1,
            h2,
            i00,
            i11,
            i12,
            i22,
        } = *self;
        let p = InPlane {
            ww: i00,
            wv1: -h2,
            wv2: h1,
            v11: m,
            v12: 0.0,
            v22: m,
        };
        let o = OutOfPlane {
            w11: i11,
            w12: i12,
            w22: i22,
            w1v: h2,
            w2v: -h1,
            vv: m,
        };
        (p, o)
    }
}

impl Add for PlanarInertia {
    type Output = Self;
    /// The composite of two inertias about the same origin.
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Self {
            m: self.m + b.m,
            h1: self.h1 + b.h1,
            h2: self.h2 + b.h2,
            i00: self.i00 + b.i00,
            i11: self.i11 + b.i11,
            i12: self.i12 + b.i12,
            i22: self.i22 + b.i22,
        }
    }
}

/// What a joint hands its parent: the articulated inertia less the joint's share, and
/// the bias force, both in the parent's axes.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Handed {
    pub p: InPlane,
    pub o: OutOfPlane,
    /// Bias force, in global index order (angular, linear), as `data.pA`.
    pub f: [f64; 6],
}

/// The two blocks of the upper triangle of a 6×6 articulated inertia (global indices),
/// for the joint about axis `K`.
#[inline(always)]
pub(super) fn blocks_of<const K: usize>(IA: &Matrix6<f64>) -> (InPlane, OutOfPlane) {
    let (g0, g1, g2) = (K, (K + 1) % 3, (K + 2) % 3);
    let up = |r: usize, col: usize| IA[(r.min(col), r.max(col))];
    let p = InPlane {
        ww: IA[(g0, g0)],
        wv1: IA[(g0, 3 + g1)],
        wv2: IA[(g0, 3 + g2)],
        v11: up(3 + g1, 3 + g1),
        v12: up(3 + g1, 3 + g2),
        v22: up(3 + g2, 3 + g2),
    };
    let o = OutOfPlane {
        w11: up(g1, g1),
        w12: up(g1, g2),
        w22: up(g2, g2),
        w1v: IA[(g1, 3 + g0)],
        w2v: IA[(g2, 3 + g0)],
        vv: up(3 + g0, 3 + g0),
    };
    (p, o)
}

/// Adds what a joint about axis `K` hands its parent to the parent's articulated inertia
/// (upper triangle) and bias force.
#[inline(always)]
pub(super) fn add_handed<const K: usize>(h: &Handed, IA: &mut Matrix6<f64>, pA: &mut Vector6<f64>) {
    add_handed_inertia::<K>(&(h.p, h.o), IA);
    for (x, f) in pA.iter_mut().zip(&h.f) {
        *x += f;
    }
}

/// [`add_handed`]'s inertia alone, given as its two blocks.
#[inline(always)]
pub(super) fn add_handed_inertia<const K: usize>(h: &(InPlane, OutOfPlane), IA: &mut Matrix6<f64>) {
    let (g0, g1, g2) = (K, (K + 1) % 3, (K + 2) % 3);
    let (p, o) = h;
    let mut add = |r: usize, col: usize, x: f64| IA[(r.min(col), r.max(col))] += x;
    add(g0, g0, p.ww);
    add(g1, g1, o.w11);
    add(g1, g2, o.w12);
    add(g2, g2, o.w22);
    add(g0, 3 + g1, p.wv1);
    add(g0, 3 + g2, p.wv2);
    add(g1, 3 + g0, o.w1v);
    add(g2, 3 + g0, o.w2v);
    add(3 + g0, 3 + g0, o.vv);
    add(3 + g1, 3 + g1, p.v11);
    add(3 + g1, 3 + g2, p.v12);
    add(3 + g2, 3 + g2, p.v22);
}

/// What the joint about axis `K` with articulated inertia `(P, O)`, bias `pA`, pivot
/// `1 / D` and `u` (`aba::pivot`) hands its parent: `ci` is the body's
/// velocity-product acceleration (no component along `K`), `tau` the joint torque, and
/// `X_parent = (R_K(q), p)` with `c = cos q`, `s = sin q`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn hand_to_parent<const K: usize>(
    P: &InPlane,
    O: &OutOfPlane,
    pA: &Vector6<f64>,
    ci: &Motion,
    tau: f64,
    (Dinv, u): (f64, f64),
    (c, s): (f64, f64),
    p: &Vector3<f64>,
) -> Handed {
    let (g0, g1, g2) = (K, (K + 1) % 3, (K + 2) % 3);
    // Ia = IA − U Uᵀ / D: the in-plane block keeps its (v_1, v_2) part only.
    let (x1, x2) = (P.wv1 * Dinv, P.wv2 * Dinv);
    let (d11, d12, d22) = (P.v11 - P.wv1 * x1, P.v12 - P.wv1 * x2, P.v22 - P.wv2 * x2);
    // pa = pA + Ia c + U u / D, with c = (0, cw1, cw2 | 0, cv1, cv2): cw is out of the
    // plane, cv in it. Row 0 is pA_0 + D u / D = τ.
    let (cw1, cw2) = (ci.angular[g1], ci.angular[g2]);
    let (cv1, cv2) = (ci.linear[g1], ci.linear[g2]);
    let uD = u * Dinv;
    let n0 = tau;
    let n1 = pA[g1] + O.w11 * cw1 + O.w12 * cw2;
    let n2 = pA[g2] + O.w12 * cw1 + O.w22 * cw2;
    let f0 = pA[3 + g0] + O.w1v * cw1 + O.w2v * cw2;
    let f1 = pA[3 + g1] + d11 * cv1 + d12 * cv2 + P.wv1 * uD;
    let f2 = pA[3 + g2] + d12 * cv1 + d22 * cv2 + P.wv2 * uD;

    // Into the parent's axes: rotate (axes 1 and 2 mix), then shift by p = (0, p1, p2)
    // (the general kernel's shift with its zero terms dropped).
    let rot = |x: f64, y: f64| (c * x - s * y, s * x + c * y);
    let (w11, w12, w22) = rotate_sym2(c, s, O.w11, O.w12, O.w22);
    let (w1v, w2v) = rot(O.w1v, O.w2v);
    let (d11, d12, d22) = rotate_sym2(c, s, d11, d12, d22);
    let (n1, n2) = rot(n1, n2);
    let (f1, f2) = rot(f1, f2);
    let (p1, p2) = (p[g1], p[g2]);
    let (s01, s02) = (p1 * d12 - p2 * d11, p1 * d22 - p2 * d12);
    let (s10, s20) = (w1v + p2 * O.vv, w2v - p1 * O.vv);
    // pA_p += X* pa: f' = R f, n' = R n + p × f'.
    let mut f = [0.0; 6];
    (f[g0], f[g1], f[g2]) = (n0 + (p1 * f2 - p2 * f1), n1 + p2 * f0, n2 - p1 * f0);
    (f[3 + g0], f[3 + g1], f[3 + g2]) = (f0, f1, f2);
    Handed {
        p: InPlane {
            ww: p1 * s02 - p2 * s01,
            wv1: s01,
            wv2: s02,
            v11: d11,
            v12: d12,
            v22: d22,
        },
        o: OutOfPlane {
            w11: w11 + p2 * w1v + p2 * s10,
            w12: w12 + p2 * w2v - p1 * s10,
            w22: w22 - p1 * w2v - p1 * s20,
            w1v: s10,
            w2v: s20,
            vv: O.vv,
        },
        f,
    }
}

/// `U = IA S = (D, 0, 0 | 0, wv1, wv2)` of the joint about axis `K` (local axes), in
/// global index order.
#[inline(always)]
pub(super) fn pivot_column<const K: usize>(P: &InPlane) -> Vector6<f64> {
    let (g0, g1, g2) = (K, (K + 1) % 3, (K + 2) % 3);
    let mut U = Vector6::zeros();
    U[g0] = P.ww;
    (U[3 + g1], U[3 + g2]) = (P.wv1, P.wv2);
    U
}
