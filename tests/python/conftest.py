"""Shared fixtures of the Python test suite (run with `pytest tests/python`)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import aeromanip

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def arm_model() -> aeromanip.Model:
    """The S1000 with the 3-DOF arm (floating base, nq = 10, nv = 9)."""
    return aeromanip.Model.from_scenario("pick-place")


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(20240611)


def random_state(model: aeromanip.Model, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A random configuration (unit base quaternion) and velocity."""
    q = rng.uniform(-1.0, 1.0, model.nq)
    if model.floating_base:
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
    return q, rng.uniform(-1.0, 1.0, model.nv)


_CLI: list[str] | None = None


def cli_command() -> list[str] | None:
    """How to run the `aeromanip` CLI: $AEROMANIP_CLI if set; else the release binary,
    brought up to date once per session with `cargo build --release -p aeromanip-cli`
    (a no-op when it is); None without cargo."""
    global _CLI
    explicit = os.environ.get("AEROMANIP_CLI")
    if explicit:
        return [explicit]
    if _CLI is None:
        if not shutil.which("cargo") or not (REPO / "crates" / "aeromanip-cli").is_dir():
            return None
        manifest = REPO / "Cargo.toml"
        subprocess.run(
            ["cargo", "build", "--release", "-q", "-p", "aeromanip-cli", "--manifest-path", str(manifest)],
            check=True, timeout=1200,
        )
        target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
        if not target.is_absolute():
            target = REPO / target
        _CLI = [str(target / "release" / "aeromanip")]
    return _CLI


def run_cli(args: list[str], cwd: Path, check: bool = True) -> subprocess.CompletedProcess[str]:
    command = cli_command()
    if command is None:
        pytest.skip("no aeromanip CLI: set AEROMANIP_CLI or install cargo")
    proc = subprocess.run(command + args, cwd=cwd, capture_output=True, text=True, timeout=300)
    if check and proc.returncode != 0:
        raise AssertionError(f"CLI {args} failed ({proc.returncode}):\n{proc.stderr}")
    return proc
