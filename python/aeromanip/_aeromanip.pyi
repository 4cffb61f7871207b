"""Type stubs of the native module ``aeromanip._aeromanip`` (checked by ``mypy.stubtest``)."""

import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, Literal, SupportsIndex, Union, final, overload

import numpy as np
import numpy.typing as npt

__all__ = [
    "__version__",
    "AeromanipError",
    "ModelError",
    "ScenarioError",
    "SimulationError",
    "DivergenceError",
    "LogError",
    "Model",
    "Scenario",
    "Simulator",
    "RunResult",
    "Comparison",
    "load_scenario",
    "scenario_names",
    "run",
    "compare",
    "run_batch",
    "default_thread_count",
    "ALLOCATION_STATUS_NAMES",
    "OVERRIDE_KEYWORDS",
]

__version__: str

ALLOCATION_STATUS_NAMES: tuple[str, str, str]
"""Names of the allocation status codes: ``ALLOCATION_STATUS_NAMES[code]``."""

OVERRIDE_KEYWORDS: dict[str, str]
"""Override keyword -> dotted scenario key (``payload_kg`` -> ``payload.mass_kg``)."""

_FloatArray = npt.NDArray[np.float64]
_ArrayLike = npt.ArrayLike
_ScenarioLike = Union["Scenario", str, bytes, "os.PathLike[str]", "os.PathLike[bytes]"]
_OverrideValue = Union[bool, int, float, str, "os.PathLike[str]", Sequence[Any], Mapping[str, Any]]
_ProgressCallback = Callable[[int, int], object]

class AeromanipError(Exception):
    """Base class of every error aeromanip raises."""

class ModelError(AeromanipError):
    """A URDF or model is invalid (a bad state argument is a ValueError)."""

class ScenarioError(AeromanipError):
    """A scenario file, override or scenario setting is invalid."""

class SimulationError(AeromanipError):
    """A simulation run did not finish."""

class DivergenceError(SimulationError):
    """The simulated UAV diverged."""

    time_s: float
    """Simulated time of the divergence (s)."""
    reason: str
    """What diverged, where (the message after its time)."""
    result: RunResult | None
    """The run up to the divergence: from `run`, `Simulator.run`, `Simulator.step` and
    each failed run of `run_batch`; from `compare`, the diverged model's (the first of
    them if several diverged)."""

class LogError(AeromanipError):
    """An MCAP log could not be written."""

@final
class Model:
    """A multibody model and its workspace.

    ``q = [p_WB (3), quat_WB (x, y, z, w), joint angles]`` for a floating base; ``v = [ω_B
    (3), v_B (3), joint rates]``, angular first, in body axes.
    """

    @staticmethod
    def from_urdf(path: str | os.PathLike[str], *, floating_base: bool = True) -> Model: ...
    @staticmethod
    def from_urdf_string(text: str, *, floating_base: bool = True, source_name: str = "<string>") -> Model: ...
    @staticmethod
    def from_scenario(scenario: _ScenarioLike, *, payload_kg: float = 0.0) -> Model: ...
    @property
    def name(self) -> str: ...
    @property
    def nq(self) -> int: ...
    @property
    def nv(self) -> int: ...
    @property
    def nbodies(self) -> int: ...
    @property
    def floating_base(self) -> bool: ...
    @property
    def body_names(self) -> list[str]: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def joint_limits(self) -> dict[str, dict[str, float]]: ...
    @property
    def frame_names(self) -> list[str]: ...
    @property
    def velocity_names(self) -> list[str]: ...
    @property
    def total_mass_kg(self) -> float: ...
    @property
    def gravity_m_s2(self) -> _FloatArray: ...
    def neutral_configuration(self) -> _FloatArray: ...
    def rnea(self, q: _ArrayLike, v: _ArrayLike, a: _ArrayLike) -> _FloatArray:
        """Inverse dynamics ``tau = M(q) a + h(q, v)``, shape (nv,)."""
    def crba(self, q: _ArrayLike) -> _FloatArray:
        """Mass matrix ``M(q)``, shape (nv, nv)."""
    def aba(self, q: _ArrayLike, v: _ArrayLike, tau: _ArrayLike) -> _FloatArray:
        """Forward dynamics ``M⁻¹(tau − h)``, shape (nv,)."""
    def forward_kinematics(self, q: _ArrayLike) -> _FloatArray:
        """World poses of the bodies as homogeneous matrices, shape (nbodies, 4, 4)."""
    def frame_pose(self, name: str, q: _ArrayLike) -> _FloatArray:
        """World pose of a frame or body, shape (4, 4)."""
    def center_of_mass(self, q: _ArrayLike) -> tuple[float, _FloatArray]:
        """Total mass (kg) and world CoM position (m), shape (3,)."""

