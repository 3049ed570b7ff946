"""What the solvers remember per model, kept beside the model rather than on it.

A `Model` is data: solving with it must leave it as it was (its pickle included). Restart
tables and the solvers of the `iksolve.solve` wrapper are remembered here instead, in a
`Memo` per live model that goes away with the model.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field

import numpy as np

from ..model import Model

_TABLES_KEPT = 8  # restart tables (one per seed) remembered per model


@dataclass(slots=True)
class Memo:
    """The solvers' memory of one model.

    Attributes:
        restart_tables: `Model.restart_table` by seed.
        solvers: solvers by the arguments that made them (`iksolve.solvers.solver`).
        last: per method, the options the last plain `solve` call gave, the type of each
            value, and its solver: ``(options, {name: type}, solver)``.
        self_pairs: the self-collision pairs checked (`iksolve.solvers.collision`), None
            until first needed.
    """

    restart_tables: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    solvers: dict[tuple, object] = field(default_factory=dict)
    last: dict[str, tuple[dict, dict, object]] = field(default_factory=dict)
    self_pairs: tuple[tuple[str, str], ...] | None = None


_MEMOS: dict[int, Memo] = {}  # id(model) -> its memo, dropped when the model is


def memo_of(model: Model) -> Memo:
    """The `Memo` the solvers keep for `model` while it lives."""
    memo = _MEMOS.get(id(model))
    if memo is None:
        memo = _MEMOS[id(model)] = Memo()
        weakref.finalize(model, _MEMOS.pop, id(model), None)
    return memo


def restart_table(model: Model, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """`Model.restart_table` of `seed`, built once per model and seed (about 25 ms)."""
    tables = memo_of(model).restart_tables
    table = tables.get(seed)
    if table is None:
        if len(tables) >= _TABLES_KEPT:
            tables.clear()
        table = tables[seed] = model.restart_table(seed)
    return table


def last_solver(model: Model, method: str, options: dict[str, object]) -> object | None:
    """The solver the last plain `solve` of `method` on `model` used, if `options` match.

    Options match when their values are equal and of the same types (True == 1 == 1.0).
    This check skips making the key of the remembered solvers: about 1 us of a 20 us
    Panda solve.
    """
    memo = _MEMOS.get(id(model))
    last = None if memo is None else memo.last.get(method)
    if last is None:
        return None
    try:
        if last[0] != options:
            return None
    except Exception:  # an array among the options (ambiguous truth), or a failing ==
        return None
    kinds = last[1]
    for name, value in options.items():
        if type(value) is not kinds[name]:
            return None
    return last[2]
