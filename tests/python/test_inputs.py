"""Array arguments: accepted forms, and clear errors for wrong shapes, dtypes and values."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import aeromanip


@pytest.fixture()
def state(arm_model: aeromanip.Model):
    q = arm_model.neutral_configuration()
    q[7:] = [0.3, -0.4, 0.2]
    return q, np.zeros(arm_model.nv)


def test_lists_ints_fortran_and_strided_arrays_are_accepted(arm_model: aeromanip.Model, state) -> None:
    q, v = state
    reference = arm_model.rnea(q, v, v)
    assert reference.dtype == np.float64 and reference.flags.c_contiguous
    np.testing.assert_array_equal(arm_model.rnea(list(q), list(v), tuple(v)), reference)
    q32 = q.astype(np.float32)
    np.testing.assert_array_equal(arm_model.rnea(q32, v, v), arm_model.rnea(q32.astype(np.float64), v, v))
    strided = np.zeros(2 * arm_model.nq)
    strided[::2] = q
    np.testing.assert_array_equal(arm_model.rnea(strided[::2], v, v), reference)
    ints = np.zeros(arm_model.nv, dtype=np.int32)
    np.testing.assert_array_equal(arm_model.rnea(q, ints, ints), reference)
    # A Fortran-ordered 2-D array is read in C order after conversion, not column-major.
    M = arm_model.crba(q)
    tau = M @ np.arange(arm_model.nv, dtype=float)
    ddq = arm_model.aba(q, v, np.asfortranarray(tau))
    np.testing.assert_allclose(ddq, np.linalg.solve(M, tau - reference), atol=1e-9)


def test_results_are_fresh_copies(arm_model: aeromanip.Model, state) -> None:
    q, v = state
    first = arm_model.rnea(q, v, v)
    first[:] = 0.0
    assert np.any(arm_model.rnea(q, v, v) != 0.0)
    q_before = q.copy()
    arm_model.forward_kinematics(q)
    np.testing.assert_array_equal(q, q_before)  # inputs are not modified


@pytest.mark.parametrize(
    "bad, message",
    [
        (np.zeros(9), r"q must have shape \(nq,\) = \(10,\), got \(9,\)"),
        (np.zeros((10, 1)), r"q must have shape \(nq,\) = \(10,\), got \(10, 1\)"),
        (np.zeros(()), r"q must have shape .* got \(\)"),
    ],
)
def test_wrong_shape_is_a_value_error(arm_model: aeromanip.Model, bad, message) -> None:
    with pytest.raises(ValueError, match=message):
        arm_model.crba(bad)


def test_wrong_velocity_shape_names_the_argument(arm_model: aeromanip.Model, state) -> None:
    q, v = state
    with pytest.raises(ValueError, match=r"^a must have shape \(nv,\) = \(9,\), got \(8,\)$"):
        arm_model.rnea(q, v, np.zeros(8))
    with pytest.raises(ValueError, match=r"^tau must have shape"):
        arm_model.aba(q, v, np.zeros(10))


def test_results_that_overflow_are_a_value_error(arm_model: aeromanip.Model, state) -> None:
    # Finite inputs too large for double precision: an error, not an array of NaN.
    q, v = state
    with pytest.raises(ValueError, match=r"rnea: tau\[\d\] = (NaN|inf|-inf): the inputs overflow"):
        arm_model.rnea(q, np.full(arm_model.nv, 1e200), v)
    with pytest.raises(ValueError, match=r"aba: ddq\[\d\] = (NaN|inf|-inf): the inputs overflow"):
        arm_model.aba(q, v, np.full(arm_model.nv, 1e308))
    far = q.copy()
    far[:3] = 1e308
    with pytest.raises(ValueError, match=r"center_of_mass: com\[\d\] = (NaN|inf|-inf): the inputs overflow"):
        arm_model.center_of_mass(far)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_is_a_value_error(arm_model: aeromanip.Model, state, value) -> None:
    q, v = state
    v = v.copy()
    v[4] = value
    with pytest.raises(ValueError, match=r"^v\[4\] = .* is not finite$"):
        arm_model.rnea(q, v, np.zeros(arm_model.nv))


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros(10, dtype=np.complex128),
        np.zeros(10, dtype=bool),
        np.array(["a"] * 10),
        np.array([object()] * 10, dtype=object),
        "not an array",
        None,
    ],
)
def test_non_numeric_is_a_type_error(arm_model: aeromanip.Model, bad) -> None:
    with pytest.raises(TypeError, match=r"^q must have a real numeric dtype"):
        arm_model.crba(bad)


def test_ragged_input_is_a_type_error(arm_model: aeromanip.Model) -> None:
    with pytest.raises(TypeError, match=r"^q must be a real array"):
        arm_model.crba([[1.0, 2.0], [3.0]])


def test_non_unit_quaternion_is_rejected(arm_model: aeromanip.Model, state) -> None:
    q, v = state
    q = q.copy()
    q[3:7] = [0.0, 0.0, 0.0, 2.0]
    with pytest.raises(ValueError, match=r"quaternion of joint 'base_link_free'.*norm 2 is not 1"):
        arm_model.forward_kinematics(q)


def test_setpoint_and_frame_arguments() -> None:
    sim = aeromanip.Simulator("hover", duration_s=0.1)
    with pytest.raises(ValueError, match=r"position_m must have shape \(3,\)"):
        sim.set_position_setpoint([1.0, 2.0])
    with pytest.raises(ValueError, match="not finite"):
        sim.set_position_setpoint([1.0, np.nan, 2.0])
    # Without the position loop a new x or y changes nothing, and says so; z does act.
    with pytest.warns(UserWarning, match="x and y are tracked only with the position loop on"):
        sim.set_position_setpoint(np.array([0, 1, 10]))
    np.testing.assert_array_equal(sim.position_setpoint_m, [0.0, 1.0, 10.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim.set_position_setpoint([0.0, 1.0, 10.5])
        aeromanip.Simulator("hover", compensation="position_hold").set_position_setpoint([1.0, 0.0, 10.0])
    model = aeromanip.Model.from_scenario("pick-place")
    with pytest.raises(KeyError, match="no frame or body named 'nope' in model '.*'; it has base_link, link1, .*gripper"):
        model.frame_pose("nope", model.neutral_configuration())


def test_vehicle_overrides_sweep_a_rotor_setting_without_files() -> None:
    import pickle

    lags = [0.02, 0.05, 0.08]
    scenarios = [
        aeromanip.load_scenario("hover", duration_s=1.0, initial_attitude_deg=[5.0, 0.0, 0.0], overrides={"vehicle_overrides.rotor_defaults.time_constant_s": lag})
        for lag in lags
    ]
    errors = [r.summary["peak_altitude_error_m"] for r in aeromanip.run_batch(scenarios)]
    # A slower motor follows the controller later: the roll recovery costs more height.
    assert errors[0] < errors[1] < errors[2], errors
    back = pickle.loads(pickle.dumps(scenarios[1]))
    assert back.to_dict()["vehicle_overrides"] == {"rotor_defaults": {"time_constant_s": 0.05}}


def test_overrides_take_any_mapping_and_name_a_list_of_pairs() -> None:
    """`overrides` is a mapping, as the stub says: a read-only MappingProxyType works like
    a dict; a list of pairs (the usual slip) is a TypeError that names `overrides` and
    shows the form (it said "'list' object is not an instance of 'dict'")."""
    import types

    frozen = types.MappingProxyType({"simulation.duration_s": 0.5})
    assert aeromanip.load_scenario("hover", overrides=frozen).duration_s == 0.5
    with pytest.raises(TypeError, match=r"^overrides: a mapping of dotted scenario keys to values.*got list"):
        aeromanip.run("hover", overrides=[("simulation.duration_s", 0.5)])
