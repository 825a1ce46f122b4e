"""Vectorised pose evaluation from Python: µs per pose, to compare with the Rust benchmark
("pose evaluation, full report (PoseEvaluation)" in BENCHMARKS.md), and the issue's ratio: one call
on 10,000 poses against a Python loop of 10,000 single-pose calls (target: at least 50 times).

    python crates/pkm-py/examples/bench_evaluate.py

The machine's speed drifts; each figure is the best of several runs, and the ratio is taken
three times, each from runs made back to back.
"""

import time

import numpy as np

import pkm


def best_of(f, n):
    best = float("inf")
    for _ in range(n):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return best


robot = pkm.Robot.preset()
g = pkm.Geometry.preset("cf1")
rng = np.random.default_rng(1)
poses = np.array([0.02, 0.71, 0.1, -0.05]) + rng.normal(0, 0.01, (100_000, 4))
vel = np.tile([0.02, 0.0, 0.01, 0.0], (len(poses), 1))
one = best_of(lambda: pkm.evaluate(robot, g, poses, vel), 20)
print(f"one call, {len(poses)} poses with velocities: {one * 1e6 / len(poses):.3f} µs per pose")

few = poses[:10_000]
for _ in range(3):
    one = best_of(lambda: pkm.evaluate(robot, g, few), 50)
    loop = best_of(lambda: [pkm.evaluate(robot, g, p.reshape(1, 4)) for p in few], 3)
    print(
        f"10,000 poses: one call {one * 1e6 / len(few):.3f} µs per pose, a Python loop of "
        f"single-pose calls {loop * 1e6 / len(few):.2f} µs per call: {loop / one:.0f} times"
    )
