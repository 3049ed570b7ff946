"""Which shapes a solve checks against which, as the compiled loop's collision tables.

`collision_tables` lays out a figure's shapes (`Model.collision_shapes`), the obstacles and
the pairs to check for `iksolve.kernels.collision`; `distances` measures them at one
configuration. A pair is checked only when a DOF that may move can change its distance: a
shape against the world when a free DOF moves its frame, two of the figure's shapes (a pair
of `self_pairs`) when a free DOF moves one frame and not the other.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..collision_pairs import prune_pairs
from ..kernels import collision as kc
from ..kernels.layout import (
    BOX,
    CAPSULE,
    CYLINDER,
    HALF_SPACE,
    S_HALF,
    S_RADIUS,
    SHAPE_FLOATS,
    SPHERE,
)
from ..model import Model
from ..shapes import Shape
from .memo import memo_of
from .options import _shapes

SAMPLED_CONFIGURATIONS = 2000  # random configurations `self_pairs` samples, once per model
SAMPLE_SEED = 0
NO_TABLES = (np.zeros((0, 2), dtype=np.int64), np.zeros((0, SHAPE_FLOATS + 1)),
             np.zeros((0, 2), dtype=np.int64))


def bounding_radius(shape: Shape) -> float:
    """Radius of a ball about the shape's origin that holds the whole shape (inf: unbounded)."""
    half, radius = shape.row[S_HALF:S_HALF + 3], float(shape.row[S_RADIUS])
    if shape.kind == SPHERE:
        return radius
    if shape.kind == CAPSULE:
        return float(half[2]) + radius
    if shape.kind == BOX:
        return float(np.linalg.norm(half))
    if shape.kind == CYLINDER:
        return float(np.hypot(half[0], half[2]))
    assert shape.kind == HALF_SPACE
    return np.inf


def self_pairs(model: Model) -> tuple[tuple[str, str], ...]:
    """The self-collision pairs a solve checks: `Model.collision_pairs`, sampled.

    Those that overlap in no or nearly every one of `SAMPLED_CONFIGURATIONS` random
    configurations are left out, as MoveIt's setup assistant leaves out the pairs "never"
    and "always" in collision: one never seen touching is taken as unable to, one touching
    nearly always as touching by design (it would hold every solve). Sampled once per model
    and process (a Panda: about a second).
    """
    memo = memo_of(model)
    if memo.self_pairs is None:
        pairs = model.collision_pairs()
        tables, names = collision_tables(model, (), True, None, pairs)
        owner = [pairs.index(name) for name in names]

        def distance(q: np.ndarray, _: object) -> np.ndarray:
            out = np.full(len(pairs), np.inf)
            np.minimum.at(out, owner, pair_results(model, q, tables)[:, kc.R_DISTANCE])
            return out

        rng = np.random.default_rng(SAMPLE_SEED)
        samples = np.array([model.random_configuration(rng)
                            for _ in range(SAMPLED_CONFIGURATIONS)])
        memo.self_pairs = prune_pairs(pairs, distance, samples) if pairs else ()
    return memo.self_pairs


