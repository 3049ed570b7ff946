"""The one definition of what crosses between Python and the kernels.

Goal kinds and their residual rows, the named columns of a goal's rows, the solve
parameters, the answer's status codes and info fields, and the packed plan of
`iksolve.kernels.single`: Python and the kernels both import these names, and nothing else
spells out a column number. Each index is a module-level integer, which Numba compiles in as
a constant. The layouts are built from field lists (name, width) in order, and `pack` /
`unpack` turn a record of named values into a row and back.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np
from numba import njit

from .unmanaged import view_of


def _starts(fields: Sequence[tuple[str, int]]) -> dict[str, int]:
    """The first column of each (name, width) field laid out back to back, and the width."""
    starts, at = {}, 0
    for name, width in fields:
        starts[name] = at
        at += width
    starts[""] = at
    return starts


def pack(fields: Sequence[tuple[str, int]], values: Mapping[str, object],
         defaults: Mapping[str, object] | None = None) -> np.ndarray:
    """A float row with each field of `fields` from `values` (else `defaults`), in order.

    Raises:
        KeyError: a field with neither a value nor a default, or a value of no field.
    """
    extra = set(values) - {name for name, _ in fields}
    if extra:
        raise KeyError(f"no such field(s): {sorted(extra)}")
    parts = []
    for name, width in fields:
        value = values[name] if name in values else (defaults or {})[name]
        part = np.asarray(value, dtype=float).reshape(-1)
        if part.shape != (width,):
            raise ValueError(f"field {name!r} has {part.size} values, not {width}")
        parts.append(part)
    return np.concatenate(parts)


def unpack(fields: Sequence[tuple[str, int]], row: np.ndarray) -> dict[str, np.ndarray | float]:
    """The named fields of a row made by `pack`: a float for width 1, else an array."""
    starts = _starts(fields)
    return {name: float(row[starts[name]]) if width == 1
            else row[starts[name]:starts[name] + width].copy() for name, width in fields}


# ----------------------------------------------------------------- goals
POSITION, ORIENTATION, POSE, AIM, DISTANCE = 0, 1, 2, 3, 4
GOAL_KINDS = ("position", "orientation", "pose", "aim", "distance")  # by kind
KIND_ROWS = np.array([3, 3, 6, 3, 1], dtype=np.int64)  # residual rows of each kind

# goal_int (ng, GOAL_INTS): the kind, the effector frame, the other frame (-1: none)
G_KIND, G_FRAME, G_OTHER = 0, 1, 2
GOAL_INTS = 3

# goal_flt (ng, GOAL_FLOATS)
GOAL_FIELDS = (
    ("point", 3),  # the point on the effector, in its frame
    ("target", 3),  # the world target point (or a distance goal's point on the other frame)
    ("rotation", 9),  # the target rotation, row-major
    ("axis", 3),  # an aim goal's local axis
    ("weight", 1),  # multiplies the goal's residual and Jacobian rows
    ("distance", 1),  # a distance goal's wanted distance
    ("tolerance", 1),  # the goal's own position tolerance (< 0: the solve's)
)
GOAL_DEFAULTS = {"point": (0.0, 0.0, 0.0), "target": (0.0, 0.0, 0.0),
                 "rotation": np.eye(3), "axis": (0.0, 0.0, 0.0), "weight": 1.0,
                 "distance": 0.0, "tolerance": -1.0}
_GOAL = _starts(GOAL_FIELDS)
G_POINT, G_TARGET, G_ROTATION, G_AXIS = (_GOAL["point"], _GOAL["target"], _GOAL["rotation"],
                                         _GOAL["axis"])
G_WEIGHT, G_DISTANCE, G_TOLERANCE = _GOAL["weight"], _GOAL["distance"], _GOAL["tolerance"]
GOAL_FLOATS = _GOAL[""]

# ----------------------------------------------------------------- collision shapes
# A shape (`iksolve.shapes`) is a convex core at a rigid pose, swollen by a radius: a sphere
# (a point), a capsule (a segment from -half[2] to +half[2] along local z), a box (half
# extents), a cylinder (radius half[0], from -half[2] to +half[2] along local z, no swelling)
# and a half-space (solid where local z <= 0).
SPHERE, CAPSULE, BOX, CYLINDER, HALF_SPACE = 0, 1, 2, 3, 4
SHAPE_KINDS = ("sphere", "capsule", "box", "cylinder", "half_space")  # by kind
SHAPE_FIELDS = (
    ("rotation", 9),  # the core's rotation, row-major
    ("origin", 3),  # the core's origin
    ("half", 3),  # half extents (box), half length in [2] (capsule, cylinder), radius in [0]
    ("radius", 1),  # the swelling radius (sphere, capsule)
)
_SHAPE = _starts(SHAPE_FIELDS)
S_ROTATION, S_ORIGIN, S_HALF, S_RADIUS = (_SHAPE[name] for name, _ in SHAPE_FIELDS)
SHAPE_FLOATS = _SHAPE[""]

# ----------------------------------------------------------------- solve parameters
INVERSE, PINV, TRANSPOSE, DLS, SDLS, LM, CG = 0, 1, 2, 3, 4, 5, 6
JACOBIAN_CODES = {"inverse": INVERSE, "pinv": PINV, "transpose": TRANSPOSE, "dls": DLS,
                  "sdls": SDLS, "lm": LM, "cg": CG}  # the compiled loop's steps
METHOD_CODES = {**JACOBIAN_CODES, "ccd": 7, "fabrik": 8, "analytic": 9, "lbfgsb": 10}

# fparams: floats of a compiled solve
FLOAT_PARAMS = (
    ("tolerance", 1),  # position tolerance [units]
    ("angle_tolerance", 1),  # [rad]
    ("step_rotation", 1),  # largest step of a rotational DOF [rad]
    ("step_translation", 1),  # largest step of a translational DOF [units]
    ("rest_weight", 1),  # gain of the null-space pull toward the rest pose
    ("damping", 1),  # dls's lambda, lm's first [units]
    ("time_limit", 1),  # [s], inf: none
    ("min_progress", 1),  # relative cost decrease that counts as progress
    ("pinv_cut", 1),  # relative singular value below which pinv ignores a direction
    ("sdls_gamma", 1),  # SDLS's largest joint change per step [rad]
    ("target_clamp", 1),  # largest position error a step aims to remove [units], inf: off
    ("seed_turn", 1),  # what a squared angle counts for against squared distances [units^2]
    ("margin", 1),  # the least distance every checked collision pair keeps [units]
    ("influence", 1),  # pairs closer than this are measured and may shape a step [units]
)
_FLOATS = _starts(FLOAT_PARAMS)
(F_TOL, F_ANGLE_TOL, F_STEP_ROT, F_STEP_TRANS, F_REST, F_DAMPING, F_TIME, F_PROGRESS,
 F_PINV_CUT, F_GAMMA, F_TARGET_CLAMP, F_SEED_TURN, F_MARGIN, F_INFLUENCE) = (
    _FLOATS[name] for name, _ in FLOAT_PARAMS)

# iparams: integers of a compiled solve
INT_PARAMS = (
    ("method", 1),  # a METHOD_CODES value
    ("max_iterations", 1),  # steps per attempt while it is no longer closing in
    ("restarts", 1),  # attempts after the first
    ("seed", 1),  # of the random restarts drawn once the stored ones are used
    ("stall_iterations", 1),  # steps without progress before a local minimum
    ("cg_iterations", 1),  # CG iterations per step
    ("plateau_steps", 1),  # steps without a PLATEAU_DROP fall of the best cost (0: off)
    ("max_total_iterations", 1),  # steps over all attempts of one solve (0: no cap)
    ("max_attempt_iterations", 1),  # steps per attempt, closing in or not
)
_INTS = _starts(INT_PARAMS)
(I_METHOD, I_MAX_ITER, I_RESTARTS, I_SEED, I_STALL, I_CG, I_PLATEAU, I_MAX_TOTAL,
 I_MAX_ATTEMPT) = (_INTS[name] for name, _ in INT_PARAMS)

# ----------------------------------------------------------------- answers
CONVERGED, LOCAL_MINIMUM, MAX_ITERATIONS, TIME_LIMIT = 0, 1, 2, 3
STATUSES = ("converged", "local_minimum", "max_iterations", "time_limit")  # by code

# info: integers a compiled solve reports
INFO_FIELDS = (
    ("status", 1),  # a status code
    ("iterations", 1),  # steps over all attempts
    ("restarts", 1),  # attempts after the first
    ("history_rows", 1),  # rows written to the history
    ("singular", 1),  # 1: inverse met a singular Jacobian
    ("success", 1),  # 1: the answer meets the tolerances
)
_INFO = _starts(INFO_FIELDS)
N_STATUS, N_ITERATIONS, N_RESTARTS, N_HISTORY, N_SINGULAR, N_SUCCESS = (
    _INFO[name] for name, _ in INFO_FIELDS)
INFO_SIZE = _INFO[""]

class DriverState(NamedTuple):
    """The attempt driver's memory (`iksolve.kernels.attempts`): what it knows of a solve."""

    attempt: int  # the attempt under way: 0 for the first, k for restart k
    steps: int  # steps of this attempt
    total: int  # steps of all attempts
    stall: int  # steps in a row without progress
    since_best: int  # steps since this attempt's best cost last fell by PLATEAU_DROP
    best_status: int  # how the attempt of the best state ended
    best_done: bool  # the best state is within tolerance
    best_free: bool  # the best state keeps every checked collision pair at the margin
    best_attempt: int  # the attempt of the best state (-1: none yet)
    out_of_time: bool  # the time limit ended the solve
    t_start: float  # the clock when the solve began [s]
    cost: float  # the cost of the current state
    attempt_best: float  # this attempt's best cost (for the plateau rule)
    best_cost: float  # the best state's cost


