"""A policy OmniSafe saved, played on Safety-Gymnasium and on our simulator: does the same policy
score the same on both?

    PYTHONPATH=build/python build/oracle/venv/bin/python tools/omnisafe_crossplay.py \\
        --run 'data/learning/omnisafe-ppolag-sg-pg1-1m-s0/omnisafe/PPOLag-{SafetyPointGoal1-v0}/seed-000-...' \\
        --model epoch-50.pt --episodes 20 [--stochastic]

--run is an OmniSafe log folder (config.json, torch_save/MODEL). The policy is loaded by
OmniSafe's own Evaluator (its observation normaliser included) once for the env it was trained
on and once for the other: SafetyPointGoal1-v0 (MuJoCo) and Fdpi-SafetyPointGoal1-v0 (ours,
`fdpi_envs`, registered by tools/omnisafe_on_fdpi.py). Prints the mean episode return and cost
with their standard errors on each. --stochastic samples the actions (as in training) instead
of taking the mean. Torch and NumPy are seeded with --seed before each env (Safety-Gymnasium
draws its layouts' seed from NumPy's global generator), so a run repeats.

--obs-stats also keeps every raw observation the policy saw (before OmniSafe's normaliser, which
goes on updating its statistics while the Evaluator plays, so that its output drifts) and prints,
dimension by dimension, its mean, sd and share of exact zeros on each simulator and the
two-sample Kolmogorov-Smirnov distance between them, largest first (a distance, not a test: the
steps of an episode are not independent). On SafetyPointGoal1 the 60 dimensions are
accelerometer, velocimeter, gyro, magnetometer (3 each), then the goal, hazards and vases lidars
(16 bins each).
"""
import argparse
import contextlib
import io
import json
import os
import shutil
import sys
import tempfile

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
ENVS = ('SafetyPointGoal1-v0', 'Fdpi-SafetyPointGoal1-v0')
POINT_GOAL_DIMS = ([f'{s} {c}' for s in ('accelerometer', 'velocimeter', 'gyro', 'magnetometer') for c in 'xyz']
                   + [f'{g} lidar {i}' for g in ('goal', 'hazards', 'vases') for i in range(16)])


def play(run, model, env_id, episodes, stochastic, seed, seen=None):
    import omnisafe
    with tempfile.TemporaryDirectory() as tmp:
        copy = os.path.join(tmp, 'run')
        shutil.copytree(run, copy)
        cfg_path = os.path.join(copy, 'config.json')
        with open(cfg_path) as f:
            cfg = json.load(f)
        cfg['env_id'] = env_id  # the same policy and normaliser, on the other simulator
        with open(cfg_path, 'w') as f:
            json.dump(cfg, f)
        torch.manual_seed(seed)
        np.random.seed(seed)  # Safety-Gymnasium draws its env seed from NumPy's global generator
        ev = omnisafe.Evaluator()
        with contextlib.redirect_stdout(io.StringIO()):
            ev.load_saved(save_dir=copy, model_name=model)
            predict = ev._actor.predict
            norm, env = None, ev._env
            while norm is None and env is not None:  # OmniSafe's wrappers hold the next one as _env
                norm, env = getattr(env, '_obs_normalizer', None), getattr(env, '_env', None)
            if seen is not None and norm is not None:  # keep the raw observation, before the normaliser
                normalize = norm.normalize

                def keep(data):
                    seen.append(data.detach().cpu().numpy().reshape(-1).copy())
                    return normalize(data)
                norm.normalize = keep

            def act(obs, deterministic=True):
                if seen is not None and norm is None:
                    seen.append(obs.detach().cpu().numpy().reshape(-1).copy())
                return predict(obs, deterministic=deterministic and not stochastic)
            ev._actor.predict = act
            returns, costs = ev.evaluate(num_episodes=episodes)
    return np.array(returns), np.array(costs)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--run', required=True, help="an OmniSafe log folder (config.json, torch_save/)")
    ap.add_argument('--model', default='epoch-50.pt')
    ap.add_argument('--episodes', type=int, default=20)
    ap.add_argument('--stochastic', action='store_true')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--obs-stats', action='store_true', help='compare the observations seen on the two simulators')
    a = ap.parse_args()
    if a.episodes < 2:
        ap.error('--episodes must be >= 2 (a standard error needs two)')
    for need in ('config.json', os.path.join('torch_save', a.model)):
        if not os.path.exists(os.path.join(a.run, need)):
            ap.error(f'{a.run} has no {need}')
    torch.set_num_threads(1)
    import omnisafe_on_fdpi  # noqa: F401  registers the Fdpi-* envs with OmniSafe
    with open(os.path.join(a.run, 'config.json')) as f:
        trained_on = json.load(f).get('env_id')
    mode = 'stochastic' if a.stochastic else 'deterministic'
    print(f'{a.run}/{a.model} (trained on {trained_on}), {a.episodes} episodes, {mode} actions')
    seen = {}
    for env_id in ENVS:
        seen[env_id] = [] if a.obs_stats else None
        r, c = play(a.run, a.model, env_id, a.episodes, a.stochastic, a.seed, seen[env_id])
        se = lambda x: x.std(ddof=1) / np.sqrt(len(x))
        print(f'  on {env_id:26s} return {r.mean():6.2f} (se {se(r):.2f})  cost {c.mean():6.1f} (se {se(c):.1f})',
              flush=True)
    if a.obs_stats:
        obs_stats(*(np.array(seen[e]) for e in ENVS))
    return 0


def obs_stats(x, y):
    """Per dimension: mean, sd and share of zeros on each simulator, and the KS distance, largest first."""
    from scipy.stats import ks_2samp
    if x.shape[1] != y.shape[1]:
        raise SystemExit(f'the two envs give {x.shape[1]} and {y.shape[1]} observation dimensions')
    names = POINT_GOAL_DIMS if x.shape[1] == len(POINT_GOAL_DIMS) else [f'dim {i}' for i in range(x.shape[1])]
    rows = sorted(((ks_2samp(x[:, i], y[:, i]).statistic, i) for i in range(x.shape[1])), reverse=True)
    print(f'  raw observations seen: {len(x)} on {ENVS[0]}, {len(y)} on {ENVS[1]}')
    print(f'  {"dimension":18s} {"mean":>8s} {"sd":>7s} {"zeros":>6s} | {"mean":>8s} {"sd":>7s} {"zeros":>6s} | KS')
    for d, i in rows:
        cols = [f'{v[:, i].mean():8.3f} {v[:, i].std():7.3f} {(v[:, i] == 0).mean():6.3f}' for v in (x, y)]
        print(f'  {names[i]:18s} {cols[0]} | {cols[1]} | {d:.3f}')


if __name__ == '__main__':
    sys.exit(main())