def collision_tables(model: Model, obstacles: Sequence[Shape], self_collision: bool,
                     scale: np.ndarray | None,
                     pairs_of_frames: Sequence[tuple[str, str]] | None = None
                     ) -> tuple[tuple[np.ndarray, ...], list[tuple]]:
    """The kernel's ``(shape_int, shape_flt, pairs)`` and a name for each pair.

    Args:
        model: the figure, with its `collision_shapes`.
        obstacles: world shapes.
        self_collision: check the figure's shapes against each other too.
        scale: (nv,) column scale (0: a frozen DOF); None: every pair, moving or not (for
            measuring, as `distances` does).
        pairs_of_frames: the frame pairs checked with `self_collision`; None: `self_pairs`.

    Returns:
        The tables, and per pair ``(frame_a, other)``: frame names, or for an obstacle its
        index in `obstacles`.
    """
    if not obstacles and not self_collision:
        return NO_TABLES, []
    free = np.ones(model.dof_count, bool) if scale is None else scale > 0.0
    frames, shapes = [], []
    first: dict[str, list[int]] = {}
    for name, frame_shapes in model.collision_shapes.items():
        index = model.frame_index(name)
        for shape in frame_shapes:
            first.setdefault(name, []).append(len(shapes))
            frames.append(index)
            shapes.append(shape)
    moved = {f: frozenset(np.flatnonzero(model.active_dofs(tip=f) & free).tolist())
             for f in set(frames)}  # the free DOFs that move each frame
    pairs, names = [], []
    for k, obstacle in enumerate(obstacles):
        at = len(shapes)
        frames.append(-1)
        shapes.append(obstacle)
        for s in range(at - k):
            if scale is None or moved[frames[s]]:
                pairs.append((s, at))
                names.append((model.joint_names[frames[s]], k))
    if self_collision:
        for name_a, name_b in (self_pairs(model) if pairs_of_frames is None
                               else pairs_of_frames):
            fa, fb = model.frame_index(name_a), model.frame_index(name_b)
            if scale is not None and moved.get(fa, frozenset()) == moved.get(fb, frozenset()):
                continue  # no free DOF moves one and not the other
            for a in first.get(name_a, []):
                for b in first.get(name_b, []):
                    pairs.append((a, b))
                    names.append((name_a, name_b))
    shape_int = np.array([(f, s.kind) for f, s in zip(frames, shapes, strict=True)],
                         dtype=np.int64).reshape(-1, 2)
    shape_flt = np.array([np.append(s.row, bounding_radius(s)) for s in shapes],
                         dtype=float).reshape(-1, SHAPE_FLOATS + 1)
    return (shape_int, shape_flt, np.array(pairs, dtype=np.int64).reshape(-1, 2)), names


def pair_results(model: Model, q: np.ndarray,
                 tables: tuple[np.ndarray, ...]) -> np.ndarray:
    """(P, RESULT_SIZE) every pair's exact result at q (none culled)."""
    shape_int, shape_flt, pairs = tables
    placed = np.empty((len(shape_int), SHAPE_FLOATS))
    kc.place_shapes(model.fk_array(q), shape_int, shape_flt, placed)
    out = np.empty((len(pairs), kc.RESULT_SIZE))
    kc.pair_distances(shape_int, shape_flt, placed, pairs, np.inf, out)
    return out


def least_distance(model: Model, q: np.ndarray, tables: tuple[np.ndarray, ...]) -> float:
    """The least signed distance over the pairs at q [model units]; inf when there are none."""
    if not len(tables[2]):
        return np.inf
    return float(pair_results(model, q, tables)[:, kc.R_DISTANCE].min())


def distances(model: Model, q: Sequence[float] | np.ndarray, obstacles: Sequence[Shape] = (),
              self_collision: bool = True) -> list[tuple[str, str | int, float]]:
    """Signed distances at q of the figure's shapes to the obstacles and to each other.

    Args:
        model: the figure, with its `collision_shapes`.
        q: (nq,) configuration.
        obstacles: world shapes (`iksolve.shapes`).
        self_collision: include the figure's own pairs (`self_pairs`).

    Returns:
        ``(frame_a, other, distance)`` per pair of shapes, nearest first: `other` a frame
        name, or an obstacle's index in `obstacles`; distance in model units, negative
        where the shapes overlap (the depth).

    Raises:
        InputError: q or an obstacle is not valid.
    """
    q_arr = model.check_config(q)
    tables, names = collision_tables(model, _shapes(obstacles), bool(self_collision), None)
    if not names:
        return []
    results = pair_results(model, q_arr, tables)[:, kc.R_DISTANCE]
    order = np.argsort(results, kind="stable")
    return [(names[i][0], names[i][1], float(results[i])) for i in order]
