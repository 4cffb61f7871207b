//! Independent planar reference model: UAV + 1-DOF arm in the world y–z plane
//! (paper §IV, DESIGN.md §3/§5). Hand-derived Lagrange equations, checked symbolically
//! by `tests/common/planar_1dof_derivation.py` (prints `OK`). Depends only on `nalgebra`.
//!
//! # Conventions
//! World: y horizontal, z up, gravity `g` along −z. q = (y, z, φ, θ):
//! * (y, z): UAV CoM in the world; φ: roll about +x, so `R_x(φ)·(0,0,1) = (0, −sφ, cφ)`.
//! * θ: arm angle relative to the UAV, from body −z, positive toward body +y.
//!   Joint at `(0, 0, −d)` in B, link CoM at `(0, c sθ, −d − c cθ)` in B.
//! * ψ := φ + θ is the link's absolute angle. Abbreviations: `sφ = sin φ`, `cψ = cos ψ`, …
//! * Moments about x of a planar vector r=(r_y,r_z) and force F=(F_y,F_z):
//!   `(r × F)_x = r_y F_z − r_z F_y`.
//!
//! # Kinematics
//! Rotating the body vectors with `R_x(φ)` (y–z block `[[cφ, −sφ], [sφ, cφ]]`):
//! * joint:    `p_j = (y + d sφ,            z − d cφ)`
//! * link CoM: `p_a = (y + d sφ + c sψ,     z − d cφ − c cψ)`
//! * `ṗ_a = J_a q̇`, with `J_a = [[1, 0, d cφ + c cψ, c cψ], [0, 1, d sφ + c sψ, c sψ]]`
//! * `p̈_a = J_a q̈ + h`, `h = J̇_a q̇ = (−d sφ φ̇² − c sψ ψ̇²,  d cφ φ̇² + c cψ ψ̇²)`
//! * angular rates: UAV `φ̇`, link `ψ̇ = φ̇ + θ̇` (both about x; Jacobians constant).
//!
//! # Lagrangian  L = T − V
//! `T = ½ m_u (ẏ² + ż²) + ½ I_x φ̇² + ½ m_a |ṗ_a|² + ½ I_a (φ̇ + θ̇)²`
//! `V = m_u g z + m_a g (z − d cφ − c cψ)`
//!
//! # Mass matrix  M = diag(m_u, m_u, I_x, 0) + m_a J_aᵀ J_a + I_a [0 0 1 1]ᵀ[0 0 1 1]
//! with m = m_u + m_a:
//! ```text
//! M11 = m               M12 = 0              M13 = m_a (d cφ + c cψ)   M14 = m_a c cψ
//! M22 = m               M23 = m_a (d sφ + c sψ)                        M24 = m_a c sψ
//! M33 = I_x + I_a + m_a (d² + c² + 2 d c cθ)   M34 = I_a + m_a (c² + d c cθ)
//! M44 = I_a + m_a c²                           (symmetric)
//! ```
//! # Bias  b = C(q,q̇) q̇ + ∂V/∂q  =  m_a J_aᵀ h + ∂V/∂q
//! (valid because the angular-velocity Jacobians are constant, so the rotational terms
//! contribute no velocity-product terms):
//! ```text
//! b_y = −m_a (d sφ φ̇² + c sψ ψ̇²)
//! b_z =  m_a (d cφ φ̇² + c cψ ψ̇²) + (m_u + m_a) g
//! b_φ = −m_a d c sθ (2 φ̇ θ̇ + θ̇²) + m_a g (d sφ + c sψ)
//! b_θ =  m_a d c sθ φ̇²            + m_a g c sψ
//! ```
//! (For b_φ: J_φ·h = d c [φ̇² sin(ψ−φ) + ψ̇² sin(φ−ψ)] = d c sθ (φ̇² − ψ̇²).)
//!
//! # Generalised forces (virtual power)
//! Thrust `U1 (−sφ, cφ)` at the UAV CoM, torque `U2` on the UAV (rate φ̇), motor torque
//! `+τ` on the link (rate ψ̇) and `−τ` on the UAV (rate φ̇): power `τ θ̇`, so
//! `Q = (−U1 sφ, U1 cφ, U2, τ)`.  Equations of motion: `M q̈ + b = Q`.
//!
//! # Reaction wrench of the arm on the UAV (Newton–Euler of the link)
//! With `a = p̈_a = J_a q̈ + h` and `g_vec = (0, −g)`:
//! * force on the link from the UAV: `F = m_a (a − g_vec) = m_a (a_y, a_z + g)`;
//! * link angular momentum about its CoM: `I_a ψ̈ = M_j + (p_j − p_a) × F`, so the moment
//!   about x that the UAV applies to the link through the joint (which, for a revolute
//!   joint about x, is the motor torque) is
//!   `M_j = I_a ψ̈ + c (sψ F_z + cψ F_y)` — this equals the θ row of `M q̈ + b`
//!   (`joint_torque_required`);
//! * on the UAV (action–reaction): force `f = −F`, moment at the joint `−M_j`; transported
//!   to the UAV CoM with `p_j − p_u = (d sφ, −d cφ)`:
//!   `T_x = −M_j + (p_j − p_u) × (−F) = −M_j − d (sφ F_z + cφ F_y)`.
//!
//! The UAV's own Newton–Euler equations then read
//! `m_u ÿ = −U1 sφ + f_y`, `m_u z̈ = U1 cφ − m_u g + f_z`, `I_x φ̈ = U2 + T_x`;
//! they coincide identically (for any q̈) with the y, z, φ rows of `M q̈ + b = Q`.
//! Note `T_x` includes the motor reaction `−τ`; it is the full wrench transmitted
//! through the joint (constraint + motor).
#![allow(dead_code)]

