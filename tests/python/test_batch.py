"""Batches: identical to serial runs, in input order, on threads with the GIL released."""

from __future__ import annotations

import numpy as np
import pytest

import aeromanip
from test_simulation import assert_runs_alongside, assert_same_run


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


def test_batch_errors(tmp_path) -> None:
    good = aeromanip.load_scenario("hover", duration_s=0.1)
    diverging = aeromanip.load_scenario("pick-place", max_tilt_deg=0.01)
    # The failed run is named by its index and scenario.
    with pytest.raises(aeromanip.DivergenceError, match=r"diverged at t = .*: scenarios\[1\] \(pick-place\): UAV tilted"):
        aeromanip.run_batch([good, diverging])
    results = aeromanip.run_batch([good, diverging], return_exceptions=True)
    assert isinstance(results[0], aeromanip.RunResult)
    assert isinstance(results[1], aeromanip.DivergenceError)
    assert results[1].reason.startswith("scenarios[1] (pick-place): ")
    # The run so far says where it diverged, as the CLI's JSON and the log's summary do.
    with pytest.raises(aeromanip.DivergenceError) as caught:
        aeromanip.run(diverging)
    so_far = caught.value.result.summary
    assert so_far["diverged"]["time_s"] == so_far["duration_s"] and "UAV tilted" in so_far["diverged"]["reason"]
    assert "diverged" not in results[0].summary
    with pytest.raises(aeromanip.ScenarioError, match=r"^scenarios\[1\]: no shipped scenario named 'nope'"):
        aeromanip.run_batch(["hover", "nope"])
    # A setting refused when its run starts is named by its index too (a scenario file's:
    # a Scenario object with it cannot be made, below).
    heavy = tmp_path / "heavy.toml"
    text = aeromanip.load_scenario("pick-place").to_toml()
    assert text.count("mass_kg = 0.0") == 1
    heavy.write_text(text.replace("mass_kg = 0.0", "mass_kg = 20.0"))
    refused = r"^scenarios\[2\]: scenario '.*heavy\.toml': .* below the weight .*payload.mass_kg = 20\)$"
    with pytest.raises(aeromanip.ScenarioError, match=refused):
        aeromanip.run_batch([good, good, heavy])
    results = aeromanip.run_batch([heavy, good], return_exceptions=True)
    assert isinstance(results[0], aeromanip.ScenarioError) and str(results[0]).startswith("scenarios[0]: ")
    # ... and before any run: a sweep with one bad point used to run the others first.
    finished = []
    negative = tmp_path / "negative.toml"
    negative.write_text(heavy.read_text().replace("mass_kg = 20.0", "mass_kg = -1.0"))
    with pytest.raises(aeromanip.ScenarioError, match=r"^scenarios\[3\]: .*payload.mass_kg = -1"):
        aeromanip.run_batch([good] * 3 + [negative], threads=1, progress=lambda done, total: finished.append(done))
    assert finished == []
    assert isinstance(results[1], aeromanip.RunResult)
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


def test_batches_release_the_gil() -> None:
    # That `threads` workers run at once is a Rust test (batch_threads_run_at_the_same_time)
    # and the speed-up a benchmark (batch/pick_place_x64): here, that Python runs meanwhile.
    work = [aeromanip.load_scenario("pick-place", duration_s=500.0)] * 4
    assert_runs_alongside(lambda: aeromanip.run_batch(work, threads=2))


def test_batch_progress_counts_finished_runs() -> None:
    calls: list[tuple[int, int]] = []
    work = [aeromanip.load_scenario("hover", duration_s=0.5)] * 5
    results = aeromanip.run_batch(work, threads=2, progress=lambda done, total: calls.append((done, total)))
    assert len(results) == 5 and calls[-1] == (5, 5)
    done = [d for d, _ in calls]
    assert done == sorted(set(done)) and all(total == 5 for _, total in calls)
    # Not callable: refused before any run.
    with pytest.raises(TypeError, match=r"progress\(done_runs, total_runs\), got int"):
        aeromanip.run_batch(work, progress=3)


def test_an_exception_from_batch_progress_stops_the_batch() -> None:
    class Stop(Exception):
        pass

    def stop(done: int, total: int) -> None:
        raise Stop(f"{done} of {total}")

    # 40 runs of 20 s take far longer than the 50 ms between two checks: the first call
    # sees some runs finished, not all, and the rest are cancelled.
    work = [aeromanip.load_scenario("pick-place", duration_s=20.0)] * 40
    with pytest.raises(Stop, match=r"^([1-9]|[1-3][0-9]) of 40$"):
        aeromanip.run_batch(work, threads=2, progress=stop)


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
    xy = lambda r: r.position_m[:, :2]  # noqa: E731
    horizontal = np.linalg.norm(xy(c["decoupled"]) - xy(c["coupled"]), axis=1)
    assert e["max_horizontal_error_m"] == pytest.approx(horizontal.max(), rel=1e-12)
    assert e["final_horizontal_error_m"] == pytest.approx(horizontal[-1], rel=1e-12)
    # The swing rolls the UAV only: its attitude error is its roll error (to rounding).
    assert e["max_attitude_error_deg"] == pytest.approx(e["max_roll_error_deg"], rel=1e-6)
    # The paper: the decoupled model within about 10 % of the coupled one.
    assert 0.0 < abs(e["final_lateral_relative_error"]) < 0.15
    # A hover does not drift: no ratio of round-off.
    hover = aeromanip.compare("hover", duration_s=1.0)
    assert hover.errors["decoupled"]["final_lateral_relative_error"] is None
