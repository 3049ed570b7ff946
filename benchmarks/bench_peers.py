"""iksolve against peer IK libraries: same robots, same goals, one process, one success check.

What it measures: for each robot (URDFs of ``example-robot-data``: Panda ``panda_link0`` ->
``panda_hand``, UR5 ``base_link`` -> ``tool0``, xArm7 ``link_base`` -> ``link_eef``) it draws
``--goals`` random in-limit configurations (seeded by ``--seed``) and takes their tip poses, in
the base link's frame, as full-pose goals. The single-solve solvers run interleaved: for each
goal, every solver in turn, so machine load falls on all of them alike, in a new random order
at each goal (seeded), so each solver follows each other one about equally often: one that
follows a slow Python peer finds its code and data evicted from the CPU caches (with a fixed
order, iksolve's first entry took 82 us median where its second took 32). With ``--block K``
the solvers take turns by blocks of K goals instead (each solves K goals in a row, in a new
random order per block): the first solve of a block meets caches the other solvers left, the
others meet the caches of that solver's own previous solve and the success check; that is
how a program that calls one library for many goals in a row sees it. Only the solve call
is timed; inputs are converted to each library's types beforehand. The batched solvers (iksolve
``solve_batch``, pytorch-kinematics) get all goals in one timed call, ``--batch-repeats``
times (default 5) taking turns; their goals/s uses the median call, and a note gives the
spread (a batch call spans seconds, so a burst of other load on the machine can hit one call
of a two-thread solver hard; the 1-minute load average is printed per robot).

How success is judged, the same way for every solver: pinocchio (on the same URDF, reduced to
the base -> tip chain) computes FK of the returned q; success needs a position error <= 1e-5 m,
a rotation angle of ``R_goal^T R`` <= 1e-4 rad, q within the URDF joint limits (slack 1e-9),
and the solver itself not reporting a failure. A solver that reports success but fails this
check counts as a failure (column "claimed, failed"; "-" for ikpy, which reports no flag and
is judged by the check alone).

Columns: n (goals given to that solver), success %, median and p95 time of one solve (us),
goals/s (single solves: n / total solve time; batches: n / median time of one call over all
n goals, with "-" for the per-goal columns).

Run (peers are not dependencies of iksolve; they live in a separate venv, see
``benchmarks/requirements-peers.txt``)::

    /work/peers-venv/bin/python benchmarks/bench_peers.py [--goals N] [--robots panda,ur5,...]
        [--slow-goals M] [--batch-repeats R] [--seed S] [--block K] [--only iksolve]

Threads: the script re-runs itself with ``OPENBLAS_NUM_THREADS=1`` unless that is already
set (the single-solve solvers run on one core); iksolve's ``solve_batch`` uses its Numba
threads (one per core) and pytorch-kinematics gets ``torch.set_num_threads`` with the same
count.

Settings of each solver (accuracy 1e-5 m / 1e-4 rad wherever a library lets it be said):

- iksolve ``solve``: ``ik.solve(model, ik.Pose(tip, T), tolerance=1e-5, angle_tolerance=1e-4)``
  with the default method and with ``method="lm"``; q0 default (rest pose); other options
  default (30 iterations an attempt, up to 100 restarts). One warm-up solve first.
- iksolve ``solve_batch``: ``ik.solve_batch(model, tip, targets, tolerance=1e-5,
  angle_tolerance=1e-4)`` on the (N, 4, 4) goals, one call (after a warm-up on two goals).
- roboticstoolbox ``ik_LM`` (C++): a ``Robot`` built from the same URDF (``URDF_read``, with
  the ``example-robot-data`` package registered for xacro), ``start=base, end=tip``,
  ``tol=1e-12`` (its error is ``E = 0.5 e^T e``, so |e| < 1.4e-6; the default 1e-6 allows
  |e| up to 1.4e-3), ``joint_limits=True``, default ``ilimit=30``, ``slimit=100`` and
  ``method="chan"``, default q0 (random; numpy's global RNG is seeded).
- TRAC-IK (``pytracik`` 0.0.3, Speed): it reads the Panda's lower limits (and all but one
  upper limit) as zero, and stores the others rounded to float32, so the URDF limits are set
  with ``set_joint_limits``. Its ``eps`` bounds each component of the twist error, so
  ``eps = 1e-5 / sqrt(3)`` keeps the position error under 1e-5 m (the rotation then under
  1e-5 rad; the Python binding offers no separate rotation tolerance). Timeout: its default
  5 ms. Seed: the middle of the joint limits (iksolve's rest pose on these robots). It starts
  threads on every call (TRAC-IK runs its KDL and NLopt solvers side by side), so its times
  move with other load on the machine more than the others'.
- ikpy: ``Chain.from_urdf_file`` along the base -> tip path, links past the tip dropped,
  fixed links inactive; ``inverse_kinematics_frame(T, orientation_mode="all")`` with its
  default optimizer (SciPy ``least_squares``, default tolerances), default initial position
  (zeros, which ikpy moves inside the limits). It reports no success flag. It gets the first
  ``--slow-goals`` goals.
- pinocchio CLIK: the loop of pinocchio's "inverse kinematics (clik)" example, written here
  for the tip frame: error ``log6(oMtip^-1 oMgoal)`` (local), ``J = -Jlog6(iMd^-1) J_local``,
  ``v = -J^T (J J^T + damp I)^-1 e``, ``q = integrate(q, v DT)``, with q clamped to the limits
  after every step. ``DT=0.1``, ``damp=1e-12``, ``IT_MAX=1000`` as documented; ``eps=1e-5``
  (the example's 1e-4 would allow 1e-4 m); starts from ``pinocchio.neutral`` (clamped), no
  restarts.
- pytorch-kinematics: ``pk.PseudoInverseIK`` on a float64 serial chain from the URDF,
  ``pos_tolerance=1e-5``, ``rot_tolerance=1e-4``, ``num_retries=10`` (random starts within the
  limits, torch seeded), ``joint_limits`` from the URDF, ``early_stopping_any_converged=True``,
  other options default (50 iterations); all goals in one ``solve`` call. A goal's answer is
  its first converged retry (else its retry with the smallest error, reported as failed).
  Quirk: the chain keeps the URDF limits rounded to float32 even after ``.to(float64)``, so an
  answer clamped to a limit can lie ~5e-9 rad outside the URDF's (e.g. the Panda's -0.0698)
  and fail the 1e-9 slack; these show under "claimed, failed".

A peer whose import or set-up fails is skipped with a printed reason.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import importlib.metadata
import inspect
import io
import math
import os
import platform
import sys
import sysconfig
import time
import warnings
import xml.etree.ElementTree as ElementTree
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

POSITION_TOL = 1e-5  # m
ANGLE_TOL = 1e-4  # rad
LIMIT_SLACK = 1e-9
ROBOTS: dict[str, tuple[str, str, str]] = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_hand"),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link_base", "link_eef"),
}
MOVABLE = ("revolute", "prismatic", "continuous")
DISTRIBUTIONS = ("iksolve", "numpy", "numba", "scipy", "pin", "example-robot-data",
                 "roboticstoolbox-python", "pytracik", "ikpy", "torch", "pytorch-kinematics")


@dataclass
class Chain:
    """One robot's base -> tip chain, with a pinocchio model of only that chain."""

    name: str
    urdf: Path
    base: str
    tip: str
    path: list[str]  # link, joint, link, ..., joint, link from base to tip
    joint_names: list[str]  # movable joints from base to tip: the canonical q order
    lower: np.ndarray
    upper: np.ndarray
    model: Any  # pinocchio.Model
    data: Any  # pinocchio.Data
    base_id: int
    tip_id: int


