#!/usr/bin/python3
"""1000 rhomp.Controller steps of candy.yaml's reactive mode from Python, the loop of
bench_motion's BM_ControllerReactiveLoop (no hand seen, the commands executed exactly): the
median over RUNS runs of the time per step [us].
Run: PYTHONPATH=build/python validation/benchmarks/controller_step.py [RUNS]"""
import os
import statistics
import sys
import time

import rhomp

runs = int(sys.argv[1]) if len(sys.argv) > 1 else 10
scenario = rhomp.load_scenario(os.path.join(os.path.dirname(__file__), "../../models/scenarios/candy.yaml"))
per_step = []
for _ in range(runs):
    controller = rhomp.Controller(scenario, "reactive")
    q = scenario.initial_q
    started = time.perf_counter()
    for k in range(1000):
        q, _ = controller.step(k * scenario.dt, q, None)
    per_step.append((time.perf_counter() - started) / 1000 * 1e6)
print(f"python Controller.step: median {statistics.median(per_step):.2f} us per step over {runs} runs of 1000 steps")
