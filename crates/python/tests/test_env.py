"""LaneChangeEnv against Gymnasium's contract and against the Rust environment's definitions."""

from __future__ import annotations

import os
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lanechange
from conftest import short_config


def test_check_env_passes_with_only_the_box_warning():
    env = gym.make(lanechange.ENV_ID, render_mode="rgb_array").unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    messages = [str(w.message) for w in caught]
    others = [m for m in messages if "symmetric and normalized" not in m]
    assert others == [], others


@pytest.mark.parametrize("mode", ["box", "discrete"])
def test_check_env_other_action_modes_without_warnings(mode):
    env = gym.make(lanechange.ENV_ID, action_mode=mode).unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    assert [str(w.message) for w in caught] == []


def test_spaces_are_the_papers():
    env = lanechange.LaneChangeEnv()
    cfg = env.config
    a_min, a_max = cfg["sim"]["ego"]["a_min"], cfg["sim"]["ego"]["a_max"]
    assert isinstance(env.action_space, gym.spaces.Tuple)
    k, accel = env.action_space.spaces
    assert k.n == 2
    assert accel.shape == (1,) and accel.low[0] == a_min and accel.high[0] == a_max
    assert env.observation_space.shape == (10,) and env.observation_space.dtype == np.float32
    assert np.all(np.isfinite(env.observation_space.low))
    assert np.all(np.isfinite(env.observation_space.high))
    # Braking harder than a_min under the safety cap stays inside the bounds.
    assert env.observation_space.low[7] * cfg["obs"]["accel"] < a_min
    box = lanechange.LaneChangeEnv(action_mode="box").action_space
    assert box.shape == (2,) and box.low.tolist() == [-1, -1] and box.high.tolist() == [1, 1]
    assert lanechange.LaneChangeEnv(action_mode="discrete", accel_bins=5).action_space.n == 10


def test_observation_is_eq11_normalised_as_the_networks_see_it():
    env = lanechange.LaneChangeEnv()
    obs, info = env.reset(seed=11)
    s = info["state"]
    scale = env.config["obs"]
    div = np.array([scale["gap"]] * 4 + [scale["speed"]] * 3 + [scale["accel"]] + [scale["speed"]] * 2)
    np.testing.assert_array_equal(obs, (s[:10] / div).astype(np.float32))
    raw, info_raw = lanechange.LaneChangeEnv(observation="raw").reset(seed=11)
    assert raw.dtype == np.float64
    np.testing.assert_array_equal(raw, s[:10])


def test_reward_is_the_sum_of_its_terms_and_info_has_the_flags():
    env = lanechange.LaneChangeEnv()
    env.reset(seed=5)
    for _ in range(50):
        _, r, term, trunc, info = env.step((1, np.array([0.5])))
        parts = info["r_lane_change"] + info["r_tracking"] + info["r_jerk"] + info["r_collision"]
        assert r == pytest.approx(parts, rel=0, abs=1e-12)
        for key in ("lane_changed", "collision", "cap_intervened"):
            assert isinstance(info[key], bool)
        if term or trunc:
            break
    assert info["time"] == pytest.approx(5.0, abs=1e-9)


def test_time_limit_truncates_and_road_end_terminates():
    env = lanechange.LaneChangeEnv(short_config(3.0))
    env.reset(seed=1)
    steps = 0
    while True:
        _, _, term, trunc, info = env.step((0, np.array([0.0])))
        steps += 1
        if term or trunc:
            break
    assert trunc and not term and steps == 30 and info["time"] == pytest.approx(3.0)
    # Full throttle on an empty road reaches the 1000 m end before the 120 s limit: terminal.
    env = lanechange.LaneChangeEnv({"sim": {"flow": {"rate": 0.0}}})
    env.reset(seed=1)
    while True:
        _, _, term, trunc, info = env.step((0, np.array([2.6])))
        if term or trunc:
            break
    assert term and not trunc and not info["collision"] and info["time"] < 120


