"""Vectorised pose evaluation from Python: µs per pose, to compare with the Rust benchmark
("pose evaluation, full report (PoseEvaluation)" in BENCHMARKS.md).

    python crates/pkm-py/examples/bench_evaluate.py
"""

import time

import numpy as np

import pkm


def best_of(f, n=20):
    best = float("inf")
    for _ in range(n):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return best


robot = pkm.Robot.preset()
g = pkm.Geometry.preset("cf1")
poses = np.array([0.02, 0.71, 0.1, -0.05]) + np.random.default_rng(1).normal(0, 0.01, (100_000, 4))
vel = np.tile([0.02, 0.0, 0.01, 0.0], (len(poses), 1))
one = best_of(lambda: pkm.evaluate(robot, g, poses, vel))
print(f"one call, {len(poses)} poses: {one * 1e6 / len(poses):.3f} µs per pose")
few = poses[:2000]
loop = best_of(lambda: [pkm.evaluate(robot, g, p.reshape(1, 4)) for p in few], 3)
print(f"a Python loop of single-pose calls: {loop * 1e6 / len(few):.2f} µs per call")
