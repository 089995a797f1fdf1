"""tools/omnisafe_compare.py: the last-10 % scores and their mean and sd over seeds, computed by hand
on made-up run folders; bad folders refused with the reason; the figure written."""
import csv
import json
import os
import subprocess
import sys

TOOL = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'tools', 'omnisafe_compare.py')


def run_folder(path, seed, returns, costs, lams=None, settings='run.json'):
    path.mkdir()
    (path / settings).write_text(json.dumps({'seed': seed}))
    with open(path / 'progress.csv', 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['Metrics/EpRet', 'Metrics/EpCost', 'TotalEnvSteps'] + (['Metrics/LagrangeMultiplier'] if lams else []))
        for i, (r, c) in enumerate(zip(returns, costs)):
            w.writerow([r, c, 1000 * (i + 1)] + ([lams[i]] if lams else []))
    return str(path)


def compare(*args):
    return subprocess.run([sys.executable, TOOL, '--title', 'T', *args], capture_output=True, text=True)


def test_scores_by_hand(tmp_path):
    # 20 epochs: the last 10 % are the last 2. Theirs: seed 0 (9+11)/2 = 10, cost (20+30)/2 = 25,
    # λ 0.5 at the end; seed 1 (4+6)/2 = 5, cost 40. Mean 7.5, sd sqrt(((10-7.5)^2+(5-7.5)^2)/1) = 3.54;
    # cost mean 32.5, sd 10.61. Ours: one seed (no λ, logged from config.json): 2, 1; sd undefined.
    t0 = run_folder(tmp_path / 't0', 0, [0] * 18 + [9, 11], [99] * 18 + [20, 30], [0.1] * 19 + [0.5])
    t1 = run_folder(tmp_path / 't1', 1, [100] * 18 + [4, 6], [0] * 18 + [40, 40], [0.1] * 20)
    o0 = run_folder(tmp_path / 'o0', 0, [7] * 18 + [1, 3], [5] * 18 + [0, 2], settings='config.json')
    svg = tmp_path / 'f.svg'
    r = compare('--side', 'OmniSafe on Safety-Gymnasium', t0, t1, '--side', 'ours on our simulator', o0,
                '--limit', '25', '--svg', str(svg))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert '| 0 | 10.00 / 25.0 / 0.50 | 2.00 / 1.0 |' in lines, r.stdout
    assert '| 1 | 5.00 / 40.0 / 0.10 | – |' in lines, r.stdout
    assert '| mean (sd) | 7.50 (3.54) / 32.5 (10.6) | 2.00 (nan) / 1.0 (nan) |' in lines, r.stdout
    text = svg.read_text()  # text kept as text in the SVG
    for label in ('OmniSafe on Safety-Gymnasium (mean of 2)', 'ours on our simulator (mean of 1)', 'cost limit 25'):
        assert label in text, label


def test_bad_folders_are_refused(tmp_path):
    good = run_folder(tmp_path / 'good', 0, [1, 2], [3, 4])
    nocol = tmp_path / 'nocol'
    nocol.mkdir()
    (nocol / 'progress.csv').write_text('Metrics/EpRet,TotalEnvSteps\n1,1000\n')
    nan = run_folder(tmp_path / 'nan', 0, [1, 'nan'], [3, 4])
    text = run_folder(tmp_path / 'text', 0, [1, 'x'], [3, 4])
    empty = tmp_path / 'empty'
    empty.mkdir()
    (empty / 'progress.csv').write_text('Metrics/EpRet,Metrics/EpCost,TotalEnvSteps\n')
    cases = [(str(tmp_path / 'missing'), 'no readable progress.csv'), (str(nocol), 'no column Metrics/EpCost'),
             (nan, 'not finite'), (text, 'row 2'), (str(empty), 'no rows')]
    for folder, message in cases:
        svg = tmp_path / 'never.svg'
        r = compare('--side', 'A', good, '--side', 'B', folder, '--svg', str(svg))
        assert r.returncode == 2 and message in r.stderr, (folder, r.returncode, r.stderr)
        assert r.stdout == '' and not svg.exists(), folder
    for args in (['--side', 'A', good], ['--side', 'A', good, '--side', 'B']):
        r = compare(*args)
        assert r.returncode == 2 and 'two or more --side' in r.stderr, (args, r.stderr)
