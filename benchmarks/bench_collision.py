"""Collision-aware solving on the Panda of example-robot-data (its meshes' capsules, its SRDF).

Goals: hand poses of random configurations whose shapes are clear of each other. Rows: the
plain solve (no collision checks), the solve with self-collision, and the solve with an
obstacle in the way plus self-collision (margin 1 cm): a sphere (radius 5 cm) where a plain
solve of the goal put the elbow (link4's origin), for the goals whose own configuration
stays clear of it by the margin (so a collision-free answer exists). Success (collision-free
where checked), median and p95 time of one `Solver.solve`; then `Solver.solve_batch` of all
goals with one shared obstacle in goals/s. All in one process, side by side.
Run: ``python benchmarks/bench_collision.py [--goals N]``.
"""

from __future__ import annotations

import argparse
import datetime
import importlib.metadata
import os
import platform
import time
from pathlib import Path

import numpy as np

import iksolve as ik

ROOT = Path(importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots/panda_description"))


def _goals(model: ik.Model, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(configuration, its hand pose) of random configurations clear of self-collision."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        q = model.random_configuration(rng)
        if min((d for _, _, d in ik.distances(model, q)), default=1.0) > 0.0:
            out.append((q, model.fk(q)["panda_hand"]))
    return out


def _timed(solver: ik.Solver, goals: list[ik.Goal]) -> tuple[float, float, float]:
    solver.solve(goals[0])
    times, reached = [], 0
    for goal in goals:
        start = time.perf_counter()
        result = solver.solve(goal)
        times.append(time.perf_counter() - start)
        reached += result.success
    us = np.array(times) * 1e6
    return 100.0 * reached / len(goals), float(np.median(us)), float(np.percentile(us, 95))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--goals", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    model = ik.load(ROOT / "urdf" / "panda.urdf", srdf=ROOT / "srdf" / "panda.srdf")
    model = model.with_collision_shapes(model.collision_shapes, replace=True)
    configurations = _goals(model, args.goals, args.seed)
    targets = [target for _, target in configurations]
    plain = ik.Solver(model)
    print(f"{datetime.date.today()}, {platform.machine()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}; Panda, {len(targets)} hand pose goals")
    print(f"| {'solve':<40} | {'success %':>9} | {'median us':>9} | {'p95 us':>9} |")
    print(f"|{'-' * 42}|{'-' * 11}|{'-' * 11}|{'-' * 11}|")
    goals = [ik.Pose("panda_hand", t) for t in targets]
    rows = [("plain (no collision checks)", plain, goals),
            ("self_collision=True", ik.Solver(model, self_collision=True), goals)]
    for label, solver, batch in rows:
        rate, median, p95 = _timed(solver, batch)
        print(f"| {label:<40} | {rate:9.1f} | {median:9.1f} | {p95:9.1f} |")
    # a sphere at each goal's plain elbow: one solver per obstacle, so time the solves alone
    reached, times = 0, []
    for (known, _), goal in zip(configurations, goals, strict=True):
        sphere = ik.Sphere(model.fk(plain.solve(goal).q)["panda_link4"][:3, 3], 0.05)
        if min(d for _, _, d in ik.distances(model, known, [sphere], False)) < 0.01:
            continue  # the goal's own configuration meets the sphere: maybe no clear answer
        solver = ik.Solver(model, obstacles=[sphere], self_collision=True, margin=0.01)
        solver.solve(goal)
        start = time.perf_counter()
        result = solver.solve(goal)
        times.append(time.perf_counter() - start)
        reached += result.success
    us = np.array(times) * 1e6
    label = f"obstacle at the plain elbow + self ({len(us)})"
    print(f"| {label:<40} | {100.0 * reached / len(us):9.1f} | "
          f"{np.median(us):9.1f} | {np.percentile(us, 95):9.1f} |")
    shared = ik.Sphere(model.fk(model.rest_pose())["panda_link4"][:3, 3] + (0.0, 0.25, 0.0),
                       0.05)
    for label, solver in (("plain", plain),
                          ("one obstacle + self", ik.Solver(model, obstacles=[shared],
                                                            self_collision=True))):
        stack = np.array(targets)
        solver.solve_batch("panda_hand", stack[:4])
        start = time.perf_counter()
        batch = solver.solve_batch("panda_hand", stack)
        seconds = time.perf_counter() - start
        print(f"solve_batch, {label}: {len(stack) / seconds:,.0f} goals/s, "
              f"{100.0 * batch.success.mean():.1f}% reached")


if __name__ == "__main__":
    main()
