"""`Result`: what one solve returns, and why it stopped."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

STATUSES = ("converged", "local_minimum", "max_iterations", "time_limit")


@dataclass
class Result:
    """The answer of one solve.

    Attributes:
        q: (nq,) joint values, always within limits.
        success: True exactly when every goal is within tolerance at `q`.
        status: "converged", "local_minimum", "max_iterations" or "time_limit".
        iterations: steps taken over all attempts.
        position_error: largest position error over the goals at `q` [model units].
        angle_error: largest angle error over the goals at `q` [rad].
        history: (k, 3) per step: cost 0.5*|e|^2, max position error, max angle error.
        method: the method that produced `q`.
        restarts: random restarts used (0: the first attempt answered).
        time: wall time of the solve [s].
        singular: True when the `inverse` method met a singular Jacobian.
        goal_errors: (ng, 2) position and angle error per goal, -1 where not applicable.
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

    def __repr__(self) -> str:
        return (f"Result(success={self.success}, status={self.status!r}, "
                f"iterations={self.iterations}, position_error={self.position_error:.3g}, "
                f"angle_error={self.angle_error:.3g}, method={self.method!r})")
