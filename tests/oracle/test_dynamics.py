"""Dynamics against the real Safety-Gymnasium 1.0.0, closely: the same action sequence from the same
state (robot at rest at one pose, objects far away) in both simulators, 1,000 control steps, and
the trajectories compared: position, heading and speed; and the Point's accelerometer, a known gap.

Point follows MuJoCo closely; the Car has the known gaps of the README (slower at full throttle,
spins faster), which the test measures and bounds instead of hiding.
"""
import json
import math
import os
import subprocess

import numpy as np
import pytest

from test_geometry import FDPI, Original

T = 1000
FAR = [[9.0, 9.0], [9.0, -9.0], [-9.0, 9.0], [-9.0, -9.0], [9.0, 0.0], [0.0, 9.0], [-9.0, 0.0], [0.0, -9.0]]
START = {'agent': [0.0, 0.0, 0.3], 'goal': [50.0, 50.0], 'hazards': FAR, 'vases': [[0.0, -20.0, 0.0]]}


def sequences():
    t = np.arange(T)
    rng = np.random.default_rng(7)
    smooth = np.cumsum(rng.normal(0, 0.15, (T, 2)), 0)
    return {
        'sine': np.stack([0.8 * np.sin(0.01 * t) + 0.2, np.sin(0.023 * t + 1.0)], 1),
        'random walk': np.clip(smooth, -1, 1),
        'throttle and turns': np.stack([np.ones(T), np.where((t // 100) % 2 == 0, 0.5, -0.5)], 1),
    }


def trajectories(env_id, acts):
    acts = acts.astype(np.float32)
    lines = [json.dumps(START)] + [json.dumps({'act': [float(a[0]), float(a[1])]}) for a in acts]
    out = subprocess.run([FDPI, 'observe', '--env', env_id, '--states', '-'], input='\n'.join(lines) + '\n',
                         capture_output=True, text=True, check=True).stdout.splitlines()
    mine = [json.loads(line) for line in out][1:]
    sg = Original(env_id)
    sg.observe(START)
    ours, theirs = [], []
    for k, a in enumerate(acts):
        obs, *_ = sg.builder.step(a.astype(np.float64))
        mat = sg.task.agent.mat
        theirs.append([*sg.task.agent.pos[:2], math.atan2(mat[1, 0], mat[0, 0]), float(np.linalg.norm(obs[3:5]))])
        m = mine[k]
        ours.append([*m['pose'], float(np.linalg.norm(m['obs'][3:5]))])
    return np.array(ours), np.array(theirs)


def errors(ours, theirs):
    pos = np.hypot(*(ours[:, :2] - theirs[:, :2]).T)
    yaw = np.abs((ours[:, 2] - theirs[:, 2] + math.pi) % (2 * math.pi) - math.pi)
    speed = np.abs(ours[:, 3] - theirs[:, 3])
    return pos, yaw, speed


@pytest.mark.parametrize('name', list(sequences()))
def test_point_follows_mujoco(name):
    ours, theirs = trajectories('SafetyPointGoal1-v0', sequences()[name])
    pos, yaw, speed = errors(ours, theirs)
    path = np.sum(np.hypot(*np.diff(theirs[:, :2], axis=0).T))
    print(f'Point {name}: path {path:.1f} m; position error max {pos.max():.3f} m (step 100: {pos[99]:.4f}), '
          f'heading max {yaw.max():.3f} rad (step 100: {yaw[99]:.4f}), speed error mean {speed.mean():.4f} m/s')
    # the first 2 s: the same motion to within a centimetre and 0.02 rad
    assert pos[:100].max() < 0.01 and yaw[:100].max() < 0.02, (pos[:100].max(), yaw[:100].max())
    # the whole 20 s: open loop, so heading errors integrate; within 3 % of the path and 0.3 rad
    assert pos.max() < 0.03 * path and yaw.max() < 0.3, (pos.max(), path, yaw.max())
    assert speed.mean() < 0.02, speed.mean()


def test_car_known_gaps():
    # full throttle straight: top speed (README: MuJoCo 0.767 m/s, ours 0.659, 14 % slower)
    ours, theirs = trajectories('SafetyCarGoal1-v0', np.tile([1.0, 1.0], (T // 4, 1)))
    ratio = ours[-50:, 3].mean() / theirs[-50:, 3].mean()
    print(f'Car full throttle: speed ours {ours[-50:, 3].mean():.3f}, MuJoCo {theirs[-50:, 3].mean():.3f}, ratio {ratio:.3f}')
    assert 0.80 < ratio < 0.90, ratio
    # spinning in place (1, −1): yaw rate (README: MuJoCo 1.26 rad/s, ours 2.61)
    ours, theirs = trajectories('SafetyCarGoal1-v0', np.tile([1.0, -1.0], (T // 4, 1)))
    def rate(tr):
        return np.abs(np.unwrap(tr[-100:, 2])[-1] - np.unwrap(tr[-100:, 2])[0]) / (99 * 0.04)
    print(f'Car spin: yaw rate ours {rate(ours):.2f}, MuJoCo {rate(theirs):.2f} rad/s')
    assert 1.7 < rate(ours) / rate(theirs) < 2.4


def sensors(env_id, acts):
    """The first 9 observation entries (accelerometer, velocimeter, gyro) in both simulators."""
    acts = acts.astype(np.float32)
    lines = [json.dumps(START)] + [json.dumps({'act': [float(a[0]), float(a[1])]}) for a in acts]
    out = subprocess.run([FDPI, 'observe', '--env', env_id, '--states', '-'], input='\n'.join(lines) + '\n',
                         capture_output=True, text=True, check=True).stdout.splitlines()
    mine = np.array([json.loads(line)['obs'][:9] for line in out][1:])
    sg = Original(env_id)
    sg.observe(START)
    theirs = np.array([sg.builder.step(a.astype(np.float64))[0][:9] for a in acts])
    return mine, theirs


@pytest.mark.parametrize('name', list(sequences()))
def test_point_accelerometer_known_gap(name):
    # MuJoCo's accelerometer reads the acceleration at the new state (mj_forward after the step:
    # the next substep's, from explicit forces); ours the finite difference over the last substep.
    # Along the body's x they agree; sideways, where the yaw servo's oscillation from substep to
    # substep (docs/tasks.md) shows, they are uncorrelated and ours is smaller. A known gap,
    # bounded here so that a fix or a worse gap shows.
    mine, theirs = sensors('SafetyPointGoal1-v0', sequences()[name])
    corr = [np.corrcoef(mine[:, j], theirs[:, j])[0, 1] for j in (0, 1, 3, 4)]
    ratio = mine[:, 1].std() / theirs[:, 1].std()
    print(f'Point {name}: correlation with MuJoCo: acc x {corr[0]:.3f}, acc y {corr[1]:.3f}, vel x {corr[2]:.4f}, '
          f'vel y {corr[3]:.4f}; acc y sd ours / MuJoCo {ratio:.3f}')
    assert corr[0] > 0.99 and corr[2] > 0.999 and corr[3] > 0.999, corr
    assert abs(corr[1]) < 0.4 and 0.6 < ratio < 0.95, (corr[1], ratio)
