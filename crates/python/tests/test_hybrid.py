"""Platform and Hard Move from Python: Gymnasium's checks, seeding, and the recorded episodes of
the original environments replayed through the Python API to the Rust ports' tolerances."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lanechange

DATA = Path(__file__).resolve().parents[2] / "hybrid-envs" / "tests" / "data"


@pytest.mark.parametrize("env_id,kwargs", [
    (lanechange.PLATFORM_ID, {}),
    (lanechange.HARD_MOVE_ID, {"n_actuators": 4}),
    (lanechange.HARD_MOVE_ID, {"n_actuators": 8}),
])
def test_check_env_and_seeding(env_id, kwargs):
    env = gym.make(env_id, **kwargs)
    check_env(env.unwrapped, skip_render_check=True)

    def run(seed):
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        for _ in range(15):
            obs, r, term, trunc, _ = env.step(env.action_space.sample())
            out.append(np.append(obs, r))
            if term or trunc:
                break
        return out

    a, b = run(3), run(3)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))


def test_platform_replays_the_original_to_1e_9():
    ref = json.loads((DATA / "platform_reference.json").read_text())
    assert ref["env"] == "platform"
    env = lanechange.PlatformEnv(max_episode_steps=None)
    worst, steps = 0.0, 0
    for ep in ref["episodes"]:
        obs, _ = env.reset(options={"recorded_noise": True})
        worst = max(worst, float(np.max(np.abs(obs - ep["init_obs"]))))
        for st in ep["steps"]:
            env.inject_noise(st["noise"])
            k, p = st["action"]
            obs, r, term, trunc, info = env.step((k, p))
            steps += 1
            worst = max(worst, float(np.max(np.abs(obs - st["obs"]))), abs(r - st["reward"]))
            assert term == st["terminal"] and info["substeps"] == st["substeps"]
    assert steps > 100
    assert worst <= 1e-9, worst


def test_hard_move_replays_the_original_to_1e_12():
    ref = json.loads((DATA / "hard_move_reference.json").read_text())
    worst, steps = 0.0, 0
    envs: dict[int, lanechange.HardMoveEnv] = {}
    for ep in ref["episodes"]:
        n = ep["n_actuators"]
        env = envs.setdefault(n, lanechange.HardMoveEnv(n_actuators=n))
        obs, _ = env.reset(options={"agent": ep["agent_pos"], "target": ep["target_pos"]})
        worst = max(worst, float(np.max(np.abs(obs - ep["init_obs"]))))
        for st in ep["steps"]:
            k, p = st["action"]
            obs, r, term, trunc, info = env.step((k, p))
            steps += 1
            diffs = [np.abs(obs - st["obs"]), [abs(r - st["reward"])],
                     np.abs(info["agent_pos"] - st["agent_pos"]),
                     np.abs(info["agent_vel"] - st["agent_vel"])]
            worst = max(worst, max(float(np.max(d)) for d in diffs))
            assert term == st["success"]
    assert steps > 100
    assert worst <= 1e-12, worst


def test_bad_actions_and_options_raise():
    env = lanechange.HardMoveEnv(n_actuators=2)
    env.reset(seed=1)
    with pytest.raises(ValueError):
        env.step((99, 0.5))
    with pytest.raises(ValueError, match="both"):
        env.reset(options={"agent": (0.0, 0.0)})
    p = lanechange.PlatformEnv()
    p.reset(seed=1)
    with pytest.raises(ValueError, match="recorded"):
        p.inject_noise([0.1])
    with pytest.raises(ValueError):
        p.step((5, 1.0))
