#!/usr/bin/env python3
"""A Ray Tune sweep over `lanechange.train`: training seeds x a grid of actor learning rates.

    pip install "./crates/python[ray]"
    python examples/python/ray_sweep.py --steps 20000 --seeds 1 2 3 --actor-lr 3e-4 1e-3

Each trial trains PASAC with the Rust loop, reports the training episodes' mean reward to Tune
as it goes (`train_reward`), then evaluates the greedy policy on `--eval-episodes` episodes of
`compare`'s episode seeds from base `--eval-seed` (default 777, the validation traffic of the
tuning protocol in RESULTS.md; the test tables use 2024) and reports that as `eval_reward`. The
best trial is chosen on `eval_reward` at the end: Tune's `TuneConfig(metric=...)` would demand
the metric in every intermediate report, which only the last one has. Without `RAY_ADDRESS` it starts a local Ray; with
it, it joins that cluster and ships the wheel given by `--wheel` (build one with
`maturin build --release -m crates/python/Cargo.toml`, it lands in `target/wheels/`) through
Ray's `runtime_env`, so the workers need nothing preinstalled. Usage statistics stay off unless
`RAY_USAGE_STATS_ENABLED` says otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path

os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

import ray  # noqa: E402
from ray import tune  # noqa: E402


def trial(config: dict) -> None:
    import lanechange

    train_cfg = {
        "checkpoint_every": 0,
        "env": {"sim": {"flow": {"rate": config["density"]}}, **config["env"]},
        "pasac": {"actor_lr": config["actor_lr"], **config["pasac"]},
    }
    out_dir = Path(tempfile.mkdtemp(prefix="lanechange-trial-"))

    def report(m: dict) -> None:
        if m["mean_episode_reward"] is not None:
            tune.report({"step": m["step"], "train_reward": m["mean_episode_reward"]})

    out = lanechange.train(
        train_cfg, steps=config["steps"], seed=config["seed"], out_dir=out_dir,
        callback=report, every=config["report_every"],
    )
    policy = lanechange.PasacPolicy.load(out["checkpoint"])
    env = lanechange.LaneChangeEnv(density=config["density"])
    rewards = []
    for i in range(config["eval_episodes"]):
        _, info = env.reset(seed=lanechange.episode_seed(config["eval_seed"], config["density"], i))
        total = 0.0
        while True:
            _, r, term, trunc, info = env.step(policy.act(info["state"]))
            total += r
            if term or trunc:
                break
        rewards.append(total)
    tune.report({"step": out["steps"], "eval_reward": sum(rewards) / len(rewards), "done": True})


def newest_wheel() -> str | None:
    wheels = sorted(Path("target/wheels").glob("lanechange-*.whl"), key=os.path.getmtime)
    return str(wheels[-1].resolve()) if wheels else None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--actor-lr", type=float, nargs="+", default=[3e-4, 1e-3])
    ap.add_argument("--density", type=float, default=0.11)
    ap.add_argument("--eval-episodes", type=int, default=10)
    ap.add_argument("--eval-seed", type=int, default=777,
                    help="base seed of the evaluation episodes (777: validation; 2024: the test tables')")
    ap.add_argument("--time-limit", type=float, default=None,
                    help="training episodes' time limit, s (default: the environment's)")
    ap.add_argument("--report-every", type=int, default=1000)
    ap.add_argument("--hidden", type=int, nargs="+", default=None, help="PASAC's hidden widths")
    ap.add_argument("--learning-starts", type=int, default=None)
    ap.add_argument("--wheel", default=None, help="wheel shipped to a cluster (RAY_ADDRESS)")
    ap.add_argument("--num-cpus", type=int, default=None, help="local Ray's CPUs")
    ap.add_argument("--storage", default=None, help="where Tune keeps results (default ~/ray_results)")
    args = ap.parse_args()

    address = os.environ.get("RAY_ADDRESS")
    if address:
        wheel = args.wheel or newest_wheel()
        if wheel is None:
            raise SystemExit("no wheel: build one with maturin or pass --wheel")
        ray.init(address=address, runtime_env={"pip": [wheel]})
    else:
        ray.init(num_cpus=args.num_cpus, include_dashboard=False, log_to_driver=False)

    pasac = {}
    if args.hidden:
        pasac["hidden"] = args.hidden
    if args.learning_starts is not None:
        pasac["learning_starts"] = args.learning_starts
    space = {
        "seed": tune.grid_search(args.seeds),
        "actor_lr": tune.grid_search(args.actor_lr),
        "steps": args.steps,
        "density": args.density,
        "eval_episodes": args.eval_episodes,
        "eval_seed": args.eval_seed,
        "env": {"scenario": {"time_limit": args.time_limit}} if args.time_limit else {},
        "report_every": args.report_every,
        "pasac": pasac,
    }
    tuner = tune.Tuner(
        tune.with_resources(trial, {"cpu": 1}),
        param_space=space,
        run_config=tune.RunConfig(
            name="lanechange_sweep",
            verbose=0,
            storage_path=str(Path(args.storage).resolve()) if args.storage else None,
        ),
    )
    results = tuner.fit()
    rows = []
    for r in results:
        if r.error:
            raise SystemExit(f"trial failed: {r.error}")
        rows.append({"seed": r.config["seed"], "actor_lr": r.config["actor_lr"],
                     "eval_reward": r.metrics["eval_reward"],
                     "reports": len(r.metrics_dataframe)})
    for row in sorted(rows, key=lambda x: (x["actor_lr"], x["seed"])):
        print(json.dumps(row))
    best = results.get_best_result(metric="eval_reward", mode="max")
    print(json.dumps({"best": {"seed": best.config["seed"], "actor_lr": best.config["actor_lr"],
                               "eval_reward": best.metrics["eval_reward"]}}))
    ray.shutdown()


if __name__ == "__main__":
    main()
