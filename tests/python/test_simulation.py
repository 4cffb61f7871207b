"""Scenarios, overrides, the Simulator, run results, errors and interruption."""

from __future__ import annotations

import copy
import os
import pickle
import signal
import threading
import time

import numpy as np
import pytest

import aeromanip

DETERMINISTIC = lambda summary: {k: v for k, v in summary.items() if k not in ("wall_s", "realtime_factor")}  # noqa: E731


def assert_same_run(a: aeromanip.RunResult, b: aeromanip.RunResult) -> None:
    assert DETERMINISTIC(a.summary) == DETERMINISTIC(b.summary)
    da, db = a.to_dict(), b.to_dict()
    assert da.keys() == db.keys()
    for name in da:
        if isinstance(da[name], np.ndarray):
            assert da[name].dtype == db[name].dtype, name
            np.testing.assert_array_equal(da[name], db[name], err_msg=name)
        else:
            assert da[name] == db[name], name


# ---- scenarios and overrides -------------------------------------------------------------


def test_shipped_scenarios_load() -> None:
    names = aeromanip.scenario_names()
    assert set(names) == {"pick-place", "swing-1dof", "hover", "rotor-failure"}
    assert aeromanip.Scenario.names() == names
    for name in names:
        sc = aeromanip.load_scenario(name)
        assert sc.name == name
        assert sc.to_dict()["name"] == name
        assert f"name = \"{name}\"" in sc.to_toml()


def test_a_scenario_pickles_and_comes_back_from_its_toml() -> None:
    import pickle

    sc = aeromanip.load_scenario("pick-place", duration_s=1.0, payload_kg=0.2)
    # The same settings, the paths where they were found (shipped:…) as to_toml writes
    # them: to_dict() gave the paths as written, relative to the shipped scenarios.
    back = pickle.loads(pickle.dumps(sc))
    assert back.source_name == sc.source_name and back.to_dict() == sc.to_dict()
    assert sc.to_dict()["arm"] == "shipped:urdf/arm_3dof.urdf"
    assert sc.to_dict()["vehicle"] == "shipped:vehicles/s1000.toml"
    assert 'arm = "shipped:urdf/arm_3dof.urdf"' in sc.to_toml()
    assert_same_run(aeromanip.run(back), aeromanip.run(sc))
    assert aeromanip.Scenario.from_toml(sc.to_toml()).to_dict() == sc.to_dict()
    with pytest.raises(aeromanip.ScenarioError, match="'mine'"):
        aeromanip.Scenario.from_toml("name = 3", "mine")


def test_a_pickle_and_a_log_keep_the_users_files_their_scenario_read(tmp_path, repo) -> None:
    import pickle
    import warnings

    arm = (repo / "assets" / "urdf" / "arm_3dof.urdf").read_text()
    mine = tmp_path / "my_arm.urdf"
    mine.write_text(arm)
    sc = aeromanip.load_scenario("pick-place", duration_s=0.2, overrides={"arm": str(mine)})
    first = aeromanip.run(sc)
    first.write_mcap(tmp_path / "first.mcap")
    pickled = pickle.dumps(sc)
    model = aeromanip.Model.from_scenario(sc)
    pickled_model = pickle.dumps(model)
    mine.write_text(arm.replace('<mass value="0.25"/>', '<mass value="0.75"/>', 1))
    edited = aeromanip.run("pick-place", duration_s=0.2, overrides={"arm": str(mine)})
    assert DETERMINISTIC(edited.summary) != DETERMINISTIC(first.summary)
    # What was pickled or logged runs as it ran, whatever the file holds now.
    assert_same_run(aeromanip.run(pickle.loads(pickled)), first)
    assert pickle.loads(pickled_model).total_mass_kg == model.total_mass_kg
    now = aeromanip.Model.from_scenario(aeromanip.load_scenario("pick-place", overrides={"arm": str(mine)}))
    assert now.total_mass_kg == pytest.approx(model.total_mass_kg + 0.5)
    with pytest.warns(UserWarning, match=r"my_arm\.urdf' has changed since the log was written: the run reads the log's copy"):
        again = aeromanip.load_scenario(tmp_path / "first.mcap")
    assert_same_run(aeromanip.run(again), first)
    mine.unlink()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert_same_run(aeromanip.run(aeromanip.load_scenario(tmp_path / "first.mcap")), first)


def without_drag_column(state: bytes) -> bytes:
    """A RunResult pickle's state as the version before the drag's column wrote it: its
    magic, header (a length-prefixed block) and 16 columns of 8-byte values (step to
    external_torque_n_m), then the rest without the drag's column."""
    pos = 8
    pos += 8 + int.from_bytes(state[pos : pos + 8], "little")
    for _ in range(16):
        pos += 8 + 8 * int.from_bytes(state[pos : pos + 8], "little")
    end = pos + 8 + 8 * int.from_bytes(state[pos : pos + 8], "little")
    return b"amrun\x00\x00\x02" + state[8:pos] + state[end:]

def test_a_run_result_pickles_bit_for_bit() -> None:
    import pickle

    runs = [
        aeromanip.run("pick-place", duration_s=2.0, allocator="qp", payload_kg=0.2),
        aeromanip.run("swing-1dof", duration_s=1.0, model="decoupled"),
        aeromanip.run("hover", duration_s=0.5),  # no arm: empty joint arrays
    ]
    for run in runs:
        back = pickle.loads(pickle.dumps(run))
        assert back.summary == run.summary  # the timing too: the same run, not a rerun
        assert_same_run(back, run)
        assert (back.model, back.scenario, back.joint_names) == (run.model, run.scenario, run.joint_names)
    # A pickle of the version before the drag's column loads, with the drag zero.
    scenario = aeromanip.load_scenario("hover")
    _, (_, state, inputs_given) = runs[2].__reduce__()
    older = aeromanip.RunResult._from_state(scenario, without_drag_column(state), inputs_given)
    assert_same_run(older, runs[2])
    assert older.drag_force_n.shape == (len(runs[2]), 3) and np.all(older.drag_force_n == 0.0)
    # Bytes that are not a pickled run say so.
    for junk in (b"", b"amrun\x00\x00\x01" + b"\xff" * 9, pickle.dumps(runs[2])[:-40]):
        with pytest.raises(ValueError, match="not a pickled RunResult"):
            aeromanip.RunResult._from_state(scenario, junk)


