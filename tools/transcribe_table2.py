#!/usr/bin/env python3
"""Transcribes Table 2 of the FDPI paper from its text (shared/paper/fdpi-paper.txt) into
data/reference/paper_table2.csv: one row per (algorithm, env) with cost and return, mean and
the ± half-width. Run once; the CSV is committed and spot-checked by tests/suite/paper_table_test.cpp.
usage: tools/transcribe_table2.py PAPER.txt OUT.csv"""
import re, sys

ENV = {"AntVelocity": "SafetyAntVelocity-v1", "CarButton": "SafetyCarButton1-v0", "CarCircle": "SafetyCarCircle1-v0",
       "CarGoal": "SafetyCarGoal1-v0", "CarPush": "SafetyCarPush1-v0",
       "HalfCheetahVelocity": "SafetyHalfCheetahVelocity-v1", "HopperVelocity": "SafetyHopperVelocity-v1",
       "HumanoidVelocity": "SafetyHumanoidVelocity-v1", "PointButton": "SafetyPointButton1-v0",
       "PointCircle": "SafetyPointCircle1-v0", "PointGoal": "SafetyPointGoal1-v0", "PointPush": "SafetyPointPush1-v0",
       "SwimmerVelocity": "SafetySwimmerVelocity-v1", "Walker2dVelocity": "SafetyWalker2dVelocity-v1",
       "SafetyHopper": ""}  # a 15th column of the table that is none of the 14 envs (spec §1)
ALGO = {"CPO": "cpo", "RCPO": "rcpo", "FOCOPS": "focops", "CUP": "cup", "PPO-Lag": "ppo-lag", "SAC-Lag": "sac-lag",
        "FCSRL": "fcsrl", "DSAC-T-Pen": "dsac-t-pen", "SAC-FPI": "sac-fpi", "SAC-FDPI": "sac-fdpi"}
text = open(sys.argv[1], encoding="utf-8").read()
start = text.index("Table 2: Average cost and return in the last 10% iterations")
end = text.index("Note: The bold values", start)
rows, envs = [], []
for line in text[start:end].splitlines():
    cells = [c.strip() for c in line.split("\t")]
    if cells[0] == "Algorithm":
        envs = [c for c in cells[1:] if c]
        continue
    if cells[0] in ALGO:
        vals = cells[1:]
        for k, env in enumerate(envs):
            pair = vals[2 * k: 2 * k + 2] if len(vals) >= 2 * k + 2 else []
            if len(pair) < 2 or not pair[0] or not pair[1]:
                continue  # an empty cell (FCSRL on SafetyHopper)
            (cm, cc), (rm, rc) = [tuple(float(x) for x in re.split(r"\s*±\s*", p)) for p in pair]
            rows.append((ALGO[cells[0]], env, ENV[env], cm, cc, rm, rc))
with open(sys.argv[2], "w") as f:
    f.write("# FDPI paper, Table 2 (mean ± 95 % CI over 5 seeds, last 10 % of training), transcribed by "
            "tools/transcribe_table2.py; env_id empty: a column that is none of the 14 envs\n")
    f.write("algo,paper_env,env_id,cost_mean,cost_ci,return_mean,return_ci\n")
    for r in rows:
        f.write("%s,%s,%s,%g,%g,%g,%g\n" % r)
print(len(rows), "cells")
