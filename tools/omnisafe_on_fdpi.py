"""OmniSafe's learners on fdpi's simulators: an OmniSafe CMDP backed by the fdpi_envs module.

The env ids are fdpi's with an "Fdpi-" prefix (Fdpi-SafetyPointGoal1-v0), so that OmniSafe's own
Safety-Gymnasium ids stay what they are. Run it with the oracle venv's Python (OmniSafe 0.5.0)
and the module on PYTHONPATH:

    make python oracle
    PYTHONPATH=build/python build/oracle/venv/bin/python tools/omnisafe_on_fdpi.py \\
        --algo PPOLag --env SafetyPointGoal1-v0 --steps 200000 --seed 0 --out runs/omnisafe

Anything else given as KEY=VALUE goes to OmniSafe's configuration (e.g. algo_cfgs.steps_per_epoch=4000).
fdpi_envs resets an env that ended inside the same step() and truncates at the time limit, as
Safety-Gymnasium's vector env does, so neither of OmniSafe's auto-reset and time-limit wrappers
is used; with one env OmniSafe adds the batch dimension itself (its Unsqueeze wrapper).
"""
from __future__ import annotations

import argparse
import sys
import time
from typing import Any, ClassVar

import numpy as np
import torch

import fdpi_envs
import omnisafe
from omnisafe.envs.core import CMDP, env_register

PREFIX = "Fdpi-"


@env_register
class FdpiEnv(CMDP):
    need_auto_reset_wrapper = False
    need_time_limit_wrapper = False
    _support_envs: ClassVar[list[str]] = [PREFIX + e["id"] for e in fdpi_envs.envs()]

    def __init__(self, env_id: str, num_envs: int = 1, device: torch.device | str = "cpu", **kwargs: Any) -> None:
        super().__init__(env_id)
        self._num_envs = num_envs
        self._device = torch.device(device)
        self._env = fdpi_envs.make(env_id[len(PREFIX):], num_envs=num_envs, seed=0, threads=1)
        self._action_space = self._env.single_action_space
        self._observation_space = self._env.single_observation_space
        self._metadata = {}

    def _out(self, x: np.ndarray) -> torch.Tensor:
        t = torch.as_tensor(np.asarray(x), dtype=torch.float32, device=self._device)
        return t[0] if self._num_envs == 1 else t  # one env: unbatched, as OmniSafe expects

    def step(self, action: torch.Tensor):
        a = action.detach().cpu().numpy().reshape(self._num_envs, -1)
        obs, reward, cost, terminated, truncated, info = self._env.step(a)
        out = {}
        if "final_observation" in info:
            dim = obs.shape[-1]
            final = np.stack([f if f is not None else np.zeros(dim, np.float32) for f in info["final_observation"]])
            out["final_observation"] = self._out(final)
        return (self._out(obs), self._out(reward), self._out(cost), self._out(terminated), self._out(truncated), out)

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, _ = self._env.reset(seed=seed)
        return self._out(obs), {}

    @property
    def max_episode_steps(self) -> int:
        return self._env.max_episode_steps

    def set_seed(self, seed: int) -> None:
        self.reset(seed=seed)

    def render(self) -> Any:
        return None

    def close(self) -> None:
        self._env.close()


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--algo", default="PPOLag")
    p.add_argument("--env", default="SafetyPointGoal1-v0")
    p.add_argument("--steps", type=int, default=200000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="runs/omnisafe")
    p.add_argument("cfg", nargs="*", help="KEY=VALUE settings of OmniSafe (dotted keys)")
    a = p.parse_args()
    if a.env not in [e["id"] for e in fdpi_envs.envs()]:
        print(f"unknown env {a.env!r} (fdpi envs lists them)", file=sys.stderr)
        return 2
    cfg: dict[str, Any] = {"seed": a.seed,
                           "train_cfgs": {"total_steps": a.steps, "torch_threads": 1, "vector_env_nums": 1},
                           "logger_cfgs": {"log_dir": a.out, "use_tensorboard": False}}
    for kv in a.cfg:
        if "=" not in kv:
            print(f"settings are KEY=VALUE, got {kv!r}", file=sys.stderr)
            return 2
        key, value = kv.split("=", 1)
        node = cfg
        *path, last = key.split(".")
        for k in path:
            node = node.setdefault(k, {})
        try:
            node[last] = int(value)
        except ValueError:
            try:
                node[last] = float(value)
            except ValueError:
                node[last] = value
    t0 = time.time()
    agent = omnisafe.Agent(a.algo, PREFIX + a.env, custom_cfgs=cfg)
    agent.learn()
    print(f"{a.algo} on {a.env} (fdpi's simulator), {a.steps} steps, seed {a.seed}: {time.time() - t0:.0f} s; log in {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