def test_models_and_comparisons_pickle(repo) -> None:
    import pickle

    rng = np.random.default_rng(3)
    urdf = repo / "assets" / "urdf" / "arm_3dof.urdf"
    models = [
        aeromanip.Model.from_urdf(urdf, floating_base=False),
        aeromanip.Model.from_urdf_string(urdf.read_text(), source_name="mine"),
        aeromanip.Model.from_scenario("pick-place", payload_kg=0.2),
    ]
    for model in models:
        for back in (pickle.loads(pickle.dumps(model)), copy.deepcopy(model)):
            assert (back.name, back.nq, back.nv, back.floating_base) == (model.name, model.nq, model.nv, model.floating_base)
            q = model.neutral_configuration()
            q[-3:] = rng.uniform(-1.0, 1.0, 3)
            v, tau = rng.normal(size=model.nv), rng.normal(size=model.nv)
            np.testing.assert_array_equal(back.aba(q, v, tau), model.aba(q, v, tau))
    assert models[2].total_mass_kg == pytest.approx(9.0 + 1.315 + 0.2)
    c = aeromanip.compare("swing-1dof", duration_s=1.0)
    back = pickle.loads(pickle.dumps(c))
    assert back.scenario == c.scenario and back.errors == c.errors
    for model in c.runs:
        assert_same_run(back[model], c[model])


def test_run_results_come_back_from_other_processes() -> None:
    import concurrent.futures
    import functools
    import multiprocessing

    spawn = multiprocessing.get_context("spawn")
    short = functools.partial(aeromanip.run, duration_s=0.5)
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=spawn) as pool:
        results = list(pool.map(short, ["hover", "swing-1dof"]))
    assert_same_run(results[1], aeromanip.run("swing-1dof", duration_s=0.5))


def test_to_toml_saved_anywhere_runs_the_same(tmp_path) -> None:
    sc = aeromanip.load_scenario("pick-place", duration_s=1.0, payload_kg=0.2)
    saved = tmp_path / "mine.toml"
    saved.write_text(sc.to_toml())
    assert_same_run(aeromanip.run(saved), aeromanip.run(sc))


def test_keyword_overrides_map_to_dotted_keys() -> None:
    sc = aeromanip.load_scenario(
        "pick-place",
        duration_s=2,
        step_s=0.0005,
        control_rate_hz=250.0,
        log_rate_hz=50,
        model="decoupled",
        uav_model="paper",
        compensation="feed_forward_and_position_hold",
        allocator="qp",
        payload_kg=0.25,
        initial_position_m=[1.0, 2.0, 3.0],
        max_tilt_deg=45,
    )
    d = sc.to_dict()
    s = d["simulation"]
    assert (s["duration_s"], s["step_s"], s["control_rate_hz"], s["log_rate_hz"]) == (2.0, 0.0005, 250.0, 50.0)
    assert (s["model"], s["uav_model"], s["compensation"]) == ("decoupled", "paper", "feed_forward_and_position_hold")
    assert d["allocator"] == {"qp": d["allocator"]["qp"]} and isinstance(d["allocator"]["qp"], dict)
    assert d["payload"]["mass_kg"] == 0.25
    assert d["initial"]["position_m"] == [1.0, 2.0, 3.0]
    assert d["limits"]["max_tilt_deg"] == 45.0
    assert sc.model == "decoupled" and sc.duration_s == 2.0 and sc.step_s == 0.0005
    assert set(aeromanip.OVERRIDE_KEYWORDS) >= {"duration_s", "payload_kg", "model"}
    assert aeromanip.OVERRIDE_KEYWORDS["payload_kg"] == "payload.mass_kg"
    # The Scenario's docstring lists every keyword.
    missing = [k for k in aeromanip.OVERRIDE_KEYWORDS if f"`{k}`" not in aeromanip.Scenario.__doc__]
    assert missing == []
    # The joints' own units (rad here): the same start as in degrees.
    rad = aeromanip.load_scenario("swing-1dof", overrides={"initial": {"position_m": [0, 0, 10], "joint_positions": [0.5]}})
    deg = aeromanip.load_scenario("swing-1dof", initial_joint_positions_deg=[np.degrees(0.5)])
    assert rad.to_dict()["initial"]["joint_positions"] == [0.5]
    assert aeromanip.Simulator(rad).arm_state[0][0] == pytest.approx(aeromanip.Simulator(deg).arm_state[0][0], abs=1e-15)


def test_generic_overrides_and_with_overrides() -> None:
    sc = aeromanip.load_scenario("swing-1dof", overrides={"controller.roll.kp": 150.0, "simulation.duration_s": 3.0})
    assert sc.to_dict()["controller"]["roll"]["kp"] == 150.0
    shorter = sc.with_overrides(duration_s=np.float64(1.5))
    assert shorter.duration_s == 1.5 and sc.duration_s == 3.0  # a copy; the original stays
    assert aeromanip.Scenario(shorter).duration_s == 1.5


def test_a_table_of_to_dict_can_be_given_back_and_paths_are_paths(repo) -> None:
    sc = aeromanip.load_scenario("pick-place")
    controller = sc.to_dict()["controller"]  # unset loop periods are None
    controller["roll"]["kp"] = 120.0
    again = aeromanip.load_scenario("pick-place", overrides={"controller": controller})
    assert again.to_dict()["controller"] == controller
    arm = repo / "assets" / "urdf" / "arm_3dof.urdf"
    by_path = aeromanip.load_scenario("pick-place", overrides={"arm": arm})
    assert by_path.to_dict()["arm"] == str(arm)


def test_a_loop_period_is_unset_unless_given_and_then_must_be_the_control_rates() -> None:
    sc = aeromanip.load_scenario("hover")
    assert sc.to_dict()["controller"]["roll"]["sample_period_s"] is None
    period = {"controller.roll.sample_period_s": 0.005}
    # Refused where the scenario is made, as a run would refuse it.
    with pytest.raises(aeromanip.ScenarioError, match=r"controller\.roll\.sample_period_s = 0\.005: .*control_rate_hz"):
        aeromanip.load_scenario("hover", overrides=period)
    with pytest.raises(aeromanip.ScenarioError, match=r"controller\.roll\.sample_period_s = 0\.005: .*control_rate_hz"):
        sc.with_overrides(overrides=period)
    given = aeromanip.load_scenario("hover", control_rate_hz=200.0, overrides=period)
    assert given.to_dict()["controller"]["roll"]["sample_period_s"] == 0.005
    with pytest.raises(aeromanip.ScenarioError, match=r"controller\.roll\.sample_period_s = 0\.005: .*control_rate_hz"):
        aeromanip.Simulator(given, control_rate_hz=500.0)
    assert len(aeromanip.run(given, duration_s=0.01)) > 0


