"""Bad input from Python is an exception with a message, never a Rust panic (pyo3 raises those
as PanicException, a BaseException) or a crash."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import lanechange
from conftest import short_config

EXPECTED = (ValueError, TypeError, RuntimeError, OSError)


def raises_cleanly(f, *args):
    try:
        f(*args)
    except EXPECTED as e:
        assert str(e), "an exception without a message"
        return e
    except BaseException as e:  # a PanicException lands here
        pytest.fail(f"{type(e).__name__}: {e}")
    pytest.fail("no exception")


BAD_HYBRID = [
    None, 1, 1.0, "keep", (0,), (0, 1, 2), (2, np.array([0.0])), (-1, np.array([0.0])),
    (0.5, np.array([0.0])), (0, np.array([np.nan])), (0, np.array([np.inf])),
    (0, np.array([0.0, 1.0])), (0, np.zeros((1, 1))), (0, "x"), (0, np.array(["a"])),
    (np.float64(1.0), np.array([0.0])), (0, None),
]


@pytest.mark.parametrize("action", BAD_HYBRID, ids=range(len(BAD_HYBRID)))
def test_bad_hybrid_actions(action):
    env = lanechange.LaneChangeEnv()
    env.reset(seed=1)
    raises_cleanly(env.step, action)
    env.step((0, np.array([0.0])))  # the env is still usable


@pytest.mark.parametrize(
    "mode, action",
    [
        ("box", np.array([0.0])), ("box", np.array([np.nan, 0.0])), ("box", "ab"),
        ("box", np.zeros((2, 1))), ("discrete", 18), ("discrete", -1), ("discrete", 1.0),
        ("discrete", "3"), ("discrete", np.array([1, 2])),
    ],
)
def test_bad_box_and_discrete_actions(mode, action):
    env = lanechange.LaneChangeEnv(action_mode=mode)
    env.reset(seed=1)
    raises_cleanly(env.step, action)


def test_stepping_before_reset_and_after_the_end():
    env = lanechange.LaneChangeEnv(short_config(0.5))
    e = raises_cleanly(env.step, (0, np.array([0.0])))
    assert "reset" in str(e)
    env.reset(seed=1)
    for _ in range(5):
        env.step((0, np.array([0.0])))
    e = raises_cleanly(env.step, (0, np.array([0.0])))
    assert isinstance(e, RuntimeError) and "reset" in str(e)


@pytest.mark.parametrize(
    "actions",
    [
        (np.zeros(3, np.int64), np.zeros((3, 1))),
        (np.zeros(4, np.float64), np.zeros((4, 1))),
        (np.array([0, 1, 2, 0]), np.zeros((4, 1))),
        (np.zeros(4, np.int64), np.full((4, 1), np.nan)),
        (np.zeros(4, np.int64), np.zeros(4)),
        np.zeros((4, 2)),
        "x",
    ],
)
def test_bad_vector_actions(actions):
    vec = lanechange.LaneChangeVectorEnv(4)
    vec.reset(seed=0)
    raises_cleanly(vec.step, actions)


def test_unreadable_checkpoints(tmp_path):
    raises_cleanly(lanechange.PasacPolicy.load, tmp_path / "missing.pasac")
    garbage = tmp_path / "garbage.pasac"
    garbage.write_bytes(b"not a checkpoint" * 10)
    raises_cleanly(lanechange.PasacPolicy.load, garbage)
    empty = tmp_path / "empty.pasac"
    empty.write_bytes(b"")
    raises_cleanly(lanechange.PasacPolicy.load, empty)
    # Ensemble manifests: a missing member, no member, an unknown field or combination.
    for i, text in enumerate([
        'members = ["nowhere/final.pasac"]\n',
        "members = []\n",
        'members = ["a.pasac"]\nvote = "all"\n',
        'members = ["a.pasac"]\naccel = "max"\n',
        "not toml at all [",
    ]):
        manifest = tmp_path / f"bad{i}.toml"
        manifest.write_text(text)
        raises_cleanly(lanechange.PasacPolicy.load, manifest)
    raises_cleanly(lanechange.EnsemblePolicy.load, tmp_path / "missing.toml")


def test_bad_states_for_the_policies(root):
    mpc = lanechange.TlaccPolicy()
    pasac = lanechange.PasacPolicy.load(root / "checkpoints/seed1/final.pasac")
    good = lanechange.LaneChangeEnv().reset(seed=1)[1]["state"]
    for p in (mpc, pasac):
        for bad in (good[:5], np.full(13, np.nan), np.array(["a"] * 13), good.reshape(1, 13)):
            raises_cleanly(p.act, bad)
        raises_cleanly(p.act_batch, good)
        raises_cleanly(p.act_batch, np.zeros((2, 12)))
    raises_cleanly(mpc.act_batch, np.stack([good, good]), np.array([True]))


def test_bad_constructor_arguments():
    raises_cleanly(lambda: lanechange.LaneChangeEnv(action_mode="continuous"))
    raises_cleanly(lambda: lanechange.LaneChangeEnv(action_mode="discrete", accel_bins=1))
    raises_cleanly(lambda: lanechange.LaneChangeEnv(observation="pixels"))
    raises_cleanly(lambda: lanechange.LaneChangeEnv(42))
    raises_cleanly(lambda: lanechange.LaneChangeEnv("/no/such/config.toml"))
    raises_cleanly(lambda: lanechange.LaneChangeVectorEnv(0))
    raises_cleanly(lambda: lanechange.LaneChangeVectorEnv(2, num_threads=0))
    raises_cleanly(lambda: lanechange.LaneChangeVectorEnv(2, autoreset_mode="Sometimes"))
    raises_cleanly(lambda: lanechange.LaneChangeEnv(density=-1.0))
    raises_cleanly(lambda: lanechange.LaneChangeEnv(density=float("nan")))


@settings(max_examples=200, deadline=None)
@given(
    k=st.one_of(st.integers(-5, 5), st.floats(allow_nan=True), st.none(), st.text(max_size=2)),
    a=st.one_of(
        st.floats(allow_nan=True, allow_infinity=True),
        st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=3),
        st.none(),
    ),
)
def test_any_hybrid_action_steps_or_raises_cleanly(k, a):
    env = lanechange.LaneChangeEnv()
    env.reset(seed=2)
    try:
        obs, r, *_ = env.step((k, np.asarray(a) if isinstance(a, list) else a))
    except EXPECTED:
        return
    assert np.isfinite(r) and np.all(np.isfinite(obs))


def test_environments_pickle():
    env = lanechange.LaneChangeEnv(short_config(3.0), action_mode="box")
    env2 = pickle.loads(pickle.dumps(env))
    assert env2.config == env.config and env2.action_space == env.action_space
    np.testing.assert_array_equal(env.reset(seed=8)[0], env2.reset(seed=8)[0])
    vec = lanechange.LaneChangeVectorEnv(3, num_threads=2)
    vec2 = pickle.loads(pickle.dumps(vec))
    np.testing.assert_array_equal(vec.reset(seed=8)[0], vec2.reset(seed=8)[0])
