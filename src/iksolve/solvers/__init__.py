"""`solve`: one entry point for every method; each family lives in its own module."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from ..camera import Camera
from ..errors import InputError
from ..goals import POSE, POSITION, Goal, encode_goals
from ..model import Model
from .jacobian import METHODS as JACOBIAN_METHODS
from .jacobian import solve_jacobian
from .options import Options
from .result import STATUSES, Result

__all__ = ["Options", "Result", "STATUSES", "solve", "METHOD_NAMES"]

METHOD_NAMES = tuple(JACOBIAN_METHODS)


def _start(model: Model, q0: Sequence[float] | np.ndarray | None) -> np.ndarray:
    """The starting configuration: the rest pose, or q0 checked and clamped to the limits."""
    if q0 is None:
        return model.rest_pose()
    return model.clamp(model.check_config(q0, "q0"))


def _scale(model: Model, active: np.ndarray | None, frozen: Iterable[str],
           base: str | None, goals_frames: list[int]) -> np.ndarray:
    """(nv,) column scale: 1/stiffness for DOFs the solve may move, 0 for frozen ones."""
    mask = np.ones(model.dof_count, dtype=bool)
    if active is not None:
        arr = np.asarray(active, dtype=bool)
        if arr.shape != (model.dof_count,):
            raise InputError(f"active must have shape ({model.dof_count},), got {arr.shape}")
        mask &= arr
    if base is not None:
        chains = np.zeros(model.dof_count, dtype=bool)
        for frame in goals_frames:
            chains |= model.active_dofs(tip=frame, base=base)
        mask &= chains
    mask &= model.active_dofs(frozen=frozen)
    return np.where(mask, 1.0 / model.stiffness, 0.0)


def _screen_tolerances(goal_int: np.ndarray, goal_flt: np.ndarray, camera: Camera,
                       pixels: float) -> None:
    """Give each position or pose goal the world tolerance of `pixels` on the camera's screen."""
    for g, kind in enumerate(goal_int[:, 0]):
        if kind in (POSITION, POSE):
            goal_flt[g, 20] = camera.world_tolerance(goal_flt[g, 3:6], pixels)


def solve(
    model: Model,
    goals: Goal | Sequence[Goal],
    q0: Sequence[float] | np.ndarray | None = None,
    method: str = "dls",
    active: np.ndarray | None = None,
    frozen: Iterable[str] = (),
    base: str | None = None,
    **options: object,
) -> Result:
    """Find joint values that reach the goals.

    Args:
        model: the figure.
        goals: one goal or a list of goals (stacked into one system).
        q0: (nq,) start; None starts from the rest pose (the same goals give the same answer).
            A q0 outside the limits is clamped to them.
        method: one of `METHOD_NAMES`.
        active: optional (nv,) bool mask of DOFs the solve may move.
        frozen: frame names whose joints stay fixed.
        base: only DOFs between `base` and each goal's effector move (a chain per goal).
        **options: see `Options` (tolerance, angle_tolerance, max_iterations, time_limit,
            restarts, seed, max_step, rest_weight, damping, ...).

    Returns:
        A `Result`; `q` is always within limits and `success` is re-checked at `q`.

    Raises:
        InputError: bad goals, q0, method or option (the message names it).
    """
    if not isinstance(model, Model):
        raise InputError(f"model must be an iksolve Model, got {type(model).__name__}")
    if method not in METHOD_NAMES:
        raise InputError(f"unknown method {method!r}; choose one of {METHOD_NAMES}")
    opts = Options.from_kwargs(options)
    goal_int, goal_flt = encode_goals(model, goals)
    if opts.camera is not None:
        _screen_tolerances(goal_int, goal_flt, opts.camera, opts.pixel_tolerance)
    start = _start(model, q0)
    scale = _scale(model, active, frozen, base, [int(f) for f in goal_int[:, 1]])
    return solve_jacobian(model, goal_int, goal_flt, start, method, opts, scale)
