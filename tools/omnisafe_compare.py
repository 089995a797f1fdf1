"""OmniSafe's runs beside ours: last-10 % scores seed by seed and the learning curves, from the
progress.csv files of each (OmniSafe's logger row per epoch, `tools/omnisafe_resumable.py`; ours
the same column names, `fdpi run`).

    build/oracle/venv/bin/python tools/omnisafe_compare.py --title "PPO-Lag, SafetyPointGoal1" \\
        --side "OmniSafe on Safety-Gymnasium" data/learning/omnisafe-ppolag-sg-pg1-1m-s{0,1,2} \\
        --side "ours on our simulator" data/learning/ppo-lag-osdefaults-pg1-1m-s{0,1,2} --limit 25 --svg FIGURE.svg

Each --side is a name and its run folders (two or more sides). Prints a Markdown table: per seed
(the folders in the order given, seed read from each run's settings) the mean of Metrics/EpRet
and Metrics/EpCost over the last 10 % of the epochs and the multiplier at the end where one is
logged, then the mean and sample sd over seeds. --svg writes
return and cost against TotalEnvSteps, one thin line a seed and the mean over seeds thick.
"""
import argparse
import csv
import json
import math
import os
import sys

RET, COST, LAM, STEPS = 'Metrics/EpRet', 'Metrics/EpCost', 'Metrics/LagrangeMultiplier', 'TotalEnvSteps'


class BadRun(Exception):
    pass


def read_run(folder):
    """(seed, rows) of a run folder: rows are dicts of floats, one per epoch"""
    path = os.path.join(folder, 'progress.csv')
    try:
        with open(path, newline='') as f:
            table = list(csv.DictReader(f))
    except OSError as e:
        raise BadRun(f'{folder}: no readable progress.csv ({e.strerror})') from e
    if not table:
        raise BadRun(f'{path}: no rows')
    for key in (RET, COST, STEPS):
        if key not in table[0]:
            raise BadRun(f'{path}: no column {key} (columns: {", ".join(list(table[0])[:8])}, ...)')
    rows = []
    for i, r in enumerate(table):
        try:
            rows.append({k: float(r[k]) for k in (RET, COST, STEPS, LAM) if k in r and r[k] != ''})
        except ValueError as e:
            raise BadRun(f'{path}, row {i + 1}: {e}') from e
        if not all(math.isfinite(v) for v in rows[-1].values()):
            raise BadRun(f'{path}, row {i + 1}: a value is not finite')
    seed = None
    for name in ('run.json', 'config.json'):  # OmniSafe's (the resumable tool) or ours
        p = os.path.join(folder, name)
        if os.path.exists(p):
            with open(p) as f:
                seed = json.load(f).get('seed')
            break
    return seed, rows


def last10(rows):
    """mean return and cost over the last 10 % of the epochs (at least one), the multiplier at the end"""
    k = max(1, round(len(rows) / 10))
    tail = rows[-k:]
    return (sum(r[RET] for r in tail) / k, sum(r[COST] for r in tail) / k, rows[-1].get(LAM), k)


def mean_sd(xs):
    m = sum(xs) / len(xs)
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1)) if len(xs) > 1 else float('nan')
    return m, sd


def table(title, sides):
    out = [f'{title}: last 10 % of the epochs (return / cost / multiplier at the end)', '',
           '| seed | ' + ' | '.join(name for name, _ in sides) + ' |', '|---|' + '---|' * len(sides)]
    n = max(len(runs) for _, runs in sides)
    scores = [[last10(rows) for _, rows in runs] for _, runs in sides]
    for i in range(n):
        seeds = {runs[i][0] for _, runs in sides if i < len(runs)}
        cells = []
        for s, (_, runs) in zip(scores, sides):
            if i >= len(runs):
                cells.append('–')
                continue
            r, c, lam, _ = s[i]
            cells.append(f'{r:.2f} / {c:.1f}' + ('' if lam is None else f' / {lam:.2f}'))
        out.append(f'| {", ".join(str(x) for x in sorted(seeds, key=str))} | ' + ' | '.join(cells) + ' |')
    cells = []
    for s in scores:
        (mr, sr), (mc, sc) = mean_sd([x[0] for x in s]), mean_sd([x[1] for x in s])
        cells.append(f'{mr:.2f} ({sr:.2f}) / {mc:.1f} ({sc:.1f})')
    out.append(f'| mean (sd) | ' + ' | '.join(cells) + ' |')
    return '\n'.join(out)


def figure(title, sides, path, limit=None):
    import matplotlib
    matplotlib.use('Agg')
    matplotlib.rcParams['svg.fonttype'] = 'none'  # labels as text: the figure diffs and greps
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for (name, runs), colour in zip(sides, ('tab:blue', 'tab:orange', 'tab:green', 'tab:red')):
        for ax, key in zip(axes, (RET, COST)):
            for _, rows in runs:
                ax.plot([r[STEPS] for r in rows], [r[key] for r in rows], color=colour, lw=0.6, alpha=0.45)
            n = min(len(rows) for _, rows in runs)
            xs = [runs[0][1][j][STEPS] for j in range(n)]
            ax.plot(xs, [sum(rows[j][key] for _, rows in runs) / len(runs) for j in range(n)], color=colour, lw=2,
                    label=f'{name} (mean of {len(runs)})')
    if limit is not None:
        axes[1].axhline(limit, color='black', lw=0.8, ls='--', label=f'cost limit {limit:g}')
        axes[1].legend(fontsize=8)
    for ax, what in zip(axes, ('episode return', 'episode cost')):
        ax.set_xlabel('environment steps')
        ax.set_ylabel(what)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, format='svg', metadata={'Date': None})


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--title', required=True)
    ap.add_argument('--side', nargs='+', action='append', required=True, metavar=('NAME', 'DIR'),
                    help='a name and its run folders')
    ap.add_argument('--svg', help='write the curves here')
    ap.add_argument('--limit', type=float, help='draw this cost limit on the cost curves')
    a = ap.parse_args()
    if len(a.side) < 2 or any(len(side) < 2 for side in a.side):
        ap.error('give two or more --side NAME DIR [DIR ...], each with at least one run folder')
    try:
        sides = [(side[0], [read_run(d) for d in side[1:]]) for side in a.side]
    except BadRun as e:
        print(f'error: {e}', file=sys.stderr)
        return 2
    print(table(a.title, sides))
    if a.svg:
        figure(a.title, sides, a.svg, a.limit)
    return 0


if __name__ == '__main__':
    sys.exit(main())
