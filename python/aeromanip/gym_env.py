"""Gymnasium environment: fly the UAV steady while the arm works.

Needs ``gymnasium`` (``pip install aeromanip[gym]``); importing this module registers the
environment as ``aeromanip/AerialManipulation-v0``.

Design
------
The scenario's arm trajectory runs as scripted (pick-and-place by default). The
**action** is held for one env step (``control_period_s``, 20 ms by default = 20 RK4
steps); ``action=`` chooses what it drives:

- ``"setpoint"`` (the default): the flight controller closes its x/y position loop
  (``compensation="position_hold"``) on a set-point that the agent moves; the action is
  the set-point's horizontal offset from the hover point, ``a ∈ [-1, 1]²`` scaled by
  ``max_setpoint_offset_m``. The altitude set-point stays at the hover altitude. A good
  policy leans the set-point against the arm's reaction so the UAV itself stays put.
- ``"rotor_speeds"``: motor-level control, the flight controller and the allocator off;
  ``a ∈ [-1, 1]^rotors`` sets each rotor's speed command to its hover speed (the trim at
  the reset) times ``1 + max_speed_change · a_i``, limited to the rotor's speed range.
  ``a = 0`` holds the trim, so a bare UAV hovers; the policy has to stabilise everything.

**Observation** (float32): UAV position error from the hover point (m, 3), velocity (m/s,
world axes, 3), roll/pitch/yaw (rad, 3), body rates (rad/s, 3), then the arm's joint
positions (rad) and rates (rad/s).

**Reward** per step: ``-(e_x² + e_y² + e_z²) - action_cost · |a|²`` with e in metres (the
lateral and altitude errors squared plus a small action cost), and
``-termination_penalty`` once if the episode terminates early.

**Episode**: the scenario's duration (``duration_s=`` shortens it); ``truncated`` at its
end, ``terminated`` when the UAV diverges (tilt or excursion past the scenario's limits)
or strays more than ``max_position_error_m`` from the hover point.

**Randomisation**: ``reset(seed=...)`` draws the payload mass grasped by the gripper
uniformly from ``payload_range_kg`` with ``self.np_random`` (scenarios with a payload
section only, such as ``pick-place``); ``reset(options={"payload_kg": m})`` fixes it.
With ``initial_tilt_deg=t`` each episode also starts tilted: roll and pitch drawn
uniformly from ``[-t, t]`` degrees (the scenario's ``initial.attitude_deg``), a
disturbance for the policy to recover from. With ``wind_range_n=w`` each episode has a
steady horizontal wind: a force on the UAV (world axes, at the airframe's origin, as
``Simulator.set_external_wrench`` applies it) of magnitude drawn uniformly from
``[0, w]`` N and heading uniformly from ``[0, 2π)``, for the whole episode (on top of the
scenario's own ``[[disturbance]]``s); ``reset(options={"wind_n": [f_x, f_y]})`` fixes
it. The observation does not include it: the policy has to infer it. The draws come in
this order (payload, tilt, wind), each only where enabled, so a seed gives the same
payload and tilt with or without wind.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Mapping, Optional, SupportsFloat, Tuple

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without gymnasium
    raise ImportError(
        "aeromanip.gym_env needs gymnasium: pip install 'aeromanip[gym]'"
    ) from exc

from . import _aeromanip as native

__all__ = ["AerialManipulationEnv", "ENV_ID"]

#: Gymnasium id of :class:`AerialManipulationEnv`.
ENV_ID = "aeromanip/AerialManipulation-v0"

_POSITION_LOOP = ("position_hold", "feed_forward_and_position_hold")
_ACTIONS = ("setpoint", "rotor_speeds")


def _with_the_position_loop_closed(base: Any, keywords: Mapping[str, Any], overrides: Any) -> Any:
    """``base`` with a compensation that closes the position loop: its own if it does;
    else position hold added to it, unless the caller chose the open one."""
    compensation = base.to_dict()["simulation"]["compensation"]
    if compensation in _POSITION_LOOP:
        return base
    table = (overrides or {}).get("simulation")
    in_table = table.get("compensation") if isinstance(table, Mapping) else None
    given = keywords.get("compensation", (overrides or {}).get("simulation.compensation", in_table))
    if given is not None:
        raise ValueError(
            f"compensation={given!r} leaves the position loop open, so the set-point "
            f"action would do nothing; use one of {_POSITION_LOOP} (or 'position-hold', 'both')"
        )
    closed = {"none": "position_hold", "feed_forward": "feed_forward_and_position_hold"}
    return native.Scenario(base, compensation=closed[compensation])


def _steps_per_action(control_period_s: Any, step_s: float, settings: Mapping[str, Any]) -> int:
    """RK4 steps of one env step: a whole number of the flight controller's periods,
    where an action (a set-point, rotor speeds) takes effect: any other period would drop
    some actions and hold the others unevenly."""
    period = _checked("control_period_s", control_period_s, positive=True)
    rate_hz = float(settings["simulation"]["control_rate_hz"])
    control_steps = max(1, int(round(1.0 / (rate_hz * step_s))))
    steps = period / step_s
    whole = int(round(steps))
    if whole < 1 or abs(whole - steps) > 1e-6 or whole % control_steps != 0:
        raise ValueError(
            f"control_period_s = {control_period_s} s is not a whole number of the flight "
            f"controller's periods of {control_steps * step_s:g} s (simulation.control_rate_hz = "
            f"{rate_hz:g} Hz): an action takes effect at a control sample, so other periods "
            f"would drop some actions and hold others unevenly"
        )
    return whole


class AerialManipulationEnv(gymnasium.Env):
    """Position set-point shaping for a UAV whose arm follows a scripted trajectory.

    Args:
        scenario: a shipped scenario name, a path or a :class:`aeromanip.Scenario`.
        action: what the action drives, ``"setpoint"`` or ``"rotor_speeds"`` (above).
        control_period_s: simulated time of one env step (s); a whole number of the flight
            controller's periods (``simulation.control_rate_hz``: 2 ms in the shipped
            scenarios), where an action takes effect.
        max_setpoint_offset_m: set-point offset (m) of a full action ``|a_i| = 1``
            (``action="setpoint"``).
        max_speed_change: rotor speed change of a full action, as a fraction of the
            hover speed (``action="rotor_speeds"``).
        payload_range_kg: ``(low, high)`` of the payload mass drawn at each reset (kg).
        initial_tilt_deg: largest roll and pitch drawn at each reset (deg, 0: level).
        wind_range_n: largest steady horizontal wind force drawn at each reset (N, 0:
            none).
        action_cost: weight of ``|a|²`` in the reward.
        max_position_error_m: distance from the hover point that ends the episode (m).
        termination_penalty: reward given once when the episode terminates early.
        overrides: dotted-key scenario overrides (as :class:`aeromanip.Scenario`).
        **keywords: keyword scenario overrides (``duration_s=12.0``, ``model=...``).
            With ``action="setpoint"``, the position loop is closed: a scenario whose
            ``compensation`` leaves it open gets ``"position_hold"`` (``"feed_forward"``:
            ``"feed_forward_and_position_hold"``), and a ``compensation`` given here must
            close it (any spelling :class:`aeromanip.Scenario` takes), or the set-point
            would do nothing.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        scenario: Any = "pick-place",
        *,
        action: str = "setpoint",
        control_period_s: float = 0.02,
        max_setpoint_offset_m: float = 0.3,
        max_speed_change: float = 0.1,
        payload_range_kg: Tuple[float, float] = (0.0, 0.3),
        initial_tilt_deg: float = 0.0,
        wind_range_n: float = 0.0,
        action_cost: float = 0.01,
        max_position_error_m: float = 2.0,
        termination_penalty: float = 10.0,
        overrides: Optional[Mapping[str, Any]] = None,
        render_mode: Optional[str] = None,
        **keywords: Any,
    ) -> None:
        super().__init__()
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r} is not supported (no rendering)")
        self.render_mode = None
        # Each reset draws the payload from payload_range_kg: a fixed payload given as a
        # scenario keyword would be overwritten without a word.
        if "payload_kg" in keywords or "payload.mass_kg" in (overrides or {}):
            raise TypeError(
                "the payload is drawn at each reset from payload_range_kg; for a fixed payload "
                "of m kg pass payload_range_kg=(m, m)"
            )
        if action not in _ACTIONS:
            raise ValueError(f"action={action!r}: expected one of {_ACTIONS}")
        self.action = action
        speed_change = float(max_speed_change)
        if not (0.0 < speed_change <= 1.0):
            raise ValueError(f"max_speed_change must satisfy 0 < change <= 1, got {max_speed_change}")
        self.max_speed_change = speed_change
        self._base = native.Scenario(scenario, overrides=dict(overrides or {}), **keywords)
        if action == "setpoint":
            self._base = _with_the_position_loop_closed(self._base, keywords, overrides)
        low, high = (float(payload_range_kg[0]), float(payload_range_kg[1]))
        if not (0.0 <= low <= high < 1e6):
            raise ValueError(f"payload_range_kg must satisfy 0 <= low <= high < 1e6 kg, got {payload_range_kg}")
        settings = self._base.to_dict()
        self._has_payload = settings.get("payload") is not None
        max_tilt = float(settings["limits"]["max_tilt_deg"])
        tilt = float(initial_tilt_deg)
        if not (0.0 <= tilt < max_tilt):
            raise ValueError(
                f"initial_tilt_deg must satisfy 0 <= tilt < limits.max_tilt_deg = {max_tilt}, got {initial_tilt_deg}"
            )
        self.initial_tilt_deg = tilt
        self.wind_range_n = _checked("wind_range_n", wind_range_n)
        if self.wind_range_n >= 1e6:
            raise ValueError(f"wind_range_n = {wind_range_n!r}: must be under 1e6 N (as every external force)")
        self._base_attitude_deg = list(settings["initial"].get("attitude_deg") or [0.0, 0.0, 0.0])
        self.payload_range_kg = (low, high)
        self.max_setpoint_offset_m = _checked("max_setpoint_offset_m", max_setpoint_offset_m, positive=True)
        self.action_cost = _checked("action_cost", action_cost)
        self.max_position_error_m = _checked("max_position_error_m", max_position_error_m, positive=True)
        self.termination_penalty = _checked("termination_penalty", termination_penalty)
        self._warn_if_the_payload_comes_too_late(settings)

        self.steps_per_action = _steps_per_action(control_period_s, self._base.step_s, settings)
        self.control_period_s = self.steps_per_action * self._base.step_s

        self._sim = native.Simulator(self._base)
        self._hover_point_m = self._sim.position_setpoint_m
        self.joint_count = len(self._sim.arm_state[0])
        size = 12 + 2 * self.joint_count
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float32)
        size = 2 if action == "setpoint" else self._sim.rotor_count
        self.action_space = spaces.Box(-1.0, 1.0, shape=(size,), dtype=np.float32)
        self._hover_speeds_rad_s = self._sim.rotor_speed_rad_s
        self.payload_kg = 0.0
        self.initial_attitude_deg = list(self._base_attitude_deg)
        self.wind_n = [0.0, 0.0]
        self._ended = False

    # ---- gymnasium API ------------------------------------------------------------------

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None
    ) -> Tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        unknown = sorted(set(options) - {"payload_kg", "wind_n"})
        if unknown:
            raise ValueError(f"reset options {unknown} are not known; those known are 'payload_kg', 'wind_n'")
        if "payload_kg" in options:
            payload = float(options["payload_kg"])
        elif self._has_payload:
            payload = float(self.np_random.uniform(*self.payload_range_kg))
        else:
            payload = 0.0
        changes: dict[str, Any] = {}
        if self._has_payload:
            changes["payload.mass_kg"] = payload
        elif payload != 0.0:
            raise ValueError(f"scenario '{self._base.name}' has no payload section to set payload_kg in")
        attitude = list(self._base_attitude_deg)
        if self.initial_tilt_deg > 0.0:
            roll, pitch = self.np_random.uniform(-self.initial_tilt_deg, self.initial_tilt_deg, size=2)
            attitude[:2] = [float(roll), float(pitch)]
            changes["initial.attitude_deg"] = attitude
        wind = self._wind_n(options)
        scenario = self._base.with_overrides(overrides=changes) if changes else self._base
        self.payload_kg = payload
        self.initial_attitude_deg = attitude
        self.wind_n = wind
        self._sim = native.Simulator(scenario)
        if wind != [0.0, 0.0]:
            self._sim.set_external_wrench([wind[0], wind[1], 0.0])
        self._hover_point_m = self._sim.position_setpoint_m
        self._hover_speeds_rad_s = self._sim.rotor_speed_rad_s
        self._ended = False
        return self._observation(), self._info()

    def step(self, action: Any) -> Tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._ended:
            raise RuntimeError("the episode has ended (terminated or truncated): call reset() first")
        a = np.clip(self._checked_action(action), -1.0, 1.0)
        if self.action == "setpoint":
            setpoint = self._hover_point_m.copy()
            setpoint[:2] += self.max_setpoint_offset_m * a
            self._sim.set_position_setpoint(setpoint)
        else:
            speeds = self._hover_speeds_rad_s * (1.0 + self.max_speed_change * a)
            self._sim.set_rotor_speed_command(speeds)
        terminated = False
        try:
            self._sim.step(self.steps_per_action)
        except native.DivergenceError:
            terminated = True
        obs = self._observation()
        error = obs[:3].astype(np.float64)
        reward = -float(error @ error) - self.action_cost * float(a @ a)
        if not terminated and float(np.linalg.norm(error)) > self.max_position_error_m:
            terminated = True
        if terminated:
            reward -= self.termination_penalty
        truncated = (not terminated) and self._sim.done
        self._ended = terminated or truncated
        return obs, reward, terminated, truncated, self._info()

    def render(self) -> None:
        return None

    # ---- helpers ------------------------------------------------------------------------

    def _wind_n(self, options: Mapping[str, Any]) -> list[float]:
        """This episode's horizontal wind force (N): the option's, else drawn (or none)."""
        if "wind_n" in options:
            wind = np.asarray(options["wind_n"], dtype=np.float64)
            if wind.shape != (2,) or not np.all(np.isfinite(wind) & (np.abs(wind) < 1e6)):
                raise ValueError(
                    f"reset option wind_n = {options['wind_n']!r}: expected 2 finite numbers (N), "
                    f"each under 1e6 in magnitude"
                )
            return [float(wind[0]), float(wind[1])]
        if self.wind_range_n == 0.0:
            return [0.0, 0.0]
        magnitude = float(self.np_random.uniform(0.0, self.wind_range_n))
        heading = float(self.np_random.uniform(0.0, 2.0 * math.pi))
        return [magnitude * math.cos(heading), magnitude * math.sin(heading)]

    def _checked_action(self, action: Any) -> np.ndarray:
        a = np.asarray(action, dtype=np.float64)
        shape = self.action_space.shape
        # A batch of one (1, n) or a column (n, 1) is its one action; a (2, 4) array of
        # eight rotor speeds is not: its order would be a guess.
        if a.shape != shape and np.squeeze(a).shape != shape:
            raise ValueError(f"action has shape {a.shape}; this env's actions have shape {shape}")
        a = a.reshape(shape)
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise ValueError(f"action[{bad[0]}] = {a[bad[0]]} is not finite")
        return a

    def _warn_if_the_payload_comes_too_late(self, settings: Mapping[str, Any]) -> None:
        payload = settings.get("payload") or {}
        attach = payload.get("attach_at_s")
        duration = float(settings["simulation"]["duration_s"])
        if attach is not None and float(attach) >= duration and self.payload_range_kg[1] > 0.0:
            warnings.warn(
                f"the gripper grasps the payload at {attach} s, at or after the episode's end "
                f"({duration} s): the payload drawn at each reset never acts",
                stacklevel=3,
            )

    @property
    def simulator(self) -> native.Simulator:
        """The simulator of the current episode."""
        return self._sim

    def _observation(self) -> np.ndarray:
        k = self._sim.kinematics
        q, v = self._sim.arm_state
        obs = np.concatenate(
            [
                k["position_m"] - self._hover_point_m,
                k["velocity_m_s"],
                k["attitude_rad"],
                k["angular_velocity_rad_s"],
                q,
                v,
            ]
        )
        return obs.astype(np.float32)

    def _info(self) -> dict[str, Any]:
        return {
            "time_s": self._sim.time_s,
            "payload_kg": self.payload_kg,
            "initial_attitude_deg": list(self.initial_attitude_deg),
            "wind_n": list(self.wind_n),
            "setpoint_m": self._sim.position_setpoint_m,
        }


def _checked(name: str, value: Any, *, positive: bool = False) -> float:
    """``value`` as a float, refused unless finite and positive (or at least 0)."""
    x = float(value)
    if not math.isfinite(x) or x < 0.0 or (positive and x == 0.0):
        bound = "> 0" if positive else ">= 0"
        raise ValueError(f"{name} = {value!r}: must be finite and {bound}")
    return x


def _register() -> None:
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="aeromanip.gym_env:AerialManipulationEnv")


_register()
