"""The Gymnasium environment: the checker passes, seeding is deterministic, episodes end."""

from __future__ import annotations

import math

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from aeromanip.gym_env import ENV_ID, AerialManipulationEnv  # noqa: E402

# Most tests run episodes shorter than the grasp (5.5 s): the warning about it is expected.
pytestmark = pytest.mark.filterwarnings("ignore:the gripper grasps the payload:UserWarning")


# The observation is unbounded (velocities, rates): the checker's note about it is expected.
@pytest.mark.filterwarnings("ignore:.*Box observation space (minimum|maximum) value is:UserWarning")
def test_env_checker_passes() -> None:
    from gymnasium.utils.env_checker import check_env

    env = AerialManipulationEnv("pick-place", duration_s=2.0)
    check_env(env, skip_render_check=True)


def test_spaces_and_first_observation() -> None:
    env = AerialManipulationEnv(duration_s=2.0)
    assert env.observation_space.shape == (18,)  # 12 UAV values + 3 joint angles + 3 rates
    assert env.action_space.shape == (2,)
    obs, info = env.reset(seed=1)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    np.testing.assert_array_equal(obs[:12], 0.0)  # trimmed hover at the set-point
    np.testing.assert_allclose(np.degrees(obs[12:15]), [90.0, -160.0, 140.0], rtol=1e-6)
    assert 0.0 <= info["payload_kg"] <= 0.3


def test_seeded_resets_are_deterministic() -> None:
    env = AerialManipulationEnv(duration_s=1.0)

    def rollout(seed: int):
        obs, info = env.reset(seed=seed)
        env.action_space.seed(seed)
        trace = [obs]
        rewards = []
        for _ in range(20):
            obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            trace.append(obs)
            rewards.append(reward)
        return info["payload_kg"], np.array(trace), np.array(rewards)

    a, b, c = rollout(7), rollout(7), rollout(8)
    assert a[0] == b[0] != c[0]
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(a[2], b[2])
    assert np.all(a[2] <= 0.0)


def test_resets_can_start_tilted() -> None:
    env = AerialManipulationEnv(duration_s=1.0, initial_tilt_deg=6.0)
    obs, info = env.reset(seed=3)
    roll, pitch, yaw = np.degrees(obs[6:9].astype(np.float64))
    assert info["initial_attitude_deg"][:2] == pytest.approx([roll, pitch], abs=1e-4)
    assert 0.0 < max(abs(roll), abs(pitch)) <= 6.0 and yaw == pytest.approx(0.0, abs=1e-6)
    again, _ = env.reset(seed=3)
    np.testing.assert_array_equal(again, obs)
    other, _ = env.reset(seed=4)
    assert not np.array_equal(other[6:8], obs[6:8])
    # The same seed draws the same payload with or without a tilt.
    level = AerialManipulationEnv(duration_s=1.0)
    assert level.reset(seed=3)[1]["payload_kg"] == info["payload_kg"]
    np.testing.assert_array_equal(level.reset(seed=3)[0][6:8], 0.0)
    with pytest.raises(ValueError, match="initial_tilt_deg must satisfy"):
        AerialManipulationEnv(initial_tilt_deg=85.0)


def test_resets_can_draw_a_steady_wind_that_pushes_the_uav_downwind() -> None:
    env = AerialManipulationEnv("hover", duration_s=2.0, wind_range_n=4.0)
    _, info = env.reset(seed=7)
    fx, fy = info["wind_n"]
    assert 0.0 < math.hypot(fx, fy) <= 4.0
    assert env.reset(seed=7)[1]["wind_n"] == [fx, fy]
    assert env.reset(seed=8)[1]["wind_n"] != [fx, fy]
    # Zero set-point offset: the position loop holds against it, but the UAV first gives
    # way downwind, and its log shows the push.
    env.reset(seed=7)
    for _ in range(25):
        obs, *_ = env.step(np.zeros(2))
    error = obs[:2].astype(np.float64)
    assert error @ np.array([fx, fy]) > 0.0, (error, (fx, fy))
    # A fixed wind, and none: the same payload and tilt draws as without wind.
    _, info = env.reset(seed=7, options={"wind_n": [1.0, -2.0]})
    assert info["wind_n"] == [1.0, -2.0]
    calm = AerialManipulationEnv("pick-place", duration_s=1.0, initial_tilt_deg=3.0)
    windy = AerialManipulationEnv("pick-place", duration_s=1.0, initial_tilt_deg=3.0, wind_range_n=2.0)
    a, b = calm.reset(seed=11)[1], windy.reset(seed=11)[1]
    assert (a["payload_kg"], a["initial_attitude_deg"]) == (b["payload_kg"], b["initial_attitude_deg"])
    assert a["wind_n"] == [0.0, 0.0] and b["wind_n"] != [0.0, 0.0]
    with pytest.raises(ValueError, match="wind_range_n"):
        AerialManipulationEnv(wind_range_n=-1.0)
    with pytest.raises(ValueError, match="under 1e6"):
        AerialManipulationEnv(wind_range_n=1e7)
    with pytest.raises(ValueError, match="under 1e6"):
        env.reset(options={"wind_n": [1e300, 0.0]})
    # What info hands out is a copy.
    info["wind_n"][0] = 99.0
    assert env.wind_n == [1.0, -2.0]
    with pytest.raises(ValueError, match="wind_n"):
        env.reset(options={"wind_n": [1.0, float("nan")]})


