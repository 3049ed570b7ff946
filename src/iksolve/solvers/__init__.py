"""Every method behind one door: `Solver`, and the `solve` / `solve_batch` wrappers over it.

Each family lives in its own module: `jacobian` (the compiled loop of inverse, pinv,
transpose, dls, sdls, lm and cg), `ccd`, `fabrik`, `analytic` (two-bone), `quasi_newton`
(L-BFGS-B) and `nonlinear` (any ``f(x) = g``).
"""

from .batch import BatchResult
from .options import Options
from .result import STATUSES, Result
from .solver import METHOD_NAMES, Solver, solve, solve_batch

__all__ = ["BatchResult", "METHOD_NAMES", "Options", "Result", "STATUSES", "Solver", "solve",
           "solve_batch"]