def test_same_seed_same_episode_and_unseeded_resets_follow_the_training_sequence():
    a, b = lanechange.LaneChangeEnv(), lanechange.LaneChangeEnv()
    oa, ia = a.reset(seed=42)
    ob, ib = b.reset(seed=42)
    np.testing.assert_array_equal(oa, ob)
    _, ia2 = a.reset()
    assert ia2["episode_seed"] == lanechange.training_episode_seed(42, 1)
    _, ib2 = b.reset(seed=lanechange.training_episode_seed(42, 1))
    np.testing.assert_array_equal(ia2["state"], ib2["state"])


def test_config_dict_toml_path_and_density(tmp_path):
    path = tmp_path / "env.toml"
    path.write_text("[sim.flow]\nrate = 0.2\n[reward]\nw0 = 3.0\n")
    env = lanechange.LaneChangeEnv(path)
    assert env.config["sim"]["flow"]["rate"] == 0.2 and env.config["reward"]["w0"] == 3.0
    assert lanechange.LaneChangeEnv({"reward": {"w0": 3.0}}).config["reward"]["w0"] == 3.0
    assert lanechange.LaneChangeEnv(density=0.05).config["sim"]["flow"]["rate"] == 0.05
    # A partial [scenario] fills in from the environment's default (the traffic start).
    assert lanechange.LaneChangeEnv(short_config()).config["scenario"]["start"] == "traffic"


@pytest.mark.parametrize(
    "config, names",
    [
        ({"reward": {"w_0": 5}}, "reward"),
        ({"sim": {"flow": {"rat": 0.1}}}, "sim.flow"),
        ({"scenario": {"leader": {"gapp": 30}}}, "scenario"),
        ({"mpc": {"tlacc": {"mpc": {"horizn": 5}}}}, "mpc.tlacc.mpc"),
        ({"obs": {"gap": -1.0}}, "obs.gap"),
        ({"sim": {"flow": {"rate": "fast"}}}, "sim.flow.rate"),
    ],
)
def test_a_bad_field_is_a_value_error_naming_it(config, names):
    with pytest.raises(ValueError) as e:
        lanechange.LaneChangeEnv(config)
    assert names in str(e.value)


def test_render_rgb_array_is_the_full_frame_with_the_ego_in_its_lane():
    env = lanechange.LaneChangeEnv(render_mode="rgb_array")
    _, info = env.reset(seed=3)
    img = env.render()
    # 12 px readout, 6 px verge, two 3.2 m lanes at 5 px/m, 6 px verge; 128 m at 5 px/m.
    assert img.dtype == np.uint8 and img.shape == (56, 640, 3)
    blue = (img[..., 0] == 40) & (img[..., 1] == 150) & (img[..., 2] == 255)
    rows = sorted(set(np.nonzero(blue)[0]))
    # Lane 0 (the right lane) is drawn at the bottom: rows 38-46; lane 1: rows 22-30.
    lane = env.unwrapped._core.scene()[0][1]
    assert rows == (list(range(38, 47)) if lane == 0 else list(range(22, 31)))
    # The ego's 5 m at 5 px/m, its front 40 m from the left edge: columns 175-199.
    assert sorted(set(np.nonzero(blue)[1])) == list(range(175, 200))
    env.step(env.action_space.sample())
    assert env.render().shape == (56, 640, 3)
    assert lanechange.LaneChangeEnv().render() is None


def test_record_video_writes_a_file(tmp_path):
    # moviepy is in the [test] extra; .ci/run (LANECHANGE_REQUIRE_EXAMPLES=1) must not skip.
    if os.environ.get("LANECHANGE_REQUIRE_EXAMPLES") != "1":
        pytest.importorskip("moviepy")
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(lanechange.LaneChangeEnv(render_mode="rgb_array"), str(tmp_path),
                      episode_trigger=lambda k: True, disable_logger=True)
    env.reset(seed=3)
    for _ in range(30):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            break
    env.close()
    videos = list(tmp_path.glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 0
