"""Throughput of `solve_batch`: goals per second over all cores, for the 7-DOF arm.

Targets are FK of random in-limit configurations; pose and point goals, default options.
Run: ``python benchmarks/bench_batch.py [--goals N]``.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import time

import numpy as np
from numba import get_num_threads

import iksolve as ik
from iksolve.figures import arm6, arm7


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--goals", type=int, default=5000)
    args = parser.parse_args()
    print(f"{datetime.date.today()}, {platform.machine()}, {os.cpu_count()} cores, "
          f"{get_num_threads()} threads, python {platform.python_version()}")
    print(f"| {'figure':<6} | {'targets':<7} | {'method':<6} | {'goals/s':>9} | {'success %':>9} |")
    print(f"|{'-' * 8}|{'-' * 9}|{'-' * 8}|{'-' * 11}|{'-' * 11}|")
    for model, effector in ((arm7(), "flange"), (arm6(), "tool")):
        rng = np.random.default_rng(0)
        poses = np.stack([model.fk(model.random_configuration(rng))[effector]
                          for _ in range(args.goals)])
        for label, targets in (("poses", poses), ("points", poses[:, :3, 3])):
            for method in ("dls", "lm"):
                ik.solve_batch(model, effector, targets[:8], method=method)  # compile
                start = time.perf_counter()
                batch = ik.solve_batch(model, effector, targets, method=method)
                rate = len(targets) / (time.perf_counter() - start)
                print(f"| {model.name:<6} | {label:<7} | {method:<6} | {rate:>9.0f} | "
                      f"{100 * batch.success.mean():>9.2f} |")


if __name__ == "__main__":
    main()
