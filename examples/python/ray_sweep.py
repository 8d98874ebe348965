#!/usr/bin/env python3
"""A Ray Tune sweep over `lanechange.train`: training seeds x a grid of actor learning rates.

    pip install "./crates/python[ray]"
    python examples/python/ray_sweep.py --steps 20000 --seeds 1 2 3 --actor-lr 3e-4 1e-3

Each trial trains PASAC with the Rust loop, reports the training episodes' mean reward to Tune
as it goes (`train_reward`), then evaluates the greedy policy on `--eval-episodes` episodes of
`compare`'s episode seeds from base `--eval-seed` (default 777, the validation traffic of the
tuning protocol in RESULTS.md; the test tables use 2024) and reports that as `eval_reward`. The
best trial is chosen on `eval_reward` at the end: Tune's `TuneConfig(metric=...)` would demand
the metric in every intermediate report, which only the last one has.

A trial survives its worker: every report carries a Tune checkpoint of the trial's folder (its
newest two training states, written every `--state-every` steps, with the config and the log),
and a trial whose worker dies is restarted by Tune (`FailureConfig(max_failures=--max-failures)`)
from that checkpoint, where `lanechange.train(..., resume=True)` goes on bit for bit: its final
result is an undisturbed run's. `--kill-seed S --kill-at STEP` kills the worker of seed S's
first attempt at STEP (with SIGKILL), which the tests use to show it.

Without `RAY_ADDRESS` it starts a local Ray; with
it, it joins that cluster and ships the wheel given by `--wheel` (build one with
`maturin build --release -m crates/python/Cargo.toml`, it lands in `target/wheels/`) through
Ray's `runtime_env`, so the workers need nothing preinstalled. Usage statistics stay off unless
`RAY_USAGE_STATS_ENABLED` says otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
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
    restored = tune.get_checkpoint()
    if restored is not None:
        with restored.as_directory() as d:
            shutil.copytree(d, out_dir, dirs_exist_ok=True)
    kill = restored is None and config["kill_seed"] == config["seed"]

    def report(m: dict) -> None:
        metrics = {"step": m["step"]}
        if m["mean_episode_reward"] is not None:
            metrics["train_reward"] = m["mean_episode_reward"]
        if any(out_dir.glob("train_state_*.pstate")):
            # Training waits while this runs, so the folder is consistent as Tune copies it.
            tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(str(out_dir)))
            if kill and m["step"] >= config["kill_at"]:
                os.kill(os.getpid(), signal.SIGKILL)
        else:
            tune.report(metrics)

    out = lanechange.train(
        train_cfg, steps=config["steps"], seed=config["seed"], out_dir=out_dir,
        callback=report, every=config["report_every"], resume=True,
        state_every=config["state_every"],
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
    tune.report({"step": out["steps"], "eval_reward": sum(rewards) / len(rewards), "done": True,
                 "resumed_at": out["resumed_at"]})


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
    ap.add_argument("--state-every", type=int, default=10_000,
                    help="a training state (and so a Tune checkpoint) every this many steps")
    ap.add_argument("--max-failures", type=int, default=2,
                    help="restarts of a trial whose worker died, from its last checkpoint")
    ap.add_argument("--kill-seed", type=int, default=None,
                    help="for the failure test: kill the worker of this seed's first attempt")
    ap.add_argument("--kill-at", type=int, default=0, help="... at this step")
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
        "state_every": args.state_every,
        "kill_seed": args.kill_seed,
        "kill_at": args.kill_at,
        "pasac": pasac,
    }
    tuner = tune.Tuner(
        tune.with_resources(trial, {"cpu": 1}),
        param_space=space,
        run_config=tune.RunConfig(
            name="lanechange_sweep",
            verbose=0,
            storage_path=str(Path(args.storage).resolve()) if args.storage else None,
            failure_config=tune.FailureConfig(max_failures=args.max_failures),
        ),
    )
    results = tuner.fit()
    rows = []
    for r in results:
        if r.error:
            raise SystemExit(f"trial failed: {r.error}")
        rows.append({"seed": r.config["seed"], "actor_lr": r.config["actor_lr"],
                     "eval_reward": r.metrics["eval_reward"],
                     "resumed_at": r.metrics.get("resumed_at"),
                     "reports": len(r.metrics_dataframe)})
    for row in sorted(rows, key=lambda x: (x["actor_lr"], x["seed"])):
        print(json.dumps(row))
    best = results.get_best_result(metric="eval_reward", mode="max")
    print(json.dumps({"best": {"seed": best.config["seed"], "actor_lr": best.config["actor_lr"],
                               "eval_reward": best.metrics["eval_reward"]}}))
    ray.shutdown()


if __name__ == "__main__":
    main()
