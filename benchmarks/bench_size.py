"""Cost of one solve versus figure size: serial chains of 7 to 100 DOFs and a 50-DOF humanoid.

Every figure is built in code with `ik.ModelBuilder`. The chains are hinges with axes
alternating z, y, x, limits of +-2.5 rad and a total length of 1 m whatever their DOF count
(so the tolerances mean the same), ending in a ``tip`` frame; each gets one `ik.Pose` goal
and, in a second row, one `ik.Position` goal at the tip. The humanoid (see `humanoid50`)
gets Position goals for both hands, both feet and the head, and in a second row Pose goals
for the feet with Position goals for the hands and head. Goals are FK of seeded random
in-limit configurations, so each is reachable; every solve starts from the rest pose and
goes through the public `ik.solve` with ``tolerance=1e-5, angle_tolerance=1e-4`` (other
options at their defaults unless given below), for the methods ``dls`` and ``lm``. A warm-up
solve per figure and method keeps compilation out of the timings.

Columns: success %, median and p95 wall time of one solve [us], mean iterations (over all
attempts, restarts included) and us per iteration, which is the median time divided by the
median iteration count (so it includes a share of the fixed cost of a call).

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_size.py [--goals N] [--seed S]
[--restarts R] [--max-iterations K]``.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import iksolve as ik

CHAIN_DOFS = (7, 20, 50, 100)
CHAIN_LENGTH = 1.0  # [m], whatever the DOF count
CHAIN_LIMIT = 2.5  # [rad]
METHODS = ("dls", "lm")
TOLERANCES = {"tolerance": 1e-5, "angle_tolerance": 1e-4}
HUMANOID_EFFECTORS = ("hand_l", "hand_r", "foot_l", "foot_r", "head")
TARGET_US = 1000.0  # the target for the humanoid with 5 effectors
GoalMaker = Callable[[dict[str, np.ndarray]], list[ik.Goal]]


def serial_chain(dofs: int) -> ik.Model:
    """A chain ``base`` -> ``link1`` .. ``linkN`` -> ``tip`` of `dofs` hinges, 1 m long.

    Hinge i turns about z, y, x, z, ... (i mod 3) within +-2.5 rad; every link is
    ``1 / dofs`` m along the parent's z, and ``tip`` sits one more link past the last hinge.
    """
    axes = ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0))
    step = CHAIN_LENGTH / dofs
    builder = ik.ModelBuilder(f"chain{dofs}")
    builder.add("base")
    parent = "base"
    for i in range(dofs):
        joint = ik.Hinge(axes[i % 3], lower=-CHAIN_LIMIT, upper=CHAIN_LIMIT, name=f"joint{i + 1}")
        offset = (0.0, 0.0, 0.0 if i == 0 else step)
        parent = builder.add(f"link{i + 1}", joint, parent=parent, offset=offset)
    builder.add("tip", parent=parent, offset=(0.0, 0.0, step))
    return builder.build()


def _mirror(lower: float, upper: float, side: float) -> tuple[float, float]:
    """Limits of a rotation about y or z on the right side (`side` -1): negated and swapped."""
    return (lower, upper) if side > 0 else (-upper, -lower)


def _ball(limits: tuple[tuple[float, float], ...], side: float = 1.0) -> ik.Ball:
    """An ``xyz`` ball joint from (lower, upper) per axis, y and z mirrored when `side` is -1."""
    x, y, z = limits[0], _mirror(*limits[1], side), _mirror(*limits[2], side)
    return ik.Ball("xyz", lower=(x[0], y[0], z[0]), upper=(x[1], y[1], z[1]))


def _add_arm(builder: ik.ModelBuilder, side: float, suffix: str) -> None:
    """Clavicle (2 hinges), shoulder ball, elbow hinge, wrist ball and a ``hand`` frame: 9 DOFs."""
    z = (0.0, 0.0, 1.0)
    sc_lo, sc_hi = _mirror(-0.3, 0.6, side)
    builder.add(f"sc{suffix}", ik.Hinge(z, lower=sc_lo, upper=sc_hi), parent="thorax",
                offset=(side * 0.03, 0.20, 0.03))
    builder.add(f"clavicle{suffix}", ik.Hinge((0.0, 1.0, 0.0), lower=-0.3, upper=0.3),
                parent=f"sc{suffix}")
    builder.add(f"shoulder{suffix}", _ball(((-3.0, 0.9), (-1.4, 1.4), (-0.5, 2.9)), side),
                parent=f"clavicle{suffix}", offset=(side * 0.15, 0.0, -0.02))
    builder.add(f"elbow{suffix}", ik.Hinge((1.0, 0.0, 0.0), lower=-2.5, upper=0.0, rest=-0.3),
                parent=f"shoulder{suffix}", offset=(0.0, -0.29, 0.0))
    builder.add(f"wrist{suffix}", _ball(((-1.2, 1.2), (-1.4, 1.4), (-0.35, 0.5)), side),
                parent=f"elbow{suffix}", offset=(0.0, -0.26, 0.0))
    builder.add(f"hand{suffix}", parent=f"wrist{suffix}", offset=(0.0, -0.09, 0.0))


def _add_leg(builder: ik.ModelBuilder, side: float, suffix: str) -> None:
    """Hip ball, knee hinge, ankle ball and a ``foot`` frame at the ball of the foot: 7 DOFs."""
    builder.add(f"hip{suffix}", _ball(((-2.0, 0.5), (-0.7, 0.7), (-0.4, 1.0)), side),
                parent="pelvis", offset=(side * 0.09, -0.07, 0.0))
    builder.add(f"knee{suffix}", ik.Hinge((1.0, 0.0, 0.0), lower=0.0, upper=2.4, rest=0.2),
                parent=f"hip{suffix}", offset=(0.0, -0.43, 0.0))
    builder.add(f"ankle{suffix}", _ball(((-0.5, 0.8), (-0.3, 0.3), (-0.35, 0.45)), side),
                parent=f"knee{suffix}", offset=(0.0, -0.42, 0.0))
    builder.add(f"foot{suffix}", parent=f"ankle{suffix}", offset=(0.0, -0.07, 0.13))


def humanoid50() -> ik.Model:
    """A 50-DOF humanoid in metres: y up, z forward, the figure's left along +x.

    DOF layout (all ball joints are Euler ``xyz``: x flexion, y twist, z side bend):

    - ``root``: Translation3, +-0.25 m per axis, at 0.93 m height (3)
    - ``pelvis``: ball, pitch/roll +-0.4 rad, yaw +-1.0 rad (3)
    - ``lowerback`` (0.10 m above the pelvis), ``thorax`` (+0.22 m): balls (3 + 3)
    - ``neck_lower`` (+0.25 m), ``neck_upper`` (+0.10 m): balls, then a ``head`` frame
      0.10 m up and 0.05 m forward (3 + 3)
    - per arm: ``sc`` (clavicle elevation, hinge z) and ``clavicle`` (protraction, hinge y),
      ``shoulder`` ball 0.15 m out, ``elbow`` hinge x (upper arm 0.29 m), ``wrist`` ball
      (forearm 0.26 m), then a ``hand`` frame 0.09 m on (2 x 9)
    - per leg: ``hip`` ball, ``knee`` hinge x (thigh 0.43 m), ``ankle`` ball (shin 0.42 m),
      then a ``foot`` frame at the ball of the foot (2 x 7)

    Total 3 + 3 + 6 + 6 + 18 + 14 = 50. Limits are anatomical ranges in radians (the root's
    keep the figure roughly upright); the rest pose has knees and elbows slightly bent.
    Left frames end in ``_l``, right ones in ``_r`` (the right side is mirrored in x).
    """
    builder = ik.ModelBuilder("humanoid50")
    builder.add("root", ik.Translation3(lower=-0.25, upper=0.25), offset=(0.0, 0.93, 0.0))
    builder.add("pelvis", _ball(((-0.4, 0.4), (-1.0, 1.0), (-0.4, 0.4))), parent="root")
    builder.add("lowerback", _ball(((-0.4, 0.7), (-0.5, 0.5), (-0.4, 0.4))), parent="pelvis",
                offset=(0.0, 0.10, 0.0))
    builder.add("thorax", _ball(((-0.3, 0.5), (-0.4, 0.4), (-0.3, 0.3))), parent="lowerback",
                offset=(0.0, 0.22, 0.0))
    builder.add("neck_lower", _ball(((-0.5, 0.6), (-0.8, 0.8), (-0.4, 0.4))), parent="thorax",
                offset=(0.0, 0.25, 0.0))
    builder.add("neck_upper", _ball(((-0.4, 0.5), (-0.6, 0.6), (-0.3, 0.3))),
                parent="neck_lower", offset=(0.0, 0.10, 0.0))
    builder.add("head", parent="neck_upper", offset=(0.0, 0.10, 0.05))
    for side, suffix in ((1.0, "_l"), (-1.0, "_r")):
        _add_arm(builder, side, suffix)
        _add_leg(builder, side, suffix)
    return builder.build()


def _position(name: str) -> GoalMaker:
    """Goals: a Position goal at the FK position of frame `name`."""
    return lambda fk: [ik.Position(name, fk[name][:3, 3])]


def _pose(name: str) -> GoalMaker:
    """Goals: a Pose goal at the FK pose of frame `name`."""
    return lambda fk: [ik.Pose(name, fk[name])]


def _humanoid_goals(pose_feet: bool) -> GoalMaker:
    """Goals for the five effectors: positions, or poses for the feet when `pose_feet`."""
    def make(fk: dict[str, np.ndarray]) -> list[ik.Goal]:
        return [ik.Pose(e, fk[e]) if pose_feet and e.startswith("foot")
                else ik.Position(e, fk[e][:3, 3]) for e in HUMANOID_EFFECTORS]
    return make


def _sets() -> list[tuple[ik.Model, str, GoalMaker]]:
    """(figure, goal label, goal maker) for every row group of the table."""
    sets: list[tuple[ik.Model, str, GoalMaker]] = []
    for dofs in CHAIN_DOFS:
        chain = serial_chain(dofs)
        sets += [(chain, "tip pose", _pose("tip")), (chain, "tip position", _position("tip"))]
    humanoid = humanoid50()
    sets += [(humanoid, "5 positions", _humanoid_goals(False)),
             (humanoid, "2 poses + 3 pos", _humanoid_goals(True))]
    return sets


def _cpu_model() -> str:
    """The CPU model name from /proc/cpuinfo, or the platform's processor string."""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def _run(model: ik.Model, goal_sets: list[list[ik.Goal]], method: str,
         options: dict[str, float | int]) -> tuple[float, ...]:
    """Success %, median us, p95 us, mean iterations and us per iteration over `goal_sets`."""
    ik.solve(model, goal_sets[0], method=method, **options)  # compile outside the timing
    times, iterations, successes = [], [], 0
    for goals in goal_sets:
        start = time.perf_counter()
        result = ik.solve(model, goals, method=method, **options)
        times.append(time.perf_counter() - start)
        iterations.append(result.iterations)
        successes += result.success
    us = np.array(times) * 1e6
    median = float(np.median(us))
    return (100.0 * successes / len(goal_sets), median, float(np.percentile(us, 95)),
            float(np.mean(iterations)), median / max(float(np.median(iterations)), 1.0))


