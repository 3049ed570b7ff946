"""Which pairs of a figure's frames to check for self-collision.

`candidate_pairs` is the rule of the tree: two frames with shapes are checked unless they
are parts of one rigid body or of adjacent bodies. `prune_pairs` is the rule of sampled
configurations (MoveIt's "always" and "never" in collision), given a distance function.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .errors import InputError

DistanceFunction = Callable[[np.ndarray, Sequence[tuple[str, str]]], np.ndarray]
"""``distance(q, pairs)``: the signed distances (P,) between each pair's shapes at q (nq,)."""


def candidate_pairs(parents: Sequence[int], rigid: Sequence[bool],
                    shaped: Sequence[bool]) -> list[tuple[int, int]]:
    """Index pairs ``(i, j)``, ``i < j``, of frames with shapes that may touch each other.

    Frames joined to their parent by a rigid joint are one body with it. Two frames are
    left out when they are in one body or in adjacent bodies: a body and the body its
    joint hangs from, where a body without shapes is passed through (its neighbours are
    adjacent to each other), so a gripper mounted on a flange link touches the arm link
    the flange is fixed to, and two legs on a pelvis without shapes touch each other.

    Args:
        parents: (n,) each frame's parent index, -1 for a root; parents come first.
        rigid: (n,) True where a frame's joint does not move it.
        shaped: (n,) True where a frame has collision shapes.
    """
    count = len(parents)
    body = list(range(count))
    for i, parent in enumerate(parents):
        if parent >= 0 and rigid[i]:
            body[i] = body[parent]
    body_shaped = [False] * count
    neighbours: list[set[int]] = [set() for _ in range(count)]
    for i, parent in enumerate(parents):
        body_shaped[body[i]] |= bool(shaped[i])
        if parent >= 0 and body[parent] != body[i]:
            neighbours[body[i]].add(body[parent])
            neighbours[body[parent]].add(body[i])
    adjacent = {b: _shaped_neighbours(b, neighbours, body_shaped)
                for b in range(count) if body_shaped[b]}
    frames = [i for i in range(count) if shaped[i]]
    return [(i, j) for k, i in enumerate(frames) for j in frames[k + 1:]
            if body[i] != body[j] and body[j] not in adjacent[body[i]]]


def _shaped_neighbours(start: int, neighbours: list[set[int]],
                       shaped: list[bool]) -> set[int]:
    """The bodies with shapes reached from `start` through bodies without shapes only."""
    found: set[int] = set()
    seen, stack = {start}, [start]
    while stack:
        for other in neighbours[stack.pop()]:
            if other in seen:
                continue
            seen.add(other)
            if shaped[other]:
                found.add(other)
            else:
                stack.append(other)
    return found


def prune_pairs(pairs: Sequence[tuple[str, str]], distance: DistanceFunction,
                configurations: np.ndarray, always: float = 0.95) -> tuple[tuple[str, str], ...]:
    """The `pairs` that touch in some but not nearly all of the `configurations`.

    A pair that never touches in a good sample cannot (MoveIt's "never in collision"); one
    that touches in at least `always` of them is touching by design (a shell about a joint)
    and would hold every solve. The caller draws the configurations (e.g. 1,000 from
    ``Model.random_configuration``) and gives the distance function.

    Args:
        pairs: frame name pairs, e.g. ``Model.collision_pairs()``.
        distance: ``distance(q, pairs)`` -> (P,) signed distances [model units], < 0 where
            the pair's shapes overlap.
        configurations: (K, nq) the sampled configurations, K >= 1.
        always: the share of configurations from which a pair counts as always touching.

    Raises:
        InputError: no configurations, `always` not in (0, 1], or distances of the wrong
            shape.
    """
    samples = np.asarray(configurations, dtype=float)
    if samples.ndim != 2 or len(samples) == 0:
        raise InputError(f"configurations must be (K, nq) with K >= 1, got shape {samples.shape}")
    if not 0.0 < always <= 1.0:
        raise InputError(f"always must be in (0, 1], got {always!r}")
    kept = list(pairs)
    touching = np.zeros(len(kept))
    for q in samples:
        distances = np.asarray(distance(q, kept), dtype=float)
        if distances.shape != (len(kept),):
            raise InputError(f"distance(q, pairs) must give ({len(kept)},) distances, got shape "
                             f"{distances.shape}")
        touching += distances < 0.0
    share = touching / len(samples)
    return tuple(pair for pair, s in zip(kept, share, strict=True) if 0.0 < s < always)