def test_episode_truncates_at_the_scenario_end() -> None:
    env = AerialManipulationEnv(duration_s=1.0, control_period_s=0.05)
    env.reset(seed=0, options={"payload_kg": 0.0})
    steps = 0
    while True:
        _, reward, terminated, truncated, info = env.step(np.zeros(2))
        steps += 1
        assert np.isfinite(reward)
        if terminated or truncated:
            break
    assert truncated and not terminated and steps == 20
    assert info["time_s"] == pytest.approx(1.0)


def test_the_action_moves_the_setpoint() -> None:
    env = AerialManipulationEnv("hover", duration_s=4.0)
    env.reset(seed=0)
    for _ in range(100):
        obs, *_ = env.step(np.array([0.0, 1.0]))
    assert obs[1] > 0.1  # the UAV followed the set-point 0.3 m to +y
    assert env.simulator.position_setpoint_m[1] == pytest.approx(0.3)


def test_rotor_speed_actions_drive_the_motors() -> None:
    env = AerialManipulationEnv("hover", action="rotor_speeds", duration_s=2.0)
    assert env.action_space.shape == (8,)
    obs, _ = env.reset(seed=0)
    hover = env.simulator.rotor_speed_rad_s
    for _ in range(25):  # a = 0 holds the trim: the bare UAV hovers
        obs, reward, terminated, truncated, _ = env.step(np.zeros(8))
    assert np.abs(obs[:3]).max() < 1e-6 and not terminated
    np.testing.assert_allclose(env.simulator.rotor_speed_rad_s, hover, rtol=1e-9)
    for _ in range(25):  # every rotor 5 % faster: about 10 % more thrust, a climb
        obs, *_ = env.step(np.full(8, 0.5))
    np.testing.assert_allclose(env.simulator.rotor_speed_rad_s, 1.05 * hover, rtol=1e-5)
    assert obs[2] > 0.02 and obs[5] > 0.3
    # Eight numbers in another shape are refused (a (2, 4) array was read row by row).
    with pytest.raises(ValueError, match=r"action has shape \(2, 4\); this env's actions have shape \(8,\)"):
        env.step(np.zeros((2, 4)))
    env.step(np.zeros((8, 1)))
    with pytest.raises(ValueError, match="action='torques'"):
        AerialManipulationEnv(action="torques")
    with pytest.raises(ValueError, match="max_speed_change"):
        AerialManipulationEnv(action="rotor_speeds", max_speed_change=0.0)


@pytest.mark.filterwarnings("ignore:.*Box observation space (minimum|maximum) value is:UserWarning")
def test_env_checker_passes_with_rotor_speed_actions() -> None:
    from gymnasium.utils.env_checker import check_env

    check_env(AerialManipulationEnv(action="rotor_speeds", duration_s=1.0), skip_render_check=True)


def test_bad_settings_are_rejected() -> None:
    with pytest.raises(ValueError, match="position loop open"):
        AerialManipulationEnv(compensation="none")
    with pytest.raises(ValueError, match="whole number of the flight controller's periods of 0.002 s"):
        AerialManipulationEnv(control_period_s=0.0205)
    with pytest.raises(ValueError, match="no payload section"):
        AerialManipulationEnv("hover").reset(options={"payload_kg": 0.1})
    # A fixed payload is a range of one value: the keyword was drawn over at each reset.
    with pytest.raises(TypeError, match=r"payload_range_kg=\(m, m\)"):
        AerialManipulationEnv(payload_kg=0.2)
    with pytest.raises(ValueError, match="payload_range_kg"):
        AerialManipulationEnv(payload_range_kg=(0.0, 5e6))
    assert AerialManipulationEnv(payload_range_kg=(0.2, 0.2)).reset(seed=0)[1]["payload_kg"] == 0.2


