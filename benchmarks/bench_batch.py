"""Throughput of `solve_batch`: goals per second over all cores, and along a trajectory.

Figures: the Panda of ``example-robot-data`` (``panda_link0`` -> ``panda_hand``, when that
package is installed) and the built-in arms. Targets are FK of random in-limit
configurations (pose and point goals), solved in parallel from the rest pose; the
trajectory rows solve poses along a smooth random joint path in order, each from the
previous answer (``trajectory=True``, one core). Accuracy ``--tolerance`` (1e-5 units) and
``--angle-tolerance`` (1e-4 rad), other options default. Each rate is the best of
``--repeats`` calls after a warm-up call (which also builds the restart table).
Run: ``python benchmarks/bench_batch.py [--goals N] [--repeats R]``.
"""

from __future__ import annotations

import argparse
import datetime
import importlib.metadata
import os
import platform
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numba import get_num_threads

import iksolve as ik
from iksolve.figures import arm6, arm7

PANDA = "cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf"


def _figures() -> list[tuple[str, ik.Model, str]]:
    """(label, model, effector): the Panda URDF when available, then the built-in arms."""
    figures = []
    try:
        path = Path(importlib.metadata.distribution("example-robot-data").locate_file(PANDA))
    except importlib.metadata.PackageNotFoundError:
        path = None
    if path is not None and path.is_file():
        figures.append(("panda", ik.load(path, tip="panda_hand"), "panda_hand"))
    figures += [("arm7", arm7(), "flange"), ("arm6", arm6(), "tool")]
    return figures


def _path_poses(model: ik.Model, effector: str, count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, 4, 4) effector poses along a smooth joint path through random configurations."""
    knots = np.stack([model.random_configuration(rng) for _ in range(count // 100 + 2)])
    t = np.linspace(0.0, len(knots) - 1.0, count)
    base = np.floor(t).astype(int).clip(max=len(knots) - 2)
    w = (t - base)[:, None]
    path = knots[base] * (1.0 - w) + knots[base + 1] * w
    return np.stack([model.fk(q)[effector] for q in path])


def _best_rate(call: Callable[[], ik.BatchResult], count: int,
               repeats: int) -> tuple[float, ik.BatchResult]:
    """Best goals/s of `repeats` calls after a warm-up one (compile, restart table)."""
    best, result = 0.0, call()
    for _ in range(repeats):
        start = time.perf_counter()
        result = call()
        best = max(best, count / (time.perf_counter() - start))
    return best, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--goals", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--tolerance", type=float, default=1e-5)
    parser.add_argument("--angle-tolerance", type=float, default=1e-4)
    args = parser.parse_args()
    tolerances = dict(tolerance=args.tolerance, angle_tolerance=args.angle_tolerance)
    print(f"{datetime.date.today()}, {platform.machine()}, {os.cpu_count()} cores, "
          f"{get_num_threads()} threads, python {platform.python_version()}; {args.goals} "
          f"targets, {args.tolerance:g} units / {args.angle_tolerance:g} rad, best of "
          f"{args.repeats}")
    print(f"| {'figure':<6} | {'targets':<17} | {'method':<6} | {'goals/s':>9} | "
          f"{'success %':>9} | {'mean iter':>9} |")
    print(f"|{'-' * 8}|{'-' * 19}|{'-' * 8}|{'-' * 11}|{'-' * 11}|{'-' * 11}|")
    for label, model, effector in _figures():
        rng = np.random.default_rng(0)
        poses = np.stack([model.fk(model.random_configuration(rng))[effector]
                          for _ in range(args.goals)])
        path = _path_poses(model, effector, args.goals, rng)
        cases = (("poses", poses, False), ("points", poses[:, :3, 3], False),
                 ("poses, trajectory", path, True))
        for name, targets, trajectory in cases:
            for method in ("dls", "lm"):
                def call(t=targets, m=method, tr=trajectory, fig=model, eff=effector):
                    return ik.solve_batch(fig, eff, t, method=m, trajectory=tr, **tolerances)

                rate, batch = _best_rate(call, len(targets), args.repeats)
                print(f"| {label:<6} | {name:<17} | {method:<6} | {rate:>9.0f} | "
                      f"{100 * batch.success.mean():>9.2f} | {batch.iterations.mean():>9.1f} |")


if __name__ == "__main__":
    main()
