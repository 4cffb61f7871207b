"""Dynamics from Python against references: CRBA vs RNEA columns, ABA vs M⁻¹(τ − h),
RNEA∘ABA = identity, kinematics and centre of mass, hover trim."""

from __future__ import annotations

import math

import numpy as np
import pytest

import aeromanip
from conftest import random_state


def test_model_sizes_and_names(arm_model: aeromanip.Model) -> None:
    assert (arm_model.nq, arm_model.nv) == (10, 9)
    assert arm_model.floating_base
    assert arm_model.body_names == ["base_link", "link1", "link2", "link3"]
    assert arm_model.joint_names[1:] == ["joint1", "joint2", "joint3"]
    assert len(arm_model.velocity_names) == arm_model.nv
    assert "gripper_tip" in arm_model.frame_names
    np.testing.assert_array_equal(arm_model.gravity_m_s2, [0.0, 0.0, -9.81])
    q0 = arm_model.neutral_configuration()
    np.testing.assert_array_equal(q0[3:7], [0.0, 0.0, 0.0, 1.0])


def test_crba_columns_equal_rnea_differences(arm_model: aeromanip.Model, rng: np.random.Generator) -> None:
    for _ in range(5):
        q, v = random_state(arm_model, rng)
        M = arm_model.crba(q)
        assert M.shape == (arm_model.nv, arm_model.nv)
        np.testing.assert_allclose(M, M.T, atol=1e-14)
        assert np.all(np.linalg.eigvalsh(M) > 0.0)
        h = arm_model.rnea(q, v, np.zeros(arm_model.nv))
        for j in range(arm_model.nv):
            e = np.zeros(arm_model.nv)
            e[j] = 1.0
            column = arm_model.rnea(q, v, e) - h
            np.testing.assert_allclose(column, M[:, j], atol=1e-12, rtol=0)


def test_aba_solves_the_equations_of_motion(arm_model: aeromanip.Model, rng: np.random.Generator) -> None:
    for _ in range(5):
        q, v = random_state(arm_model, rng)
        tau = rng.uniform(-5.0, 5.0, arm_model.nv)
        ddq = arm_model.aba(q, v, tau)
        M = arm_model.crba(q)
        h = arm_model.rnea(q, v, np.zeros(arm_model.nv))
        np.testing.assert_allclose(ddq, np.linalg.solve(M, tau - h), atol=1e-9, rtol=1e-10)
        np.testing.assert_allclose(arm_model.rnea(q, v, ddq), tau, atol=1e-10, rtol=0)


def test_fixed_base_model_from_urdf(repo) -> None:
    arm = aeromanip.Model.from_urdf(repo / "assets" / "urdf" / "arm_3dof.urdf", floating_base=False)
    assert not arm.floating_base
    assert arm.nq == arm.nv == 3
    q = np.array([0.3, -0.5, 0.2])
    tau = arm.rnea(q, np.zeros(3), np.zeros(3))  # static gravity torques
    np.testing.assert_allclose(arm.aba(q, np.zeros(3), tau), np.zeros(3), atol=1e-12)
    # The URDF's <limit> elements, in SI units.
    limits = arm.joint_limits
    assert list(limits) == ["joint1", "joint2", "joint3"]
    assert limits["joint1"] == {"lower": -1.7453292519943295, "upper": 1.7453292519943295, "effort": 6.0, "velocity": 3.0}
    assert [limits[j]["effort"] for j in ("joint2", "joint3")] == [4.0, 2.0]
    floating = aeromanip.Model.from_urdf(repo / "assets" / "urdf" / "arm_3dof.urdf", floating_base=True)
    free = floating.joint_limits[floating.joint_names[0]]
    assert free == {"lower": -np.inf, "upper": np.inf, "effort": np.inf, "velocity": np.inf}


def test_a_shipped_urdf_loads_by_its_shipped_name(repo) -> None:
    """The wheel carries the shipped URDFs: `shipped:urdf/arm_3dof.urdf` loads them (a pip
    user has no assets folder; `Scenario.to_toml()` writes such names), the same model as
    the file, and pickles; a name that is no asset lists those there are."""
    import pickle

    shipped = aeromanip.Model.from_urdf("shipped:urdf/arm_3dof.urdf", floating_base=False)
    on_disk = aeromanip.Model.from_urdf(repo / "assets" / "urdf" / "arm_3dof.urdf", floating_base=False)
    q = np.array([0.3, -0.5, 0.2])
    np.testing.assert_array_equal(shipped.crba(q), on_disk.crba(q))
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(shipped)).crba(q), on_disk.crba(q))
    with pytest.raises(aeromanip.ModelError, match=r"no shipped asset 'urdf/nope.urdf' \(shipped: shipped:urdf/"):
        aeromanip.Model.from_urdf("shipped:urdf/nope.urdf")


def test_forward_kinematics_and_centre_of_mass(arm_model: aeromanip.Model, rng: np.random.Generator) -> None:
    q, _ = random_state(arm_model, rng)
    X = arm_model.forward_kinematics(q)
    assert X.shape == (arm_model.nbodies, 4, 4)
    for pose in X:
        R = pose[:3, :3]
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        np.testing.assert_array_equal(pose[3], [0.0, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(X[0, :3, 3], q[:3], atol=0)  # the base is at p_WB
    mass, com = arm_model.center_of_mass(q)
    assert mass == pytest.approx(arm_model.total_mass_kg, rel=1e-14)
    assert com.shape == (3,)
    # The CoM is invariant under a pure translation of the base by d: it moves by d.
    d = np.array([1.0, -2.0, 0.5])
    q2 = q.copy()
    q2[:3] += d
    np.testing.assert_allclose(arm_model.center_of_mass(q2)[1], com + d, atol=1e-12)
    tip = arm_model.frame_pose("gripper_tip", q)
    assert tip.shape == (4, 4)
    np.testing.assert_allclose(arm_model.frame_pose("base_link", q), X[0], atol=0)


def test_static_hover_wrench_is_the_weight(arm_model: aeromanip.Model) -> None:
    q = arm_model.neutral_configuration()
    tau = arm_model.rnea(q, np.zeros(arm_model.nv), np.zeros(arm_model.nv))
    # Base force along body z (level base) carries the whole weight.
    assert tau[5] == pytest.approx(arm_model.total_mass_kg * 9.81, rel=1e-12)


def test_hover_trim_rotor_speeds(repo) -> None:
    tomllib = pytest.importorskip("tomllib")
    vehicle = tomllib.loads((repo / "assets" / "vehicles" / "s1000.toml").read_text())
    k_f = vehicle["rotor_defaults"]["thrust_coefficient"]
    mass = aeromanip.Model.from_scenario("hover").total_mass_kg
    result = aeromanip.run("hover", duration_s=1.0)
    assert result.rotor_count == 8
    expected = math.sqrt(mass * 9.81 / (8 * k_f))
    np.testing.assert_allclose(result.rotor_speed_rad_s[0], expected, rtol=1e-12)
    assert result.rotor_thrust_n[0].sum() == pytest.approx(mass * 9.81, rel=1e-12)
    # Trimmed: it stays where it started.
    assert np.abs(result.position_m - result.position_m[0]).max() < 1e-9
