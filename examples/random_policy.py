#!/usr/bin/env python3
"""A Safety-Gymnasium-style random-policy loop over fdpi_envs.

    make python
    PYTHONPATH=build/python python3 examples/random_policy.py [ENV_ID] [NUM_ENVS] [STEPS]

Prints each finished episode's return and cost, then the mean over them. In an existing
Safety-Gymnasium script, replace

    envs = safety_gymnasium.vector.make("SafetyPointGoal1-v0", num_envs=16)
by
    envs = fdpi_envs.make("SafetyPointGoal1-v0", num_envs=16)

and keep the loop: reset() and step() return the same tuples, with the same auto-reset and
info["final_observation"]. Differences (docs/python.md): observations are float32, actions
must be a float array of shape (num_envs, act_dim), and reset(seed=s) seeds env i from (s, i).
"""
import sys

import numpy as np

import fdpi_envs


def main():
    env_id = sys.argv[1] if len(sys.argv) > 1 else "SafetyPointGoal1-v0"
    num_envs = int(sys.argv[2]) if len(sys.argv) > 2 else 8
    steps = int(sys.argv[3]) if len(sys.argv) > 3 else 3000
    envs = fdpi_envs.make(env_id, num_envs=num_envs, seed=0)
    envs.action_space.seed(0)
    obs, info = envs.reset(seed=0)
    ep_ret = np.zeros(num_envs)
    ep_cost = np.zeros(num_envs)
    finished = []
    for _ in range(steps):
        actions = envs.action_space.sample()
        obs, reward, cost, terminated, truncated, info = envs.step(actions)
        ep_ret += reward
        ep_cost += cost
        for i in np.flatnonzero(terminated | truncated):
            finished.append((ep_ret[i], ep_cost[i]))
            print(f"env {i}: return {ep_ret[i]:8.3f}  cost {ep_cost[i]:6.1f}")
            ep_ret[i] = ep_cost[i] = 0.0
    envs.close()
    if finished:
        r, c = np.mean(finished, axis=0)
        print(f"{len(finished)} episodes of {env_id}: mean return {r:.3f}, mean cost {c:.1f}")


if __name__ == "__main__":
    main()
