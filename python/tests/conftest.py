"""Shared helpers of the Python module's tests (run by ctest with PYTHONPATH set to the build's
python folder, FDPI_VECENV_DUMP to the C++ dump tool and FDPI to the fdpi binary)."""
import os
import subprocess

import numpy as np
import pytest

import fdpi_envs


def random_actions(steps, num_envs, act_dim, seed, scale=1.2):
    """float32 actions uniform in [-scale, scale] (beyond the box, so clipping is exercised)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-scale, scale, size=(steps, num_envs, act_dim)).astype(np.float32)


def cpp_dump(tmp_path, env_id, num_envs, seed, threads, actions):
    """What the C++ VecEnv returns for these actions, read back from vecenv_dump's file."""
    tool = os.environ["FDPI_VECENV_DUMP"]
    a = tmp_path / "actions.f32"
    out = tmp_path / "dump.bin"
    actions.astype(np.float32).tofile(a)
    subprocess.run([tool, env_id, str(num_envs), str(seed), str(threads), str(a), str(out)], check=True)
    spec = next(e for e in fdpi_envs.envs() if e["id"] == env_id)
    n, od = num_envs, spec["obs_dim"]
    raw = out.read_bytes()
    pos = 0

    def take(dtype, count):
        nonlocal pos
        width = np.dtype(dtype).itemsize * count
        x = np.frombuffer(raw, dtype=dtype, count=count, offset=pos)
        pos += width
        return x

    first = take(np.float32, n * od).reshape(n, od)
    steps = []
    for _ in range(actions.shape[0]):
        steps.append(dict(
            obs=take(np.float32, n * od).reshape(n, od),
            final_obs=take(np.float32, n * od).reshape(n, od),
            reward=take(np.float32, n), cost=take(np.float32, n),
            terminated=take(np.uint8, n).astype(bool), truncated=take(np.uint8, n).astype(bool),
            goal_met=take(np.uint8, n).astype(bool)))
    assert pos == len(raw), "dump longer than expected"
    return first, steps


def run_module(env_id, num_envs, seed, threads, actions):
    """The same through the Python module."""
    env = fdpi_envs.make(env_id, num_envs=num_envs, seed=seed, threads=threads)
    first, _ = env.reset()
    steps = []
    for a in actions:
        obs, reward, cost, terminated, truncated, info = env.step(a)
        steps.append(dict(obs=obs, reward=reward, cost=cost, terminated=terminated, truncated=truncated,
                          info=info))
    env.close()
    return first, steps


@pytest.fixture
def fdpi_binary():
    return os.environ["FDPI"]
