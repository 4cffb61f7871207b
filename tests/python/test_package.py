"""The package itself: the stub matches the native module; the example script runs."""

from __future__ import annotations

import importlib.util
import inspect
import os
import subprocess
import sys
from pathlib import Path

import pytest

import aeromanip
import aeromanip._aeromanip as native


def test_stub_matches_the_runtime_with_stubtest() -> None:
    if importlib.util.find_spec("mypy") is None:
        pytest.skip("mypy not installed (the next test checks names by hand)")
    proc = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "aeromanip._aeromanip"],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def _stub_names(stub: Path) -> set[str]:
    import ast

    tree = ast.parse(stub.read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return {n for n in names if not n.startswith("_") or n == "__version__"}


def test_stub_names_match_the_runtime_by_hand() -> None:
    stub = Path(native.__file__).with_name("_aeromanip.pyi")
    assert stub.is_file() and stub.with_name("py.typed").is_file()
    runtime = {n for n in dir(native) if not n.startswith("_") or n == "__version__"}
    assert _stub_names(stub) == runtime
    assert set(native.__all__) == runtime
    for name in native.__all__:
        assert hasattr(aeromanip, name), name
    for cls in (native.Model, native.Scenario, native.Simulator, native.RunResult, native.Comparison):
        assert inspect.isclass(cls) and cls.__module__ == "aeromanip._aeromanip"


def test_version_matches_the_package_metadata() -> None:
    from importlib.metadata import version

    assert aeromanip.__version__ == version("aeromanip")


def test_example_writes_the_paper_figures(repo, tmp_path) -> None:
    pytest.importorskip("matplotlib")
    out = tmp_path / "figures"
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, str(repo / "examples" / "paper_figures.py"), str(out)],
        capture_output=True, text=True, timeout=300, env=env,
    )
    assert proc.returncode == 0, proc.stderr
    for name in ("fig4_swing_1dof.png", "fig5_pick_place.png"):
        png = out / name
        assert png.is_file() and png.stat().st_size > 20_000
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "final lateral displacement" in proc.stdout


def test_plot_accepts_a_mapping(tmp_path) -> None:
    pytest.importorskip("matplotlib")
    from aeromanip.plotting import plot_paper_figure

    runs = {m: aeromanip.run("swing-1dof", duration_s=2.0, model=m) for m in ("coupled", "decoupled")}
    fig = plot_paper_figure(runs, tmp_path / "fig.svg", title="test")
    assert len(fig.axes) == 3
    assert [line.get_linestyle() for line in fig.axes[0].get_lines()[:2]] == ["-", "--"]
    assert (tmp_path / "fig.svg").read_text().startswith("<?xml")
    with pytest.raises(ValueError, match="no runs"):
        plot_paper_figure({})
    # The path given where the runs go, or something else in the list: said so.
    with pytest.raises(TypeError, match="the first argument is the runs.*got the path 'fig.png'"):
        plot_paper_figure("fig.png")
    with pytest.raises(TypeError, match="must be RunResult objects, got Scenario"):
        plot_paper_figure({"coupled": aeromanip.load_scenario("hover")})
    with pytest.raises(TypeError, match="must be RunResult objects, got int"):
        plot_paper_figure([1, 2])
    assert len(fig.axes) == 3  # the swing moves in y and roll only
    # A run that drifts forward and pitches gets those panels too.
    tilted = aeromanip.run("hover", duration_s=2.0, initial_attitude_deg=[0.0, 5.0, 0.0])
    labels = [ax.get_ylabel() for ax in plot_paper_figure([tilted]).axes]
    assert "longitudinal displacement x (m)" in labels and "pitch (deg)" in labels
    # Its y and roll panels hold round-off only: drawn flat on the round-off span (1e-3),
    # not 1e-16 drawn full height, as the CLI's plot does.
    y_axis = plot_paper_figure([tilted]).axes[0]
    low, high = y_axis.get_ylim()
    assert high - low >= 1e-3 and low < 0.0 < high, (low, high)
    # Two runs of one model are told apart: numbered, in two colours.
    twice = plot_paper_figure([runs["coupled"], runs["coupled"]])
    lines = twice.axes[0].get_lines()
    assert [l.get_label() for l in lines[:2]] == ["coupled (reference): [1]", "coupled (reference): [2]"]
    assert lines[0].get_color() != lines[1].get_color()
    # A sweep is labelled by what it sweeps (it read "[2]", "[3]" in the other models'
    # colours), and each run's settings are there to read.
    sweep = aeromanip.run_batch([aeromanip.load_scenario("pick-place", duration_s=1.0, payload_kg=m) for m in (0.0, 0.3, 0.6)])
    assert [r.settings["payload"]["mass_kg"] for r in sweep] == [0.0, 0.3, 0.6]
    lines = plot_paper_figure(sweep).axes[0].get_lines()
    labels = [l.get_label() for l in lines[:3]]
    assert labels == [f"coupled (reference): payload.mass_kg = {m}" for m in (0.0, 0.3, 0.6)], labels
    assert len({l.get_color() for l in lines[:3]}) == 3
    # A sweep over a list of tables is labelled by the entries that differ, wrapped (the
    # whole list, cut off, squeezed the axes), and titled by what it plots.
    segments = lambda T: [{"to_deg": [16.4, -36.58, 20.18], "duration_s": T}, {"dwell_s": 0.5}]
    moves = aeromanip.run_batch(
        [aeromanip.load_scenario("pick-place", duration_s=1.0, overrides={"trajectory.segments": segments(T)}) for T in (2.0, 4.0)]
    )
    fig = plot_paper_figure(moves)
    labels = [l.get_label() for l in fig.axes[0].get_lines()[:2]]
    assert [l.replace("\n  ", " ") for l in labels] == [
        f"coupled (reference): trajectory.segments[0].duration_s = {T}" for T in (2.0, 4.0)
    ], labels
    assert all(len(line) <= 48 for label in labels for line in label.split("\n")), labels
    assert fig.get_suptitle() == "pick-place: coupled model, 2 runs"
    assert plot_paper_figure(runs).get_suptitle() == "swing-1dof: coupled vs decoupled models"


def test_import_needs_neither_matplotlib_nor_gymnasium() -> None:
    code = (
        "import sys, aeromanip; from aeromanip import *; "
        "assert 'matplotlib' not in sys.modules and 'gymnasium' not in sys.modules, sys.modules.keys(); "
        "assert callable(aeromanip.plotting.plot_paper_figure)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
