"""The damped least-squares step against its closed form, for every shape the solvers meet."""

import numpy as np
import pytest

from iksolve.kernels.steps import damped_step


def _oracle(jac, e, damping_sq):
    """argmin |J x - e|^2 + damping_sq |x|^2 (= J^T (J J^T + damping_sq I)^-1 e), by lstsq."""
    cols = jac.shape[1]
    stacked = np.vstack([jac, np.sqrt(damping_sq) * np.eye(cols)])
    return np.linalg.lstsq(stacked, np.concatenate([e, np.zeros(cols)]), rcond=None)[0]


@pytest.mark.parametrize("rows", [1, 3, 5, 6, 7, 12])
@pytest.mark.parametrize("cols", [2, 5, 6, 7, 30])
def test_damped_step_matches_the_closed_form(rows, cols):
    rng = np.random.default_rng(rows * 100 + cols)
    for damping_sq in (1e-8, 1e-4, 1.0):
        jac, e = rng.normal(size=(rows, cols)), rng.normal(size=rows)
        np.testing.assert_allclose(damped_step(jac, e, damping_sq),
                                   _oracle(jac, e, damping_sq), rtol=1e-9, atol=1e-11)


@pytest.mark.parametrize(("rows", "cols"), [(6, 6), (6, 7), (3, 3), (3, 7)])
def test_rank_deficient_steps_fall_back_to_the_pseudo_inverse(rows, cols):
    rng = np.random.default_rng(cols)
    jac = rng.normal(size=(rows, 2)) @ rng.normal(size=(2, cols))  # J J^T singular
    e = jac @ rng.normal(size=cols)  # reachable: the minimum-norm step reaches it
    step = damped_step(jac, e, 1e-300)
    assert np.all(np.isfinite(step))
    np.testing.assert_allclose(jac @ step, e, atol=1e-9)
    np.testing.assert_allclose(step, np.linalg.pinv(jac) @ e, atol=1e-9)
