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

import mujoco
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


def play_both(env_id, acts, after_step=None):
    """the same actions from START in both: our `fdpi observe` records, and Safety-Gymnasium's
    observation, position and orientation matrix after each step (after_step(sg) called then)"""
    acts = acts.astype(np.float32)
    lines = [json.dumps(START)] + [json.dumps({'act': [float(a[0]), float(a[1])]}) for a in acts]
    out = subprocess.run([FDPI, 'observe', '--env', env_id, '--states', '-'], input='\n'.join(lines) + '\n',
                         capture_output=True, text=True, check=True).stdout.splitlines()
    mine = [json.loads(line) for line in out][1:]
    sg = Original(env_id)
    sg.observe(START)
    theirs = []
    for a in acts:
        obs, *_ = sg.builder.step(a.astype(np.float64))
        theirs.append((np.asarray(obs), sg.task.agent.pos[:2].copy(), sg.task.agent.mat.copy()))
        if after_step:
            after_step(sg)
    return mine, theirs


def trajectories(env_id, acts):
    mine, theirs = play_both(env_id, acts)
    ours = [[*m['pose'], float(np.linalg.norm(m['obs'][3:5]))] for m in mine]
    theirs = [[*pos, math.atan2(mat[1, 0], mat[0, 0]), float(np.linalg.norm(obs[3:5]))] for obs, pos, mat in theirs]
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


@pytest.mark.parametrize('name', list(sequences()))
def test_point_accelerometer_known_gap(name, monkeypatch):
    # MuJoCo's accelerometer reads the acceleration at the new state (Safety-Gymnasium runs
    # mj_forward after the substeps: the next substep's, from explicit forces); ours is the finite
    # difference over the last substep. Along the body's x they agree; sideways, where the yaw
    # servo's oscillation from substep to substep (docs/tasks.md) shows, they are uncorrelated and
    # ours is smaller. Nor is the moment of reading all of it: MuJoCo's own difference over its last
    # substep (its slide velocities around the last mj_step) is not ours either. A known gap,
    # bounded here so that a fix or a worse gap shows.
    last = {}
    step = mujoco.mj_step

    def recorded(m, d, *args):
        v0 = np.array([d.joint('x').qvel[0], d.joint('y').qvel[0]])
        step(m, d, *args)
        last['acc'] = (np.array([d.joint('x').qvel[0], d.joint('y').qvel[0]]) - v0) / m.opt.timestep
    monkeypatch.setattr(mujoco, 'mj_step', recorded)
    substep = []  # MuJoCo's last-substep acceleration, world to body frame
    mine, theirs = play_both('SafetyPointGoal1-v0', sequences()[name],
                             lambda sg: substep.append(sg.task.agent.mat[:2, :2].T @ last['acc']))
    ours_obs = np.array([m['obs'][:5] for m in mine])
    theirs, substep = np.array([t[0][:5] for t in theirs]), np.array(substep)

    def corr(x, y):
        return np.corrcoef(x, y)[0, 1]
    acc_x, acc_y = corr(ours_obs[:, 0], theirs[:, 0]), corr(ours_obs[:, 1], theirs[:, 1])
    vel_x, vel_y = corr(ours_obs[:, 3], theirs[:, 3]), corr(ours_obs[:, 4], theirs[:, 4])
    sub_y = corr(ours_obs[:, 1], substep[:, 1])
    ratio = ours_obs[:, 1].std() / theirs[:, 1].std()
    print(f'Point {name}: correlation with MuJoCo: acc x {acc_x:.3f}, acc y {acc_y:.3f}, vel x {vel_x:.4f}, '
          f'vel y {vel_y:.4f}; acc y sd ours / MuJoCo {ratio:.3f}; acc y against MuJoCo\'s last substep {sub_y:.3f}')
    assert acc_x > 0.99 and vel_x > 0.999 and vel_y > 0.999, (acc_x, vel_x, vel_y)
    assert abs(acc_y) < 0.4 and 0.6 < ratio < 0.95, (acc_y, ratio)
    assert sub_y < 0.9, sub_y