@dataclass
class Single:
    """A solver called once per goal: prepare (untimed), solve (timed), read (untimed)."""

    name: str
    prepare: Callable[[np.ndarray], Any]
    solve: Callable[[Any], Any]
    read: Callable[[Any], tuple[np.ndarray | None, bool | None]]  # None: reports nothing
    slow: bool = False
    times: list[float] = field(default_factory=list)
    ok: list[bool] = field(default_factory=list)
    claimed_failed: int | None = 0
    errors: list[str] = field(default_factory=list)


@dataclass
class Batch:
    """A solver given all goals in one call; read gives (N, n) q and (N,) reported success."""

    name: str
    prepare: Callable[[np.ndarray], Any]
    solve: Callable[[Any], Any]
    read: Callable[[Any], tuple[np.ndarray, np.ndarray]]


# ----------------------------------------------------------------------------- robots


def robots_dir() -> Path:
    """The ``robots`` folder that the ``example-robot-data`` wheel installs."""
    purelib = Path(sysconfig.get_paths()["purelib"])
    return purelib / "cmeel.prefix" / "share" / "example-robot-data" / "robots"


def urdf_path_between(urdf: Path, base: str, tip: str) -> tuple[list[str], list[str]]:
    """The URDF path from base to tip and its movable joints.

    Returns:
        ``(path, movable)``: path alternates link and joint names, base first, tip last;
        movable lists the revolute/prismatic/continuous joints on it, base to tip.

    Raises:
        ValueError: if tip does not hang below base.
    """
    root = ElementTree.parse(urdf).getroot()
    parent_joint = {}
    for joint in root.findall("joint"):
        child = joint.find("child").get("link")
        parent_joint[child] = (joint.get("name"), joint.find("parent").get("link"),
                               joint.get("type"))
    path, movable, link = [tip], [], tip
    while link != base:
        if link not in parent_joint:
            raise ValueError(f"{urdf}: link {tip!r} is not below {base!r}")
        name, parent, kind = parent_joint[link]
        path[:0] = [parent, name]
        if kind in MOVABLE:
            movable.insert(0, name)
        link = parent
    return path, movable


