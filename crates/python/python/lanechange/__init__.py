"""lanechange: discretionary lane changes as a Gymnasium environment.

The embedded simulator (SUMO-exact Krauss traffic in Rust) runs an environment step in about a
microsecond and has the paper's hybrid action (keep/change plus a continuous acceleration).
The two controllers of Lin, Liu and Zheng (2024, *Machines*), TLACC (MPC) and PASAC, act from
Python as they do in the Rust workspace, and PASAC trains from Python with the Rust loop.

>>> import lanechange
>>> env = lanechange.LaneChangeEnv()
>>> obs, info = env.reset(seed=7)
>>> mpc = lanechange.TlaccPolicy()
>>> obs, reward, terminated, truncated, info = env.step(mpc.act(info["state"]))
"""

from __future__ import annotations

import gymnasium as _gym

from ._config import env_config
from ._lanechange import (
    OBS_DIM,
    STATE_DIM,
    SimulationError,
    episode_seed,
    training_episode_seed,
)
from .env import LaneChangeEnv
from .hybrid import HardMoveEnv, PlatformEnv
from .policies import EnsemblePolicy, PasacPolicy, TlaccPolicy
from .training import train
from .vector import LaneChangeVectorEnv

__version__ = "0.1.0"

#: The components of ``info["state"]``.
STATE_FIELDS = (
    "d_p", "d_f", "d_tp", "d_tf", "v_tp", "v_tf", "v_ego", "a_ego", "v_p", "v_f",
    "jerk", "target_lane", "speed_cap",
)

ENV_ID = "lanechange/LaneChange-v0"
#: Platform and Hard Move (``n_actuators`` as an argument), the Rust ports.
PLATFORM_ID = "lanechange/Platform-v0"
HARD_MOVE_ID = "lanechange/HardMove-v0"


def _register_envs() -> None:
    if ENV_ID in _gym.registry:
        return
    _gym.register(
        id=ENV_ID,
        entry_point="lanechange.env:LaneChangeEnv",
        vector_entry_point="lanechange.vector:LaneChangeVectorEnv",
    )
    # The ports truncate episodes themselves (Platform after 200 actions by default, Hard Move
    # after 30 steps), so no TimeLimit wrapper is added.
    _gym.register(id=PLATFORM_ID, entry_point="lanechange.hybrid:PlatformEnv")
    _gym.register(id=HARD_MOVE_ID, entry_point="lanechange.hybrid:HardMoveEnv")


_register_envs()

__all__ = [
    "ENV_ID",
    "EnsemblePolicy",
    "HARD_MOVE_ID",
    "HardMoveEnv",
    "LaneChangeEnv",
    "LaneChangeVectorEnv",
    "OBS_DIM",
    "PLATFORM_ID",
    "PasacPolicy",
    "PlatformEnv",
    "STATE_DIM",
    "STATE_FIELDS",
    "SimulationError",
    "TlaccPolicy",
    "env_config",
    "episode_seed",
    "train",
    "training_episode_seed",
]
