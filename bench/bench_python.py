#!/usr/bin/env python3
"""Env steps/s of SafetyPointGoal1-v0 stepped from a Python loop through fdpi_envs, beside the
C++ VecEnv (Google Benchmark, bench_env) at the same sizes in the same run, and beside the real
Safety-Gymnasium's vector env (MuJoCo) when a Python that has it is given.

    PYTHONPATH=build/python python3 bench/bench_python.py --bench-env build/bench_env \
        [--oracle build/oracle/venv/bin/python] [--sizes 1,16,64] [--min-time 1.0]

Actions are uniform random, drawn ahead of time (256 batches, cycled), as bench_env draws them,
so each column times the env and its binding, not the random numbers. One thread everywhere.
Every figure is the median of three timed runs of at least --min-time seconds.
"""
import argparse
import json
import os
import platform
import subprocess
import sys
import time

ENV_ID = "SafetyPointGoal1-v0"

# the same loop, run in a Python that has Safety-Gymnasium (the oracle venv of `make oracle`)
SAFETY_GYMNASIUM_LOOP = r"""
import sys, time, warnings
warnings.filterwarnings("ignore")
import numpy as np
import safety_gymnasium
n, min_time = int(sys.argv[1]), float(sys.argv[2])
env = safety_gymnasium.vector.make("SafetyPointGoal1-v0", num_envs=n, asynchronous=False)
env.reset(seed=1)
acts = np.random.default_rng(7).uniform(-1, 1, (256, n, 2))
rates = []
for _ in range(3):
    steps, t0 = 0, time.perf_counter()
    while True:
        env.step(acts[steps % 256])
        steps += 1
        el = time.perf_counter() - t0
        if el >= min_time:
            break
    rates.append(n * steps / el)
print(sorted(rates)[1])
"""


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def cpp_rates(bench_env, sizes, min_time):
    pattern = "^VecEnv/%s/envs:(%s)/threads:1/" % (ENV_ID, "|".join(str(n) for n in sizes))
    out = subprocess.run([bench_env, "--benchmark_filter=" + pattern, "--benchmark_format=json",
                          "--benchmark_min_time=%g" % min_time, "--benchmark_repetitions=3",
                          "--benchmark_report_aggregates_only=true"],
                         check=True, capture_output=True, text=True).stdout
    rates = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        n = int(b["name"].split("envs:")[1].split("/")[0])
        rates[n] = b["env_steps/s"]
    missing = [n for n in sizes if n not in rates]
    if missing:
        sys.exit("bench_python: bench_env has no VecEnv/%s row for envs %s" % (ENV_ID, missing))
    return rates


def python_rate(n, min_time):
    import numpy as np
    import fdpi_envs
    env = fdpi_envs.make(ENV_ID, num_envs=n, seed=1, threads=1)
    env.reset()
    acts = np.random.default_rng(7).uniform(-1, 1, (256, n, 2)).astype(np.float32)
    rates = []
    for _ in range(3):
        steps, t0 = 0, time.perf_counter()
        while True:
            env.step(acts[steps % 256])
            steps += 1
            el = time.perf_counter() - t0
            if el >= min_time:
                break
        rates.append(n * steps / el)
    env.close()
    return sorted(rates)[1]


def oracle_rate(python, n, min_time):
    r = subprocess.run([python, "-c", SAFETY_GYMNASIUM_LOOP, str(n), str(min_time)], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("bench_python: Safety-Gymnasium's loop failed in %s:\n%s" % (python, r.stderr[-2000:]))
    return float(r.stdout.strip().splitlines()[-1])


def fmt(x):
    return "%.1fk" % (x / 1000) if x >= 1000 else "%.0f" % x


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--bench-env", required=True, help="the bench_env binary of the same build")
    p.add_argument("--oracle", help="a Python with safety_gymnasium 1.0.0 (build/oracle/venv/bin/python)")
    p.add_argument("--sizes", default="1,16,64", help="comma-separated num_envs (default 1,16,64)")
    p.add_argument("--min-time", type=float, default=1.0, help="seconds per timed run (default 1.0)")
    a = p.parse_args()
    try:
        sizes = [int(s) for s in a.sizes.split(",")]
    except ValueError:
        sys.exit("bench_python: --sizes takes comma-separated integers such as 1,16,64 (got %r)" % a.sizes)
    if not sizes or min(sizes) < 1 or any(n not in (1, 16, 64) for n in sizes):
        sys.exit("bench_python: --sizes must be among 1, 16, 64 (the sizes bench_env registers)")
    if not (0 < a.min_time <= 60):
        sys.exit("bench_python: --min-time must be in (0, 60] seconds")
    if not os.access(a.bench_env, os.X_OK):
        sys.exit("bench_python: no bench_env at %s (build it: make build)" % a.bench_env)
    if a.oracle and not os.access(a.oracle, os.X_OK):
        sys.exit("bench_python: no Python at %s (make oracle builds build/oracle/venv)" % a.oracle)

    cpp = cpp_rates(a.bench_env, sizes, a.min_time)
    print("%s, 1 thread, %s, %s" % (ENV_ID, cpu_model(), time.strftime("%Y-%m-%d")))
    head = "| num_envs | C++ VecEnv | fdpi_envs from Python | Python / C++ |"
    rule = "|---|---|---|---|"
    if a.oracle:
        head += " Safety-Gymnasium from Python | fdpi_envs / Safety-Gymnasium |"
        rule += "---|---|"
    print(head)
    print(rule)
    for n in sizes:
        py = python_rate(n, a.min_time)
        row = "| %d | %s | %s | %.0f %% |" % (n, fmt(cpp[n]), fmt(py), 100 * py / cpp[n])
        if a.oracle:
            sg = oracle_rate(a.oracle, n, a.min_time)
            row += " %s | %.1f× |" % (fmt(sg), py / sg)
        print(row, flush=True)


if __name__ == "__main__":
    main()