use nalgebra::{Matrix4, Vector2, Vector4};

/// Physical parameters of the planar UAV + 1-DOF arm model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// UAV mass [kg].
    pub m_u: f64,
    /// UAV moment of inertia about body x through its CoM [kg m²].
    pub i_x: f64,
    /// Link mass [kg].
    pub m_a: f64,
    /// Link moment of inertia about its own CoM (x axis) [kg m²].
    pub i_a: f64,
    /// Joint distance below the UAV CoM along body −z [m].
    pub d: f64,
    /// Link CoM distance from the joint [m].
    pub c: f64,
    /// Gravity magnitude [m/s²] (acts along −z).
    pub g: f64,
}

impl Params {
    /// DESIGN.md §5 defaults: m_u = 9.0, I_x = 0.40, 1.0 kg rod 0.13 m (c = 0.065,
    /// I_a = 1.41e-3), d = 0.12, g = 9.81.
    pub fn design_defaults() -> Self {
        Params {
            m_u: 9.0,
            i_x: 0.40,
            m_a: 1.0,
            i_a: 1.41e-3,
            d: 0.12,
            c: 0.065,
            g: 9.81,
        }
    }
}

/// Joint position `(y, z)` in the world.
pub fn joint_position(p: &Params, q: &Vector4<f64>) -> Vector2<f64> {
    let (s, c) = q[2].sin_cos();
    Vector2::new(q[0] + p.d * s, q[1] - p.d * c)
}

/// Link CoM position `(y, z)` in the world.
pub fn link_com_position(p: &Params, q: &Vector4<f64>) -> Vector2<f64> {
    let (sf, cf) = q[2].sin_cos();
    let (sp, cp) = (q[2] + q[3]).sin_cos();
    Vector2::new(q[0] + p.d * sf + p.c * sp, q[1] - p.d * cf - p.c * cp)
}

