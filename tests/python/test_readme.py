"""The README's Python examples run as written: each block in a fresh namespace, from a
scratch folder (so that any file it writes lands there)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"
BLOCKS = re.findall(r"^```python\n(.*?)^```", README.read_text(encoding="utf-8"), re.S | re.M)


def test_the_readme_has_its_python_examples() -> None:
    # The simulator's and the dynamics' examples at least: blocks marked otherwise
    # (```py) would leave the test below with nothing to run.
    assert len(BLOCKS) >= 2


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_a_readme_python_example_runs_as_written(
    index: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    if "gym_env" in BLOCKS[index] and importlib.util.find_spec("gymnasium") is None:
        pytest.skip("gymnasium not installed (the README block uses the gym env)")
    monkeypatch.chdir(tmp_path)
    code = compile(BLOCKS[index], f"README.md, Python block {index + 1}", "exec")
    exec(code, {"__name__": "__readme__"})
