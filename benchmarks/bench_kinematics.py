"""Microseconds per FK + Jacobian: the 7-DOF arm and the 23-joint wasp skeleton.

Two numbers per figure: the public API from Python (`Model.fk_array` + `Model.jacobian`,
input checks included) and the compiled kernels called in a compiled loop (what a
compiled solver iteration pays). Run: ``python benchmarks/bench_kinematics.py``.
"""

from __future__ import annotations

import platform
import time
from pathlib import Path

import numpy as np
from numba import njit

import iksolve as ik
from iksolve.figures import arm7
from iksolve.kernels import kinematics as kin

WASP = Path(__file__).resolve().parents[2] / "shared" / "data" / "skel" / "wasp.skel"


@njit  # not cached: a cached copy would keep old kernels compiled into it
def _kernel_loop(qs, joint_int, origin, prim_int, prim_flt, col_int, col_mult, frame, reps):
    """FK + Jacobian of `frame` for each row of qs, `reps` times; returns a checksum."""
    nj = joint_int.shape[0]
    nc = col_int.shape[0]
    world = np.empty((nj, 4, 4))
    col_axis = np.empty((nc, 3))
    col_point = np.empty((nc, 3))
    jac = np.empty((6, qs.shape[1]))
    empty = np.empty((0, 4, 4))
    total = 0.0
    for _ in range(reps):
        for i in range(qs.shape[0]):
            kin.forward_kinematics(qs[i], joint_int, origin, prim_int, prim_flt, empty, empty,
                                   world, col_axis, col_point)
            kin.jacobian(joint_int, col_int, col_mult, col_axis, col_point, frame,
                         world[frame, :3, 3], jac)
            total += jac[0, 0]
    return total


def _time_kernel(model: ik.Model, effector: str, qs: np.ndarray, reps: int) -> float:
    frame = model.frame_index(effector)
    args = (model._joint_int, model._origin, model._prim_int, model._prim_flt,
            model._col_int, model._col_mult, frame)
    _kernel_loop(qs[:1], *args, 1)
    start = time.perf_counter()
    _kernel_loop(qs, *args, reps)
    return (time.perf_counter() - start) / (reps * len(qs)) * 1e6


def _time_api(model: ik.Model, effector: str, qs: np.ndarray) -> float:
    model.jacobian(qs[0], effector)
    start = time.perf_counter()
    for q in qs:
        model.fk_array(q)
        model.jacobian(q, effector)
    return (time.perf_counter() - start) / len(qs) * 1e6


def main() -> None:
    figures = [("arm7 (7 DOF)", arm7(), "flange")]
    if WASP.exists():
        figures.append(("wasp (23 joints, 69 DOF)", ik.load(WASP), "tail_04"))
    rng = np.random.default_rng(0)
    print(f"machine: {platform.machine()}, {platform.processor() or 'cpu'}, "
          f"python {platform.python_version()}")
    print(f"{'figure':<28} {'kernel us':>10} {'API us':>10}")
    for label, model, effector in figures:
        qs = np.stack([model.random_configuration(rng) for _ in range(1000)])
        kernel_us = min(_time_kernel(model, effector, qs, 20) for _ in range(3))
        api_us = min(_time_api(model, effector, qs) for _ in range(3))
        print(f"{label:<28} {kernel_us:>10.2f} {api_us:>10.2f}")


if __name__ == "__main__":
    main()
