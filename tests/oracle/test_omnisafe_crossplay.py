"""tools/omnisafe_crossplay.py --obs-stats: the per-dimension table (mean, sd, share of exact zeros,
Kolmogorov-Smirnov distance, largest first) on made-up observations with hand-computed values."""
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'tools'))
import omnisafe_crossplay  # noqa: E402


def rows(text):
    return [line.split() for line in text.splitlines() if line.startswith('  dim ')]


def test_obs_stats_by_hand(capsys):
    # dim 0: all zeros on one side, all ones on the other: KS 1, zeros 1 and 0, means 0 and 1, sd 0.
    # dim 1: the same values on both: KS 0. dim 2: {0, 1, 2, 3} against {2, 3, 4, 5}: the CDFs differ
    # by at most 2/4 (at 1 and at 3), so KS 0.5; means 1.5 and 3.5, sd sqrt(1.25) = 1.118.
    x = np.array([[0, 7, 0], [0, 7, 1], [0, 7, 2], [0, 7, 3]], float)
    y = np.array([[1, 7, 2], [1, 7, 3], [1, 7, 4], [1, 7, 5]], float)
    omnisafe_crossplay.obs_stats(x, y)
    r = rows(capsys.readouterr().out)
    assert [row[1] for row in r] == ['0', '2', '1']  # largest distance first
    assert r[0][2:] == ['0.000', '0.000', '1.000', '|', '1.000', '0.000', '0.000', '|', '1.000']
    assert r[1][2:] == ['1.500', '1.118', '0.250', '|', '3.500', '1.118', '0.000', '|', '0.500']
    assert r[2][2:] == ['7.000', '0.000', '0.000', '|', '7.000', '0.000', '0.000', '|', '0.000']


def test_obs_stats_names_point_goal_dims(capsys):
    x = np.zeros((3, 60))
    y = np.zeros((3, 60))
    y[:, 1] = 1.0
    omnisafe_crossplay.obs_stats(x, y)
    first = [line for line in capsys.readouterr().out.splitlines() if line.startswith('  ') and '|' in line][1]
    assert first.split()[:2] == ['accelerometer', 'y']


def test_obs_stats_refuses_other_shapes():
    with pytest.raises(SystemExit, match='60 and 12'):
        omnisafe_crossplay.obs_stats(np.zeros((2, 60)), np.zeros((2, 12)))
