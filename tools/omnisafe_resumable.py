"""OmniSafe's on-policy training, resumable between epochs, for runs longer than a session.

OmniSafe 0.5.0 (the oracle venv, `make oracle`) has no resume. This driver builds OmniSafe's own
algorithm through `omnisafe.Agent` and runs the same epoch as `PolicyGradient.learn` (rollout,
update, noise annealing, actor lr scheduler, the logger's row), then, after every epoch, writes a
checkpoint of everything the next epoch reads: the actor-critic and its optimisers and scheduler,
the Lagrange multiplier and its optimiser (where the algorithm has one), the env wrappers'
normalisers, Safety-Gymnasium's layout generator, the torch / NumPy / Python random states and the
logger's windows (the 100-episode EpRet/EpCost/EpLen that the multiplier reads); a loaded CPO actor
is given the flat-vector parameter layout its own update leaves (the low bits depend on it). The env is reset at
every epoch's start in OmniSafe, so no episode spans a checkpoint: a resumed run gives the same rows
as one that never stopped (the self-test in tests/oracle/test_omnisafe_resumable.py).

    build/oracle/venv/bin/python tools/omnisafe_resumable.py --algo PPOLag --env SafetyPointGoal1-v0 \\
        --seed 0 --steps 1000000 --out DIR [--set train_cfgs.torch_threads=1 ...] [--stop-after K]

DIR/progress.csv has one row per epoch with OmniSafe's own keys (its logger's row); DIR/run.json
the command's settings; DIR/checkpoint.pt the state after the last finished epoch; DIR/resumes.log
a line per start. Run the same command again to resume. --stop-after K stops after K epochs of
this process (for the self-test). An epoch cut by a signal is done again from its start.
"""
import argparse
import csv
import json
import os
import random
import sys
import time

import numpy as np
import torch


def parse_value(text):
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return {'true': True, 'false': False}.get(text.lower(), text)


def nested(sets):
    """['a.b=1', ...] -> {'a': {'b': 1}}"""
    out = {}
    for item in sets:
        if '=' not in item:
            raise ValueError(f'--set takes KEY=VALUE (a dotted OmniSafe config key), got {item!r}')
        key, value = item.split('=', 1)
        node = out
        parts = key.split('.')
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node[parts[-1]] = parse_value(value)
    return out


def wrappers(env):
    """the chain of OmniSafe env wrappers from the adapter's env inwards"""
    chain = []
    while env is not None:
        chain.append(env)
        env = getattr(env, '_env', None) if '_env' in getattr(env, '__dict__', {}) else None
    return chain


def normalisers(algo):
    found = {}
    for i, w in enumerate(wrappers(algo._env._env)):
        for name in ('_obs_normalizer', '_reward_normalizer', '_cost_normalizer'):
            if name in w.__dict__:
                found[f'{i}.{type(w).__name__}.{name}'] = w.__dict__[name]
    return found


def layout_generator(algo):
    """Safety-Gymnasium's RandomState that draws every reset's layout"""
    inner = wrappers(algo._env._env)[-1]  # the gymnasium env inside omnisafe's SafetyGymnasiumEnv
    return inner.unwrapped.task.random_generator.random_generator


def optimisers(algo):
    ac = algo._actor_critic
    out = {}
    for name in ('actor_optimizer', 'reward_critic_optimizer', 'cost_critic_optimizer', 'actor_scheduler'):
        if hasattr(ac, name):
            out[name] = getattr(ac, name)
    lag = getattr(algo, '_lagrange', None)
    if lag is not None:
        out['lambda_optimizer'] = lag.lambda_optimizer
    return out


def state_of(algo, epoch, elapsed):
    lag = getattr(algo, '_lagrange', None)
    log = algo._logger
    return {
        'epoch': epoch,
        'elapsed': elapsed,
        'actor_critic': algo._actor_critic.state_dict(),
        'optimisers': {k: v.state_dict() for k, v in optimisers(algo).items()},
        'lagrangian_multiplier': None if lag is None else lag.lagrangian_multiplier.detach().clone(),
        'normalisers': {k: v.state_dict() for k, v in normalisers(algo).items()},
        'layout_generator': layout_generator(algo).get_state(),
        'rng': {'torch': torch.get_rng_state(), 'numpy': np.random.get_state(), 'python': random.getstate()},
        'logger': {'data': {k: list(v) for k, v in log._data.items()}, 'current_row': dict(log._current_row),
                   'epoch': log._epoch},
    }


