"""Platform and Hard Move, the field's hybrid-action benchmarks, as Gymnasium environments.

Both are the Rust ports of ``crates/hybrid-envs``, which reproduce the originals step by step
(gym-platform's Platform to 1e-9, HyAR's Hard Move to 1e-12; ``tests/test_hybrid.py`` replays the
recordings through this API).

>>> import gymnasium as gym, lanechange
>>> env = gym.make("lanechange/HardMove-v0", n_actuators=4)
>>> obs, info = env.reset(seed=1)
>>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _lanechange
from .env import seed_for_reset


def _split(action: Any) -> tuple[int, Any]:
    k, params = action
    return int(k), params


class PlatformEnv(gym.Env):
    """Platform (Masson et al., 2016): run, hop or leap across three platforms, avoiding enemies.

    Action: ``Tuple(Discrete(3), Tuple(Box(0, 30, (1,)), Box(0, 720, (1,)), Box(0, 430, (1,))))``,
    gym-platform's layout: the discrete action ``k`` and one parameter per action, of which
    ``params[k]`` is used (a plain float is taken as that parameter). Observation: the port's
    nine scaled values (float64). Episodes end at the goal or a fall (terminated) or after
    ``max_episode_steps`` actions (truncated; gym-platform registers 200). ``info["substeps"]``:
    the simulation sub-steps the action lasted.

    ``reset(seed=s)`` seeds the dynamics' normal draws; ``reset(options={"recorded_noise":
    True})`` takes them instead from ``inject_noise(draws)`` (the hook that replays a recording).
    """

    metadata = {"render_modes": []}

    def __init__(self, max_episode_steps: int | None = 200) -> None:
        self._core = _lanechange.PlatformCore(0, max_episode_steps)
        low, high = _lanechange.PlatformCore.parameter_bounds()
        self.action_space = spaces.Tuple((
            spaces.Discrete(3),
            spaces.Tuple(tuple(
                spaces.Box(np.float32(lo), np.float32(hi), (1,), np.float32)
                for lo, hi in zip(low, high)
            )),
        ))
        n = _lanechange.PlatformCore.obs_dim()
        self.observation_space = spaces.Box(-np.inf, np.inf, (n,), np.float64)
        self._started = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        seed = seed_for_reset(self, seed)
        recorded = bool((options or {}).get("recorded_noise", False))
        return self._core.reset(seed, recorded), {}

    def inject_noise(self, draws: Any) -> None:
        """Appends ``draws`` to the recorded normal draws (after ``reset(options={"recorded_noise":
        True})``): the dynamics take them, in order, instead of drawing."""
        self._core.inject_noise([float(x) for x in draws])

    def step(
        self, action: Any
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        k, params = _split(action)
        param = params if np.isscalar(params) else np.asarray(params[k]).reshape(-1)[0]
        obs, reward, terminal, truncated, substeps = self._core.step(k, float(param))
        return obs, reward, terminal, truncated, {"substeps": substeps}


class HardMoveEnv(gym.Env):
    """Hard Move (Li et al., HyAR, ICLR 2022): steer a point to a target with ``n_actuators``
    actuators; ``2^n`` discrete patterns, each with its own parameter in ``[-1, 1]``.

    Action: ``Tuple(Discrete(2^n), Box(-1, 1, (2^n,)))``: the pattern ``k`` and the parameters of
    every pattern, of which ``params[k]`` is used (a plain float is taken as that parameter).
    Observation: the port's four values (float64). Terminated on success, truncated after 30
    steps. ``info["success"]``, ``info["agent_pos"]``, ``info["agent_vel"]``.

    ``reset(seed=s)`` seeds the draws of the start positions; ``reset(options={"agent": (x, y),
    "target": (x, y)})`` starts at given positions (the replay of a recording).
    """

    metadata = {"render_modes": []}

    def __init__(self, n_actuators: int = 4) -> None:
        self._core = _lanechange.HardMoveCore(int(n_actuators), 0)
        k = self._core.num_actions
        self.action_space = spaces.Tuple((
            spaces.Discrete(k),
            spaces.Box(np.float32(-1.0), np.float32(1.0), (k,), np.float32),
        ))
        self.observation_space = spaces.Box(-np.inf, np.inf, (4,), np.float64)
        self._started = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        seed = seed_for_reset(self, seed)
        options = options or {}
        agent, target = options.get("agent"), options.get("target")
        if (agent is None) != (target is None):
            raise ValueError("give both options['agent'] and options['target'], or neither")
        if agent is not None:
            agent = tuple(float(x) for x in agent)
            target = tuple(float(x) for x in target)
        obs = self._core.reset(seed, agent, target)
        return obs, self._info(False)

    def _info(self, success: bool) -> dict[str, Any]:
        return {
            "success": success,
            "agent_pos": np.array(self._core.agent_pos),
            "agent_vel": np.array(self._core.agent_vel),
        }

    def step(
        self, action: Any
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        k, params = _split(action)
        param = params if np.isscalar(params) else np.asarray(params).reshape(-1)[k]
        obs, reward, success, truncated = self._core.step(k, float(param))
        return obs, reward, success, truncated, self._info(success)