def load_chain(name: str, directory: Path) -> Chain:
    """Read a robot, reduce pinocchio's model to its base -> tip chain."""
    relative, base, tip = ROBOTS[name]
    urdf = directory / relative
    path, movable = urdf_path_between(urdf, base, tip)
    full = pin.buildModelFromUrdf(str(urdf))
    locked = [full.getJointId(j) for j in list(full.names)[1:] if j not in movable]
    model = pin.buildReducedModel(full, locked, pin.neutral(full))
    if list(model.names)[1:] != movable:
        raise ValueError(f"{urdf}: pinocchio joints {list(model.names)[1:]} != {movable}")
    return Chain(name, urdf, base, tip, path, movable, model.lowerPositionLimit.copy(),
                 model.upperPositionLimit.copy(), model, model.createData(),
                 model.getFrameId(base), model.getFrameId(tip))


def fk(chain: Chain, q: np.ndarray) -> np.ndarray:
    """4x4 pose of the tip in the base link's frame (pinocchio)."""
    pin.framesForwardKinematics(chain.model, chain.data, q)
    return chain.data.oMf[chain.base_id].actInv(chain.data.oMf[chain.tip_id]).homogeneous


def make_goals(chain: Chain, count: int, seed: int) -> np.ndarray:
    """(count, 4, 4) tip poses of uniformly random in-limit configurations."""
    rng = np.random.default_rng(seed)
    qs = rng.uniform(chain.lower, chain.upper, size=(count, len(chain.lower)))
    return np.array([fk(chain, q) for q in qs])


def check(chain: Chain, T_base_goal: np.ndarray, q: np.ndarray | None) -> bool:
    """The one success test: pinocchio FK of q within 1e-5 m, 1e-4 rad, q within limits."""
    if q is None:
        return False
    q = np.asarray(q, dtype=float)
    if q.shape != chain.lower.shape or not np.all(np.isfinite(q)):
        return False
    if np.any(q < chain.lower - LIMIT_SLACK) or np.any(q > chain.upper + LIMIT_SLACK):
        return False
    T = fk(chain, q)
    position_error = np.linalg.norm(T[:3, 3] - T_base_goal[:3, 3])
    angle_error = np.linalg.norm(pin.log3(T_base_goal[:3, :3].T @ T[:3, :3]))
    return bool(position_error <= POSITION_TOL and angle_error <= ANGLE_TOL)


# ----------------------------------------------------------------------------- solvers


def iksolve_single(chain: Chain, method: str | None, reused: bool = False) -> Single:
    """The public ``ik.solve`` of iksolve (its default method or the one named).

    With `reused`, one ``ik.Solver`` made beforehand solves every goal instead.
    """
    import iksolve as ik

    model = ik.load(chain.urdf, base=chain.base, tip=chain.tip)
    if list(model.dof_names) != chain.joint_names:
        raise ValueError(f"iksolve DOFs {model.dof_names} != {chain.joint_names}")
    options: dict[str, Any] = {"tolerance": POSITION_TOL, "angle_tolerance": ANGLE_TOL}
    if method is not None:
        options["method"] = method
    default = inspect.signature(ik.solve).parameters["method"].default
    if reused:
        solver = ik.Solver(model, **options)
        label = f"iksolve Solver.solve ({method or f'default {default}'})"

        def solve(goal: Any) -> Any:
            return solver.solve(goal)
    else:
        label = f"iksolve solve ({method or f'default {default}'})"

        def solve(goal: Any) -> Any:
            return ik.solve(model, goal, **options)

    solve(ik.Pose(chain.tip, fk(chain, model.rest_pose())))  # compile / load the cache
    return Single(label, lambda T: ik.Pose(chain.tip, T), solve,
                  lambda r: (np.asarray(r.q), bool(r.success)))


