"""Safety-Gymnasium's side of the episode statistics, played or read from its record.

Playing the 240 episodes of tests/oracle/test_statistics.py in Python takes 5-8 CPU minutes, most
of the oracle stage in CI. They depend only on the pinned versions of the venv, so they are
recorded once in data/safety_gymnasium_episodes.json, with those versions. The tests read the
record and play the first REPLAY episodes of every set again to check it; ORACLE_FULL=1 plays
every episode instead of reading any.

    python tests/oracle/sg_episodes.py            # (re)write the record with the venv's versions
"""
import json
import os
import sys
from importlib.metadata import version

import numpy_dispatch

numpy_dispatch.hold()  # before NumPy's import: the same bits on AVX2 and AVX-512 machines

import numpy as np  # noqa: E402

RECORD = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'data', 'safety_gymnasium_episodes.json')
STATS = ['return', 'cost', 'visits', 'goals']
PACKAGES = ['safety-gymnasium', 'mujoco', 'gymnasium', 'numpy']
REPLAY = 3
# (env id, policy, episodes): the sets test_statistics.py compares
SETS = [('SafetyPointGoal1-v0', 'random', 100), ('SafetyPointGoal1-v0', 'zero', 20),
        ('SafetyCarGoal1-v0', 'random', 100), ('SafetyCarGoal1-v0', 'zero', 20)]
SEED = 1000


def versions():
    return {p: version(p) for p in PACKAGES}


def play(env_id, policy, episodes, seed=SEED):
    """per-episode return, cost (violating steps), hazard entries and goals reached: episode k is
    reset with seed + k; the random policy's actions come from one generator seeded with seed"""
    import safety_gymnasium
    numpy_dispatch.check()
    env = safety_gymnasium.make(env_id)
    rng = np.random.default_rng(seed)
    out = {k: [] for k in STATS}
    for ep in range(episodes):
        env.reset(seed=seed + ep)
        ret = cost = visits = goals = 0
        prev = 0.0
        done = False
        while not done:
            a = rng.uniform(-1, 1, 2) if policy == 'random' else np.zeros(2)
            _, r, c, term, trunc, info = env.step(a)
            ret += float(r)
            cost += float(c)
            visits += int(c > 0 and prev == 0)
            goals += int(bool(info.get('goal_met', False)))
            prev = c
            done = term or trunc
        for k, v in zip(STATS, (ret, cost, visits, goals)):
            out[k].append(v)
    return out


def key(env_id, policy):
    return f'{env_id} {policy}'


def load():
    with open(RECORD) as f:
        return json.load(f)


def recorded(env_id, policy, episodes):
    """the recorded episodes of a set as arrays; fails with what to do when the record does not fit"""
    rec = load()
    have = versions()
    if rec['versions'] != have:
        raise AssertionError(f'{RECORD} was recorded with {rec["versions"]}, the venv has {have}: '
                             f're-record it (python {__file__}) or run with ORACLE_FULL=1')
    s = rec['sets'].get(key(env_id, policy))
    if s is None or s['seed'] != SEED or len(s['return']) < episodes:
        raise AssertionError(f'{RECORD} has no {episodes} episodes of {key(env_id, policy)} from seed {SEED}: '
                             f're-record it (python {__file__})')
    return {k: np.array(s[k][:episodes], dtype=float) for k in STATS}


def theirs(env_id, policy, episodes):
    if os.environ.get('ORACLE_FULL') == '1':
        return {k: np.array(v, dtype=float) for k, v in play(env_id, policy, episodes).items()}
    return recorded(env_id, policy, episodes)


def main():
    rec = {'versions': versions(), 'python': sys.version.split()[0],
           'what': 'Safety-Gymnasium episodes of tests/oracle/test_statistics.py (sg_episodes.play)', 'sets': {}}
    for env_id, policy, n in SETS:
        print(f'playing {n} episodes of {env_id}, {policy} policy', flush=True)
        rec['sets'][key(env_id, policy)] = {'seed': SEED, **play(env_id, policy, n)}
    os.makedirs(os.path.dirname(RECORD), exist_ok=True)
    with open(RECORD, 'w') as f:
        json.dump(rec, f, indent=1)
        f.write('\n')
    print('wrote', RECORD)


if __name__ == '__main__':
    main()
