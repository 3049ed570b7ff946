"""Every method on the same goal set: success rate, median and p95 time, mean iterations.

Goals are FK of random in-limit configurations of the built-in 7-DOF arm (pose goals,
1e-4 m / 1e-3 rad) and position goals for the arm. Run: ``python benchmarks/bench_solvers.py``.
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

import iksolve as ik
from iksolve.figures import arm7
from iksolve.solvers import METHOD_NAMES


def _goal_sets(model: ik.Model, count: int, seed: int) -> dict[str, list[list[ik.Goal]]]:
    rng = np.random.default_rng(seed)
    poses = [model.fk(model.random_configuration(rng))["flange"] for _ in range(count)]
    return {
        "pose": [[ik.Pose("flange", t)] for t in poses],
        "position": [[ik.Position("flange", t[:3, 3])] for t in poses],
    }


def _run(model: ik.Model, goal_sets: list[list[ik.Goal]], method: str) -> tuple[float, ...]:
    ik.solve(model, goal_sets[0], method=method)  # compile outside the timing
    times, iterations, successes = [], [], 0
    for goals in goal_sets:
        start = time.perf_counter()
        result = ik.solve(model, goals, method=method)
        times.append(time.perf_counter() - start)
        iterations.append(result.iterations)
        successes += result.success
    us = np.array(times) * 1e6
    return (100.0 * successes / len(goal_sets), float(np.median(us)),
            float(np.percentile(us, 95)), float(np.mean(iterations)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--goals", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    model = arm7()
    sets = _goal_sets(model, args.goals, args.seed)
    print(f"machine: {platform.machine()}, python {platform.python_version()}; "
          f"{args.goals} goals per set, default options")
    print(f"{'goal':<9} {'method':<10} {'success %':>9} {'median us':>10} {'p95 us':>10} "
          f"{'mean iter':>9}")
    for kind, goal_sets in sets.items():
        for method in METHOD_NAMES:
            if method == "inverse":
                continue  # needs a square system; the arm has 7 DOFs for 6 or 3 rows
            rate, median, p95, iters = _run(model, goal_sets, method)
            print(f"{kind:<9} {method:<10} {rate:>9.1f} {median:>10.1f} {p95:>10.1f} "
                  f"{iters:>9.1f}")


if __name__ == "__main__":
    main()
