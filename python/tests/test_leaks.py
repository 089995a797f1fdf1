"""No reference or memory leak over 10^5 steps (auto-resets and info arrays included)."""
import gc
import sys
import tracemalloc

import numpy as np

import fdpi_envs


def test_no_leak_over_1e5_steps():
    # Hopper ends an episode every few dozen random steps: the final_observation path runs often
    env = fdpi_envs.make("SafetyHopperVelocity-v1", num_envs=2, seed=0, threads=1)
    env.reset()
    acts = np.random.default_rng(0).uniform(-1, 1, (64, 2, 3)).astype(np.float32)

    def run(steps):
        ends = 0
        for t in range(steps):
            out = env.step(acts[t % 64])
            ends += "final_observation" in out[5]
        return ends

    run(2000)
    gc.collect()
    tracemalloc.start()
    before_mem = tracemalloc.get_traced_memory()[0]
    before_none, before_true, before_false = sys.getrefcount(None), sys.getrefcount(True), sys.getrefcount(False)
    before_objects = len(gc.get_objects())
    ends = run(100_000)
    gc.collect()
    grown = tracemalloc.get_traced_memory()[0] - before_mem
    tracemalloc.stop()
    assert ends > 1000, "the terminal-observation path must have run"
    assert abs(sys.getrefcount(None) - before_none) < 50
    assert abs(sys.getrefcount(True) - before_true) < 50
    assert abs(sys.getrefcount(False) - before_false) < 50
    assert len(gc.get_objects()) - before_objects < 100
    assert grown < 64 * 1024, f"{grown} bytes more after 1e5 steps"
    assert sys.getrefcount(env) <= 3
