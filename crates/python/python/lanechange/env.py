"""`LaneChangeEnv`: the paper's lane-change task as a Gymnasium environment."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _lanechange
from ._config import ConfigLike, env_config_json

ACTION_MODES = ("hybrid", "box", "discrete")
OBSERVATIONS = ("normalized", "raw")


def make_spaces(
    core: Any, action_mode: str, accel_bins: int, observation: str
) -> tuple[spaces.Box, spaces.Space[Any]]:
    """The observation and action spaces of one environment."""
    low, high = core.obs_bounds()
    dtype = np.float32 if observation == "normalized" else np.float64
    obs_space = spaces.Box(np.array(low, dtype=dtype), np.array(high, dtype=dtype), dtype=dtype)
    a_min, a_max = core.accel_bounds()
    if action_mode == "hybrid":
        # float64: the MPC's and the policy's accelerations reach the simulator unrounded.
        act: spaces.Space[Any] = spaces.Tuple(
            (spaces.Discrete(2), spaces.Box(a_min, a_max, (1,), dtype=np.float64))
        )
    elif action_mode == "box":
        act = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    else:
        act = spaces.Discrete(2 * accel_bins)
    return obs_space, act


class LaneChangeEnv(gym.Env):
    """The ego on the paper's two-lane 1000 m road in SUMO-exact Krauss traffic.

    Observation: eq. (11), ``[d_p, d_f, d_tp, d_tf, v_tp, v_tf, v_ego, a_ego, v_p, v_f]``,
    normalised as the Rust networks see it (float32), or raw SI units (float64) with
    ``observation="raw"``.

    Action (``action_mode``): ``"hybrid"`` (the paper's ``(k, array([accel]))``, k = 1 changes
    lanes, accel in m/s²), ``"box"`` (``Box(-1, 1, (2,))``: change when the first component is
    > 0, the second scaled to ``[a_min, a_max]``), ``"discrete"`` (``change * accel_bins + bin``
    over ``accel_bins`` evenly spaced accelerations).

    ``info`` holds the reward's terms (``r_lane_change``, ``r_tracking``, ``r_jerk``,
    ``r_collision``), ``lane_changed``, ``collision``, ``cap_intervened``, ``time`` (s),
    ``episode_seed`` and ``state``: the float64 vector the controllers act on (eq. 11 raw, jerk,
    target lane or -1, safe-speed cap or +inf).

    Seeding: ``reset(seed=s)`` runs traffic seed ``s``, the same episode as the Rust
    ``LaneChangeEnv::reset(s)``; the k-th reset after it without a seed runs
    ``training_episode_seed(s, k)``.

    Terminated: collision or road end. Truncated: the scenario's time limit.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        config: ConfigLike = None,
        *,
        density: float | None = None,
        action_mode: str = "hybrid",
        accel_bins: int = 9,
        observation: str = "normalized",
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self._config_json = env_config_json(config, density)
        self._core = _lanechange.EnvCore(
            self._config_json, action_mode, accel_bins, observation
        )
        self._kwargs = dict(
            action_mode=action_mode, accel_bins=accel_bins, observation=observation,
            render_mode=render_mode,
        )
        self.observation_space, self.action_space = make_spaces(
            self._core, action_mode, accel_bins, observation
        )
        self.render_mode = render_mode
        self._started = False

    @property
    def config(self) -> dict[str, Any]:
        """The full config, every default filled in."""
        import json

        return json.loads(self._config_json)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        return self._core.reset(seed_for_reset(self, seed))

    def step(
        self, action: Any
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        return self._core.step(action)

    def render(self) -> np.ndarray | None:
        """The top-down frame of the road around the ego (``height x width x 3`` uint8): lanes
        and markings, every vehicle to scale (the ego blue, its leader orange, the slow leader
        placed at the start red, others grey), the last action's lane-change request and a
        readout of time, speed and acceleration; the frames of Rust's ``trace --video``."""
        if self.render_mode != "rgb_array":
            return None
        return self._core.frame()

    def __reduce__(self) -> tuple[Any, ...]:
        # The episode in progress is not shipped: an unpickled env starts with `reset`.
        return (_rebuild_env, (self._config_json, self._kwargs))


def seed_for_reset(env: gym.Env, seed: int | None) -> int | None:
    """Gymnasium's seeding for an env whose core keeps its own stream: ``seed`` when given;
    for the first reset without one, a seed drawn from ``env.np_random``; else ``None`` (the
    core's next episode). Expects ``env._started`` (False until the first reset)."""
    gym.Env.reset(env, seed=seed)
    if seed is None and not env._started:
        seed = int(env.np_random.integers(0, 2**63))
    env._started = True
    return seed


def _rebuild_env(config_json: str, kwargs: dict[str, Any]) -> LaneChangeEnv:
    import json

    return LaneChangeEnv(json.loads(config_json), **kwargs)