def test_a_named_allocator_takes_qp_settings_from_overrides() -> None:
    sc = aeromanip.load_scenario("pick-place", allocator="qp", overrides={"allocator.qp.max_iterations": 20})
    assert sc.to_dict()["allocator"]["qp"]["max_iterations"] == 20
    kept = aeromanip.load_scenario("rotor-failure", overrides={"allocator.qp.max_iterations": 9})
    assert aeromanip.load_scenario(kept, allocator="qp").to_dict()["allocator"]["qp"]["max_iterations"] == 9
    with pytest.raises(aeromanip.ScenarioError, match=r"allocator\.qp\.max_iterations.*also named"):
        aeromanip.load_scenario("rotor-failure", allocator="pseudo_inverse", overrides={"allocator.qp.max_iterations": 20})


def test_scenario_from_a_path(repo, tmp_path) -> None:
    sc = aeromanip.load_scenario(repo / "assets" / "scenarios" / "swing-1dof.toml", duration_s=1.0)
    assert sc.name == "swing-1dof"
    assert sc.source_name.endswith("swing-1dof.toml")
    shipped = aeromanip.run("swing-1dof", duration_s=1.0)
    assert_same_run(aeromanip.run(sc), shipped)
    # A bytes path is a path (os.fspath's rule); one that is not UTF-8 is shown.
    as_bytes = aeromanip.load_scenario(bytes(repo / "assets" / "scenarios" / "swing-1dof.toml"))
    assert as_bytes.name == "swing-1dof"
    assert aeromanip.load_scenario(b"hover").name == "hover"
    with pytest.raises(ValueError, match=r"scenario path b'bad\\xff.toml' is not valid UTF-8"):
        aeromanip.load_scenario(b"bad\xff.toml")


def test_an_override_path_is_relative_to_the_working_directory(repo, tmp_path, monkeypatch) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "mine.urdf").write_bytes((repo / "assets" / "urdf" / "arm_1dof.urdf").read_bytes())
    (tmp_path / "sub" / "s.toml").write_text('name = "s"\nvehicle = "shipped:vehicles/s1000.toml"\n[simulation]\nduration_s = 0.2\n')
    monkeypatch.chdir(tmp_path)
    sc = aeromanip.load_scenario("sub/s.toml", overrides={"arm": "mine.urdf"})
    assert aeromanip.Simulator(sc).arm_state[0].shape == (1,)
    # The keyword, and a disturbed start by keywords too.
    tilted = aeromanip.Simulator("sub/s.toml", arm=tmp_path / "mine.urdf", initial_attitude_deg=[5.0, 0.0, 0.0], initial_velocity_m_s=[0.0, 1.0, 0.0])
    assert np.degrees(tilted.kinematics["attitude_rad"][0]) == pytest.approx(5.0)
    np.testing.assert_allclose(tilted.kinematics["velocity_m_s"], [0.0, 1.0, 0.0], atol=1e-15)


def test_unknown_keyword_is_a_type_error() -> None:
    with pytest.raises(TypeError, match="unexpected override keyword 'duration'.*overrides="):
        aeromanip.load_scenario("hover", duration=3.0)
    with pytest.raises(TypeError, match="overridden twice"):
        aeromanip.load_scenario("hover", duration_s=1.0, overrides={"simulation.duration_s": 2.0})
    with pytest.raises(TypeError, match="values must be bool, int, float, str"):
        aeromanip.load_scenario("hover", duration_s=object())


# ---- errors --------------------------------------------------------------------------------


def test_exception_tree() -> None:
    for cls in (aeromanip.ModelError, aeromanip.ScenarioError, aeromanip.SimulationError, aeromanip.LogError):
        assert issubclass(cls, aeromanip.AeromanipError)
    assert issubclass(aeromanip.DivergenceError, aeromanip.SimulationError)
    assert issubclass(aeromanip.AeromanipError, Exception)


