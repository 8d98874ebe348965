"""The paper's two controllers from Python: TLACC (the MPC) and a trained PASAC policy.

Both act on the float64 state vector the environments put in ``info["state"]`` (eq. 11 raw,
jerk, target lane or -1, safe-speed cap or +inf: what the MPC needs beyond the float32
observation) and return the hybrid action ``(k, array([accel]))``; the batched forms take an
``(N, 13)`` array and return ``(k (N,), accel (N, 1))``, the vector env's hybrid action.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Mapping, Union

import numpy as np

from . import _lanechange
from ._config import ConfigLike, env_config_json

StateLike = Union[np.ndarray, Mapping[str, Any]]


def _state(x: StateLike) -> np.ndarray:
    if isinstance(x, Mapping):
        x = x["state"]
    a = np.asarray(x)
    if a.dtype.kind not in "fiu":
        raise ValueError(f"a state must be floats, got dtype {a.dtype}")
    return np.ascontiguousarray(a, dtype=np.float64)


def _states(x: StateLike) -> np.ndarray:
    a = _state(x)
    if a.ndim != 2:
        raise ValueError(f"states must have shape (N, {_lanechange.STATE_DIM}), got {a.shape}")
    return a


def _mask(m: Any, n: int) -> np.ndarray | None:
    if m is None:
        return None
    a = np.asarray(m)
    if a.dtype != np.bool_ or a.shape != (n,):
        raise ValueError(f"episode_start must be a bool array of shape ({n},), got {a.dtype} {a.shape}")
    return np.ascontiguousarray(a)


class TlaccPolicy:
    """TLACC (Algorithm 2) on the environment config's reward, horizon and readings.

    Call :meth:`reset` at the start of every episode (it forgets the last lane change, which the
    policy's minimum interval between changes uses); :meth:`act_batch` resets the rows whose
    ``episode_start`` is set.
    """

    def __init__(self, config: ConfigLike = None, *, density: float | None = None) -> None:
        self._core = _lanechange.TlaccCore(env_config_json(config, density))

    def reset(self) -> None:
        """Starts a new episode for :meth:`act`."""
        self._core.reset()

    def act(self, state: StateLike) -> tuple[int, np.ndarray]:
        """The action for one state vector (or an ``info`` dict holding one)."""
        return self._core.act(_state(state))

    def act_batch(
        self, states: StateLike, episode_start: Any = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The actions for ``(N, 13)`` states (or a vector env's ``info``, whose
        ``episode_start`` is then used unless given)."""
        if episode_start is None and isinstance(states, Mapping):
            episode_start = states.get("episode_start")
        s = _states(states)
        return self._core.act_batch(s, _mask(episode_start, s.shape[0]))

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild_tlacc, (self._core.config_json,))


def _rebuild_tlacc(config_json: str) -> TlaccPolicy:
    return TlaccPolicy(json.loads(config_json))


class PasacPolicy:
    """A trained PASAC agent acting deterministically (the mean acceleration, the argmax
    weight), as ``compare`` evaluates it. Load with :meth:`load`."""

    def __init__(self, core: Any) -> None:
        self._core = core

    @classmethod
    def load(cls, path: str | os.PathLike[str], config: ConfigLike = None) -> "PasacPolicy":
        """Loads a checkpoint written by the Rust side (``final.pasac``), fed as ``compare``
        feeds it: what only the learner sees (its observation reading, its action reading, its
        hold after a lane change, its steps per decision) comes from the ``train_config.json``
        beside the checkpoint when there is one. The environment (the decoder's limits and, for
        a policy correcting the MPC, the MPC's settings) comes from ``config``, else from that
        ``train_config.json``, else the default; without a ``train_config.json`` the observation
        reading is ``config``'s too. An ensemble's
        manifest (a ``.toml`` file, as ``compare --checkpoint`` reads it) loads as an
        :class:`EnsemblePolicy`."""
        p = Path(path)
        if p.suffix == ".toml":
            return EnsemblePolicy.load(p, config)
        if config is None:
            beside = p.parent / "train_config.json"
            if beside.is_file():
                config = json.loads(beside.read_text())["env"]
        return cls(_lanechange.PasacCore.load(os.fspath(p), env_config_json(config)))

    def reset(self) -> None:
        """Starts an episode: forgets the last lane change and the decision in progress, for a
        policy trained with a hold after lane changes (``change_hold_s``) or deciding every few
        steps (``decision_steps``); otherwise the policy keeps no state."""
        self._core.reset()

    def act(self, state: StateLike) -> tuple[int, np.ndarray]:
        """The action for one state vector (or an ``info`` dict holding one)."""
        return self._core.act(_state(state))

    def act_batch(
        self, states: StateLike, episode_start: Any = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The actions for ``(N, 13)`` states (``episode_start`` is ignored)."""
        return self._core.act_batch(_states(states))

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild_pasac, (self._core.checkpoint_bytes(), self._core.config_json,
                                 self._core.learner_json))


def _rebuild_pasac(data: bytes, config_json: str, learner_json: str = "") -> PasacPolicy:
    return PasacPolicy(_lanechange.PasacCore.from_bytes(data, config_json, learner_json))


class EnsemblePolicy(PasacPolicy):
    """Several PASAC checkpoints acting as one, as ``compare`` evaluates an ensemble's manifest
    (``members = [...]`` relative to the manifest's folder, ``accel = "median"`` or ``"mean"``):
    every member acts on the same state, the command is the median (or mean) of their
    accelerations and the lane changes when more than half of them ask for it. Load with
    :meth:`load` (or :meth:`PasacPolicy.load` on a ``.toml`` file)."""

    @classmethod
    def load(cls, path: str | os.PathLike[str], config: ConfigLike = None) -> "EnsemblePolicy":
        """Loads the manifest at ``path`` and its members, each fed as the ``train_config.json``
        beside it says (:meth:`PasacPolicy.load`), in the environment ``config`` (without it,
        the first member's training environment)."""
        config_json = None if config is None else env_config_json(config)
        return cls(_lanechange.EnsembleCore.load(os.fspath(path), config_json))

    def __len__(self) -> int:
        """The number of members."""
        return len(self._core)

    @property
    def combine(self) -> str:
        """How the members' accelerations are combined: ``"median"`` or ``"mean"``."""
        return self._core.combine

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild_ensemble, (self._core.member_parts(), self._core.config_json,
                                    self._core.combine))


def _rebuild_ensemble(members: list[tuple[bytes, str]], config_json: str,
                      combine: str) -> EnsemblePolicy:
    return EnsemblePolicy(_lanechange.EnsembleCore.from_parts(members, config_json, combine))