/// Link CoM velocity `J_a q̇` in the world.
pub fn link_com_velocity(p: &Params, q: &Vector4<f64>, qd: &Vector4<f64>) -> Vector2<f64> {
    let (sf, cf) = q[2].sin_cos();
    let (sp, cp) = (q[2] + q[3]).sin_cos();
    let psid = qd[2] + qd[3];
    Vector2::new(
        qd[0] + p.d * cf * qd[2] + p.c * cp * psid,
        qd[1] + p.d * sf * qd[2] + p.c * sp * psid,
    )
}

/// Link CoM acceleration `J_a q̈ + J̇_a q̇` in the world.
pub fn link_com_acceleration(
    p: &Params,
    q: &Vector4<f64>,
    qd: &Vector4<f64>,
    qdd: &Vector4<f64>,
) -> Vector2<f64> {
    let (sf, cf) = q[2].sin_cos();
    let (sp, cp) = (q[2] + q[3]).sin_cos();
    let (phd, psid) = (qd[2], qd[2] + qd[3]);
    let psidd = qdd[2] + qdd[3];
    Vector2::new(
        qdd[0] + p.d * cf * qdd[2] + p.c * cp * psidd
            - p.d * sf * phd * phd
            - p.c * sp * psid * psid,
        qdd[1]
            + p.d * sf * qdd[2]
            + p.c * sp * psidd
            + p.d * cf * phd * phd
            + p.c * cp * psid * psid,
    )
}

/// Mass matrix M(q).
pub fn mass_matrix(p: &Params, q: &Vector4<f64>) -> Matrix4<f64> {
    let (sf, cf) = q[2].sin_cos();
    let (sp, cp) = (q[2] + q[3]).sin_cos();
    let ct = q[3].cos();
    let m = p.m_u + p.m_a;
    let m13 = p.m_a * (p.d * cf + p.c * cp);
    let m14 = p.m_a * p.c * cp;
    let m23 = p.m_a * (p.d * sf + p.c * sp);
    let m24 = p.m_a * p.c * sp;
    let m33 = p.i_x + p.i_a + p.m_a * (p.d * p.d + p.c * p.c + 2.0 * p.d * p.c * ct);
    let m34 = p.i_a + p.m_a * (p.c * p.c + p.d * p.c * ct);
    let m44 = p.i_a + p.m_a * p.c * p.c;
    Matrix4::new(
        m, 0.0, m13, m14, //
        0.0, m, m23, m24, //
        m13, m23, m33, m34, //
        m14, m24, m34, m44,
    )
}

/// Gravity part of the bias, ∂V/∂q.
pub fn gravity(p: &Params, q: &Vector4<f64>) -> Vector4<f64> {
    let sf = q[2].sin();
    let sp = (q[2] + q[3]).sin();
    Vector4::new(
        0.0,
        (p.m_u + p.m_a) * p.g,
        p.m_a * p.g * (p.d * sf + p.c * sp),
        p.m_a * p.g * p.c * sp,
    )
}

/// Coriolis/centrifugal part of the bias, C(q,q̇) q̇.
pub fn coriolis(p: &Params, q: &Vector4<f64>, qd: &Vector4<f64>) -> Vector4<f64> {
    let (sf, cf) = q[2].sin_cos();
    let (sp, cp) = (q[2] + q[3]).sin_cos();
    let st = q[3].sin();
    let (phd, thd) = (qd[2], qd[3]);
    let psid = phd + thd;
    let mdc = p.m_a * p.d * p.c;
    Vector4::new(
        -p.m_a * (p.d * sf * phd * phd + p.c * sp * psid * psid),
        p.m_a * (p.d * cf * phd * phd + p.c * cp * psid * psid),
        -mdc * st * (2.0 * phd * thd + thd * thd),
        mdc * st * phd * phd,
    )
}

/// Bias b(q, q̇) = Coriolis/centrifugal + gravity, so that `M q̈ + b = Q`.
pub fn bias(p: &Params, q: &Vector4<f64>, qd: &Vector4<f64>) -> Vector4<f64> {
    coriolis(p, q, qd) + gravity(p, q)
}

