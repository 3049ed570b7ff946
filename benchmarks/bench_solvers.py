"""Every method on the same goal sets: success rate, median and p95 time, mean iterations.

Goals are FK of random in-limit configurations (so each is reachable), with default options
(1e-4 units, 1e-3 rad). A method that does not apply to a goal set is left out. The
families that run in Python (fabrik, lbfgsb) get the first ``--slow-goals`` goals.
Run: ``python benchmarks/bench_solvers.py [--goals N] [--slow-goals M]``.
"""

from __future__ import annotations

import argparse
import datetime
import platform
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import iksolve as ik
from iksolve.figures import arm6, arm7
from iksolve.solvers import METHOD_NAMES

WASP = Path(__file__).resolve().parents[2] / "shared" / "data" / "skel" / "wasp.skel"


def _leg() -> ik.Model:
    """A two-bone leg: a ball-joint hip and a hinge knee, 0.45 m bones."""
    builder = ik.ModelBuilder("leg")
    builder.add("hip", ik.Ball(lower=-2.0, upper=2.0))
    builder.add("knee", ik.Hinge((1, 0, 0), lower=0.05, upper=2.6), parent="hip",
                offset=(0, -0.45, 0))
    builder.add("ankle", parent="knee", offset=(0, -0.45, 0))
    return builder.build()


SLOW = ("fabrik", "lbfgsb")
GoalMaker = Callable[[dict[str, np.ndarray]], list[ik.Goal]]


def _sets() -> list[tuple[str, ik.Model, GoalMaker]]:
    sets: list[tuple[str, ik.Model, GoalMaker]] = [
        ("arm6 pose", arm6(), lambda fk: [ik.Pose("tool", fk["tool"])]),
        ("arm7 pose", arm7(), lambda fk: [ik.Pose("flange", fk["flange"])]),
        ("arm7 position", arm7(), lambda fk: [ik.Position("flange", fk["flange"][:3, 3])]),
        ("leg position", _leg(), lambda fk: [ik.Position("ankle", fk["ankle"][:3, 3])]),
    ]
    if WASP.exists():
        wasp = ik.load(WASP)
        feet = [n for n in wasp.joint_names if n.startswith("knee")]
        sets.append(("wasp 6 feet", wasp,
                     lambda fk: [ik.Position(f, fk[f][:3, 3]) for f in feet]))
    return sets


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
    parser.add_argument("--goals", type=int, default=300)
    parser.add_argument("--slow-goals", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(f"{datetime.date.today()}, {platform.machine()}, python {platform.python_version()};"
          f" {args.goals} goals per set, default options")
    print(f"| {'goals':<14} | {'method':<9} | {'n':>4} | {'success %':>9} | {'median us':>10} | "
          f"{'p95 us':>10} | {'mean iter':>9} |")
    print(f"|{'-' * 16}|{'-' * 11}|{'-' * 6}|{'-' * 11}|{'-' * 12}|{'-' * 12}|{'-' * 11}|")
    for label, model, make in _sets():
        rng = np.random.default_rng(args.seed)
        goal_sets = [make(model.fk(model.random_configuration(rng))) for _ in range(args.goals)]
        for method in METHOD_NAMES:
            chosen = goal_sets[:args.slow_goals] if method in SLOW else goal_sets
            try:
                rate, median, p95, iters = _run(model, chosen, method)
            except ik.InputError:
                continue  # the method does not apply (e.g. inverse on a non-square system)
            print(f"| {label:<14} | {method:<9} | {len(chosen):>4} | {rate:>9.1f} | "
                  f"{median:>10.1f} | {p95:>10.1f} | {iters:>9.1f} |")


if __name__ == "__main__":
    main()
