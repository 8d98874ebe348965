"""The Python examples run end to end: SB3 SAC for 2,000 steps, a local Ray sweep of 2 tiny
trials. Skipped when SB3 or Ray is not installed, unless LANECHANGE_REQUIRE_EXAMPLES=1 (as
`.ci/run` sets), which makes a missing package a failure."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys

import pytest

REQUIRE = os.environ.get("LANECHANGE_REQUIRE_EXAMPLES") == "1"


def need(module: str) -> None:
    if importlib.util.find_spec(module) is None:
        if REQUIRE:
            pytest.fail(f"{module} is not installed (LANECHANGE_REQUIRE_EXAMPLES=1)")
        pytest.skip(f"{module} is not installed")


def run(root, *args, timeout):
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")
    env.pop("RAY_ADDRESS", None)
    p = subprocess.run(
        [sys.executable, *args], cwd=root, env=env, capture_output=True, text=True,
        timeout=timeout,
    )
    assert p.returncode == 0, p.stderr[-3000:]
    return [json.loads(line) for line in p.stdout.splitlines() if line.startswith("{")]


def test_sb3_sac_smoke(root):
    need("stable_baselines3")
    (out,) = run(root, "examples/python/sb3_sac.py", "--steps", "2000", "--eval-episodes", "2",
                 "--learning-starts", "200", timeout=600)
    assert out["steps"] == 2000 and out["episodes"] == 2
    assert out["reward_mean"] < 0 and out["avg_speed"] > 0


def test_ray_sweep_two_tiny_trials(root, tmp_path):
    need("ray")
    # 20 s episodes (200 steps): 500 steps finish two training episodes, so each trial makes
    # intermediate reports before its final one (the case that failed with Tune's ValueError).
    rows = run(root, "examples/python/ray_sweep.py", "--steps", "500", "--seeds", "1",
               "--actor-lr", "3e-4", "1e-3", "--eval-episodes", "2", "--report-every", "100",
               "--hidden", "16", "16", "--learning-starts", "100", "--num-cpus", "2",
               "--time-limit", "20", "--eval-seed", "777",
               "--storage", str(tmp_path), timeout=600)
    trials = [r for r in rows if "best" not in r]
    assert sorted(r["actor_lr"] for r in trials) == [3e-4, 1e-3]
    assert all(r["reports"] >= 3 for r in trials), trials
    assert all(r["eval_reward"] < 0 for r in trials)
    best = rows[-1]["best"]
    assert best["eval_reward"] == max(r["eval_reward"] for r in trials)


def test_ray_sweep_trial_whose_worker_is_killed_resumes_to_the_undisturbed_result(root, tmp_path):
    need("ray")
    common = ["--steps", "600", "--actor-lr", "3e-4", "--eval-episodes", "2",
              "--report-every", "100", "--state-every", "100", "--hidden", "16", "16",
              "--learning-starts", "100", "--num-cpus", "2", "--time-limit", "10",
              "--eval-seed", "777"]
    killed = run(root, "examples/python/ray_sweep.py", *common, "--seeds", "1", "2",
                 "--kill-seed", "1", "--kill-at", "300", "--storage", str(tmp_path / "k"),
                 timeout=600)
    undisturbed = run(root, "examples/python/ray_sweep.py", *common, "--seeds", "1",
                      "--storage", str(tmp_path / "u"), timeout=600)
    by_seed = {r["seed"]: r for r in killed if "best" not in r}
    assert sorted(by_seed) == [1, 2], killed
    assert by_seed[1]["resumed_at"] is not None, "seed 1's worker was killed and restored"
    assert by_seed[2]["resumed_at"] is None
    [clean] = [r for r in undisturbed if "best" not in r]
    assert clean["resumed_at"] is None
    assert by_seed[1]["eval_reward"] == clean["eval_reward"]