def iksolve_batch(chain: Chain) -> Batch:
    """The ``ik.solve_batch`` of iksolve over all goals at once."""
    import iksolve as ik

    model = ik.load(chain.urdf, base=chain.base, tip=chain.tip)

    def solve(targets: np.ndarray) -> Any:
        return ik.solve_batch(model, chain.tip, targets, tolerance=POSITION_TOL,
                              angle_tolerance=ANGLE_TOL)

    solve(np.array([fk(chain, model.rest_pose())] * 2))  # compile / load the cache
    return Batch("iksolve solve_batch", lambda Ts: np.ascontiguousarray(Ts), solve,
                 lambda r: (np.asarray(r.q), np.asarray(r.success, dtype=bool)))


def rtb_single(chain: Chain) -> Single:
    """The C++ ``ik_LM`` of roboticstoolbox on a Robot read from the same URDF."""
    import roboticstoolbox as rtb
    import xacrodoc.packages
    from roboticstoolbox.models.URDF.URDFRobot import URDF_read

    xacrodoc.packages.update_package_cache({"example-robot-data": str(robots_dir().parent)})
    links, name, *_ = URDF_read(chain.urdf)
    robot = rtb.Robot(links, name=name)
    by_name = {link.name: link for link in robot.links}
    names, link = [], by_name[chain.tip]
    while link.name != chain.base:
        if link.isjoint:
            names.insert(0, link._joint_name)
        link = link.parent
    if names != chain.joint_names:
        raise ValueError(f"rtb joints {names} != {chain.joint_names}")

    def solve(T: np.ndarray) -> Any:
        return robot.ik_LM(T, start=chain.base, end=chain.tip, tol=1e-12, joint_limits=True)

    return Single("roboticstoolbox ik_LM", lambda T: T, solve,
                  lambda s: (np.asarray(s.q), bool(s.success)))


def tracik_single(chain: Chain) -> Single:
    """TRAC-IK through pytracik, with the URDF limits set explicitly."""
    import pytracik

    urdf_text = chain.urdf.read_text()
    solver = pytracik.TRAC_IK(chain.base, chain.tip, urdf_text, 0.005,
                              POSITION_TOL / math.sqrt(3.0), pytracik.SolveType.Speed)
    if pytracik.get_num_joints(solver) != len(chain.joint_names):
        raise ValueError("pytracik chain size differs")
    pytracik.set_joint_limits(solver, chain.lower.tolist(), chain.upper.tolist())
    seed = 0.5 * (chain.lower + chain.upper)

    def prepare(T: np.ndarray) -> tuple[float, ...]:
        x, y, z, w = pin.Quaternion(T[:3, :3]).coeffs()
        return (float(T[0, 3]), float(T[1, 3]), float(T[2, 3]), x, y, z, w)

    def solve(args: tuple[float, ...]) -> np.ndarray:
        return pytracik.ik(solver, seed, *args)

    def read(r: np.ndarray) -> tuple[np.ndarray | None, bool]:
        return (np.asarray(r[1:]), True) if r[0] >= 0 else (None, False)

    return Single("TRAC-IK (pytracik)", prepare, solve, read)


def ikpy_single(chain: Chain) -> Single:
    """An ikpy chain read from the URDF, full-pose target, default optimizer."""
    from ikpy.chain import Chain as IkpyChain

    read_chain = IkpyChain.from_urdf_file(str(chain.urdf), base_elements=chain.path)
    last_joint = chain.path[-2]
    keep = [link.name for link in read_chain.links].index(last_joint) + 1
    links = read_chain.links[:keep]
    mask = [link.joint_type in MOVABLE for link in links]
    ikpy_chain = IkpyChain(links, active_links_mask=mask, name=chain.name)
    active = [link.name for link, on in zip(links, mask, strict=True) if on]
    if active != chain.joint_names:
        raise ValueError(f"ikpy joints {active} != {chain.joint_names}")

    def solve(T: np.ndarray) -> np.ndarray:
        return ikpy_chain.inverse_kinematics_frame(T, orientation_mode="all")

    return Single("ikpy", lambda T: T, solve,
                  lambda q: (np.asarray(q)[np.array(mask)], None), slow=True, claimed_failed=None)


