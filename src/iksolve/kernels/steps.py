"""Compiled step rules: given the stacked Jacobian J (m, n) and residual e (m,), a step dq (n,).

Each solves J dq ~ e in its own way (Buss 2004, "Introduction to inverse kinematics with
Jacobian transpose, pseudoinverse and damped least squares methods"; Buss & Kim 2005 for
SDLS). Columns of J are already scaled by stiffness and zeroed for frozen DOFs.
"""

from __future__ import annotations

import numpy as np
from numba import njit

INVERSE, PINV, TRANSPOSE, DLS, SDLS, LM, CG = 0, 1, 2, 3, 4, 5, 6
_SINGULAR = 1e-12


@njit(cache=True, inline="always")
def dot(a: np.ndarray, b: np.ndarray) -> float:
    """Dot product of 1-D arrays without a BLAS call (at small sizes its overhead dominates)."""
    acc = 0.0
    for i in range(a.shape[0]):
        acc += a[i] * b[i]
    return acc


@njit(cache=True)
def matvec(jac: np.ndarray, x: np.ndarray) -> np.ndarray:
    """J x (m,) for J (m, n), without BLAS."""
    out = np.empty(jac.shape[0])
    matvec_into(jac, x, out)
    return out


@njit(cache=True)
def matvec_into(jac: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """Out (m,) <- J x, without BLAS."""
    m, n = jac.shape
    for i in range(m):
        acc = 0.0
        for j in range(n):
            acc += jac[i, j] * x[j]
        out[i] = acc


@njit(cache=True)
def rmatvec_into(jac: np.ndarray, y: np.ndarray, out: np.ndarray) -> None:
    """Out (n,) <- J^T y, without BLAS."""
    m, n = jac.shape
    out[:] = 0.0
    for i in range(m):
        yi = y[i]
        for j in range(n):
            out[j] += jac[i, j] * yi


@njit(cache=True)
def svd_solve(jac: np.ndarray, e: np.ndarray, cut: float) -> np.ndarray:
    """Pseudo-inverse step sum over s_i > cut * s_max of (u_i . e / s_i) v_i."""
    u, s, vt = np.linalg.svd(jac, full_matrices=False)
    out = np.zeros(jac.shape[1])
    if s.shape[0] == 0 or s[0] <= 0.0:
        return out
    for i in range(s.shape[0]):
        if s[i] > cut * s[0]:
            out += dot(u[:, i], e) / s[i] * vt[i]
    return out


@njit(cache=True)
def inverse_step(jac: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, bool]:
    """J^-1 e for a square J; when J is singular, the pseudo-inverse step and True."""
    u, s, vt = np.linalg.svd(jac)
    if s.shape[0] == 0 or s[-1] <= _SINGULAR * max(s[0], 1e-300):
        return svd_solve(jac, e, _SINGULAR), True
    return np.linalg.solve(jac, e), False


@njit(cache=True)
def transpose_step(jac: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Alpha J^T e with the optimal alpha = <e, J J^T e> / |J J^T e|^2."""
    out = np.empty(jac.shape[1])
    transpose_step_into(jac, e, np.empty(jac.shape[0]), out)
    return out


@njit(cache=True)
def transpose_step_into(jac: np.ndarray, e: np.ndarray, jg: np.ndarray,
                        out: np.ndarray) -> None:
    """`transpose_step` into out (n,); jg (m,) is a work buffer."""
    rmatvec_into(jac, e, out)  # the gradient J^T e, scaled in place below
    matvec_into(jac, out, jg)
    denom = dot(jg, jg)
    if denom <= 1e-300:
        out[:] = 0.0
        return
    alpha = dot(e, jg) / denom
    for j in range(out.shape[0]):
        out[j] = alpha * out[j]


@njit(cache=True, inline="always")
def cholesky_solve_into(a: np.ndarray, b: np.ndarray, x: np.ndarray) -> bool:
    """Solve a x = b for a symmetric positive definite a (k, k), writing x (k,) in place.

    a is overwritten by its Cholesky factor L, with 1 / L[j, j] on the diagonal (one
    division per pivot; the rest multiply). Returns False (x unusable) when a pivot falls
    below 1e-13 of the largest diagonal entry: a is singular to working precision.
    """
    k = a.shape[0]
    scale = 0.0
    for j in range(k):
        scale = max(scale, abs(a[j, j]))
    floor = 1e-13 * scale
    for j in range(k):
        d = a[j, j]
        for p in range(j):
            d -= a[j, p] * a[j, p]
        if not d > floor:  # also catches NaN
            return False
        inverse = 1.0 / np.sqrt(d)
        a[j, j] = inverse
        for i in range(j + 1, k):
            v = a[i, j]
            for p in range(j):
                v -= a[i, p] * a[j, p]
            a[i, j] = v * inverse
    for i in range(k):
        x[i] = b[i]
    for i in range(k):  # forward: L y = b
        v = x[i]
        for p in range(i):
            v -= a[i, p] * x[p]
        x[i] = v * a[i, i]
    for i in range(k - 1, -1, -1):  # back: L^T x = y
        v = x[i]
        for p in range(i + 1, k):
            v -= a[p, i] * x[p]
        x[i] = v * a[i, i]
    return True


@njit(cache=True)
def damped_step(jac: np.ndarray, e: np.ndarray, damping_sq: float) -> np.ndarray:
    """J^T (J J^T + damping_sq I)^-1 e: damped least squares (also LM's step).

    Solved in the smaller of the two spaces: (m, m) when m <= n, else the equal
    (J^T J + damping_sq I)^-1 J^T e in (n, n).
    """
    m, n = jac.shape
    k = min(m, n)
    out = np.empty(n)
    damped_step_into(jac, e, damping_sq, np.empty((k, k)), np.empty(k), np.empty(m + n), out)
    return out


@njit(cache=True, inline="always")
def damped_step_into(jac: np.ndarray, e: np.ndarray, damping_sq: float, a: np.ndarray,
                     y: np.ndarray, work: np.ndarray, out: np.ndarray) -> None:
    """`damped_step` into out (n,), with work buffers a (k, k), y (k,), work (m + n,).

    k = min(m, n); nothing is allocated unless damping_sq <= 0 or the damped matrix is
    singular to working precision (then the SVD pseudo-inverse step).
    """
    m, n = jac.shape
    if damping_sq <= 0.0:
        out[:] = svd_solve(jac, e, _SINGULAR)
        return
    if m <= n:
        # the lower triangle of J J^T (all Cholesky reads), summed column by column of J: the
        # k(k+1)/2 sums then grow side by side instead of one long chain of additions each
        for i in range(m):
            for k in range(i + 1):
                a[i, k] = 0.0
        for v in range(n):
            for i in range(m):
                x = jac[i, v]
                for k in range(i + 1):
                    a[i, k] += x * jac[k, v]
        for i in range(m):
            a[i, i] += damping_sq
        if not cholesky_solve_into(a, e, y):
            out[:] = svd_solve(jac, e, _SINGULAR)
            return
        for v in range(n):  # out = J^T y, row by row of J
            out[v] = 0.0
        for i in range(m):
            yi = y[i]
            for v in range(n):
                out[v] += jac[i, v] * yi
        return
    np.dot(jac.T, jac, a)
    for v in range(n):
        a[v, v] += damping_sq
    rhs = work[:n]
    rmatvec_into(jac, e, rhs)
    if not cholesky_solve_into(a, rhs, out):
        out[:] = svd_solve(jac, e, _SINGULAR)


@njit(cache=True)
def cg_step(jac: np.ndarray, e: np.ndarray, iterations: int) -> np.ndarray:
    """CGLS: conjugate gradient on the normal equations J^T J x = J^T e, `iterations` steps."""
    m, n = jac.shape
    out = np.empty(n)
    cg_step_into(jac, e, iterations, np.empty(2 * m + 2 * n), out)
    return out


@njit(cache=True)
def cg_step_into(jac: np.ndarray, e: np.ndarray, iterations: int, work: np.ndarray,
                 x: np.ndarray) -> None:
    """`cg_step` into x (n,); work (2 m + 2 n,) holds the residual r, J p, J^T r and p."""
    m, n = jac.shape
    r = work[:m]
    qv = work[m:2 * m]
    s = work[2 * m:2 * m + n]
    p = work[2 * m + n:2 * m + 2 * n]
    x[:] = 0.0
    r[:] = e
    rmatvec_into(jac, r, s)
    p[:] = s
    gamma = dot(s, s)
    for _ in range(iterations):
        if gamma <= 1e-300:
            break
        matvec_into(jac, p, qv)
        denom = dot(qv, qv)
        if denom <= 1e-300:
            break
        alpha = gamma / denom
        for j in range(n):
            x[j] += alpha * p[j]
        for i in range(m):
            r[i] -= alpha * qv[i]
        rmatvec_into(jac, r, s)
        new_gamma = dot(s, s)
        beta = new_gamma / gamma
        for j in range(n):
            p[j] = s[j] + beta * p[j]
        gamma = new_gamma


@njit(cache=True)
def _clamp_max_abs(v: np.ndarray, limit: float) -> None:
    """Scale v in place so that max |v_i| <= limit."""
    peak = np.max(np.abs(v)) if v.shape[0] else 0.0
    if peak > limit:
        v *= limit / peak


@njit(cache=True)
def sdls_step(jac: np.ndarray, e: np.ndarray, blocks: np.ndarray, gamma_max: float) -> np.ndarray:
    """Selectively damped least squares (Buss & Kim 2005).

    Args:
        jac: (m, n) Jacobian; e: (m,) residual.
        blocks: (nb + 1,) row starts of the per-effector blocks (3 rows each, 1 for distances).
        gamma_max: largest joint change per step [rad], pi/4 in the paper.
    """
    m, n = jac.shape
    u, s, vt = np.linalg.svd(jac, full_matrices=False)
    rho = np.zeros((blocks.shape[0] - 1, n))  # |J_block,j|
    for b in range(blocks.shape[0] - 1):
        for j in range(n):
            acc = 0.0
            for r in range(blocks[b], blocks[b + 1]):
                acc += jac[r, j] ** 2
            rho[b, j] = np.sqrt(acc)
    rho_sum = rho.sum(axis=0)
    out = np.zeros(n)
    if s.shape[0] == 0 or s[0] <= 0.0:
        return out
    for i in range(s.shape[0]):
        if s[i] <= _SINGULAR * s[0]:
            continue
        alpha = dot(u[:, i], e)
        n_i = 0.0
        for b in range(blocks.shape[0] - 1):
            acc = 0.0
            for r in range(blocks[b], blocks[b + 1]):
                acc += u[r, i] ** 2
            n_i += np.sqrt(acc)
        m_i = 0.0
        for j in range(n):
            m_i += abs(vt[i, j]) * rho_sum[j]
        m_i /= s[i]
        gamma = gamma_max * min(1.0, n_i / m_i) if m_i > 0.0 else gamma_max
        phi = (alpha / s[i]) * vt[i]
        _clamp_max_abs(phi, gamma)
        out += phi
    _clamp_max_abs(out, gamma_max)
    return out


@njit(cache=True)
def null_space_pull(jac: np.ndarray, z: np.ndarray) -> np.ndarray:
    """(I - J^+ J) z: the part of a secondary motion z that leaves the goals unchanged."""
    return z - svd_solve(jac, matvec(jac, z), 1e-9)
