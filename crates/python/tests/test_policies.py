"""The controllers from Python reproduce `compare`'s per-episode results (results/results.json,
the committed Table 3 run; results/ensemble-row/ for an ensemble's manifest), and their batched
forms agree with the single ones."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest

import lanechange



@pytest.fixture(scope="module")
def table3(root):
    data = json.loads((root / "results" / "results.json").read_text())
    return data["settings"]["env"], data["episodes"]


def run(env, policy, seed):
    obs, info = env.reset(seed=seed)
    policy.reset()
    total, speed, steps, changes = 0.0, 0.0, 0, 0
    while True:
        obs, r, term, trunc, info = env.step(policy.act(info["state"]))
        total += r
        speed += info["state"][6]
        steps += 1
        changes += info["lane_changed"]
        if term or trunc:
            return dict(
                steps=steps, total_reward=total, avg_speed=speed / steps,
                lane_changes=changes, collided=info["collision"], truncated=trunc,
            )


def check(rows, env, policy):
    for row in rows:
        got = run(env, policy, row["seed"])
        for key, value in got.items():
            assert value == row[key], (row["seed"], key, value, row[key])


@pytest.mark.parametrize("density", [0.11, 0.05, 0.2])
def test_tlacc_from_python_gives_compares_episodes(table3, density):
    env_cfg, episodes = table3
    rows = [e for e in episodes if e["controller"] == "tlacc" and e["density"] == density]
    env = lanechange.LaneChangeEnv(env_cfg, density=density)
    assert len(rows) == 100
    check(rows, env, lanechange.TlaccPolicy(env_cfg, density=density))


@pytest.mark.parametrize("density", [0.11, 0.05, 0.2])
def test_pasac_from_python_gives_compares_episodes(table3, root, density):
    env_cfg, episodes = table3
    for ckpt in (f"checkpoints/seed{s}/final.pasac" for s in (1, 2, 3)):
        rows = [
            e for e in episodes
            if e["controller"] == "pasac" and e["density"] == density and e["checkpoint"] == ckpt
        ]
        assert len(rows) == 100
        env = lanechange.LaneChangeEnv(env_cfg, density=density)
        check(rows, env, lanechange.PasacPolicy.load(root / ckpt, env_cfg))


@pytest.mark.parametrize("density", [0.11, 0.05, 0.2])
def test_tuned_pasac_from_python_gives_compares_episodes(table3, root, density):
    # The tuned row is fed as it was trained: the centred observation, the action as a
    # correction of the MPC, a decision every 3 steps and the 6 s hold, all from its
    # train_config.json.
    env_cfg, episodes = table3
    # The row's first checkpoint, as compare evaluated it.
    ckpt = min(e["checkpoint"] for e in episodes if e["controller"] == "pasac-tuned")
    rows = [
        e for e in episodes
        if e["controller"] == "pasac-tuned" and e["density"] == density and e["checkpoint"] == ckpt
    ]
    assert len(rows) == 100
    env = lanechange.LaneChangeEnv(env_cfg, density=density)
    policy = lanechange.PasacPolicy.load(root / ckpt)
    check(rows, env, policy)
    q = pickle.loads(pickle.dumps(policy))
    check(rows[:3], env, q)
    state = env.reset(seed=1)[1]["state"]
    with pytest.raises(ValueError, match="change_hold_s"):
        policy.act_batch(np.stack([state, state]))


def test_regression_a_config_given_to_load_does_not_replace_the_learners_observation(table3, root):
    # PasacPolicy.load(path, config) used to feed the policy config's observation reading: a
    # policy trained on the centred reading, loaded with the evaluation environment's config
    # (the default reading), drove off the set speed. What only the learner sees comes from its
    # train_config.json, as compare feeds it.
    env_cfg, episodes = table3
    ckpt = min(e["checkpoint"] for e in episodes if e["controller"] == "pasac-tuned")
    rows = [
        e for e in episodes
        if e["controller"] == "pasac-tuned" and e["density"] == 0.11 and e["checkpoint"] == ckpt
    ][:5]
    assert env_cfg["obs"].get("reading", "scaled") != "centred"
    env = lanechange.LaneChangeEnv(env_cfg, density=0.11)
    check(rows, env, lanechange.PasacPolicy.load(root / ckpt, env_cfg))


def test_a_policy_deciding_every_3_steps_gives_compares_episodes(root):
    # Round 3's row decides every 3 steps (decision_steps in its train_config.json): from
    # Python it holds each decision as compare did (results/tuned-round3/).
    data = json.loads((root / "results" / "tuned-round3" / "results.json").read_text())
    env_cfg, episodes = data["settings"]["env"], data["episodes"]
    ckpt = min(e["checkpoint"] for e in episodes if e["controller"] == "pasac-tuned-r3")
    rows = [
        e for e in episodes
        if e["controller"] == "pasac-tuned-r3" and e["density"] == 0.11 and e["checkpoint"] == ckpt
    ][:10]
    assert len(rows) == 10
    env = lanechange.LaneChangeEnv(env_cfg, density=0.11)
    policy = lanechange.PasacPolicy.load(root / ckpt)
    check(rows, env, policy)
    check(rows[:2], env, pickle.loads(pickle.dumps(policy)))
    state = env.reset(seed=1)[1]["state"]
    with pytest.raises(ValueError, match="decision_steps"):
        policy.act_batch(np.stack([state, state]))


@pytest.mark.parametrize("density,n", [(0.11, 20), (0.05, 5), (0.2, 5)])
def test_an_ensemble_from_python_gives_compares_episodes(root, density, n):
    # The pasac-ens3 row's first seed (results/ensemble-row/): three t68 runs on the mean of
    # their commands, each member fed as its own train_config.json says, as compare fed them.
    data = json.loads((root / "results" / "ensemble-row" / "results.json").read_text())
    env_cfg, episodes = data["settings"]["env"], data["episodes"]
    manifest = "checkpoints/ens3/seed1.toml"
    rows = [
        e for e in episodes
        if e["controller"] == "pasac-ens3" and e["density"] == density
        and e["checkpoint"] == manifest
    ][:n]
    assert len(rows) == n
    env = lanechange.LaneChangeEnv(env_cfg, density=density)
    policy = lanechange.PasacPolicy.load(root / manifest)
    assert isinstance(policy, lanechange.EnsemblePolicy)
    assert (len(policy), policy.combine) == (3, "mean")
    check(rows, env, policy)
    check(rows[:2], env, pickle.loads(pickle.dumps(policy)))
    check(rows[:2], env, lanechange.EnsemblePolicy.load(root / manifest, env_cfg))
    # Its members hold after a lane change and decide every 3 steps.
    state = env.reset(seed=1)[1]["state"]
    with pytest.raises(ValueError, match="change_hold_s"):
        policy.act_batch(np.stack([state, state]))


def test_an_ensemble_of_one_acts_as_its_member(root, tmp_path):
    # A one-member ensemble's median and mean are the member's own command and its majority is
    # the member's own decision; batching works for members that keep no state.
    (tmp_path / "one.toml").write_text(
        f'members = ["{(root / "checkpoints/seed2/final.pasac").as_posix()}"]\n'
    )
    one = lanechange.EnsemblePolicy.load(tmp_path / "one.toml")
    alone = lanechange.PasacPolicy.load(root / "checkpoints/seed2/final.pasac")
    assert (len(one), one.combine) == (1, "median")
    env = lanechange.LaneChangeEnv()
    _, info = env.reset(seed=9)
    states = []
    for _ in range(60):
        k1, a1 = one.act(info)
        k2, a2 = alone.act(info)
        assert k1 == k2 and (a1 == a2).all()
        states.append(info["state"])
        _, _, term, trunc, info = env.step((k1, a1))
        assert not (term or trunc)
    k, a = one.act_batch(np.stack(states))
    kb, ab = alone.act_batch(np.stack(states))
    assert (k == kb).all() and (a == ab).all()


def test_batched_policies_match_the_single_ones(root):
    vec = lanechange.LaneChangeVectorEnv(6)
    obs, info = vec.reset(seed=20)
    mpc_batch = lanechange.TlaccPolicy()
    singles = [lanechange.TlaccPolicy() for _ in range(6)]
    pasac = lanechange.PasacPolicy.load(root / "checkpoints/seed1/final.pasac")
    for t in range(80):
        k, a = mpc_batch.act_batch(info)
        for i, p in enumerate(singles):
            if info["episode_start"][i]:
                p.reset()
            ks, as_ = p.act(info["state"][i])
            assert (ks, as_[0]) == (k[i], a[i, 0])
        pk, pa = pasac.act_batch(info["state"])
        assert (pasac.act(info["state"][3])[1] == pa[3]).all()
        assert k.dtype == np.int64 and a.shape == (6, 1)
        obs, r, term, trunc, info = vec.step((k, a))


def test_policies_pickle(root):
    s = lanechange.LaneChangeEnv().reset(seed=4)[1]["state"]
    for p in (lanechange.TlaccPolicy(density=0.2),
              lanechange.PasacPolicy.load(root / "checkpoints/seed3/final.pasac")):
        q = pickle.loads(pickle.dumps(p))
        k1, a1 = p.act(s)
        k2, a2 = q.act(s)
        assert k1 == k2 and (a1 == a2).all()
