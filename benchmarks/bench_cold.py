"""What iksolve's calls cost right after another library's solve, against the same calls hot.

The goal-by-goal run of ``bench_peers.py`` times iksolve's solves after the peers' solves,
which evict iksolve's code and data from the CPU caches. This script takes that loop (the
peers in a new random order at each Panda goal, each solve followed by the pinocchio success
check) and after every peer's turn times one probe, chosen at random: an iksolve solve of the
goal, a solve that starts at its goal, making the goal (``ik.Pose``), the packed kernel call
alone, a do-nothing compiled call with the same arguments and result, ``np.empty(14)`` and an
empty Python call. It prints each
probe's median there and hot (the same calls in a loop: over all the goals for the random-goal
solve, 200 times for the others).

Run (peers: see ``benchmarks/requirements-peers.txt``)::

    /work/peers-venv/bin/python benchmarks/bench_cold.py [--goals N] [--seed S]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_peers as peers  # noqa: E402


@njit(cache=False)
def _do_nothing(q0, plan_int, plan_flt, seed_q, seed_frames, goal_int, goal_flt, out):  # type: ignore[no-untyped-def]
    """The packed kernel's arguments and result (its usual one: no long history), no work."""
    history = None if out.shape[0] > 0 else np.empty(3)
    return history, 1, 2, 3, 4, True, False, 1.0, 2.0, 3.0


def main() -> None:
    if "OPENBLAS_NUM_THREADS" not in os.environ:  # must be set before numpy loads: re-run
        os.environ["OPENBLAS_NUM_THREADS"] = "1"
        os.execv(sys.executable, [sys.executable, *sys.argv])
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--goals", type=int, default=400)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    import iksolve as ik
    from iksolve.kernels import single

    chain = peers.load_chain("panda", peers.robots_dir())
    goals = peers.make_goals(chain, args.goals, args.seed)
    np.random.seed(args.seed)  # roboticstoolbox draws its random starts from numpy's RNG
    notes: list[str] = []
    others = [s for s in (peers.build(lambda: peers.rtb_single(chain), "roboticstoolbox", notes),
                          peers.build(lambda: peers.tracik_single(chain), "pytracik", notes),
                          peers.build(lambda: peers.ikpy_single(chain), "ikpy", notes),
                          peers.build(lambda: peers.clik_single(chain), "pinocchio CLIK", notes))
              if s is not None]
    model = ik.load(chain.urdf, base=chain.base, tip=chain.tip)
    options = {"tolerance": peers.POSITION_TOL, "angle_tolerance": peers.ANGLE_TOL}
    at_goal = ik.Pose(chain.tip, peers.fk(chain, model.rest_pose()))
    ik.solve(model, at_goal, **options)
    plan = ik.Solver(model, "dls", **options).plan
    goal_int, goal_flt = at_goal.kernel_arrays(model)
    start = model._rest_start
    arguments = (start, *plan.packed, goal_int, goal_flt,
                 np.empty(single.out_size(len(start), len(goal_int))))
    _do_nothing(*arguments)
    poses = [ik.Pose(chain.tip, T) for T in goals]
    for pose in poses:
        pose.kernel_arrays(model)
    probes: dict[str, Callable[[int], object]] = {
        "ik.solve, a random goal": lambda i: ik.solve(model, poses[i], **options),
        "ik.solve, at its goal": lambda i: ik.solve(model, at_goal, **options),
        "ik.Pose(tip, T)": lambda i: ik.Pose(chain.tip, goals[i]),
        "packed kernel call, at goal": lambda i: single.solve_packed(*arguments),
        "do-nothing compiled call": lambda i: _do_nothing(*arguments),
        "np.empty(14)": lambda i: np.empty(14),
        "empty Python call": lambda i: None,
    }
    names = list(probes)
    after: dict[str, list[float]] = {name: [] for name in names}
    order = np.random.default_rng(args.seed)
    for index, T in enumerate(goals):
        for turn in order.permutation(len(others)):
            peers.run_single(others[turn], chain, T)
            name = names[order.integers(len(names))]
            begin = time.perf_counter()
            probes[name](index)
            after[name].append(time.perf_counter() - begin)
    print(peers.header(1))
    print(f"\nPanda, {args.goals} goals; after a peer: median of the probe's turns\n")
    print(f"| {'probe':<28} | {'turns':>5} | {'after a peer us':>15} | {'hot us':>7} |")
    print(f"|{'-' * 30}|{'-' * 7}|{'-' * 17}|{'-' * 9}|")
    for name in names:
        count = len(goals) if name == names[0] else 200
        hot = []
        for i in range(count):
            begin = time.perf_counter()
            probes[name](i % len(goals))
            hot.append(time.perf_counter() - begin)
        print(f"| {name:<28} | {len(after[name]):>5} | {np.median(after[name]) * 1e6:>15.1f} | "
              f"{np.median(hot) * 1e6:>7.2f} |")
    for note in notes:
        print(f"- {note}")
    os._exit(0)  # roboticstoolbox's nanobind modules print pages of "leaked instance" lines


if __name__ == "__main__":
    main()
