"""Nanoseconds per signed distance of two shapes: iksolve's kernel beside coal's distance call.

For each pair of kinds and each regime (apart, overlapping) it draws ``--pairs`` random
pairs (sizes 0.05 to 1, centres spread 0.8, as the tests do) and times every pair alone:
iksolve's `shape_distance` ``--reps`` times in a compiled loop read by the monotonic clock
(the solver's own situation: a hot loop, no Python), and ``coal.distance`` (signed,
default tolerances 1e-6) ``--reps`` times from Python, with the pair prepared as coal
objects beforehand; each pair's time is the best of 3 such runs (the least disturbed by
other load). The columns are the median and 90th percentile over pairs of the time of
one call. coal is only reachable through its Python binding here, so its column pays
for the call from Python; the last column takes away that cost as estimated by the
sphere-sphere call (which coal does in a few nanoseconds of C++). Run:
``python benchmarks/bench_distance.py [--pairs N] [--reps R] [--seed S]``.
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

from iksolve.collision import signed_distance
from iksolve.kernels.clock import monotonic_seconds
from iksolve.kernels.distance import shape_distance
from iksolve.kernels.layout import HALF_SPACE

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from distance_reference import KIND_NAMES, random_shape, to_coal  # noqa: E402

ITERATIVE = {(2, 2), (2, 3), (1, 3), (3, 3)}


@njit  # not cached: a cached copy would keep old kernels compiled into it
def _time_one(kind_a, row_a, kind_b, row_b, reps):
    """Seconds per `shape_distance` call on one pair, over `reps` calls."""
    out = np.empty(10)
    total = 0.0
    start = monotonic_seconds()
    for _ in range(reps):
        shape_distance(kind_a, row_a, kind_b, row_b, out)
        total += out[0]
    elapsed = monotonic_seconds() - start
    return elapsed / reps if total == total else -1.0  # keep the loop from being dropped


def _time_coal(a, b, reps: int) -> float:
    """Seconds per coal.distance call on one pair (signed), over `reps` calls from Python."""
    import coal

    (geom_a, pose_a), (geom_b, pose_b) = to_coal(a), to_coal(b)
    request = coal.DistanceRequest()
    request.enable_signed_distance = True
    result = coal.DistanceResult()
    distance = coal.distance
    start = time.perf_counter()
    for _ in range(reps):
        distance(geom_a, pose_a, geom_b, pose_b, request, result)
    return (time.perf_counter() - start) / reps


def _draw(rng: np.random.Generator, ka: int, kb: int, count: int, apart: bool) -> list:
    """`count` random pairs of kinds (ka, kb), all apart or all overlapping."""
    pairs = []
    while len(pairs) < count:
        a, b = random_shape(rng, ka), random_shape(rng, kb)
        if (signed_distance(a, b)[0] > 0.0) == apart:
            pairs.append((a, b))
    return pairs


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=100)
    parser.add_argument("--reps", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    pair_kinds = [p for p in itertools.combinations_with_replacement(range(5), 2)
                  if p != (HALF_SPACE, HALF_SPACE)]
    first = random_shape(rng, 0)
    _time_one(first.kind, first.row, first.kind, first.row, 1)  # compile
    rows = []
    for ka, kb in pair_kinds:
        for apart in (True, False):
            ours, theirs = [], []
            for a, b in _draw(rng, ka, kb, args.pairs, apart):  # best of 3: not preempted
                ours.append(min(_time_one(a.kind, a.row, b.kind, b.row, args.reps)
                                for _ in range(3)))
                theirs.append(min(_time_coal(a, b, max(args.reps // 4, 1)) for _ in range(3)))
            rows.append((ka, kb, apart, np.array(ours) * 1e9, np.array(theirs) * 1e9))
    overhead = next(np.median(t) for ka, kb, apart, _, t in rows if (ka, kb, apart) == (0, 0, True))
    print(f"load average {os.getloadavg()[0]:.2f}, {args.pairs} pairs each, "
          f"coal's Python call overhead taken as {overhead:.0f} ns (sphere-sphere apart)")
    print(f"{'pair':22s} {'regime':8s} {'method':9s} {'ours med':>9s} {'ours p90':>9s} "
          f"{'coal med':>9s} {'coal p90':>9s} {'coal-call':>9s}   [ns per call]")
    for ka, kb, apart, ours, theirs in rows:
        method = "GJK/EPA" if (ka, kb) in ITERATIVE else "closed"
        print(f"{KIND_NAMES[ka] + '-' + KIND_NAMES[kb]:22s} {'apart' if apart else 'overlap':8s} "
              f"{method:9s} {np.median(ours):9.0f} {np.quantile(ours, 0.9):9.0f} "
              f"{np.median(theirs):9.0f} {np.quantile(theirs, 0.9):9.0f} "
              f"{max(np.median(theirs) - overhead, 0.0):9.0f}")


if __name__ == "__main__":
    main()