def clik_single(chain: Chain, eps: float = 1e-5, it_max: int = 1000, dt: float = 0.1,
                damp: float = 1e-12) -> Single:
    """Pinocchio's documented CLIK loop on the tip frame, clamped to the limits."""
    model, data = chain.model, chain.model.createData()
    q_start = np.clip(pin.neutral(model), chain.lower, chain.upper)
    eye = np.eye(6)

    def prepare(T: np.ndarray) -> Any:
        pin.framesForwardKinematics(model, data, q_start)
        return data.oMf[chain.base_id] * pin.SE3(T)  # goal in pinocchio's world frame

    def solve(oMgoal: Any) -> tuple[np.ndarray, bool]:
        q = q_start.copy()
        for _ in range(it_max + 1):
            pin.framesForwardKinematics(model, data, q)
            iMd = data.oMf[chain.tip_id].actInv(oMgoal)
            err = pin.log6(iMd).vector
            if np.linalg.norm(err) < eps:
                return q, True
            J = pin.computeFrameJacobian(model, data, q, chain.tip_id, pin.LOCAL)
            J = -pin.Jlog6(iMd.inverse()) @ J
            v = -J.T @ np.linalg.solve(J @ J.T + damp * eye, err)
            q = np.clip(pin.integrate(model, q, v * dt), chain.lower, chain.upper)
        return q, False

    return Single("pinocchio CLIK", prepare, solve, lambda r: r)


def pk_batch(chain: Chain, threads: int, seed: int) -> Batch:
    """pytorch-kinematics ``PseudoInverseIK`` on all goals at once (CPU, float64)."""
    import pytorch_kinematics as pk
    import torch

    torch.set_num_threads(threads)
    torch.manual_seed(seed)
    serial = pk.build_serial_chain_from_urdf(chain.urdf.read_bytes(), chain.tip, chain.base)
    serial = serial.to(dtype=torch.float64)
    names = list(serial.get_joint_parameter_names())
    if names != chain.joint_names:
        raise ValueError(f"pytorch-kinematics joints {names} != {chain.joint_names}")
    limits = torch.tensor(np.stack([chain.lower, chain.upper], axis=1), dtype=torch.float64)
    solver = pk.PseudoInverseIK(serial, pos_tolerance=POSITION_TOL, rot_tolerance=ANGLE_TOL,
                                num_retries=10, joint_limits=limits,
                                early_stopping_any_converged=True)

    def prepare(Ts: np.ndarray) -> Any:
        return pk.Transform3d(matrix=torch.tensor(Ts, dtype=torch.float64))

    def read(sol: Any) -> tuple[np.ndarray, np.ndarray]:
        converged = sol.converged.numpy()
        error = (sol.err_pos / POSITION_TOL + sol.err_rot / ANGLE_TOL).numpy()
        pick = np.where(converged.any(axis=1), converged.argmax(axis=1), error.argmin(axis=1))
        qs = sol.solutions.numpy()[np.arange(len(pick)), pick]
        return qs, converged.any(axis=1)

    solver.solve(prepare(np.array([fk(chain, 0.5 * (chain.lower + chain.upper))] * 2)))
    return Batch("pytorch-kinematics (batch)", prepare, solver.solve, read)