/// Generalised forces Q = (−U1 sφ, U1 cφ, U2, τ).
pub fn generalized_forces(
    p: &Params,
    q: &Vector4<f64>,
    u1: f64,
    u2: f64,
    tau: f64,
) -> Vector4<f64> {
    let _ = p;
    let (sf, cf) = q[2].sin_cos();
    Vector4::new(-u1 * sf, u1 * cf, u2, tau)
}

/// Forward dynamics q̈ = M⁻¹ (Q − b).
pub fn forward_dynamics(
    p: &Params,
    q: &Vector4<f64>,
    qd: &Vector4<f64>,
    u1: f64,
    u2: f64,
    tau: f64,
) -> Vector4<f64> {
    let m = mass_matrix(p, q);
    let rhs = generalized_forces(p, q, u1, u2, tau) - bias(p, q, qd);
    m.cholesky().expect("mass matrix is SPD").solve(&rhs)
}

/// Force `(F_y, F_z)` that the UAV exerts on the link through the joint:
/// `F = m_a (p̈_a − g_vec)`.
pub fn force_on_link(
    p: &Params,
    q: &Vector4<f64>,
    qd: &Vector4<f64>,
    qdd: &Vector4<f64>,
) -> Vector2<f64> {
    let a = link_com_acceleration(p, q, qd, qdd);
    Vector2::new(p.m_a * a[0], p.m_a * (a[1] + p.g))
}

/// Torque the joint motor must apply (on the link, about +x) for the given motion:
/// `M_j = I_a ψ̈ + c (sψ F_z + cψ F_y)`, identical to the θ row of `M q̈ + b`.
pub fn joint_torque_required(
    p: &Params,
    q: &Vector4<f64>,
    qd: &Vector4<f64>,
    qdd: &Vector4<f64>,
) -> f64 {
    let f = force_on_link(p, q, qd, qdd);
    let (sp, cp) = (q[2] + q[3]).sin_cos();
    p.i_a * (qdd[2] + qdd[3]) + p.c * (sp * f[1] + cp * f[0])
}

/// Wrench that the arm exerts on the UAV through the joint, given the motion:
/// `(f_y, f_z, T_x)` with `f = −F` (world y, z components) and
/// `T_x = −M_j − d (sφ F_z + cφ F_y)` about +x, taken about the UAV CoM
/// (includes the motor reaction −τ).
pub fn reaction_on_uav(
    p: &Params,
    q: &Vector4<f64>,
    qd: &Vector4<f64>,
    qdd: &Vector4<f64>,
) -> (f64, f64, f64) {
    let f = force_on_link(p, q, qd, qdd);
    let mj = joint_torque_required(p, q, qd, qdd);
    let (sf, cf) = q[2].sin_cos();
    let tx = -mj - p.d * (sf * f[1] + cf * f[0]);
    (-f[0], -f[1], tx)
}

/// Kinetic energy T = ½ q̇ᵀ M q̇ (written out from the velocities).
pub fn kinetic_energy(p: &Params, q: &Vector4<f64>, qd: &Vector4<f64>) -> f64 {
    let va = link_com_velocity(p, q, qd);
    let psid = qd[2] + qd[3];
    0.5 * p.m_u * (qd[0] * qd[0] + qd[1] * qd[1])
        + 0.5 * p.i_x * qd[2] * qd[2]
        + 0.5 * p.m_a * va.norm_squared()
        + 0.5 * p.i_a * psid * psid
}

/// Potential energy V = m_u g z + m_a g z_a (zero at z = 0).
pub fn potential_energy(p: &Params, q: &Vector4<f64>) -> f64 {
    let pa = link_com_position(p, q);
    p.m_u * p.g * q[1] + p.m_a * p.g * pa[1]
}