def test_errors_map_to_their_classes(tmp_path) -> None:
    with pytest.raises(aeromanip.ModelError, match=r"^cannot read '.*missing\.urdf'"):
        aeromanip.Model.from_urdf(tmp_path / "missing.urdf")
    with pytest.raises(aeromanip.ModelError, match="invalid URDF 'bad'"):
        aeromanip.Model.from_urdf_string("<robot", source_name="bad")
    # A URDF that parses but does not validate is named by its source too.
    negative = '<robot name="r"><link name="a"><inertial><mass value="-1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>'
    with pytest.raises(aeromanip.ModelError, match=r"^neg mass\.urdf: link 'a'"):
        aeromanip.Model.from_urdf_string(negative, source_name="neg mass.urdf")
    with pytest.raises(aeromanip.ScenarioError, match=r"^no shipped scenario named 'nope' \(shipped: "):
        aeromanip.load_scenario("nope")
    with pytest.raises(aeromanip.ScenarioError, match=r"^cannot read scenario '.*missing\.toml'"):
        aeromanip.load_scenario(str(tmp_path / "missing.toml"))
    with pytest.raises(aeromanip.ScenarioError, match=r"^override 'simulation\.nope'"):
        aeromanip.load_scenario("hover", overrides={"simulation.nope": 1})
    with pytest.raises(aeromanip.ScenarioError, match=r"simulation\.step_s = -0\.001: must be positive"):
        aeromanip.Simulator("hover", step_s=-0.001)
    with pytest.raises(aeromanip.ScenarioError, match="is not a whole number of steps"):
        aeromanip.run("hover", step_s=0.0007)
    with pytest.raises(aeromanip.DivergenceError, match=r"^simulation diverged at t = .*limits\.max_tilt_deg") as diverged:
        aeromanip.run("pick-place", max_tilt_deg=0.01)
    # When and what, as attributes: the message's time and text after it.
    assert f"at t = {diverged.value.time_s:.3f} s: {diverged.value.reason}" in str(diverged.value)
    assert 0 < diverged.value.time_s < 30 and "UAV tilted" in diverged.value.reason
    # The run's warnings come as notes (shown under the message from Python 3.11).
    with pytest.raises(aeromanip.DivergenceError) as sank:
        aeromanip.run("pick-place", payload_kg=6.0, overrides={"limits.max_excursion_m": 3.0})
    if hasattr(sank.value, "add_note"):
        notes = sank.value.__notes__
        assert notes == [f"warning: {w}" for w in sank.value.result.summary["warnings"]]
        assert any("leaves out the payload (6 kg)" in n for n in notes), notes
    # The flight up to the failure comes with it, as the Simulator's result would be.
    partial = diverged.value.result
    # Its log ends at the divergence, with the state past the limit (it ended before).
    assert isinstance(partial, aeromanip.RunResult) and partial.time_s[-1] == diverged.value.time_s
    sim = aeromanip.Simulator("pick-place", max_tilt_deg=0.01)
    with pytest.raises(aeromanip.DivergenceError) as stepped:
        sim.step(30_000)
    assert_same_run(stepped.value.result, partial)
    assert_same_run(sim.result(), partial)
    assert sim.done and sim.diverged and sim.step_count < sim.total_steps
    assert not aeromanip.Simulator("hover", duration_s=0.01).diverged
    # A batch's and a comparison's diverged runs carry theirs too.
    with pytest.raises(aeromanip.DivergenceError) as batched:
        aeromanip.run_batch([aeromanip.load_scenario("hover", duration_s=0.1), aeromanip.load_scenario("pick-place", max_tilt_deg=0.01)])
    assert_same_run(batched.value.result, partial)
    assert batched.value.result.summary["diverged"]["time_s"] == diverged.value.time_s
    with pytest.raises(aeromanip.DivergenceError, match="coupled model: UAV tilted") as compared:
        aeromanip.compare("pick-place", max_tilt_deg=0.01)
    assert_same_run(compared.value.result, partial)
    with pytest.raises(aeromanip.LogError, match="cannot write MCAP log"):
        aeromanip.run("hover", duration_s=0.05).write_mcap(tmp_path / "no" / "such" / "dir" / "x.mcap")
    # The CLI's rule for names: .mcap or no extension; nothing is written otherwise.
    short = aeromanip.run("hover", duration_s=0.05)
    with pytest.raises(ValueError, match=r"the log '.*run\.txt': the file is MCAP, so its name must end in \.mcap"):
        short.write_mcap(tmp_path / "run.txt")
    assert not (tmp_path / "run.txt").exists()
    assert short.write_mcap(tmp_path / "run") == (tmp_path / "run").stat().st_size
    # A log records the scenario it ran: loaded back, the same run, bit for bit.
    tuned = aeromanip.run("pick-place", duration_s=0.2, payload_kg=0.2, overrides={"controller.roll.kp": 150.0})
    tuned.write_mcap(tmp_path / "tuned.mcap")
    again = aeromanip.load_scenario(tmp_path / "tuned.mcap")
    assert again.to_dict()["controller"]["roll"]["kp"] == 150.0
    assert_same_run(aeromanip.run(again), tuned)
    # A Simulator's run given inputs besides its scenario is not its scenario's run: its
    # log says so, and is not run again.
    driven = aeromanip.Simulator("hover", duration_s=0.1, compensation="position_hold")
    driven.set_position_setpoint([0.5, 0.0, 10.0])
    driven.step(50)
    driven.result().write_mcap(tmp_path / "driven.mcap")
    with pytest.raises(aeromanip.ScenarioError, match=r"is of a run given 1 input\(s\) besides its scenario"):
        aeromanip.load_scenario(tmp_path / "driven.mcap")
    import pickle

    pickle.loads(pickle.dumps(driven.result())).write_mcap(tmp_path / "pickled.mcap")
    with pytest.raises(aeromanip.ScenarioError, match="besides its scenario"):
        aeromanip.load_scenario(tmp_path / "pickled.mcap")
    (tmp_path / "fake.mcap").write_text("x")
    with pytest.raises(aeromanip.ScenarioError, match=r"'.*fake\.mcap' is not a readable MCAP log"):
        aeromanip.load_scenario(tmp_path / "fake.mcap")


# ---- runs ----------------------------------------------------------------------------------