@final
class Scenario:
    """A scenario (shipped name or TOML file) with overrides applied."""

    def __new__(
        cls,
        name_or_path: str | os.PathLike[str] | Scenario,
        /,
        *,
        overrides: Mapping[str, _OverrideValue] | None = None,
        **keywords: _OverrideValue,
    ) -> Scenario: ...
    @staticmethod
    def names() -> list[str]: ...
    def with_overrides(
        self, *, overrides: Mapping[str, _OverrideValue] | None = None, **keywords: _OverrideValue
    ) -> Scenario: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def source_name(self) -> str: ...
    @property
    def model(self) -> str: ...
    @property
    def duration_s(self) -> float: ...
    @property
    def step_s(self) -> float: ...
    def to_dict(self) -> dict[str, Any]: ...
    def to_toml(self) -> str: ...
    @staticmethod
    def from_toml(text: str, /, source_name: str = ...) -> Scenario: ...
    def __reduce__(self) -> tuple[Any, tuple[str, str, list[tuple[os.PathLike[str], str]]]]: ...

@final
class RunResult:
    """Recorded time series (one row per log sample) and summary of one run."""

    allocation_status_names: tuple[str, str, str]
    @property
    def scenario(self) -> str: ...
    @property
    def model(self) -> str: ...
    @property
    def settings(self) -> dict[str, Any]: ...
    @property
    def summary(self) -> dict[str, Any]: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def rotor_count(self) -> int: ...
    @property
    def step_ns(self) -> int: ...
    @property
    def step(self) -> npt.NDArray[np.uint64]: ...
    @property
    def time_s(self) -> _FloatArray: ...
    @property
    def position_m(self) -> _FloatArray: ...
    @property
    def velocity_m_s(self) -> _FloatArray: ...
    @property
    def attitude_rad(self) -> _FloatArray: ...
    @property
    def angular_velocity_rad_s(self) -> _FloatArray: ...
    @property
    def quaternion_xyzw(self) -> _FloatArray: ...
    @property
    def joint_position_rad(self) -> _FloatArray: ...
    @property
    def joint_velocity_rad_s(self) -> _FloatArray: ...
    @property
    def joint_torque_n_m(self) -> _FloatArray: ...
    @property
    def rotor_speed_rad_s(self) -> _FloatArray: ...
    @property
    def rotor_thrust_n(self) -> _FloatArray: ...
    @property
    def reaction_force_n(self) -> _FloatArray: ...
    @property
    def reaction_torque_n_m(self) -> _FloatArray: ...
    @property
    def external_force_n(self) -> _FloatArray: ...
    @property
    def external_torque_n_m(self) -> _FloatArray: ...
    @property
    def drag_force_n(self) -> _FloatArray: ...
    @property
    def control_u(self) -> _FloatArray: ...
    @property
    def allocation_status(self) -> npt.NDArray[np.int8]: ...
    @property
    def saturated_rotors(self) -> npt.NDArray[np.uint32]: ...
    def to_dict(self) -> dict[str, Any]: ...
    def write_mcap(self, path: str | os.PathLike[str]) -> int: ...
    def __len__(self) -> int: ...