def load_dicts(what, have, saved):
    """each object of `have` takes its state from `saved`, which must name the same ones"""
    if set(have) != set(saved):
        raise SystemExit(f'error: the checkpoint has the {what} {sorted(saved)}, this run {sorted(have)}')
    for k, v in have.items():
        v.load_state_dict(saved[k])


def sets_actor_from_flat_vector(algo):
    from omnisafe.algorithms.on_policy.base.natural_pg import NaturalPG
    return isinstance(algo, NaturalPG)


def load_state(algo, st):
    algo._actor_critic.load_state_dict(st['actor_critic'])
    load_dicts('optimisers', optimisers(algo), st['optimisers'])
    lag = getattr(algo, '_lagrange', None)
    if (lag is None) != (st['lagrangian_multiplier'] is None):
        raise SystemExit('error: the checkpoint and the algorithm disagree on having a Lagrange multiplier')
    if lag is not None:
        with torch.no_grad():
            lag.lagrangian_multiplier.copy_(st['lagrangian_multiplier'])
    if sets_actor_from_flat_vector(algo):
        # TRPO, CPO and the rest of NaturalPG's family set the actor's parameters as views into one
        # flat vector (omnisafe.utils.tools.set_param_values_to_model); the product kernels round
        # differently on those than on separately allocated tensors, so the loaded actor is given
        # the same layout (without it a resumed CPO's next rollout differs from the first action on)
        from omnisafe.utils.tools import get_flat_params_from, set_param_values_to_model
        set_param_values_to_model(algo._actor_critic.actor, get_flat_params_from(algo._actor_critic.actor))
    load_dicts('normalisers', normalisers(algo), st['normalisers'])
    layout_generator(algo).set_state(st['layout_generator'])
    torch.set_rng_state(st['rng']['torch'])
    np.random.set_state(st['rng']['numpy'])
    random.setstate(st['rng']['python'])
    log = algo._logger
    for k, values in st['logger']['data'].items():
        d = log._data[k]
        d.clear()
        d.extend(values)
    log._current_row.update(st['logger']['current_row'])
    log._epoch = st['logger']['epoch']


def save_atomic(obj, path):
    tmp = path + '.tmp'
    torch.save(obj, tmp)
    with open(tmp, 'rb') as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)


def keep_rows(path, rows):
    """progress.csv cut to its header and first `rows` rows (a row written after the last checkpoint
    is written again by the epoch done again)"""
    if not os.path.exists(path):
        return
    with open(path, newline='') as f:
        lines = list(csv.reader(f))
    with open(path, 'w', newline='') as f:
        csv.writer(f).writerows(lines[:1 + rows] if lines else [])


