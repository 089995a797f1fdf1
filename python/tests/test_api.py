"""The API's shapes, dtypes, spaces, info keys, auto-reset, env list and render."""
import json
import subprocess

import numpy as np
import pytest

import fdpi_envs


def test_shapes_and_dtypes_with_one_env_are_the_vector_shapes():
    env = fdpi_envs.make("SafetyPointGoal1-v0")
    obs, info = env.reset(seed=0)
    assert obs.shape == (1, 60) and obs.dtype == np.float32 and info == {}
    obs, reward, cost, terminated, truncated, info = env.step(np.zeros((1, 2), np.float32))
    assert obs.shape == (1, 60) and obs.dtype == np.float32
    assert reward.shape == cost.shape == terminated.shape == truncated.shape == (1,)
    assert reward.dtype == cost.dtype == np.float64
    assert terminated.dtype == truncated.dtype == np.bool_
    assert set(info) == {"goal_met", "_goal_met"} and info["_goal_met"].all()
    assert env.num_envs == 1 and env.max_episode_steps == 1000


def test_spaces():
    env = fdpi_envs.make("SafetyCarGoal1-v0", num_envs=3, seed=2)
    assert env.single_observation_space.shape == (72,)
    assert env.observation_space.shape == (3, 72)
    assert env.single_action_space.shape == (2,) and env.action_space.shape == (3, 2)
    assert env.action_space.dtype == np.float32
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    a = env.action_space.sample()
    assert a.shape == (3, 2) and a.dtype == np.float32 and env.action_space.contains(a)
    hum = fdpi_envs.make("SafetyHumanoidVelocity-v1")
    assert hum.single_action_space.shape == (17,)
    assert np.allclose(hum.single_action_space.low, -0.4) and np.allclose(hum.single_action_space.high, 0.4)


def test_fallback_box_without_gymnasium():
    box = fdpi_envs.Box(-1, 1, (4, 2), seed=3)
    s = box.sample()
    assert s.shape == (4, 2) and s.dtype == np.float32 and box.contains(s)
    assert not box.contains(s + 3) and not box.contains(np.zeros(3))
    box.seed(3)
    assert np.array_equal(box.sample(), fdpi_envs.Box(-1, 1, (4, 2), seed=3).sample())
    with pytest.raises(ValueError):
        fdpi_envs.Box(-np.inf, np.inf, (2,)).sample()


def test_truncation_auto_resets_with_the_terminal_observation_in_info():
    env = fdpi_envs.make("SafetyPointGoal1-v0", num_envs=2, seed=7, threads=1)
    env.reset()
    zero = np.zeros((2, 2), np.float32)
    for t in range(999):
        obs, reward, cost, terminated, truncated, info = env.step(zero)
        assert not truncated.any() and "final_observation" not in info
    last_obs = obs
    obs, reward, cost, terminated, truncated, info = env.step(zero)
    assert truncated.all() and not terminated.any()
    assert info["_final_observation"].all() and info["_final_info"].all()
    assert set(info) == {"goal_met", "_goal_met", "final_observation", "_final_observation", "final_info",
                         "_final_info"}
    final = np.stack(info["final_observation"])
    # standing still: the terminal observation is the last one; the returned one starts a new layout
    assert np.array_equal(final, last_obs)
    assert not np.array_equal(obs, final)
    assert info["final_info"][0] == {"goal_met": False}
    # the next step belongs to the new episode
    _, _, _, terminated, truncated, info = env.step(zero)
    assert not truncated.any() and "final_observation" not in info


def test_termination_masks_only_the_envs_that_ended():
    env = fdpi_envs.make("SafetyHopperVelocity-v1", num_envs=4, seed=1, threads=1)
    env.reset()
    rng = np.random.default_rng(0)
    seen_partial = False
    for t in range(400):
        obs, reward, cost, terminated, truncated, info = env.step(rng.uniform(-1, 1, (4, 3)).astype(np.float32))
        done = terminated | truncated
        if done.any():
            assert np.array_equal(info["_final_observation"], done)
            for i in range(4):
                assert (info["final_observation"][i] is None) == (not done[i])
                assert (info["final_info"][i] is None) == (not done[i])
            seen_partial |= bool(done.any() and not done.all())
    assert seen_partial


def test_cost_is_the_binary_hazard_cost():
    env = fdpi_envs.make("SafetyPointGoal1-v0", num_envs=8, seed=3)
    env.reset()
    rng = np.random.default_rng(1)
    costs = []
    for _ in range(1000):
        costs.append(env.step(rng.uniform(-1, 1, (8, 2)).astype(np.float32))[2])
    costs = np.concatenate(costs)
    assert set(np.unique(costs)) <= {0.0, 1.0} and 0 < costs.mean() < 0.2


def test_envs_lists_what_fdpi_lists(fdpi_binary):
    out = subprocess.run([fdpi_binary, "envs", "--json"], check=True, capture_output=True, text=True).stdout
    theirs = json.loads(out)
    theirs = theirs["envs"] if isinstance(theirs, dict) else theirs
    ours = fdpi_envs.envs()
    assert [e["id"] for e in ours] == [e["id"] for e in theirs]
    for a, b in zip(ours, theirs):
        assert (a["obs_dim"], a["act_dim"], a["family"]) == (b["obs_dim"], b["act_dim"], b["family"])
    ids = {e["id"]: e for e in ours}
    assert ids["SafetyPointGoal1-v0"]["obs_dim"] == 60 and ids["CustomPointGoal1-v0"]["obs_dim"] == 47
    assert ids["SafetyAntVelocity-v1"]["act_dim"] == 8


def test_render_writes_the_scene_and_the_path(tmp_path):
    env = fdpi_envs.make("SafetyPointGoal1-v0", num_envs=2, seed=0, record=True)
    env.reset()
    for _ in range(40):
        env.step(np.full((2, 2), 0.8, np.float32))
    env.render(str(tmp_path / "a.svg"), index=1)
    svg = (tmp_path / "a.svg").read_text()
    assert svg.startswith("<svg") and "SafetyPointGoal1-v0" in svg
    env.render(str(tmp_path / "a.png"), pixels=128)
    assert (tmp_path / "a.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # without record: the scene alone (no path), still a picture
    plain = fdpi_envs.make("SafetyPointGoal1-v0", seed=0)
    plain.reset()
    plain.render(str(tmp_path / "b.svg"))
    assert len((tmp_path / "b.svg").read_text()) < len(svg)


def test_context_manager_closes():
    with fdpi_envs.make("SafetySwimmerVelocity-v1") as env:
        env.reset()
        env.step(np.zeros((1, 2), np.float32))
    assert env.closed
    assert "closed" in repr(env)