# ----------------------------------------------------------------------------- running


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """Silence what Python and C++ code print (file descriptors 1 and 2) while inside."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            with contextlib.redirect_stdout(io.StringIO()), \
                    contextlib.redirect_stderr(io.StringIO()), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved:
            os.close(fd)


def build(factory: Callable[[], Any], label: str, notes: list[str]) -> Any | None:
    """Set up one solver quietly (KDL and pytorch-kinematics chatter); None if it fails."""
    try:
        with quiet():
            return factory()
    except Exception as error:  # any set-up failure skips the peer
        notes.append(f"skipped {label}: {type(error).__name__}: {error}".splitlines()[0])
        return None


def run_single(solver: Single, chain: Chain, T: np.ndarray) -> None:
    """One timed solve of one goal, judged by the common check."""
    arg = solver.prepare(T)
    start = time.perf_counter()
    try:
        raw = solver.solve(arg)
    except Exception as error:  # counted and reported, not fatal
        solver.times.append(time.perf_counter() - start)
        solver.ok.append(False)
        solver.errors.append(f"{type(error).__name__}: {error}")
        return
    solver.times.append(time.perf_counter() - start)
    q, reported = solver.read(raw)
    passed = check(chain, T, q)
    solver.ok.append(reported is not False and passed)
    if reported and not passed:
        solver.claimed_failed += 1


def row(name: str, n: int, ok: int, median: str, p95: str, rate: float,
        claimed: int | None) -> str:
    """One markdown table row; claimed is None for a solver that reports no success flag."""
    return (f"| {name:<34} | {n:>5} | {100.0 * ok / n:>9.1f} | {median:>10} | {p95:>10} | "
            f"{rate:>9.0f} | {'-' if claimed is None else claimed:>15} |")


def bench_robot(chain: Chain, args: argparse.Namespace, threads: int) -> list[str]:
    """Run every available solver on one robot; return the table lines and notes."""
    notes: list[str] = []
    goals = make_goals(chain, args.goals, args.seed)
    np.random.seed(args.seed)  # roboticstoolbox draws its random starts from numpy's RNG
    singles = [s for s in (
        build(lambda: iksolve_single(chain, None), "iksolve solve", notes),
        build(lambda: iksolve_single(chain, "lm"), "iksolve solve (lm)", notes),
        build(lambda: iksolve_single(chain, None, reused=True), "iksolve Solver.solve", notes),
        build(lambda: rtb_single(chain), "roboticstoolbox", notes),
        build(lambda: tracik_single(chain), "pytracik", notes),
        build(lambda: ikpy_single(chain), "ikpy", notes),
        build(lambda: clik_single(chain), "pinocchio CLIK", notes),
    ) if s is not None]
    batches = [b for b in (
        build(lambda: iksolve_batch(chain), "iksolve solve_batch", notes),
        build(lambda: pk_batch(chain, threads, args.seed), "pytorch-kinematics", notes),
    ) if b is not None]
    if args.only:
        singles = [s for s in singles if s.name.startswith(args.only)]
        batches = [b for b in batches if b.name.startswith(args.only)]
    slow_count = min(args.slow_goals or args.goals, args.goals)
    order = np.random.default_rng(args.seed)
    for first in range(0, len(goals), args.block):
        block = range(first, min(first + args.block, len(goals)))
        for turn in order.permutation(len(singles)):
            solver = singles[turn]
            for index in block:
                if not solver.slow or index < slow_count:
                    run_single(solver, chain, goals[index])
    load = os.getloadavg()[0]
    turns = "goal by goal" if args.block == 1 else f"in blocks of {args.block} goals"
    lines = [f"### {chain.name}: {chain.urdf.name}, {chain.base} -> {chain.tip}, "
             f"{len(chain.joint_names)} DOF, {args.goals} goals, solvers taking turns {turns} "
             f"(load average {load:.2f})",
             "",
             f"| {'solver':<34} | {'n':>5} | {'success %':>9} | {'median us':>10} | "
             f"{'p95 us':>10} | {'goals/s':>9} | {'claimed, failed':>15} |",
             f"|{'-' * 36}|{'-' * 7}|{'-' * 11}|{'-' * 12}|{'-' * 12}|{'-' * 11}|{'-' * 17}|"]
    for solver in singles:
        us = np.array(solver.times) * 1e6
        lines.append(row(solver.name, len(us), sum(solver.ok), f"{np.median(us):.1f}",
                         f"{np.percentile(us, 95):.1f}", len(us) / (us.sum() * 1e-6),
                         solver.claimed_failed))
        if solver.errors:
            notes.append(f"{solver.name}: {len(solver.errors)} errors, first: "
                         f"{solver.errors[0]}")
    lines += bench_batches(batches, chain, goals, args.batch_repeats, notes)
    return lines + [""] + [f"- {note}" for note in notes]


def bench_batches(batches: list[Batch], chain: Chain, goals: np.ndarray, repeats: int,
                  notes: list[str]) -> list[str]:
    """Time each batched solver on all goals, ``repeats`` rounds taking turns; check answers.

    goals/s is the number of goals over the median time of one call; the answers of the
    first call are checked (both batch solvers are deterministic for a given seed).
    """
    times: dict[str, list[float]] = {batch.name: [] for batch in batches}
    first: dict[str, Any] = {}
    for _ in range(repeats):
        for batch in batches:
            if batch.name in first and first[batch.name] is None:
                continue
            arg = batch.prepare(goals)
            start = time.perf_counter()
            try:
                raw = batch.solve(arg)
            except Exception as error:  # reported, not fatal
                notes.append(f"{batch.name} failed: {type(error).__name__}: {error}")
                first[batch.name] = None
                continue
            times[batch.name].append(time.perf_counter() - start)
            first.setdefault(batch.name, raw)
    lines = []
    for batch in batches:
        if first.get(batch.name) is None:
            lines.append(row(batch.name, len(goals), 0, "-", "-", 0.0, 0))
            continue
        seconds = times[batch.name]
        notes.append(f"{batch.name}: {len(seconds)} calls of {len(goals)} goals took "
                     f"{min(seconds):.3f}-{max(seconds):.3f} s (median "
                     f"{float(np.median(seconds)):.3f} s)")
        qs, reported = batch.read(first[batch.name])
        passed = np.array([check(chain, T, q) for T, q in zip(goals, qs, strict=True)])
        lines.append(row(batch.name, len(goals), int(np.sum(reported & passed)), "-", "-",
                         len(goals) / float(np.median(times[batch.name])),
                         int(np.sum(reported & ~passed))))
    return lines


def header(threads: int) -> str:
    """Date, CPU, cores, Python and the version of every library used."""
    cpu = platform.processor() or platform.machine()
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    versions = []
    for dist in DISTRIBUTIONS:
        try:
            versions.append(f"{dist} {importlib.metadata.version(dist)}")
        except importlib.metadata.PackageNotFoundError:
            versions.append(f"{dist} (not installed)")
    return (f"{datetime.datetime.now():%Y-%m-%d %H:%M}; {cpu}; {os.cpu_count()} cores; "
            f"Python {platform.python_version()}; OPENBLAS_NUM_THREADS="
            f"{os.environ.get('OPENBLAS_NUM_THREADS')}, batch threads {threads}; "
            + ", ".join(versions))


def main() -> None:
    if "OPENBLAS_NUM_THREADS" not in os.environ:  # must be set before numpy loads: re-run
        os.environ["OPENBLAS_NUM_THREADS"] = "1"
        os.execv(sys.executable, [sys.executable, *sys.argv])
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--goals", type=int, default=1000, help="goals per robot")
    parser.add_argument("--slow-goals", type=int, default=None,
                        help="goals for the slow peers (ikpy); default: all")
    parser.add_argument("--robots", default=",".join(ROBOTS),
                        help=f"comma-separated, from {', '.join(ROBOTS)}")
    parser.add_argument("--batch-repeats", type=int, default=5,
                        help="timed calls of each batched solver (median reported)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--block", type=int, default=1,
                        help="goals each single solver solves in a row before the next one's "
                             "turn (default 1: goal by goal)")
    parser.add_argument("--only", default="",
                        help="run only the solvers whose name starts with this (e.g. iksolve: "
                             "its times alone, without the peers in between)")
    parser.add_argument("--robots-dir", type=Path, default=robots_dir(),
                        help="example-robot-data's robots folder")
    args = parser.parse_args()
    # ikpy warns on every call whose start it moves inside the limits
    warnings.filterwarnings("ignore", message="The initial position is outside the bounds")
    names = [n.strip() for n in args.robots.split(",") if n.strip()]
    unknown = [n for n in names if n not in ROBOTS]
    if unknown:
        parser.error(f"unknown robot(s) {unknown}; choose from {list(ROBOTS)}")
    if args.block < 1:
        parser.error(f"--block must be at least 1, got {args.block}")
    threads = os.cpu_count() or 1
    print(header(threads))
    print(f"Success: pinocchio FK of the returned q within {POSITION_TOL:g} m and "
          f"{ANGLE_TOL:g} rad of the goal, q within the URDF limits (slack {LIMIT_SLACK:g}).\n")
    for name in names:
        chain = load_chain(name, args.robots_dir)
        print("\n".join(bench_robot(chain, args, threads)), flush=True)
        print(flush=True)
    # roboticstoolbox's nanobind modules print pages of "leaked instance" lines at exit
    os._exit(0)


if __name__ == "__main__":
    main()