# the algorithms whose resumed runs were seen to equal an uninterrupted one
VERIFIED = ('PPOLag', 'CPO')


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--algo', required=True, help='|'.join(VERIFIED))
    ap.add_argument('--env', required=True)
    ap.add_argument('--seed', type=int, required=True)
    ap.add_argument('--steps', type=int, required=True, help='train_cfgs.total_steps')
    ap.add_argument('--out', required=True)
    ap.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                    help='an OmniSafe config key, dotted (algo_cfgs.steps_per_epoch=2000)')
    ap.add_argument('--stop-after', type=int, default=0, help='stop after this many epochs of this process')
    a = ap.parse_args()

    import omnisafe  # after argparse: --help needs no torch start-up
    from omnisafe.algorithms import ALGORITHMS
    from omnisafe.envs import support_envs

    on_policy = ALGORITHMS['on-policy']
    if a.algo not in on_policy:
        ap.error(f'--algo {a.algo!r} is not one of OmniSafe {omnisafe.__version__}\'s on-policy algorithms: '
                 f'{", ".join(on_policy)}')
    if a.algo not in VERIFIED:
        ap.error(f'--algo {a.algo}: a resume is known to continue the run exactly only for '
                 f'{", ".join(VERIFIED)} (tests/oracle/test_omnisafe_resumable.py); the others are untried')
    if a.env not in support_envs():
        ap.error(f'--env {a.env!r} is not an env OmniSafe supports (e.g. SafetyPointGoal1-v0)')
    if a.steps < 1 or a.seed < 0 or a.stop_after < 0:
        ap.error('--steps must be >= 1, --seed and --stop-after >= 0')
    try:
        cfgs = nested(a.set)
    except ValueError as e:
        ap.error(str(e))

    out = os.path.abspath(a.out)
    os.makedirs(out, exist_ok=True)
    run = {'algo': a.algo, 'env': a.env, 'seed': a.seed, 'steps': a.steps, 'set': a.set,
           'omnisafe': omnisafe.__version__, 'torch': torch.__version__}
    run_path, ckpt_path, progress = (os.path.join(out, n) for n in ('run.json', 'checkpoint.pt', 'progress.csv'))
    if os.path.exists(run_path):
        with open(run_path) as f:
            before = json.load(f)
        if {k: before.get(k) for k in ('algo', 'env', 'seed', 'steps', 'set')} != \
                {k: run[k] for k in ('algo', 'env', 'seed', 'steps', 'set')}:
            ap.error(f'{out} holds a run of {before}, not of these arguments: use another --out')

    cfgs['seed'] = a.seed
    cfgs.setdefault('train_cfgs', {})['total_steps'] = a.steps
    cfgs['train_cfgs'].setdefault('device', 'cpu')
    cfgs.setdefault('logger_cfgs', {})['log_dir'] = os.path.join(out, 'omnisafe')
    try:
        agent = omnisafe.Agent(a.algo, a.env, custom_cfgs=cfgs)
    except (AssertionError, KeyError, TypeError, ValueError) as e:  # OmniSafe's checks of the config
        ap.error(f'OmniSafe refused the settings: {type(e).__name__}: {e}')
    algo = agent.agent
    if algo._cfgs.train_cfgs.epochs < 1:
        ap.error(f'--steps {a.steps} is less than one epoch ({algo._cfgs.algo_cfgs.steps_per_epoch} steps)')
    if not os.path.exists(run_path):
        with open(run_path, 'w') as f:
            json.dump(run, f, indent=1)
    epochs = algo._cfgs.train_cfgs.epochs
    steps_per_epoch = algo._cfgs.algo_cfgs.steps_per_epoch

    done, elapsed = 0, 0.0
    if os.path.exists(ckpt_path):
        try:
            st = torch.load(ckpt_path, weights_only=False)
        except Exception as e:  # a damaged file: nothing is overwritten, the run stops
            raise SystemExit(f'error: {ckpt_path} cannot be read ({type(e).__name__}: {e}); it is left as it is')
        load_state(algo, st)
        done, elapsed = st['epoch'], st['elapsed']
    keep_rows(progress, done)
    with open(os.path.join(out, 'resumes.log'), 'a') as f:
        f.write(f'{time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())} start at epoch {done} of {epochs}, '
                f'pid {os.getpid()}\n')
    if done >= epochs:
        print(f'{out}: finished ({epochs} epochs)')
        return

    log = algo._logger
    ac = algo._actor_critic
    start = time.time() - elapsed
    this_process = 0
    for epoch in range(done, epochs):
        t_epoch = time.time()
        t = time.time()
        algo._env.rollout(steps_per_epoch=steps_per_epoch, agent=ac, buffer=algo._buf, logger=log)
        log.store({'Time/Rollout': time.time() - t})
        t = time.time()
        algo._update()
        log.store({'Time/Update': time.time() - t})
        if algo._cfgs.model_cfgs.exploration_noise_anneal:
            ac.annealing(epoch)
        if algo._cfgs.model_cfgs.actor.lr is not None:
            ac.actor_scheduler.step()
        log.store({
            'TotalEnvSteps': (epoch + 1) * steps_per_epoch,
            'Time/FPS': steps_per_epoch / (time.time() - t_epoch),
            'Time/Total': time.time() - start,
            'Time/Epoch': time.time() - t_epoch,
            'Train/Epoch': epoch,
            'Train/LR': 0.0 if algo._cfgs.model_cfgs.actor.lr is None else ac.actor_scheduler.get_last_lr()[0],
        })
        log.dump_tabular()
        row = dict(log._current_row)
        new = not os.path.exists(progress) or os.path.getsize(progress) == 0
        with open(progress, 'a', newline='') as f:
            w = csv.writer(f)
            if new:
                w.writerow(row.keys())
            w.writerow(row.values())
        if (epoch + 1) % algo._cfgs.logger_cfgs.save_model_freq == 0 or epoch + 1 == epochs:
            log.torch_save()
        save_atomic(state_of(algo, epoch + 1, time.time() - start), ckpt_path)
        this_process += 1
        if a.stop_after and this_process >= a.stop_after and epoch + 1 < epochs:
            print(f'stopped after epoch {epoch + 1} of {epochs} (--stop-after)')
            return
    print(f'{out}: finished ({epochs} epochs)')


if __name__ == '__main__':
    sys.exit(main())
