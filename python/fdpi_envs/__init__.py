"""fdpi_envs: the fdpi simulators from Python, with Safety-Gymnasium's vector-env API.

    import fdpi_envs
    envs = fdpi_envs.make("SafetyPointGoal1-v0", num_envs=16, seed=0)
    obs, info = envs.reset()
    obs, reward, cost, terminated, truncated, info = envs.step(envs.action_space.sample())

The envs are the C++ VecEnv that the fdpi binary trains on (same sources, same bits): env i
draws from its own random stream, so results do not depend on the thread count. Observations
and actions are float32 (the simulator's precision; Safety-Gymnasium gives float64), rewards
and costs float64, the flags bool; every array has num_envs rows, num_envs = 1 included.
docs/python.md describes the API in full.
"""

import numpy as _np

from . import _fdpi_envs

__all__ = ["make", "envs", "VectorEnv", "Box"]

try:  # a gymnasium.spaces.Box when gymnasium is importable
    from gymnasium.spaces import Box as _GymBox
except Exception:  # noqa: BLE001 - any failure to import means: use our own
    _GymBox = None


class Box:
    """A box of float32 values (used when gymnasium is not importable): shape, low, high,
    dtype, sample(), contains(), seed()."""

    def __init__(self, low, high, shape, dtype=_np.float32, seed=None):
        self.shape = tuple(shape)
        self.dtype = _np.dtype(dtype)
        self.low = _np.broadcast_to(_np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = _np.broadcast_to(_np.asarray(high, dtype=self.dtype), self.shape).copy()
        self._rng = _np.random.default_rng(seed)

    def seed(self, seed=None):
        self._rng = _np.random.default_rng(seed)
        return [seed]

    def sample(self):
        if not (_np.all(_np.isfinite(self.low)) and _np.all(_np.isfinite(self.high))):
            raise ValueError("sample() needs a bounded box")
        return self._rng.uniform(self.low, self.high).astype(self.dtype)

    def contains(self, x):
        x = _np.asarray(x)
        return x.shape == self.shape and bool(_np.all(x >= self.low) and _np.all(x <= self.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


def _box(low, high, shape):
    if _GymBox is not None:
        return _GymBox(low=_np.broadcast_to(_np.asarray(low, _np.float32), shape).copy(),
                       high=_np.broadcast_to(_np.asarray(high, _np.float32), shape).copy(),
                       shape=shape, dtype=_np.float32)
    return Box(low, high, shape)


class VectorEnv(_fdpi_envs.VecEnv):
    """num_envs copies of one env, stepped together with auto-reset (Gymnasium 0.28's rule).

    reset(seed=None) -> (obs, info)
        obs float32 (num_envs, obs_dim); info {}. With a seed, env i restarts its random
        stream from (seed, i), as make() does; without, the streams continue.
    step(actions) -> (obs, reward, cost, terminated, truncated, info)
        actions: a float32 (or float64, rounded) array of shape (num_envs, act_dim), copied in
        (any strides, read-only is fine); out-of-box values are clipped, NaN/inf refused.
        An env whose episode ended is reset at once: obs holds its new first observation,
        info["final_observation"][i] the terminal one (see docs/python.md for every key).
    render(path, index=0, pixels=640)
        writes env `index`'s scene (with its path this episode when made with record=True)
        as .svg or .png; navigation envs only.
    close()
    """

    def __init__(self, env_id, num_envs=1, seed=0, threads=None, record=False):
        super().__init__(env_id, num_envs, seed, threads, record)
        s = self.spec
        self.env_id = env_id
        self.max_episode_steps = s["max_episode_steps"]
        self.single_observation_space = _box(-_np.inf, _np.inf, (s["obs_dim"],))
        self.single_action_space = _box(s["act_low"], s["act_high"], (s["act_dim"],))
        self.observation_space = _box(-_np.inf, _np.inf, (num_envs, s["obs_dim"]))
        self.action_space = _box(_np.tile(s["act_low"], (num_envs, 1)), _np.tile(s["act_high"], (num_envs, 1)),
                                 (num_envs, s["act_dim"]))
        self.metadata = {"render_modes": ["svg", "png"] if s["family"] == "nav" else []}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __repr__(self):
        state = "closed" if self.closed else f"{self.num_envs} envs, {self.threads} threads"
        return f"fdpi_envs.VectorEnv({self.env_id}, {state})"


def make(env_id, num_envs=1, seed=0, threads=None, record=False):
    """A VectorEnv of num_envs copies of env_id.

    seed: env i draws from the stream (seed, i). threads: OpenMP threads that step the envs
    (None: one per core, at most num_envs); results are the same for any count. record: keep
    each navigation env's path this episode, for render().
    Raises ValueError for an unknown id (naming the closest ids), num_envs < 1 or more than
    the memory holds, threads < 1, or a negative seed.
    """
    return VectorEnv(env_id, num_envs=num_envs, seed=seed, threads=threads, record=record)


def envs():
    """Every env id with its sizes: a list of dicts (id, family, obs_dim, act_dim,
    max_episode_steps, act_low, act_high, control_dt, costs, variant_of)."""
    return _fdpi_envs.envs()
