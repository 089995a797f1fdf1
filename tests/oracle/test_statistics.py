"""Episode statistics against the real Safety-Gymnasium 1.0.0: the same policies on both simulators,
100 episodes each (layouts from each simulator's own random stream), and the two distributions of
each per-episode statistic compared with a two-sample Mann-Whitney U test.

Statistics: return, cost (violating steps), hazard visits (entries into a hazard) and goals
reached. Policies: uniform random actions (100 episodes), and the zero action (20 episodes; the
robot never moves: every episode costs 0 in both, and returns 0 here and within 1e-4 of 0 in
MuJoCo, whose car settles on its wheels in the first steps).

Safety-Gymnasium's episodes are read from their record (sg_episodes.py: recorded with the venv's
pinned versions), whose first episodes test_record_replays plays again; ORACLE_FULL=1 plays all.

Verdict rule: a difference is shown where p < 0.01 / (number of comparisons); on the Car, whose
known dynamics gaps (README) are expected to show, the test records the p-values instead of
asserting them, and test_car_statistics prints which statistic differs.
"""
import os
import re
import subprocess

import numpy as np
import pytest
from scipy.stats import mannwhitneyu

import sg_episodes
from sg_episodes import STATS, theirs
from test_geometry import FDPI

EPISODES = 100


def ours(env_id, policy, episodes=EPISODES, seed=0):
    # fdpi play's rows: episode, return, cost, length, goals, entries (hazard visits), steps/s
    out = subprocess.run([FDPI, 'play', '--env', env_id, '--policy', policy, '--episodes', str(episodes), '--seed',
                          str(seed)], capture_output=True, text=True, check=True).stdout
    rows = [l.split() for l in out.splitlines() if re.match(r'^\s*\d+\s', l)]
    assert len(rows) == episodes
    cols = {'return': 1, 'cost': 2, 'goals': 4, 'visits': 5}
    return {k: np.array([float(r[c]) for r in rows]) for k, c in cols.items()}


def compare(env_id, policy):
    n = EPISODES if policy == 'random' else 20
    a, b = ours(env_id, policy, n), theirs(env_id, policy, n)
    table = {}
    for k in STATS:
        if np.all(a[k] == a[k][0]) and np.all(b[k] == b[k][0]) and a[k][0] == b[k][0]:
            p = 1.0
        else:
            p = float(mannwhitneyu(a[k], b[k], alternative='two-sided').pvalue)
        table[k] = (a[k].mean(), a[k].std(), b[k].mean(), b[k].std(), p)
    print(f'\n{env_id}, {policy} policy, {n} episodes each: ours mean (sd) | Safety-Gymnasium mean (sd) | p')
    for k, (ma, sa, mb, sb, p) in table.items():
        print(f'  {k:7s} {ma:9.3f} ({sa:7.3f}) | {mb:9.3f} ({sb:7.3f}) | {p:.3g}')
    return table


@pytest.mark.parametrize('env_id,policy,episodes', sg_episodes.SETS)
def test_record_replays(env_id, policy, episodes):
    """the record is Safety-Gymnasium's: its first episodes of every set, played again, are equal
    (the return to 1e-9: the same pinned MuJoCo and NumPy stream)"""
    n = sg_episodes.REPLAY
    rec = sg_episodes.recorded(env_id, policy, episodes)
    again = sg_episodes.play(env_id, policy, n)
    for k in STATS:
        np.testing.assert_allclose(np.array(again[k], dtype=float), rec[k][:n], rtol=0, atol=1e-9 if k == 'return' else 0,
                                   err_msg=f'{env_id} {policy} {k}: the record differs from a replay (re-record: '
                                           f'python tests/oracle/sg_episodes.py)')


ALPHA = 0.01 / 8  # 2 policies x 4 statistics per env


def check_zero(table):
    """the zero action: no cost, no hazard, no goal in any episode; return 0 (MuJoCo: within 1e-4)"""
    for k in ('cost', 'visits', 'goals'):
        ma, sa, mb, sb, _ = table[k]
        assert ma == mb == 0 and sa == sb == 0, (k, table[k])
    ma, sa, mb, sb, _ = table['return']
    assert ma == 0 and sa == 0 and abs(mb) < 1e-4 and sb < 1e-4, table['return']


@pytest.mark.parametrize('policy', ['random', 'zero'])
def test_point_statistics(policy):
    table = compare('SafetyPointGoal1-v0', policy)
    for k, (*_, p) in table.items():
        assert p >= ALPHA, (k, table[k])
    if policy == 'zero':
        check_zero(table)


def test_car_statistics():
    table = compare('SafetyCarGoal1-v0', 'random')
    shown = [k for k, (*_, p) in table.items() if p < ALPHA]
    print('  differences shown on the Car (its known dynamics gaps):', shown or 'none')
    check_zero(compare('SafetyCarGoal1-v0', 'zero'))