# ----------------------------------------------------------------- the packed plan
# `iksolve.kernels.single.solve_packed` takes what stays fixed for a model and its options
# as two vectors; ``plan_int`` starts with the offsets (PLAN_HEADER entries) where each field
# below starts, in plan_int for the integer fields and in plan_flt for the float ones, each
# list with its end last. A field's leading extent is its size over its trailing ones.
PLAN_INTS = (("joint_int", 5), ("prim_int", 5), ("col_int", 2), ("scalar_q", 1),
             ("scalar_v", 1), ("quat_q", 1), ("quat_v", 1), ("iparams", 1), ("shape_int", 2),
             ("pairs", 2))
PLAN_FLOATS = (("origin", 16), ("prim_flt", 5), ("col_mult", 1), ("lower", 1), ("upper", 1),
               ("sample_lo", 1), ("sample_hi", 1), ("rest", 1), ("scale", 1),
               ("step_limit", 1), ("fparams", 1), ("shape_flt", SHAPE_FLOATS + 1))
(P_JOINT_INT, P_PRIM_INT, P_COL_INT, P_SCALAR_Q, P_SCALAR_V, P_QUAT_Q, P_QUAT_V,
 P_IPARAMS, P_SHAPE_INT, P_PAIRS) = range(len(PLAN_INTS))
