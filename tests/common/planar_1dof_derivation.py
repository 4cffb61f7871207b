#!/usr/bin/env python3
"""Symbolic check of tests/common/planar_1dof.rs (planar UAV + 1-DOF arm, y-z plane).

1. Builds positions from the 3D rotation R_x(phi) and the body-frame points, forms
   L = T - V and applies Euler-Lagrange; compares M and the bias with the hand-written
   entries (transcribed from planar_1dof.rs).
2. Checks the generalised forces by virtual power.
3. Checks the reaction wrench: the UAV's own Newton-Euler equations with U1, U2,
   gravity and the arm's reaction reproduce the y, z, phi rows of M qdd + b = Q
   identically, and joint_torque_required equals the theta row (symbolic and numeric).
Usage: python3 tests/common/planar_1dof_derivation.py   (prints OK)
"""
import random

import sympy as sp

t = sp.symbols("t")
m_u, i_x, m_a, i_a, d, c, g = sp.symbols("m_u I_x m_a I_a d c g", positive=True)
U1, U2, tau = sp.symbols("U1 U2 tau")

y, z, ph, th = [sp.Function(n)(t) for n in ("y", "z", "phi", "theta")]
q = sp.Matrix([y, z, ph, th])
qd = q.diff(t)
qdd = qd.diff(t)

# --- kinematics from the 3D rotation -------------------------------------------------
Rx = sp.Matrix([[1, 0, 0], [0, sp.cos(ph), -sp.sin(ph)], [0, sp.sin(ph), sp.cos(ph)]])
assert sp.simplify(Rx * sp.Matrix([0, 0, 1]) - sp.Matrix([0, -sp.sin(ph), sp.cos(ph)])) == sp.zeros(3, 1)
p_u = sp.Matrix([0, y, z])
p_j = p_u + Rx * sp.Matrix([0, 0, -d])
p_a = p_u + Rx * sp.Matrix([0, c * sp.sin(th), -d - c * sp.cos(th)])
v_a = p_a.diff(t)

T = (sp.Rational(1, 2) * m_u * (y.diff(t) ** 2 + z.diff(t) ** 2)
     + sp.Rational(1, 2) * i_x * ph.diff(t) ** 2
     + sp.Rational(1, 2) * m_a * v_a.dot(v_a)
     + sp.Rational(1, 2) * i_a * (ph.diff(t) + th.diff(t)) ** 2)
V = m_u * g * z + m_a * g * p_a[2]
L = T - V

EL = sp.Matrix([sp.diff(L.diff(qd[i]), t) - L.diff(q[i]) for i in range(4)])
M_sym = EL.jacobian(qdd)
b_sym = sp.simplify(EL - M_sym * qdd)
assert all(sp.simplify(M_sym[i, j].diff(qdd[k])) == 0 for i in range(4) for j in range(4) for k in range(4))  # EL linear in qdd

# --- hand-written expressions (as in planar_1dof.rs) ---------------------------------
sf, cf = sp.sin(ph), sp.cos(ph)
ps = ph + th
sps, cps = sp.sin(ps), sp.cos(ps)
st, ct = sp.sin(th), sp.cos(th)
phd, thd = ph.diff(t), th.diff(t)
psd = phd + thd
m = m_u + m_a
M13 = m_a * (d * cf + c * cps)
M14 = m_a * c * cps
M23 = m_a * (d * sf + c * sps)
M24 = m_a * c * sps
M33 = i_x + i_a + m_a * (d**2 + c**2 + 2 * d * c * ct)
M34 = i_a + m_a * (c**2 + d * c * ct)
M44 = i_a + m_a * c**2
M_hand = sp.Matrix([[m, 0, M13, M14], [0, m, M23, M24], [M13, M23, M33, M34], [M14, M24, M34, M44]])
b_hand = sp.Matrix([
    -m_a * (d * sf * phd**2 + c * sps * psd**2),
    m_a * (d * cf * phd**2 + c * cps * psd**2) + m * g,
    -m_a * d * c * st * (2 * phd * thd + thd**2) + m_a * g * (d * sf + c * sps),
    m_a * d * c * st * phd**2 + m_a * g * c * sps,
])

def zero(expr):
    return sp.simplify(sp.expand_trig(sp.expand(expr))) == 0

for i in range(4):
    for j in range(4):
        assert zero(M_sym[i, j] - M_hand[i, j]), ("M", i, j, M_sym[i, j])
    assert zero(b_sym[i] - b_hand[i]), ("b", i, b_sym[i])
print("M and bias from Euler-Lagrange match the hand derivation")

