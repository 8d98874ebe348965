#!/usr/bin/env python3
"""Speed of the lanechange Python package (BENCHMARKS.md, "Python bindings").

    pip install ./crates/python && python scripts/bench_python.py [--quick] [--json FILE]

Measures, on this machine:
  1. one LaneChangeEnv through Python, a fixed valid action (no sampling in the timing), the
     median of single-step times (episode resets excluded);
  2. LaneChangeVectorEnv with 64 (and 256) environments, random actions drawn from numpy inside
     the timed loop, autoresets included: env steps per second on 1 and 2 threads (the median of
     3 runs, with their range);
  3. TlaccPolicy and PasacPolicy batched over 64 states: microseconds per state;
  4. highway-env's `highway-fast-v0`, when it is installed, for comparison;
  5. one PlatformEnv and one HardMoveEnv (n = 4 and 10) through Python: the median single-step
     time with a fixed valid action (resets excluded).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

import lanechange

ROOT = Path(__file__).resolve().parents[1]


def single_env(steps: int) -> dict:
    return hybrid_env(lanechange.LaneChangeEnv, (0, np.array([0.3])), steps)


def hybrid_env(make, action, steps: int) -> dict:
    """Median single-step time of `make()` under a fixed valid action, resets excluded."""
    env = make()
    env.reset(seed=0)
    step = env.step
    times = []
    clock = time.perf_counter_ns
    while len(times) < steps:
        t0 = clock()
        _, _, term, trunc, _ = step(action)
        times.append(clock() - t0)
        if term or trunc:
            env.reset()
    times.sort()
    return {
        "steps": steps,
        "median_us": statistics.median(times) / 1e3,
        "p90_us": times[int(0.9 * len(times))] / 1e3,
    }


def vector_env(num_envs: int, threads: int, batches: int) -> dict:
    vec = lanechange.LaneChangeVectorEnv(num_envs, num_threads=threads)
    rng = np.random.default_rng(0)
    vec.reset(seed=0)
    a_min, a_max = -4.5, 2.6
    for _ in range(50):  # warm up
        vec.step((rng.integers(0, 2, num_envs), rng.uniform(a_min, a_max, (num_envs, 1))))
    resets = 0
    t0 = time.perf_counter()
    for _ in range(batches):
        _, _, term, trunc, _ = vec.step(
            (rng.integers(0, 2, num_envs), rng.uniform(a_min, a_max, (num_envs, 1)))
        )
        resets += int(term.sum() + trunc.sum())
    dt = time.perf_counter() - t0
    return {
        "num_envs": num_envs,
        "threads": threads,
        "batches": batches,
        "episodes_ended": resets,
        "env_steps_per_s": num_envs * batches / dt,
    }


def repeated(run, times: int) -> dict:
    """`run()` `times` times: the median's figures, and the range of the throughput."""
    runs = sorted((run() for _ in range(times)), key=lambda r: r["env_steps_per_s"])
    out = dict(runs[len(runs) // 2])
    out["runs"] = times
    out["env_steps_per_s_min"] = runs[0]["env_steps_per_s"]
    out["env_steps_per_s_max"] = runs[-1]["env_steps_per_s"]
    return out


def policies(num: int, reps: int) -> dict:
    vec = lanechange.LaneChangeVectorEnv(num)
    _, info = vec.reset(seed=1)
    states = info["state"]
    out = {}
    mpc = lanechange.TlaccPolicy()
    pasac = lanechange.PasacPolicy.load(ROOT / "checkpoints/seed1/final.pasac")
    for name, policy in (("tlacc", mpc), ("pasac", pasac)):
        policy.act_batch(states)
        times = []
        for _ in range(reps):
            t0 = time.perf_counter_ns()
            policy.act_batch(states)
            times.append(time.perf_counter_ns() - t0)
        out[name] = {"batch": num, "us_per_state": statistics.median(times) / 1e3 / num}
    return out


def highway(steps: int) -> dict | None:
    try:
        import gymnasium as gym
        import highway_env  # noqa: F401
    except ImportError:
        return None
    env = gym.make("highway-fast-v0")
    env.reset(seed=0)
    times = []
    while len(times) < steps:
        t0 = time.perf_counter_ns()
        _, _, term, trunc, _ = env.step(1)
        times.append(time.perf_counter_ns() - t0)
        if term or trunc:
            env.reset()
    return {"steps": steps, "median_us": statistics.median(times) / 1e3}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run)")
    ap.add_argument("--json", type=Path, help="also write the figures here")
    args = ap.parse_args()
    q = args.quick
    res = {
        "single_env": single_env(2_000 if q else 200_000),
        "vector_env": [
            repeated(lambda: vector_env(n, t, (50 if q else 3_000) * 64 // n), 1 if q else 3)
            for n in (64, 256)
            for t in (1, 2)
        ],
        "policies": policies(64, 5 if q else 200),
        "highway_fast_v0": highway(20 if q else 300),
        "platform": hybrid_env(lambda: lanechange.PlatformEnv(), (0, 5.0), 2_000 if q else 100_000),
        "hard_move_n4": hybrid_env(lambda: lanechange.HardMoveEnv(4), (5, 0.5),
                                   2_000 if q else 100_000),
        "hard_move_n10": hybrid_env(lambda: lanechange.HardMoveEnv(10), (5, 0.5),
                                    2_000 if q else 100_000),
    }
    print(json.dumps(res, indent=2))
    if args.json:
        args.json.write_text(json.dumps(res, indent=2) + "\n")


if __name__ == "__main__":
    main()
