"""Python runs against the `aeromanip` CLI: the same summary numbers bit for bit, the same
MCAP bytes, the same error messages.

Runs the CLI through $AEROMANIP_CLI if set, else the release binary built (or found up to
date) by `cargo build --release -p aeromanip-cli` (skipped without cargo). Expects `aeromanip pick-place --json --out FILE` to print the
RunSummary as JSON and write the MCAP log, and errors as `error: MESSAGE` on stderr.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import aeromanip
from conftest import run_cli

WALL_CLOCK = ("wall_s", "realtime_factor")


def deterministic(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in WALL_CLOCK}


@pytest.mark.parametrize(
    "cli_args, name, keywords",
    [
        (["pick-place"], "pick-place", {}),
        (
            ["run", "swing-1dof", "--model", "decoupled", "--duration", "12", "--allocator", "qp"],
            "swing-1dof",
            {"model": "decoupled", "duration_s": 12, "allocator": "qp"},
        ),
    ],
)
def test_summary_and_mcap_equal_the_cli(tmp_path, cli_args, name, keywords) -> None:
    cli_log = tmp_path / "cli.mcap"
    proc = run_cli(cli_args + ["--json", "--out", str(cli_log)], cwd=tmp_path)
    cli_summary = json.loads(proc.stdout)

    result = aeromanip.run(name, **keywords)
    assert deterministic(result.summary) == deterministic(cli_summary)  # floats compared exactly
    assert set(result.summary) == set(cli_summary)

    py_log = tmp_path / "python.mcap"
    size = result.write_mcap(py_log)
    assert size == py_log.stat().st_size
    assert py_log.read_bytes() == cli_log.read_bytes()


def test_error_messages_equal_the_cli(tmp_path) -> None:
    proc = run_cli(["run", "no-such-scenario", "--no-log"], cwd=tmp_path, check=False)
    assert proc.returncode == 2
    with pytest.raises(aeromanip.ScenarioError) as error:
        aeromanip.run("no-such-scenario")
    assert proc.stderr.strip() == f"error: {error.value}"

    proc = run_cli(["hover", "--step", "0.0007", "--no-log"], cwd=tmp_path, check=False)
    assert proc.returncode == 2
    with pytest.raises(aeromanip.ScenarioError) as error:
        aeromanip.run("hover", step_s=0.0007)
    assert proc.stderr.strip() == f"error: {error.value}"


def test_mcap_reads_back(tmp_path) -> None:
    reader = pytest.importorskip("mcap.reader")
    result = aeromanip.run("pick-place", duration_s=1.0)
    path = tmp_path / "run.mcap"
    result.write_mcap(path)
    with open(path, "rb") as f:
        r = reader.make_reader(f)
        summary = r.get_summary()
        topics = {c.topic for c in summary.channels.values()}
        assert {"/tf", "/scene", "/uav/state", "/rotors"} <= topics
        counts = summary.statistics.channel_message_counts
        by_topic = {summary.channels[cid].topic: n for cid, n in counts.items()}
        assert by_topic["/uav/state"] == len(result)
        metadata = {m.name: m.metadata for m in r.iter_metadata()}
        assert metadata["aeromanip.run"]["scenario"] == "pick-place"
        assert "wall_s" not in metadata["aeromanip.summary"]
        # The arrays' times are the log's, to the bit, and the decimals a user writes.
        times = [m.log_time for _, c, m in r.iter_messages() if c.topic == "/uav/state"]
        assert np.array_equal(np.array(times) / 1e9, result.time_s)
        assert result.time_s[35] == 0.35