def test_run_result_arrays() -> None:
    r = aeromanip.run("pick-place", duration_s=2.0, log_rate_hz=50.0)
    n = len(r)
    assert n == 101  # t = 0 and every 20 ms
    assert r.scenario == "pick-place" and r.model == "coupled"
    assert r.joint_names == ["joint1", "joint2", "joint3"] and r.rotor_count == 8
    assert r.step_ns == 1_000_000
    np.testing.assert_array_equal(r.step, np.arange(n) * 20)
    assert r.step.dtype == np.uint64
    np.testing.assert_allclose(r.time_s, np.arange(n) * 0.02, atol=1e-12)
    shapes = {
        "position_m": (n, 3), "velocity_m_s": (n, 3), "attitude_rad": (n, 3), "angular_velocity_rad_s": (n, 3),
        "quaternion_xyzw": (n, 4), "joint_position_rad": (n, 3), "joint_velocity_rad_s": (n, 3),
        "joint_torque_n_m": (n, 3), "rotor_speed_rad_s": (n, 8), "rotor_thrust_n": (n, 8),
        "reaction_force_n": (n, 3), "reaction_torque_n_m": (n, 3), "external_force_n": (n, 3),
        "external_torque_n_m": (n, 3), "control_u": (n, 4),
        "allocation_status": (n,), "saturated_rotors": (n,),
    }
    for name, shape in shapes.items():
        value = getattr(r, name)
        assert value.shape == shape, name
        assert np.all(np.isfinite(value)), name
    assert r.allocation_status.dtype == np.int8
    assert r.allocation_status_names == aeromanip.ALLOCATION_STATUS_NAMES == ("solved", "saturated", "fell_back")
    np.testing.assert_allclose(np.linalg.norm(r.quaternion_xyzw, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.degrees(r.joint_position_rad[0]), [90.0, -160.0, 140.0], atol=1e-12)
    # A fresh copy each time: editing one does not change the result.
    p = r.position_m
    p[:] = 0.0
    assert np.any(r.position_m != 0.0)
    s = r.summary
    assert s["steps"] == 2000 and s["model"] == "coupled" and s["duration_s"] == 2.0
    assert set(r.to_dict()) >= set(shapes) | {"time_s", "step", "joint_names"}


def test_bare_uav_has_empty_joint_arrays() -> None:
    r = aeromanip.run("hover", duration_s=0.1)
    assert r.joint_names == [] and r.joint_position_rad.shape == (len(r), 0)


def test_step_and_progress_arguments_are_named() -> None:
    sim = aeromanip.Simulator("hover", duration_s=0.01)
    assert sim.step(2**70) == 10 and sim.done  # past u64: to the end, as any large n
    # What a user's __index__ raises comes through as it is.
    class Broken:
        def __index__(self) -> int:
            raise ValueError("mine")

    with pytest.raises(ValueError, match="^mine$"):
        aeromanip.Simulator("hover", duration_s=0.01).step(Broken())
    # NumPy's integers are integers (a count from an array), its bool is not.
    sim = aeromanip.Simulator("hover", duration_s=0.01)
    assert sim.step(np.int64(3)) == 3 and sim.step(np.uint8(2)) == 2 and sim.step_count == 5
    for bad, error, message in (
        (-1, ValueError, "n = -1: must be >= 0"),
        (np.int64(-1), ValueError, "n = -1: must be >= 0"),
        (1.5, TypeError, "n must be an int"),
        (True, TypeError, "n must be an int"),
        (np.True_, TypeError, "n must be an int"),
    ):
        with pytest.raises(error, match=message):
            aeromanip.Simulator("hover", duration_s=0.01).step(bad)
    with pytest.raises(TypeError, match=r"^progress must be callable .*got int"):
        aeromanip.run("hover", duration_s=3.0, progress=5)
    with pytest.raises(ValueError, match=r"^position_m must have shape \(3,\), got \(2,\)$"):
        sim.set_position_setpoint([1.0, 2.0])


def test_a_float32_duration_is_the_whole_number_of_steps_it_rounds_to() -> None:
    run = aeromanip.run("hover", duration_s=np.float32(0.1))
    assert run.summary["steps"] == 100 and run.summary["duration_s"] == pytest.approx(0.1, abs=1e-15)


def test_a_payload_out_of_range_is_a_scenario_error_wherever_it_is_given() -> None:
    for call in (
        lambda: aeromanip.Model.from_scenario("pick-place", payload_kg=-1.0),
        lambda: aeromanip.run("pick-place", duration_s=0.01, payload_kg=-1.0),
    ):
        with pytest.raises(aeromanip.ScenarioError, match="payload.mass_kg"):
            call()


def test_a_setting_a_run_refuses_is_refused_where_the_scenario_is_made() -> None:
    # For a sweep: the bad point raises on its own line, not when the batch runs.
    cases = [
        ({"payload_kg": -1.0}, r"payload\.mass_kg = -1"),
        ({"payload_kg": float("nan")}, r"payload\.mass_kg = NaN"),
        ({"duration_s": -1.0}, r"simulation\.duration_s = -1"),
        ({"initial_joint_positions_deg": [0.0, 0.0]}, r"initial\.joint_positions"),
    ]
    base = aeromanip.load_scenario("pick-place")
    for keywords, message in cases:
        for make in (
            lambda: aeromanip.load_scenario("pick-place", **keywords),
            lambda: aeromanip.Scenario("pick-place", **keywords),
            lambda: base.with_overrides(**keywords),
        ):
            with pytest.raises(aeromanip.ScenarioError, match=message):
                make()


def test_a_keyword_the_model_ignores_is_refused_as_on_the_command_line() -> None:
    with pytest.raises(aeromanip.ScenarioError, match="uav_model: sets the UAV equations of the decoupled models"):
        aeromanip.run("swing-1dof", duration_s=0.01, uav_model="paper")
    with pytest.raises(aeromanip.ScenarioError, match="arm_drive: servo drives the coupled model's joints"):
        aeromanip.Simulator("swing-1dof", model="decoupled", arm_drive="servo")
    assert len(aeromanip.run("swing-1dof", duration_s=0.01, model="decoupled", uav_model="paper")) > 0
    # The same fields in `overrides`, as `--set` on the command line.
    with pytest.raises(aeromanip.ScenarioError, match="uav_model: sets the UAV equations"):
        aeromanip.run("swing-1dof", duration_s=0.01, overrides={"simulation.uav_model": "paper"})
    with pytest.raises(aeromanip.ScenarioError, match="arm_drive: servo drives"):
        aeromanip.Simulator("swing-1dof", model="decoupled", overrides={"simulation.arm_drive": "servo"})
    prescribed = {"simulation.arm_drive": "prescribed"}
    assert len(aeromanip.run("swing-1dof", duration_s=0.01, model="decoupled", overrides=prescribed)) > 0


def test_a_negative_step_count_names_the_argument() -> None:
    sim = aeromanip.Simulator("hover", duration_s=0.01)
    with pytest.raises(ValueError, match="n = -1: must be >= 0"):
        sim.step(-1)
    assert sim.step(0) == 0


def test_stepping_equals_running() -> None:
    whole = aeromanip.run("pick-place", duration_s=3.0)
    sim = aeromanip.Simulator("pick-place", duration_s=3.0)
    assert sim.total_steps == 3000 and sim.step_count == 0 and not sim.done
    assert sim.step() == 1
    assert sim.step(499) == 499
    assert sim.time_s == pytest.approx(0.5)
    # Stepping is timed as running is: a finite real-time factor.
    assert sim.summary["wall_s"] > 0 and np.isfinite(sim.summary["realtime_factor"])
    state = sim.state
    assert state["q"].shape == (10,) and state["v"].shape == (9,) and state["x"].shape == (8,)
    assert state["step"] == 500
    q, v = sim.arm_state
    np.testing.assert_array_equal(q, state["q"][7:])
    np.testing.assert_array_equal(v, state["v"][6:])
    k = sim.kinematics
    np.testing.assert_array_equal(k["position_m"], state["q"][:3])
    assert sim.step(10_000) == 2500  # stops at the end
    assert sim.done and sim.step(5) == 0
    assert_same_run(sim.result(), whole)
    assert_same_run(sim.run(), whole)  # nothing left to run


def test_a_copied_simulator_is_an_independent_branch() -> None:
    sim = aeromanip.Simulator("pick-place", duration_s=3.0, allocator="qp")
    sim.step(1200)
    branch, shallow, deep = sim.copy(), copy.copy(sim), copy.deepcopy(sim)
    assert branch.step_count == 1200 and branch.time_s == sim.time_s
    np.testing.assert_array_equal(branch.state["q"], sim.state["q"])
    # A what-if on the branch: a higher altitude setpoint; the original is unaffected.
    branch.set_position_setpoint([0.0, 0.0, 10.5])
    branch.run()
    assert branch.state["q"][2] > sim.state["q"][2] + 0.1
    whole = aeromanip.run("pick-place", duration_s=3.0, allocator="qp")
    for s in (sim, shallow, deep):
        assert_same_run(s.run(), whole)


def test_a_simulator_pickles_mid_run_and_goes_on_bit_for_bit() -> None:
    import pickle

    sim = aeromanip.Simulator("pick-place", duration_s=3.0, compensation="position_hold")
    sim.step(400)
    sim.set_position_setpoint([0.1, 0.0, 10.0])
    sim.step(300)
    sim.set_control_input(sim.control_u + np.array([0.0, 0.0, 0.02, 0.0]))
    sim.step(100)
    sim.set_rotor_speed_command(sim.rotor_speed_rad_s)
    sim.step(50)
    sim.set_control_input(None)
    sim.step(150)
    again = pickle.loads(pickle.dumps(sim))
    assert again.step_count == sim.step_count == 1000
    np.testing.assert_array_equal(again.state["q"], sim.state["q"])
    np.testing.assert_array_equal(again.position_setpoint_m, [0.1, 0.0, 10.0])
    assert_same_run(again.run(), sim.run())
    # A diverged run unpickles diverged, at the same step.
    toppled = aeromanip.Simulator("hover", duration_s=2.0)
    toppled.set_control_input(toppled.control_u + np.array([0.0, 40.0, 0.0, 0.0]))
    with pytest.raises(aeromanip.DivergenceError):
        toppled.run()
    back = pickle.loads(pickle.dumps(toppled))
    assert back.diverged and back.step_count == toppled.step_count
    np.testing.assert_array_equal(back.state["v"], toppled.state["v"])
    # A diverged run takes no more inputs: they could act on nothing.
    with pytest.raises(aeromanip.DivergenceError, match="takes no more inputs") as info:
        toppled.set_position_setpoint([0.0, 0.0, 10.0])
    assert info.value.result is not None and info.value.time_s == toppled.time_s


def test_the_attitude_setpoint_is_tracked() -> None:
    sim = aeromanip.Simulator("hover", duration_s=3.0, initial_attitude_deg=[0.0, 0.0, 30.0])
    np.testing.assert_allclose(sim.attitude_setpoint_rad, [0.0, 0.0, np.radians(30.0)])
    sim.set_attitude_setpoint(0.1, -0.05, np.radians(30.0))
    sim.step(2000)
    np.testing.assert_allclose(sim.attitude_setpoint_rad, [0.1, -0.05, np.radians(30.0)])
    np.testing.assert_allclose(sim.kinematics["attitude_rad"], [0.1, -0.05, np.radians(30.0)], atol=2e-3)
    with pytest.raises(ValueError, match="pitch_rad = NaN: must be finite"):
        sim.set_attitude_setpoint(0.0, float("nan"), 0.0)


def test_a_given_control_input_replaces_the_controller() -> None:
    sim = aeromanip.Simulator("hover", duration_s=3.0)
    sim.step(500)
    trim = sim.control_u
    sim.set_control_input(trim + np.array([0.0, 0.2, 0.0, 0.0]))  # a roll torque
    sim.step(500)
    assert sim.kinematics["attitude_rad"][0] > np.radians(1.0)
    np.testing.assert_array_equal(sim.control_u, trim + np.array([0.0, 0.2, 0.0, 0.0]))
    sim.set_control_input(None)  # the controller levels it again
    sim.run()
    assert abs(sim.kinematics["attitude_rad"][0]) < np.radians(0.5)
    with pytest.raises(ValueError, match=r"u\[0\] = inf is not finite"):
        sim.set_control_input([np.inf, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"\(4,\)"):
        sim.set_control_input([1.0, 2.0])


def test_rotor_speed_commands_replace_the_controller_and_the_allocator() -> None:
    sim = aeromanip.Simulator("hover", duration_s=20.0)
    sim.step(500)
    hover = sim.rotor_speed_rad_s
    assert sim.rotor_count == hover.shape[0] == 8
    # Equal speeds with 10 % more thrust than the weight: once the 30 ms motor lag has
    # settled, the UAV climbs at g / 10 (T = k_f Ω², k_f and the 9 kg of s1000.toml).
    climb = np.full(8, np.sqrt(1.1 * 9.0 * 9.81 / (8 * 7.2e-5)))
    sim.set_rotor_speed_command(climb)
    sim.step(500)
    v0 = sim.kinematics["velocity_m_s"][2]
    sim.step(200)
    a_z = (sim.kinematics["velocity_m_s"][2] - v0) / 0.2
    assert a_z == pytest.approx(0.981, rel=1e-5)
    np.testing.assert_allclose(sim.control_u[0], 1.1 * 9.0 * 9.81, rtol=1e-12)
    sim.set_rotor_speed_command(np.full(8, 1e4))  # past the top speed: held at it
    sim.step(600)
    assert sim.allocation == ("saturated", 8)
    np.testing.assert_allclose(sim.rotor_speed_rad_s, 650.0, atol=1e-6)
    sim.set_rotor_speed_command(None)  # the controller brings it back
    sim.run()
    np.testing.assert_allclose(sim.kinematics["position_m"], sim.position_setpoint_m, atol=0.05)
    with pytest.raises(ValueError, match=r"speeds_rad_s\[2\] = NaN is not finite"):
        sim.set_rotor_speed_command([400.0, 400.0, np.nan] + [400.0] * 5)
    with pytest.raises(ValueError, match=r"\(rotor_count,\) = \(8,\)"):
        sim.set_rotor_speed_command([400.0] * 4)


def test_joint_torque_commands_drive_a_servo_arm() -> None:
    sim = aeromanip.Simulator("swing-1dof", arm_drive="servo", duration_s=4.0)
    sim.step(100)
    # The rod, nearly hanging: pushed either way, it swings that way.
    back = sim.copy()
    sim.set_joint_torque_command([2.0])
    back.set_joint_torque_command(np.full(1, -2.0))
    sim.step(200)
    back.step(200)
    assert sim.arm_state[0][0] > 0.05 > -0.05 > back.arm_state[0][0]
    # A pickled simulator replays its inputs bit for bit.
    back = pickle.loads(pickle.dumps(sim))
    np.testing.assert_array_equal(back.arm_state[0], sim.arm_state[0])
    sim.set_joint_torque_command(None)  # the servo takes the arm back to its trajectory
    summary = sim.run().summary
    assert summary["peak_servo_error_deg"] > 1.0
    servo = aeromanip.Simulator("swing-1dof", arm_drive="servo", duration_s=4.0)
    servo.run()
    assert sim.arm_state[0][0] == pytest.approx(servo.arm_state[0][0], abs=0.01)
    with pytest.raises(ValueError, match=r"torques\[0\] = NaN is not finite"):
        aeromanip.Simulator("swing-1dof", arm_drive="servo").set_joint_torque_command([np.nan])
    with pytest.raises(ValueError, match=r"\(1,\)"):
        aeromanip.Simulator("swing-1dof", arm_drive="servo").set_joint_torque_command([0.0, 0.0])
    with pytest.raises(ValueError, match="set simulation.arm_drive"):
        aeromanip.Simulator("swing-1dof").set_joint_torque_command([0.0])


def test_an_external_wrench_pushes_the_uav_and_pickles() -> None:
    # A push on the level UAV at its centre of mass: x = ½ (F/m) t² (no drag; the
    # position loop is open in hover).
    mass = aeromanip.Model.from_scenario("hover").total_mass_kg
    sim = aeromanip.Simulator("hover", duration_s=3.0)
    x0 = sim.kinematics["position_m"][0]
    sim.set_external_wrench([2.0, 0.0, 0.0])
    sim.step(2000)
    x = sim.kinematics["position_m"][0] - x0
    assert x == pytest.approx(0.5 * 2.0 / mass * 2.0**2, rel=1e-6)
    # A pickled simulator replays it bit for bit; None removes it (the velocity holds).
    back = pickle.loads(pickle.dumps(sim))
    for part in ("q", "v", "x"):
        np.testing.assert_array_equal(back.state[part], sim.state[part])
    sim.set_external_wrench(None)
    v = sim.kinematics["velocity_m_s"].copy()
    sim.step(500)
    np.testing.assert_allclose(sim.kinematics["velocity_m_s"][:2], v[:2], atol=1e-6)
    # A torque alone (world axes) tilts it.
    tilted = aeromanip.Simulator("hover", duration_s=1.0)
    tilted.set_external_wrench(None, torque_n_m=[0.0, 1.0, 0.0])
    tilted.step(300)
    assert abs(tilted.kinematics["attitude_rad"][1]) > 1e-3
    with pytest.raises(ValueError, match=r"force_n\[1\] = NaN is not finite"):
        sim.set_external_wrench([0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match=r"\(3,\)"):
        sim.set_external_wrench([1.0, 2.0])


def test_a_wind_carries_an_airframe_with_drag_as_the_analytic_solution() -> None:
    # 9 kg airframe, linear drag k = 0.6 N·s/m, wind 4 m/s along x: v = w (1 - exp(-k t / m)).
    drag = {"drag": {"linear_n_s_m": [0.6, 0.6, 0.6]}}
    result = aeromanip.run("hover", duration_s=3.0, overrides={"vehicle_overrides": drag, "wind": {"velocity_m_s": [4.0, 0.0, 0.0]}})
    expected = 4.0 * (1.0 - np.exp(-0.6 * 3.0 / 9.0))
    assert result.velocity_m_s[-1, 0] == pytest.approx(expected, rel=1e-9)
    # The log's drag is -k u at every sample (level flight: body and world axes agree).
    airspeed = result.velocity_m_s - [4.0, 0.0, 0.0]
    np.testing.assert_allclose(result.drag_force_n, -0.6 * airspeed, rtol=0, atol=1e-12)
    assert np.all(result.external_force_n == 0.0)  # the drag is not an external push
    still = aeromanip.run("hover", duration_s=1.0, overrides={"wind": {"velocity_m_s": [4.0, 0.0, 0.0]}})
    assert np.all(np.abs(still.velocity_m_s) < 1e-12)  # as in still air: rounding only
    assert any(w.startswith("wind.velocity_m_s set, but vehicle") for w in still.summary["warnings"])


def test_a_scenarios_disturbances_push_log_and_pickle() -> None:
    # A gust from 0.5 s to 1 s given as overrides (a list of tables): the run equals one
    # that sets the wrench at those steps, and the log shows it from its samples on.
    gust = {"force_n": [3.0, 0.0, 0.0], "from_s": 0.5, "until_s": 1.0}
    run = aeromanip.run("hover", duration_s=2.0, overrides={"disturbance": [gust]})
    sim = aeromanip.Simulator("hover", duration_s=2.0)
    sim.step(500)
    sim.set_external_wrench([3.0, 0.0, 0.0])
    sim.step(500)
    sim.set_external_wrench(None)
    sim.step(1000)
    np.testing.assert_array_equal(run.position_m[-1], sim.kinematics["position_m"])
    t = run.time_s
    expected = np.where(((t > 0.4999) & (t < 0.9999))[:, None], [3.0, 0.0, 0.0], 0.0)
    np.testing.assert_array_equal(run.external_force_n, expected)
    np.testing.assert_array_equal(run.external_torque_n_m, np.zeros((len(t), 3)))
    assert [e["field"] for e in run.summary["events"]] == ["disturbance[0].from_s", "disturbance[0].until_s"]
    back = pickle.loads(pickle.dumps(run))
    np.testing.assert_array_equal(back.external_force_n, run.external_force_n)
    with pytest.raises(aeromanip.ScenarioError, match=r"disturbance\[0\]\.until_s = 0\.5 s: not after its start"):
        aeromanip.run("hover", overrides={"disturbance": [dict(gust, until_s=0.5)]})


def test_the_simulator_reads_its_rotors_now() -> None:
    # At a log sample, what the log records; in between, the state's motor speeds.
    sim = aeromanip.Simulator("rotor-failure", duration_s=3.0)
    sim.step(2500)
    log = sim.result()
    np.testing.assert_array_equal(sim.rotor_speed_rad_s, log.rotor_speed_rad_s[-1])
    np.testing.assert_array_equal(sim.rotor_thrust_n, log.rotor_thrust_n[-1])
    assert sim.rotor_speed_rad_s[0] < 1.0 < sim.rotor_speed_rad_s[1]  # rotor 0 failed at 2 s
    sim.step(3)
    np.testing.assert_array_equal(sim.rotor_speed_rad_s, sim.state["x"])  # motor lag: x is the speed
    assert sim.allocation == ("solved", 0)
    assert sim.rotor_thrust_n.sum() == pytest.approx(9.0 * 9.81, rel=0.02)  # the 9 kg S1000 in hover


def test_the_summary_lists_the_events_and_whether_the_run_reached_them() -> None:
    sim = aeromanip.Simulator("rotor-failure", duration_s=3.0, overrides={"rotor_failure.at_s": 1.0})
    expected = {"field": "rotor_failure.at_s", "what": "rotor 0 fails", "time_s": 1.0}
    assert sim.summary["events"] == [{**expected, "happened": False}]
    sim.step(1001)
    assert sim.summary["events"] == [{**expected, "happened": True}]
    late = aeromanip.run("rotor-failure", duration_s=0.5, overrides={"rotor_failure.at_s": 100.0})
    assert [e["happened"] for e in late.summary["events"]] == [False]


def test_the_plan_says_before_the_run_what_it_does() -> None:
    sim = aeromanip.Simulator("rotor-failure", duration_s=3.0, log_rate_hz=40.0, overrides={"rotor_failure.at_s": 5.0})
    plan = sim.plan
    assert (plan["model"], plan["allocator"], plan["steps"], plan["log_samples"]) == ("coupled", "qp", 3000, 121)
    assert plan["events"] == [{"field": "rotor_failure.at_s", "what": "rotor 0 fails", "time_s": 5.0, "happened": False}]
    assert plan["warnings"] == ["rotor_failure.at_s = 5 s is not before the run's end (3 s, simulation.duration_s): no rotor fails"]
    result = sim.run()
    assert len(result.time_s) == plan["log_samples"]
    assert result.summary["warnings"] == plan["warnings"]


def test_decoupled_arm_state_is_the_prescribed_motion_now() -> None:
    # A sparse log: the arm state is the time's, not the last sample's (t = 2.0 s).
    sims = {m: aeromanip.Simulator("pick-place", duration_s=3.0, model=m, log_rate_hz=1.0) for m in ("coupled", "decoupled")}
    for sim in sims.values():
        sim.step(2500)
    q, v = sims["decoupled"].arm_state
    assert q.shape == (3,) and v.shape == (3,)
    assert sims["decoupled"].state["q"].shape == (7,)
    # The coupled model's prescribed arm is snapped onto the same motion at each step.
    q_coupled, v_coupled = sims["coupled"].arm_state
    np.testing.assert_allclose(q, q_coupled, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, v_coupled, rtol=0, atol=1e-12)
    assert not np.allclose(q, sims["decoupled"].result().joint_position_rad[-1])


def test_position_setpoint_moves_the_uav() -> None:
    sim = aeromanip.Simulator("hover", duration_s=25.0, compensation="position_hold")
    start = sim.position_setpoint_m
    target = start + [0.0, 0.5, 0.0]
    sim.set_position_setpoint(target)
    r = sim.run()
    assert r.position_m[-1, 1] == pytest.approx(0.5, abs=0.01)
    assert r.position_m[0, 1] == 0.0


# ---- the GIL and interruption ---------------------------------------------------------------


def assert_runs_alongside(work) -> None:
    """`work()`, on a thread, leaves the GIL to this one: the longest stretch this thread
    did not run is a small part of the whole (one call holding the GIL throughout would
    be a single stretch as long as the call)."""
    worker = threading.Thread(target=work)
    ticks = [time.perf_counter()]
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
    worker.join()
    total, longest = ticks[-1] - ticks[0], float(np.diff(ticks).max())
    assert total > 0.2, f"the call took {total:.3f} s: too short to tell"
    assert longest < 0.5 * total, f"this thread stood still {longest:.3f} s of {total:.3f} s"


def test_runs_release_the_gil() -> None:
    assert_runs_alongside(lambda: aeromanip.run("pick-place", duration_s=1000.0))


def test_progress_reports_the_end_of_short_runs() -> None:
    calls = []
    aeromanip.run("hover", duration_s=1.0, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(1000, 1000)]


def test_progress_callback_and_resume_after_interruption() -> None:
    calls = []

    def progress(done: int, total: int) -> None:
        calls.append((done, total))
        if len(calls) == 3:
            raise KeyboardInterrupt

    sim = aeromanip.Simulator("pick-place", duration_s=10.0)
    with pytest.raises(KeyboardInterrupt):
        sim.run(progress=progress)
    assert calls[0][1] == 10_000 and 0 < sim.step_count < sim.total_steps
    stopped_at = sim.step_count
    resumed = sim.run()  # the simulator stays usable and continues where it stopped
    assert sim.step_count == 10_000 > stopped_at
    assert_same_run(resumed, aeromanip.run("pick-place", duration_s=10.0))


class _Interrupted(Exception):
    pass


@pytest.fixture()
def sigint_raises():
    """SIGINT raises _Interrupted (not KeyboardInterrupt, which would stop pytest if the
    signal landed outside the test's `raises`)."""

    def handler(signum, frame):
        raise _Interrupted

    previous = signal.signal(signal.SIGINT, handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _interrupt_soon(delay_s: float = 0.2) -> threading.Timer:
    timer = threading.Timer(delay_s, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def test_ctrl_c_stops_a_long_run(sigint_raises) -> None:
    start = time.perf_counter()
    timer = _interrupt_soon()
    with pytest.raises(_Interrupted):
        aeromanip.run("pick-place", duration_s=3000.0)  # ~40 s if not stopped
    timer.join()
    assert time.perf_counter() - start < 5.0


def test_ctrl_c_stops_writing_a_log_and_leaves_the_old_file(tmp_path, sigint_raises) -> None:
    """write_mcap used to ignore Ctrl-C until the whole log was written (about 1.3 s here)."""
    result = aeromanip.run("hover", duration_s=100.0, log_rate_hz=1000.0)
    path = tmp_path / "x.mcap"
    path.write_text("old")
    start = time.perf_counter()
    timer = _interrupt_soon()
    with pytest.raises(_Interrupted):
        result.write_mcap(path)
    timer.join()
    assert time.perf_counter() - start < 1.0
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["x.mcap"]  # no temporary file
    assert result.write_mcap(path) == path.stat().st_size  # and it still writes


def test_ctrl_c_stops_a_batch(sigint_raises) -> None:
    start = time.perf_counter()
    timer = _interrupt_soon()
    with pytest.raises(_Interrupted):
        aeromanip.run_batch([aeromanip.load_scenario("pick-place", duration_s=3000.0)] * 4, threads=2)
    timer.join()
    assert time.perf_counter() - start < 5.0