# energies: T = 1/2 qd^T M qd
assert zero(T - sp.Rational(1, 2) * (qd.T * M_hand * qd)[0])

# --- generalised forces by virtual power ---------------------------------------------
F_thrust = Rx * sp.Matrix([0, 0, U1])
power = (F_thrust.dot(p_u.diff(t)) + U2 * phd + tau * psd - tau * phd)
Q_hand = sp.Matrix([-U1 * sf, U1 * cf, U2, tau])
Q_sym = sp.Matrix([sp.expand(power).coeff(qd[i]) for i in range(4)])
assert all(zero(Q_sym[i] - Q_hand[i]) for i in range(4))
print("generalised forces match virtual power")

# --- reaction wrench (formulas as in planar_1dof.rs) ---------------------------------
a_hand = sp.Matrix([
    qdd[0] + d * cf * qdd[2] + c * cps * (qdd[2] + qdd[3]) - d * sf * phd**2 - c * sps * psd**2,
    qdd[1] + d * sf * qdd[2] + c * sps * (qdd[2] + qdd[3]) + d * cf * phd**2 + c * cps * psd**2,
])
a_sym = p_a.diff(t, 2)[1:, :]
assert all(zero(a_sym[i] - a_hand[i]) for i in range(2))
Fy, Fz = m_a * a_hand[0], m_a * (a_hand[1] + g)           # on link, from UAV
Mj = i_a * (qdd[2] + qdd[3]) + c * (sps * Fz + cps * Fy)   # joint torque required
fy, fz = -Fy, -Fz                                           # on UAV, from link
Tx = -Mj - d * (sf * Fz + cf * Fy)                          # about UAV CoM

# cross-check Mj and Tx with explicit lever arms: (r x F)_x = r_y F_z - r_z F_y
def cross_x(r, F):
    return r[0] * F[1] - r[1] * F[0]
r_ja = (p_j - p_a)[1:, :]
r_ju = (p_j - p_u)[1:, :]
assert zero(i_a * (qdd[2] + qdd[3]) - (Mj + cross_x(r_ja, (Fy, Fz))))  # link ang. mom.
assert zero(Tx - (-Mj + cross_x(r_ju, (-Fy, -Fz))))

lhs = M_hand * qdd + b_hand
uav_ne = sp.Matrix([
    m_u * qdd[0] - fy,                 # = -U1 sphi
    m_u * qdd[1] + m_u * g - fz,       # =  U1 cphi
    i_x * qdd[2] - Tx,                 # =  U2
])
for i in range(3):
    assert zero(uav_ne[i] - lhs[i]), ("reaction row", i)
assert zero(Mj - lhs[3])
print("UAV Newton-Euler with the reaction reproduces rows y, z, phi; Mj = theta row (symbolic)")

# numeric spot check: random state and inputs, forward dynamics, then NE balance
syms = list(q) + list(qd) + list(qdd)
plain = sp.symbols("y z phi theta yd zd phid thetad ydd zdd phidd thetadd")
sub_plain = dict(zip(reversed(syms), reversed(plain)))  # derivatives first
def to_plain(e):
    return e.subs(sub_plain)
Mp, bp, Qp = to_plain(M_hand), to_plain(b_hand), to_plain(Q_hand)
rx = [to_plain(e) for e in (fy, fz, Tx, Mj)]
rng = random.Random(1)
for _ in range(20):
    par = {m_u: 9.0, i_x: 0.40, m_a: 1.0, i_a: 1.41e-3, d: 0.12, c: 0.065, g: 9.81}
    st8 = {s: rng.uniform(-2, 2) for s in plain[:8]}
    inp = {U1: rng.uniform(50, 150), U2: rng.uniform(-3, 3), tau: rng.uniform(-2, 2)}
    env = {**par, **st8, **inp}
    Mn = Mp.subs(env).evalf()
    qddn = Mn.LUsolve((Qp - bp).subs(env).evalf())
    env.update(dict(zip(plain[8:], list(qddn))))
    fyn, fzn, Txn, Mjn = [float(e.subs(env)) for e in rx]
    ph_n = env[plain[2]]
    r = [
        par[m_u] * env[plain[8]] - (-env[U1] * sp.sin(ph_n) + fyn),
        par[m_u] * env[plain[9]] - (env[U1] * sp.cos(ph_n) - par[m_u] * par[g] + fzn),
        par[i_x] * env[plain[10]] - (env[U2] + Txn),
        Mjn - env[tau],
    ]
    assert max(abs(float(x)) for x in r) < 1e-9, r
print("numeric check (20 random states, forward dynamics): UAV NE balance and joint torque < 1e-9")
print("OK")
