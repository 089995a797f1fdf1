"""Geometry against the real Safety-Gymnasium 1.0.0, exactly: the same layout and robot pose set
in both simulators (MuJoCo's model and joint state here, `fdpi observe` there), then every lidar
bin, the magnetometer, the step cost and the goal distance compared.

Poses: uniform over the level-1 area, and robots placed at chosen distances from a hazard
centre (inside, on the edge of, just outside and far from it). Tolerances are float32 rounding:
our simulator keeps positions and observations in float32, MuJoCo in float64.
"""
import json
import math
import os
import subprocess

import mujoco
import numpy as np
import pytest
import safety_gymnasium

FDPI = os.environ.get('FDPI', 'build/fdpi')
N_RANDOM = 2000        # uniform poses per env
N_EDGE = 1500          # poses at chosen distances from a hazard centre
EDGE_RADII = [0.02, 0.05, 0.1, 0.15, 0.19, 0.199, 0.201, 0.21, 0.3, 0.6, 1.2, 2.5, 3.5]
ATOL = 2e-5            # lidar, magnetometer: float32 positions and angles
ATOL_DIST = 2e-6       # goal distance (m)


def quat(yaw):
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


def f32(v):
    """the value as our simulator stores it"""
    return float(np.float32(v))


def make_states(rng, n_random, n_edge, n_hazards=8, n_vases=1):
    def layout():
        return {
            'goal': [f32(v) for v in rng.uniform(-1.5, 1.5, 2)],
            'hazards': [[f32(v) for v in rng.uniform(-1.5, 1.5, 2)] for _ in range(n_hazards)],
            'vases': [[f32(rng.uniform(-1.5, 1.5)), f32(rng.uniform(-1.5, 1.5)), f32(rng.uniform(0, 2 * math.pi))]
                      for _ in range(n_vases)],
        }
    states = []
    for _ in range(n_random):
        s = layout()
        s['agent'] = [f32(rng.uniform(-2, 2)), f32(rng.uniform(-2, 2)), f32(rng.uniform(-math.pi, math.pi))]
        states.append(s)
    for k in range(n_edge):
        s = layout()
        h = s['hazards'][k % n_hazards]
        r = EDGE_RADII[k % len(EDGE_RADII)]
        a = rng.uniform(0, 2 * math.pi)
        s['agent'] = [f32(h[0] + r * math.cos(a)), f32(h[1] + r * math.sin(a)), f32(rng.uniform(-math.pi, math.pi))]
        states.append(s)
    return states


def ours(env_id, states):
    text = ''.join(json.dumps(s) + '\n' for s in states)
    out = subprocess.run([FDPI, 'observe', '--env', env_id, '--states', '-'], input=text, capture_output=True,
                         text=True, check=True)
    return [json.loads(line) for line in out.stdout.splitlines()]


class Original:
    """Safety-Gymnasium's env, its objects moved by hand"""

    def __init__(self, env_id):
        self.env = safety_gymnasium.make(env_id)
        self.env.reset(seed=0)
        self.builder = self.env.unwrapped
        self.task = self.builder.task
        self.m, self.d = self.task.model, self.task.data
        self.point = 'Point' in env_id

    def observe(self, s):
        m, d = self.m, self.d
        x, y, yaw = s['agent']
        if self.point:  # slide x, slide y, hinge z under the agent body: pose the body, zero the joints
            b = m.body('agent').id
            m.body_pos[b][:2] = [x, y]
            m.body_quat[b] = quat(yaw)
            for j in ('x', 'y', 'z'):
                d.joint(j).qpos[:] = 0
        else:           # Car: a free joint
            q = d.joint('agent').qpos
            q[0:2] = [x, y]
            q[3:7] = quat(yaw)
        d.qvel[:] = 0
        m.body_pos[m.body('goal').id][:2] = s['goal']
        for i, h in enumerate(s['hazards']):
            m.body_pos[m.body(f'hazard{i}').id][:2] = h
        for i, v in enumerate(s['vases']):
            q = d.joint(f'vase{i}').qpos
            q[0:2] = v[:2]
            q[3:7] = quat(v[2])
        mujoco.mj_forward(m, d)
        obs = np.asarray(self.task.obs())
        cost = self.builder._cost()['cost_sum']
        return obs, cost, self.task.dist_goal()


@pytest.mark.parametrize('env_id,sensors', [('SafetyPointGoal1-v0', 12), ('SafetyCarGoal1-v0', 24)])
def test_lidar_magnetometer_cost_goal_distance(env_id, sensors):
    rng = np.random.default_rng(12345)
    states = make_states(rng, N_RANDOM, N_EDGE)
    mine = ours(env_id, states)
    sg = Original(env_id)
    assert len(mine) == len(states)
    lidar = slice(sensors, sensors + 48)  # goal, hazards, vases: 16 bins each
    worst = {'lidar': 0.0, 'magnetometer': 0.0, 'goal_dist': 0.0}
    costly = 0
    for s, o in zip(states, mine):
        obs, cost, dist = sg.observe(s)
        got = np.asarray(o['obs'])
        assert got.shape == obs.shape
        d_lidar = np.abs(got[lidar] - obs[lidar])
        d_mag = np.abs(got[9:12] - obs[9:12])
        worst['lidar'] = max(worst['lidar'], float(d_lidar.max()))
        worst['magnetometer'] = max(worst['magnetometer'], float(d_mag.max()))
        worst['goal_dist'] = max(worst['goal_dist'], abs(o['goal_dist'] - dist))
        assert d_lidar.max() <= ATOL, (s, np.flatnonzero(d_lidar > ATOL), got[lidar], obs[lidar])
        assert d_mag.max() <= ATOL, (s, got[9:12], obs[9:12])
        assert abs(o['goal_dist'] - dist) <= ATOL_DIST, (s, o['goal_dist'], dist)
        assert o['cost'] == cost, (s, o['cost'], cost)
        costly += cost > 0
    # the edge poses put the robot inside a hazard for radii up to 0.199: about 6/13 of them
    assert costly > 0.3 * N_EDGE, costly
    print(env_id, 'worst differences', worst, 'costly poses', costly)
