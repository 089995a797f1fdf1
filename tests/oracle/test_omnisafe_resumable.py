"""tools/omnisafe_resumable.py: OmniSafe's PPO-Lag and CPO for 3 epochs in one process, and again
stopped after epochs 1 and 2 and resumed from its checkpoints: the same rows (every column but the
timings) and the same parameter bits."""
import csv
import os
import subprocess
import sys

import pytest
import torch

TOOL = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'tools', 'omnisafe_resumable.py')
ARGS = ['--algo', 'PPOLag', '--env', 'SafetyPointGoal1-v0', '--seed', '3', '--steps', '3000',
        '--set', 'algo_cfgs.steps_per_epoch=1000', '--set', 'algo_cfgs.update_iters=1',
        '--set', 'train_cfgs.torch_threads=1', '--set', 'logger_cfgs.use_tensorboard=false']


def with_algo(algo):
    return [algo if a == 'PPOLag' else a for a in ARGS]


def train(out, *extra, algo='PPOLag'):
    r = subprocess.run([sys.executable, TOOL, *with_algo(algo), '--out', str(out), *extra], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return r.stdout


def rows(out):
    with open(os.path.join(out, 'progress.csv'), newline='') as f:
        table = list(csv.DictReader(f))
    return [{k: v for k, v in row.items() if not k.startswith('Time/')} for row in table]


# CPO sets its actor's parameters as views into one flat vector: without the tool giving the loaded
# actor that layout, the resumed rollout differs from its first action (seen)
@pytest.mark.parametrize('algo', ['PPOLag', 'CPO'])
def test_resumed_run_equals_uninterrupted(tmp_path, algo):
    straight, resumed = tmp_path / 'straight', tmp_path / 'resumed'
    train(straight, algo=algo)
    assert 'stopped after epoch 1' in train(resumed, '--stop-after', '1', algo=algo)
    assert 'stopped after epoch 2' in train(resumed, '--stop-after', '1', algo=algo)
    train(resumed, algo=algo)
    a, b = rows(straight), rows(resumed)
    assert len(a) == len(b) == 3
    assert len(a[0]) > 20, sorted(a[0])
    for i, (x, y) in enumerate(zip(a, b)):
        diff = {k: (x[k], y[k]) for k in x if x[k] != y[k]}
        assert not diff, f'epoch {i + 1}: {diff}'
    pa = torch.load(straight / 'checkpoint.pt', weights_only=False)['actor_critic']
    pb = torch.load(resumed / 'checkpoint.pt', weights_only=False)['actor_critic']
    assert pa.keys() == pb.keys()
    for k in pa:
        assert torch.equal(pa[k], pb[k]), k
    with open(resumed / 'resumes.log') as f:
        assert len(f.readlines()) == 3


def test_bad_input_is_refused_and_nothing_is_written(tmp_path):
    base = ['--env', 'SafetyPointGoal1-v0', '--seed', '0']
    cases = [
        (['--algo', 'SACLag', *base, '--steps', '40000'], "is not one of OmniSafe"),
        (['--algo', 'PPOLag', '--env', 'Nope-v0', '--seed', '0', '--steps', '40000'], 'is not an env OmniSafe supports'),
        (['--algo', 'PPOLag', *base, '--steps', '100'], 'is less than one epoch'),
        (['--algo', 'PPOLag', *base, '--steps', '40000', '--set', 'algo_cfgs.nope=1'], 'OmniSafe refused the settings'),
        (['--algo', 'PPOLag', *base, '--steps', '40000', '--set', 'nokey'], '--set takes KEY=VALUE'),
    ]
    for i, (args, message) in enumerate(cases):
        out = tmp_path / f'case{i}'
        r = subprocess.run([sys.executable, TOOL, *args, '--out', str(out)], capture_output=True, text=True)
        assert r.returncode == 2 and message in r.stderr, (args, r.returncode, r.stderr[-1000:])
        assert not (out / 'run.json').exists() and not (out / 'checkpoint.pt').exists(), args
    # a folder of another run is not resumed with these arguments
    other = tmp_path / 'other'
    other.mkdir()
    (other / 'run.json').write_text('{"algo": "CPO"}')
    r = subprocess.run([sys.executable, TOOL, '--algo', 'PPOLag', *base, '--steps', '40000', '--out', str(other)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and 'holds a run of' in r.stderr, r.stderr[-1000:]
    assert (other / 'run.json').read_text() == '{"algo": "CPO"}'


def test_damaged_checkpoint_stops_the_run_and_is_kept(tmp_path):
    out = tmp_path / 'run'
    out.mkdir()
    (out / 'run.json').write_text('{"algo": "PPOLag", "env": "SafetyPointGoal1-v0", "seed": 0, "steps": 40000, "set": []}')
    (out / 'checkpoint.pt').write_bytes(b'not a checkpoint')
    r = subprocess.run([sys.executable, TOOL, '--algo', 'PPOLag', '--env', 'SafetyPointGoal1-v0', '--seed', '0',
                        '--steps', '40000', '--out', str(out)], capture_output=True, text=True)
    assert r.returncode == 1 and 'cannot be read' in r.stderr, (r.returncode, r.stderr[-1000:])
    assert (out / 'checkpoint.pt').read_bytes() == b'not a checkpoint'
    assert not (out / 'progress.csv').exists()


def test_unverified_algorithm_is_refused(tmp_path):
    # an algorithm whose resume was not compared with a straight run: the tool says so, runs nothing
    r = subprocess.run([sys.executable, TOOL, *with_algo('PCPO'), '--out', str(tmp_path / 'pcpo')],
                       capture_output=True, text=True)
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert '--algo PCPO' in r.stderr and 'PPOLag, CPO' in r.stderr, r.stderr
    assert not (tmp_path / 'pcpo').exists()
