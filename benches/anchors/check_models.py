"""Cross-check that the MJCF models (MuJoCo) and the URDF models (Pinocchio) describe the
same multibody: total mass, joint-space mass matrix, bias forces and forward dynamics at
one state. Identity base orientation and zero base linear velocity make MuJoCo's
free-joint velocity convention (linear part in world frame) coincide with Pinocchio's
(local frame), so the quantities are directly comparable.

Usage: python check_models.py MODELS_DIR
"""

import sys

import mujoco
import numpy as np
import pinocchio as pin

G = 9.81


def state(nj):
    # base at 10 m, identity orientation; joints at 0.3 rad
    # base: zero linear, angular (0.2, -0.1, 0.3) rad/s; joints 0.5 rad/s
    w = np.array([0.2, -0.1, 0.3])
    qj = np.full(nj, 0.3)
    vj = np.full(nj, 0.5)
    return w, qj, vj


def main(models_dir):
    worst = 0.0
    for name in ("uav", "uav_arm1", "uav_arm3"):
        pm = pin.buildModelFromUrdf(f"{models_dir}/{name}.urdf", pin.JointModelFreeFlyer())
        pd = pm.createData()
        mm = mujoco.MjModel.from_xml_path(f"{models_dir}/{name}.xml")
        md = mujoco.MjData(mm)
        nj = pm.nv - 6
        assert mm.nv == pm.nv and mm.nq == pm.nq, (name, mm.nv, pm.nv)
        w, qj, vj = state(nj)
        total_mass = sum(pm.inertias[i].mass for i in range(pm.njoints))
        tau = np.zeros(pm.nv)
        tau[2] = total_mass * G  # hover force on the base (body z = world z here)
        tau[6:] = 0.1            # small joint torques, N m

        q_p = np.concatenate([[0, 0, 10], [0, 0, 0, 1], qj])  # xyz + quat (x, y, z, w)
        v_p = np.concatenate([[0, 0, 0], w, vj])
        md.qpos[:] = np.concatenate([[0, 0, 10], [1, 0, 0, 0], qj])  # quat (w, x, y, z)
        md.qvel[:] = v_p
        md.qfrc_applied[:] = tau
        mujoco.mj_forward(mm, md)

        M_p = pin.crba(pm, pd, q_p)
        M_p = np.triu(M_p) + np.triu(M_p, 1).T
        M_m = np.zeros((mm.nv, mm.nv))
        mujoco.mj_fullM(mm, md, M_m)
        b_p = pin.rnea(pm, pd, q_p, v_p, np.zeros(pm.nv))
        a_p = pin.aba(pm, pd, q_p, v_p, tau)

        dM = np.abs(M_p - M_m).max()
        db = np.abs(b_p - md.qfrc_bias).max()
        da = np.abs(a_p - md.qacc).max()
        worst = max(worst, dM, db, da)
        print(f"{name}: nq={pm.nq} nv={pm.nv} mass pin={total_mass:.4f} "
              f"mujoco={mm.body_mass.sum():.4f} | max|dM|={dM:.2e} "
              f"max|dbias|={db:.2e} max|dqacc|={da:.2e}")
    ok = worst < 1e-9
    print("models agree" if ok else "MODELS DISAGREE", f"(worst difference {worst:.2e})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "models"))