@final
class Simulator:
    """A simulation of one scenario, stepped from Python or run to the end."""

    def __new__(
        cls,
        scenario: _ScenarioLike,
        /,
        *,
        overrides: Mapping[str, _OverrideValue] | None = None,
        **keywords: _OverrideValue,
    ) -> Simulator: ...
    @property
    def rotor_speed_rad_s(self) -> npt.NDArray[np.float64]: ...
    @property
    def rotor_thrust_n(self) -> npt.NDArray[np.float64]: ...
    @property
    def allocation(self) -> tuple[str, int]: ...
    def copy(self) -> Simulator: ...
    def __copy__(self) -> Simulator: ...
    def __deepcopy__(self, memo: object) -> Simulator: ...
    def step(self, n: SupportsIndex = 1) -> int: ...
    def run(self, *, progress: _ProgressCallback | None = None) -> RunResult: ...
    def result(self) -> RunResult: ...
    @property
    def summary(self) -> dict[str, Any]: ...
    @property
    def plan(self) -> dict[str, Any]: ...
    @property
    def state(self) -> dict[str, Any]: ...
    @property
    def kinematics(self) -> dict[str, _FloatArray]: ...
    @property
    def arm_state(self) -> tuple[_FloatArray, _FloatArray]: ...
    @property
    def control_u(self) -> _FloatArray: ...
    def set_position_setpoint(self, position_m: _ArrayLike) -> None: ...
    def set_attitude_setpoint(self, roll_rad: float, pitch_rad: float, yaw_rad: float) -> None: ...
    def set_control_input(self, u: _ArrayLike | None) -> None: ...
    def set_rotor_speed_command(self, speeds_rad_s: _ArrayLike | None) -> None: ...
    def set_joint_torque_command(self, torques: _ArrayLike | None) -> None: ...
    def set_external_wrench(
        self, force_n: _ArrayLike | None, torque_n_m: _ArrayLike | None = None
    ) -> None: ...
    @property
    def rotor_count(self) -> int: ...
    @property
    def attitude_setpoint_rad(self) -> npt.NDArray[np.float64]: ...
    @property
    def position_setpoint_m(self) -> _FloatArray: ...
    @property
    def time_s(self) -> float: ...
    @property
    def step_count(self) -> int: ...
    @property
    def total_steps(self) -> int: ...
    @property
    def done(self) -> bool: ...
    @property
    def diverged(self) -> bool: ...
    @property
    def step_s(self) -> float: ...
    @property
    def model(self) -> str: ...
    @property
    def scenario(self) -> Scenario: ...

@final
class Comparison:
    """The coupled (reference), decoupled and corrected models on one scenario."""

    @property
    def scenario(self) -> str: ...
    @property
    def runs(self) -> dict[str, RunResult]: ...
    @property
    def errors(self) -> dict[str, dict[str, float | None]]: ...
    def __getitem__(self, model: str, /) -> RunResult: ...

def load_scenario(
    name_or_path: _ScenarioLike,
    /,
    *,
    overrides: Mapping[str, _OverrideValue] | None = None,
    **keywords: _OverrideValue,
) -> Scenario: ...
def scenario_names() -> list[str]: ...
def run(
    scenario: _ScenarioLike,
    /,
    *,
    progress: _ProgressCallback | None = None,
    overrides: Mapping[str, _OverrideValue] | None = None,
    **keywords: _OverrideValue,
) -> RunResult: ...
def compare(
    scenario: _ScenarioLike,
    /,
    *,
    threads: int | None = None,
    overrides: Mapping[str, _OverrideValue] | None = None,
    **keywords: _OverrideValue,
) -> Comparison: ...
@overload
def run_batch(
    scenarios: Iterable[_ScenarioLike],
    /,
    *,
    threads: int | None = None,
    return_exceptions: Literal[False] = False,
    progress: _ProgressCallback | None = None,
) -> list[RunResult]: ...
@overload
def run_batch(
    scenarios: Iterable[_ScenarioLike],
    /,
    *,
    threads: int | None = None,
    return_exceptions: bool,
    progress: _ProgressCallback | None = None,
) -> list[RunResult | AeromanipError]: ...
def default_thread_count() -> int: ...
