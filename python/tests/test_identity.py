"""Bit identity: the module returns exactly what the C++ VecEnv that fdpi trains on returns, for
a fixed seed and a recorded action sequence, across auto-resets; and 1 thread = 2 threads."""
import numpy as np
import pytest

import fdpi_envs
from conftest import cpp_dump, random_actions, run_module

# (env, steps): a navigation task over two truncations at 1000 steps and into a third episode;
# Hopper, whose random-action episodes end by falling within tens of steps
CASES = [("SafetyPointGoal1-v0", 2300), ("SafetyHopperVelocity-v1", 600)]


def bits(x):
    return np.ascontiguousarray(x).view(np.uint8)


@pytest.mark.parametrize("env_id,steps", CASES)
@pytest.mark.parametrize("num_envs", [1, 4])
def test_module_equals_cpp_vecenv(tmp_path, env_id, steps, num_envs):
    spec = next(e for e in fdpi_envs.envs() if e["id"] == env_id)
    actions = random_actions(steps, num_envs, spec["act_dim"], seed=11)
    c_first, c_steps = cpp_dump(tmp_path, env_id, num_envs, seed=5, threads=1, actions=actions)
    p_first, p_steps = run_module(env_id, num_envs, seed=5, threads=1, actions=actions)
    assert np.array_equal(bits(c_first), bits(p_first))
    resets = 0
    for t, (c, p) in enumerate(zip(c_steps, p_steps)):
        assert np.array_equal(bits(c["obs"]), bits(p["obs"])), f"obs differ at step {t}"
        # float64 rewards and costs carry the simulator's float32 values exactly
        assert np.array_equal(bits(c["reward"]), bits(p["reward"].astype(np.float32))), f"reward at {t}"
        assert np.array_equal(p["reward"], p["reward"].astype(np.float32).astype(np.float64))
        assert np.array_equal(c["cost"], p["cost"].astype(np.float32)), f"cost at {t}"
        assert np.array_equal(c["terminated"], p["terminated"]) and np.array_equal(c["truncated"], p["truncated"])
        assert np.array_equal(c["goal_met"], p["info"]["goal_met"])
        done = c["terminated"] | c["truncated"]
        if done.any():
            resets += int(done.sum())
            info = p["info"]
            assert np.array_equal(info["_final_observation"], done)
            for i in range(num_envs):
                if done[i]:
                    assert np.array_equal(bits(c["final_obs"][i]), bits(info["final_observation"][i]))
                else:
                    assert info["final_observation"][i] is None
        else:
            assert "final_observation" not in p["info"]
    assert resets >= 2 * num_envs, f"only {resets} auto-resets: the test must cross several"


@pytest.mark.parametrize("env_id,steps", CASES)
def test_thread_count_changes_no_bit(env_id, steps):
    spec = next(e for e in fdpi_envs.envs() if e["id"] == env_id)
    actions = random_actions(steps // 2, 6, spec["act_dim"], seed=3)
    f1, s1 = run_module(env_id, 6, seed=9, threads=1, actions=actions)
    f2, s2 = run_module(env_id, 6, seed=9, threads=2, actions=actions)
    assert np.array_equal(bits(f1), bits(f2))
    for a, b in zip(s1, s2):
        for k in ("obs", "reward", "cost", "terminated", "truncated"):
            assert np.array_equal(bits(a[k]), bits(b[k]))


def test_reset_with_a_seed_restarts_the_streams_as_make_does():
    actions = random_actions(50, 3, 2, seed=4)
    a_first, a_steps = run_module("SafetyCarGoal1-v0", 3, seed=21, threads=1, actions=actions)
    env = fdpi_envs.make("SafetyCarGoal1-v0", num_envs=3, seed=0, threads=1)
    env.reset()
    env.step(actions[0])
    first, _ = env.reset(seed=21)
    assert np.array_equal(bits(first), bits(a_first))
    for a, s in zip(actions, a_steps):
        obs = env.step(a)[0]
        assert np.array_equal(bits(obs), bits(s["obs"]))
    # without a seed the streams continue: a new layout, not the same one again
    again, _ = env.reset()
    assert not np.array_equal(again, a_first)
    env.close()


def test_seeds_give_different_layouts_and_envs_differ_among_themselves():
    a, _ = fdpi_envs.make("SafetyPointGoal1-v0", num_envs=2, seed=0).reset()
    b, _ = fdpi_envs.make("SafetyPointGoal1-v0", num_envs=2, seed=1).reset()
    assert not np.array_equal(a, b)
    assert not np.array_equal(a[0], a[1])