(P_ORIGIN, P_PRIM_FLT, P_COL_MULT, P_LOWER, P_UPPER, P_SAMPLE_LO, P_SAMPLE_HI, P_REST,
 P_SCALE, P_STEP_LIMIT, P_FPARAMS, P_SHAPE_FLT) = range(len(PLAN_INTS) + 1,
                                                        len(PLAN_INTS) + 1 + len(PLAN_FLOATS))
PLAN_HEADER = len(PLAN_INTS) + len(PLAN_FLOATS) + 2


def pack_plan(arrays: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """``(plan_int, plan_flt)`` holding every field of PLAN_INTS and PLAN_FLOATS, by name.

    Raises:
        KeyError: a field missing from `arrays`.
    """
    ints = [np.asarray(arrays[name], dtype=np.int64).ravel() for name, _ in PLAN_INTS]
    floats = [np.asarray(arrays[name], dtype=float).ravel() for name, _ in PLAN_FLOATS]
    int_starts = PLAN_HEADER + np.cumsum([0, *map(len, ints)])
    float_starts = np.cumsum([0, *map(len, floats)])
    header = np.concatenate([int_starts, float_starts])
    return (np.concatenate([header, *ints]).astype(np.int64),
            np.concatenate(floats).astype(float))


_INT_WIDTHS = np.array([width for _, width in PLAN_INTS], dtype=np.int64)
_FLOAT_WIDTHS = np.array([width for _, width in PLAN_FLOATS], dtype=np.int64)


@njit(cache=True, inline="always")
def _rows_of(plan_int: np.ndarray, k: int) -> np.ndarray:
    """Integer field k of a packed plan (rows, width) as an unmanaged view."""
    start, width = plan_int[k], _INT_WIDTHS[k]
    return view_of(plan_int, start, ((plan_int[k + 1] - start) // width, width))


@njit(cache=True, inline="always")
def _float_rows_of(plan_int: np.ndarray, plan_flt: np.ndarray, k: int) -> np.ndarray:
    """Float field k of a packed plan (rows, width) as an unmanaged view."""
    start, width = plan_int[k], _FLOAT_WIDTHS[k - P_ORIGIN]
    return view_of(plan_flt, start, ((plan_int[k + 1] - start) // width, width))


@njit(cache=True, inline="always")
def _ints_of(plan_int: np.ndarray, k: int) -> np.ndarray:
    """Integer field k of width 1 of a packed plan (n,)."""
    return plan_int[plan_int[k]:plan_int[k + 1]]


@njit(cache=True, inline="always")
def _floats_of(plan_int: np.ndarray, plan_flt: np.ndarray, k: int) -> np.ndarray:
    """Float field k of width 1 of a packed plan (n,)."""
    return plan_flt[plan_int[k]:plan_int[k + 1]]


@njit(cache=True, inline="always")
def unpack_plan(plan_int: np.ndarray, plan_flt: np.ndarray) -> tuple:  # type: ignore[type-arg]
    """Every field of a plan made by `pack_plan`, in the order of PLAN_INTS, then PLAN_FLOATS.

    Fields of width 1 are 1-D, `origin` is (nj, 4, 4), the others (rows, width). Views of
    the plan (unmanaged where the plan is: `iksolve.kernels.unmanaged`), compiled code only.
    """
    frames = (plan_int[P_ORIGIN + 1] - plan_int[P_ORIGIN]) // 16
    return (_rows_of(plan_int, P_JOINT_INT), _rows_of(plan_int, P_PRIM_INT),
            _rows_of(plan_int, P_COL_INT), _ints_of(plan_int, P_SCALAR_Q),
            _ints_of(plan_int, P_SCALAR_V), _ints_of(plan_int, P_QUAT_Q),
            _ints_of(plan_int, P_QUAT_V), _ints_of(plan_int, P_IPARAMS),
            _rows_of(plan_int, P_SHAPE_INT), _rows_of(plan_int, P_PAIRS),
            view_of(plan_flt, plan_int[P_ORIGIN], (frames, 4, 4)),
            _float_rows_of(plan_int, plan_flt, P_PRIM_FLT),
            _floats_of(plan_int, plan_flt, P_COL_MULT), _floats_of(plan_int, plan_flt, P_LOWER),
            _floats_of(plan_int, plan_flt, P_UPPER), _floats_of(plan_int, plan_flt, P_SAMPLE_LO),
            _floats_of(plan_int, plan_flt, P_SAMPLE_HI), _floats_of(plan_int, plan_flt, P_REST),
            _floats_of(plan_int, plan_flt, P_SCALE), _floats_of(plan_int, plan_flt, P_STEP_LIMIT),
            _floats_of(plan_int, plan_flt, P_FPARAMS),
            _float_rows_of(plan_int, plan_flt, P_SHAPE_FLT))
