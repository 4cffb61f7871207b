"""Batches: identical to serial runs, in input order, and really parallel."""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

import aeromanip
from test_simulation import assert_same_run


def scenarios(count: int) -> list[aeromanip.Scenario]:
    base = aeromanip.load_scenario("pick-place", duration_s=2.0, payload_attach_s=1.0)
    return [base.with_overrides(payload_kg=0.005 * i) for i in range(count)]


def test_compare_with_the_paper_uav_model_runs_corrected_on_nonlinear_equations() -> None:
    # As the CLI's `compare`: the corrected model's composite body needs the nonlinear
    # equations, so it uses them whatever the scenario asks for.
    c = aeromanip.compare("swing-1dof", duration_s=3.0, uav_model="paper")
    models = {k: r.summary["uav_model"] for k, r in c.runs.items()}
    assert models == {"coupled": "multibody", "decoupled": "paper", "corrected": "nonlinear"}
    assert_same_run(c["corrected"], aeromanip.run("swing-1dof", duration_s=3.0, model="corrected"))


def test_batch_of_64_equals_64_serial_runs() -> None:
    batch_scenarios = scenarios(64)
    batch = aeromanip.run_batch(batch_scenarios, threads=2)
    assert len(batch) == 64
    finals = []
    for scenario, result in zip(batch_scenarios, batch):
        assert_same_run(result, aeromanip.run(scenario))
        finals.append(result.summary["final_lateral_m"])
    # Different payloads give different runs, so the order check means something.
    assert len(set(finals)) == 64


def test_batch_accepts_names_and_paths_and_keeps_order(repo) -> None:
    items = ["hover", repo / "assets" / "scenarios" / "swing-1dof.toml", aeromanip.load_scenario("hover", duration_s=0.5)]
    results = aeromanip.run_batch(items)
    assert [r.scenario for r in results] == ["hover", "swing-1dof", "hover"]
    assert results[2].summary["duration_s"] == 0.5
    assert aeromanip.run_batch([]) == []


def test_batch_errors() -> None:
    good = aeromanip.load_scenario("hover", duration_s=0.1)
    diverging = aeromanip.load_scenario("pick-place", max_tilt_deg=0.01)
    # The failed run is named by its index and scenario.
    with pytest.raises(aeromanip.DivergenceError, match=r"diverged at t = .*: scenarios\[1\] \(pick-place\): UAV tilted"):
        aeromanip.run_batch([good, diverging])
    results = aeromanip.run_batch([good, diverging], return_exceptions=True)
    assert isinstance(results[0], aeromanip.RunResult)
    assert isinstance(results[1], aeromanip.DivergenceError)
    assert results[1].reason.startswith("scenarios[1] (pick-place): ")
    with pytest.raises(aeromanip.ScenarioError, match=r"^scenarios\[1\]: no shipped scenario named 'nope'"):
        aeromanip.run_batch(["hover", "nope"])
    for threads in (0, -1):
        with pytest.raises(ValueError, match=f"threads = {threads}: must be >= 1"):
            aeromanip.run_batch([good], threads=threads)
    # One name is not a list of names (it used to be read letter by letter).
    with pytest.raises(TypeError, match="not one str"):
        aeromanip.run_batch("hover")


def test_compare_refuses_a_model() -> None:
    with pytest.raises(TypeError, match="'model' cannot be set"):
        aeromanip.compare("swing-1dof", model="coupled")
    with pytest.raises(TypeError, match="'model' cannot be set"):
        aeromanip.compare("swing-1dof", overrides={"simulation.model": "decoupled"})


def test_threads_run_in_parallel() -> None:
    cores = aeromanip.default_thread_count()
    if cores < 2:
        pytest.skip("one core")
    work = [aeromanip.load_scenario("pick-place", duration_s=20.0)] * 4

    def timed(threads: int) -> float:
        start = time.perf_counter()
        aeromanip.run_batch(work, threads=threads)
        return time.perf_counter() - start

    # Best of a few tries, so that a moment of other work on the machine does not count.
    serial, parallel = min(timed(1) for _ in range(2)), min(timed(2) for _ in range(2))
    for _ in range(2):
        if serial / parallel > 1.3:
            break
        serial, parallel = min(serial, timed(1)), min(parallel, timed(2))
    message = f"threads=1: {serial:.3f} s, threads=2: {parallel:.3f} s (speed-up {serial / parallel:.2f})"
    if serial / parallel <= 1.3 and os.getloadavg()[0] > cores - 1:
        pytest.skip(f"machine busy (load {os.getloadavg()[0]:.1f} on {cores} cores): {message}")
    assert serial / parallel > 1.3, message


def test_compare_runs_three_models() -> None:
    c = aeromanip.compare("swing-1dof", duration_s=12.0)
    assert c.scenario == "swing-1dof"
    assert set(c.runs) == {"coupled", "decoupled", "corrected"}
    for model, result in c.runs.items():
        assert result.model == model
        assert_same_run(result, aeromanip.run("swing-1dof", duration_s=12.0, model=model))
    assert set(c.errors) == {"decoupled", "corrected"}
    e = c.errors["decoupled"]
    coupled, decoupled = c["coupled"].summary, c["decoupled"].summary
    assert e["final_lateral_error_m"] == decoupled["final_lateral_m"] - coupled["final_lateral_m"]
    y = lambda r: r.position_m[:, 1]  # noqa: E731
    assert e["max_lateral_error_m"] == np.abs(y(c["coupled"]) - y(c["decoupled"])).max()
    # The paper: the decoupled model within about 10 % of the coupled one.
    assert 0.0 < abs(e["final_lateral_relative_error"]) < 0.15
    # A hover does not drift: no ratio of round-off.
    hover = aeromanip.compare("hover", duration_s=1.0)
    assert hover.errors["decoupled"]["final_lateral_relative_error"] is None
