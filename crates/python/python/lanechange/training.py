"""`train`: PASAC's Rust training loop from Python."""

from __future__ import annotations

import os
from typing import Any, Callable

from . import _lanechange
from ._config import ConfigLike, train_config_parts

Metrics = dict[str, Any]


def train(
    config: ConfigLike = None,
    steps: int | None = None,
    seed: int | None = None,
    out_dir: str | os.PathLike[str] = "runs/pasac",
    callback: Callable[[Metrics], bool | None] | None = None,
    every: int = 1000,
    resume: bool = False,
    state_every: int | None = None,
) -> dict[str, Any]:
    """Trains PASAC as the Rust ``train`` example does, with the GIL released.

    ``config`` is a training config (``TrainConfig``: ``steps``, ``seed``, ``checkpoint_every``,
    ``env``, ``pasac``, ``bootstrap_at_road_end``) as a dict or TOML path; ``steps`` and ``seed``
    override it. ``out_dir`` receives ``train_config.json``, ``train_log.csv``, periodic
    checkpoints and ``final.pasac``, the same files as the Rust side writes.

    ``callback(metrics)`` runs every ``every`` steps and at the end, with ``step``, ``episodes``,
    ``window_episodes``, ``mean_episode_reward`` (over the episodes finished since the last call,
    ``None`` if none), ``window_collisions`` and the last finished episode's ``episode_reward``,
    ``episode_steps`` and mean losses. Returning ``False`` stops training (the final checkpoint
    is still written); an exception stops it and is raised.

    A training state (``train_state_<step>.pstate``: the agent, its replay buffer, every random
    stream, the log so far) is written at the first episode end after every ``state_every``
    steps (default 10,000). ``resume=True`` goes on from the newest intact state in ``out_dir``
    with the run's own config (a ``config``, ``seed`` given must match it; a larger ``steps``
    extends it), ending with the same files, byte for byte, as a run never stopped; with no run
    in ``out_dir`` it starts one. On Ctrl-C the episode in progress is finished, a state is
    written, and ``KeyboardInterrupt`` is raised.

    Returns ``{"checkpoint", "log", "episodes", "steps", "stopped", "resumed_at", "state"}``
    (``resumed_at``: the step a resume went on from, else ``None``).
    """
    j, p = train_config_parts(config)
    return _lanechange.train(j, p, steps, seed, os.fspath(out_dir), callback, int(every),
                             bool(resume), None if state_every is None else int(state_every))