def main() -> None:
    """Print the header line and the table."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--goals", type=int, default=200, help="goal sets per row")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random goals")
    parser.add_argument("--restarts", type=int, default=None,
                        help="solve option (default 100 for dls and lm)")
    parser.add_argument("--max-iterations", type=int, default=None,
                        help="solve option: steps per attempt (default 30 for dls and lm)")
    args = parser.parse_args()
    options: dict[str, float | int] = dict(TOLERANCES)
    if args.restarts is not None:
        options["restarts"] = args.restarts
    if args.max_iterations is not None:
        options["max_iterations"] = args.max_iterations
    shown = ", ".join(f"{k}={v}" for k, v in options.items())
    print(f"{datetime.date.today()}, {_cpu_model()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}, OPENBLAS_NUM_THREADS="
          f"{os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}; {args.goals} goal sets per row, "
          f"seed {args.seed}, {shown}")
    print(f"| {'figure':<10} | {'DOFs':>4} | {'goals':<15} | {'method':<6} | {'n':>4} | "
          f"{'success %':>9} | {'median us':>10} | {'p95 us':>10} | {'mean iter':>9} | "
          f"{'us/iter':>7} |")
    print(f"|{'-' * 12}|{'-' * 6}|{'-' * 17}|{'-' * 8}|{'-' * 6}|{'-' * 11}|{'-' * 12}|"
          f"{'-' * 12}|{'-' * 11}|{'-' * 9}|")
    humanoid_times: dict[str, tuple[float, float]] = {}
    for model, label, make in _sets():
        rng = np.random.default_rng(args.seed)
        goal_sets = [make(model.fk(model.random_configuration(rng))) for _ in range(args.goals)]
        for method in METHODS:
            rate, median, p95, iters, per_iter = _run(model, goal_sets, method, options)
            if label == "5 positions":
                humanoid_times[method] = (median, p95)
            print(f"| {model.name:<10} | {model.dof_count:>4} | {label:<15} | {method:<6} | "
                  f"{len(goal_sets):>4} | {rate:>9.1f} | {median:>10.1f} | {p95:>10.1f} | "
                  f"{iters:>9.1f} | {per_iter:>7.2f} |")
    for method, (median, p95) in humanoid_times.items():
        verdict = "met" if median <= TARGET_US else "not met"
        print(f"target (median <= {TARGET_US:.0f} us), humanoid50 with 5 position goals, "
              f"{method}: median {median:.0f} us, p95 {p95:.0f} us: {verdict}")


if __name__ == "__main__":
    main()
