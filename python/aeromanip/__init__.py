"""aeromanip: simulator of aerial manipulators (a multirotor UAV carrying a robot arm).

The physics is Rust (``aeromanip-core``); this package is its Python front:

- :class:`Model`: a multibody model from a URDF, with ``rnea``, ``crba``, ``aba``,
  ``forward_kinematics`` and ``center_of_mass`` on NumPy float64 arrays;
- :class:`Scenario`, :func:`load_scenario`: the shipped scenarios (``pick-place``,
  ``swing-1dof``, ``hover``, ``rotor-failure``) or a TOML file, with keyword overrides whose
  names carry their units (``duration_s=2.0``, ``payload_kg=0.2``, ``model="decoupled"``);
- :class:`Simulator`, :func:`run`, :func:`compare`, :func:`run_batch`: runs returning
  :class:`RunResult` objects (every logged signal as a NumPy array, and a summary dict);
- :mod:`aeromanip.gym_env` (needs ``gymnasium``) and :mod:`aeromanip.plotting` (needs
  ``matplotlib``), imported on first use.

Long calls release the GIL and still answer Ctrl-C (``KeyboardInterrupt``). Errors in
what is simulated (a URDF, a scenario or one of its settings, a run, a log) are
:class:`AeromanipError` subclasses whose messages are those of the CLI; a bad argument
(a wrong type, shape or dtype, a non-finite state, a quaternion that is not unit) is a
``TypeError`` or ``ValueError``, as in NumPy.
"""

from __future__ import annotations

from typing import Any

from ._aeromanip import (
    ALLOCATION_STATUS_NAMES,
    OVERRIDE_KEYWORDS,
    AeromanipError,
    Comparison,
    DivergenceError,
    LogError,
    Model,
    ModelError,
    RunResult,
    Scenario,
    ScenarioError,
    SimulationError,
    Simulator,
    __version__,
    compare,
    default_thread_count,
    load_scenario,
    run,
    run_batch,
    scenario_names,
)

__all__ = [
    "ALLOCATION_STATUS_NAMES",
    "OVERRIDE_KEYWORDS",
    "AeromanipError",
    "Comparison",
    "DivergenceError",
    "LogError",
    "Model",
    "ModelError",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "Simulator",
    "__version__",
    "compare",
    "default_thread_count",
    "load_scenario",
    "run",
    "run_batch",
    "scenario_names",
]


# PEP 562: the optional submodules load on first use (`aeromanip.plotting.…`), so that
# `import aeromanip` needs neither matplotlib nor gymnasium. They are not in __all__, so
# `from aeromanip import *` does not import them either.
def __getattr__(name: str) -> Any:
    if name in ("gym_env", "plotting"):
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
