"""`Result`: what one solve returns, and why it stopped."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..kernels.layout import STATUSES

__all__ = ["STATUSES", "BufferResult", "PackedAnswer", "Result"]

# `iksolve.kernels.single.solve_packed`'s answer: a long history (or None), status code,
# iterations, restarts, history rows, singular, success, position error, angle error, least
# pair distance, time [s]
PackedAnswer = tuple[np.ndarray | None, int, int, int, int, bool, bool, float, float, float,
                     float]


@dataclass
class Result:
    """The answer of one solve.

    Attributes:
        q: (nq,) joint values, always within limits.
        success: True exactly when every goal is within tolerance at `q` and, with collision
            checks (``obstacles=``, ``self_collision=``), every checked pair is at least
            ``margin`` apart.
        status: "converged", "local_minimum", "max_iterations" or "time_limit".
        iterations: steps taken over all attempts.
        position_error: largest position error over the goals at `q` [model units].
        angle_error: largest angle error over the goals at `q` [rad].
        history: (k, 3) per step: cost 0.5*|e|^2, max position error, max angle error; the
            start of every attempt and each step after it; of a compiled solve, the first
            rows that fit ``max_iterations + 1`` per attempt and one attempt's closing-in
            steps past it, at most 100,000 (`iksolve.kernels.single.HISTORY_CAP`), as for
            a CCD attempt.
        method: the method that produced `q`.
        restarts: random restarts used (0: the first attempt answered).
        time: wall time of the solve [s]; for the compiled methods the compiled loop's own,
            measured inside it (the Python call around it adds a few microseconds).
        singular: True when the `inverse` method met a singular Jacobian.
        goal_errors: (ng, 2) position and angle error per goal, -1 where not applicable.
        min_distance: the least signed distance over the checked collision pairs at `q`
            [model units], negative where shapes overlap; inf without collision checks.
    """

    q: np.ndarray
    success: bool
    status: str
    iterations: int
    position_error: float
    angle_error: float
    history: np.ndarray
    method: str
    restarts: int = 0
    time: float = 0.0
    singular: bool = False
    goal_errors: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    min_distance: float = math.inf

    def __repr__(self) -> str:
        return (f"Result(success={self.success}, status={self.status!r}, "
                f"iterations={self.iterations}, position_error={self.position_error:.3g}, "
                f"angle_error={self.angle_error:.3g}, method={self.method!r})")


class BufferResult(Result):
    """A `Result` of the compiled loop: its arrays are views of the solve's one output buffer.

    The buffer holds q (nq,), the goal errors (ng, 2) and, when it has at most
    `iksolve.kernels.single.HISTORY_KEPT` rows, the history (rows, 3) back to back; a longer
    history is an array of its own. `history` and `goal_errors` are made when first read: a
    view costs about a microsecond in Python, and most callers read only `q` and `success`.
    Assigning either replaces the view.
    """

    def __init__(self, raw: PackedAnswer, buffer: np.ndarray, nq: int, ng: int,
                 method: str) -> None:
        """From the tuple `iksolve.kernels.single.solve_packed` returns and its ``out``."""
        (long_history, code, self.iterations, self.restarts, rows, self.singular, self.success,
         self.position_error, self.angle_error, self.min_distance, self.time) = raw
        self.q = buffer[:nq]
        self.status = STATUSES[code]
        self.method = method
        self._layout = (buffer, long_history, nq, ng, rows)

    def _view(self, name: str, buffer: np.ndarray, at: int, shape: tuple[int, int]
              ) -> np.ndarray:
        """The attribute `name`: once made, the view of `buffer` from `at` with `shape`."""
        view = self.__dict__.get(name)
        if view is None:
            view = self.__dict__[name] = buffer[at:at + shape[0] * shape[1]].reshape(shape)
        return view

    @property  # type: ignore[override]
    def goal_errors(self) -> np.ndarray:
        """(ng, 2) position and angle error per goal, -1 where not applicable."""
        buffer, _, nq, ng, _ = self._layout
        return self._view("goal_errors", buffer, nq, (ng, 2))

    @goal_errors.setter
    def goal_errors(self, value: np.ndarray) -> None:
        self.__dict__["goal_errors"] = value

    @property  # type: ignore[override]
    def history(self) -> np.ndarray:
        """(k, 3) per step: cost 0.5*|e|^2, max position error, max angle error."""
        buffer, long_history, nq, ng, rows = self._layout
        if long_history is not None:
            return self._view("history", long_history, 0, (rows, 3))
        return self._view("history", buffer, nq + 2 * ng, (rows, 3))

    @history.setter
    def history(self, value: np.ndarray) -> None:
        self.__dict__["history"] = value