@pytest.mark.filterwarnings("error:the gripper grasps the payload:UserWarning")
def test_settings_and_actions_are_checked() -> None:
    for name in ("max_setpoint_offset_m", "max_position_error_m"):
        for bad in (float("nan"), -1.0, 0.0):
            with pytest.raises(ValueError, match=f"{name} = .*must be finite and > 0"):
                AerialManipulationEnv(**{name: bad})
    for name in ("action_cost", "termination_penalty"):
        with pytest.raises(ValueError, match=f"{name} = nan: must be finite and >= 0"):
            AerialManipulationEnv(**{name: float("nan")})
    # An episode that ends before the grasp draws payloads that never act.
    with pytest.warns(UserWarning, match="grasps the payload at 5.5 s, at or after the episode's end"):
        AerialManipulationEnv(duration_s=5.0)
    AerialManipulationEnv(duration_s=5.0, payload_range_kg=(0.0, 0.0))  # nothing drawn: no warning
    env = AerialManipulationEnv(duration_s=6.0)
    with pytest.raises(ValueError, match=r"reset options \['bogus'\] are not known"):
        env.reset(options={"bogus": 1})
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action has shape \(3,\); this env's actions have shape \(2,\)"):
        env.step([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"action\[1\] = nan is not finite"):
        env.step([0.0, float("nan")])
    env.step(np.array([[0.1, 0.2]]))  # a batch of one is its one action


def test_a_step_after_the_end_asks_for_a_reset() -> None:
    env = AerialManipulationEnv("hover", duration_s=0.04)
    env.reset(seed=0)
    assert env.step(np.zeros(2))[3] is False
    assert env.step(np.zeros(2))[3] is True
    with pytest.raises(RuntimeError, match=r"call reset\(\) first"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    env.step(np.zeros(2))


def test_an_env_pickles_mid_episode() -> None:
    import pickle

    env = AerialManipulationEnv(duration_s=2.0, wind_range_n=3.0)
    env.reset(seed=5)
    for _ in range(10):
        env.step(np.array([0.3, -0.2]))
    twin = pickle.loads(pickle.dumps(env))
    assert twin.wind_n == env.wind_n != [0.0, 0.0]
    for _ in range(10):
        a, b = env.step(np.array([-0.1, 0.4])), twin.step(np.array([-0.1, 0.4]))
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1] == b[1]
    assert twin.reset(seed=9)[1]["payload_kg"] == env.reset(seed=9)[1]["payload_kg"]


def test_registered_with_gymnasium() -> None:
    env = gymnasium.make(ENV_ID, duration_s=1.0)
    obs, _ = env.reset(seed=3)
    assert obs.shape == (18,)
    env.close()


def test_an_env_step_is_a_whole_number_of_control_periods() -> None:
    """An action takes effect at a control sample (2 ms): with a 1 ms env step every other
    action was dropped (alternating +1/-1 speed changes only ever sped the rotors up),
    and with 3 ms they were held for 2 or 4 ms. Such periods are refused; 4 ms holds each
    action for its whole env step."""
    for period in (0.001, 0.003, float("nan"), -0.002):
        with pytest.raises(ValueError, match="control_period_s"):
            AerialManipulationEnv("hover", action="rotor_speeds", control_period_s=period)
    env = AerialManipulationEnv("hover", action="rotor_speeds", control_period_s=0.004)
    env.reset(seed=0)
    hover = env.simulator.rotor_speed_rad_s.copy()
    commanded = []
    for k in range(6):
        env.step(np.full(8, 1.0 if k % 2 == 0 else -1.0))
        commanded.append(env.simulator.control_u[0])
    # The thrust command follows the actions: up, down, up, ...
    assert all((b - a) * (1 if k % 2 == 0 else -1) < 0 for k, (a, b) in enumerate(zip(commanded, commanded[1:])))
    assert np.all(np.isfinite(hover))


def test_the_scenario_keeps_its_own_compensation_and_aliases_are_taken() -> None:
    """A scenario that closes the position loop keeps its compensation (feed-forward was
    dropped for position hold), one that leaves it open gets position hold added, and
    the spellings Scenario takes ('both', 'position-hold') are taken here too."""
    import aeromanip

    closed = aeromanip.load_scenario("pick-place", compensation="feed_forward_and_position_hold")
    kept = AerialManipulationEnv(closed).simulator.scenario.to_dict()["simulation"]["compensation"]
    assert kept == "feed_forward_and_position_hold"
    fed = aeromanip.load_scenario("pick-place", compensation="feed_forward")
    added = AerialManipulationEnv(fed).simulator.scenario.to_dict()["simulation"]["compensation"]
    assert added == "feed_forward_and_position_hold"
    for alias, canonical in (("both", "feed_forward_and_position_hold"), ("position-hold", "position_hold")):
        env = AerialManipulationEnv(compensation=alias)
        assert env.simulator.scenario.to_dict()["simulation"]["compensation"] == canonical
    with pytest.raises(ValueError, match="compensation='feed-forward' leaves the position loop open"):
        AerialManipulationEnv(compensation="feed-forward")
    # Chosen in a table of overrides, too (it was replaced by position hold).
    simulation = dict(aeromanip.load_scenario("pick-place").to_dict()["simulation"], compensation="none")
    with pytest.raises(ValueError, match="compensation='none' leaves the position loop open"):
        AerialManipulationEnv(overrides={"simulation": simulation})
