"""Compiled step rules: given the stacked Jacobian J (m, n) and residual e (m,), a step dq (n,).

Each solves J dq ~ e in its own way (Buss 2004, "Introduction to inverse kinematics with
Jacobian transpose, pseudoinverse and damped least squares methods"; Buss & Kim 2005 for
SDLS). Columns of J are already scaled by stiffness and zeroed for frozen DOFs.
"""

from __future__ import annotations

import numpy as np
from numba import njit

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


@njit(cache=True, inline="always")
def _finite_matrix(jac: np.ndarray) -> bool:
    """True when no entry of jac (m, n) is NaN or infinite (LAPACK's SVD raises on them)."""
    for i in range(jac.shape[0]):
        for j in range(jac.shape[1]):
            if not np.isfinite(jac[i, j]):
                return False
    return True


@njit(cache=True, inline="always")
def _pinv_into(u: np.ndarray, s: np.ndarray, vt: np.ndarray, e: np.ndarray, cut: float,
               out: np.ndarray) -> None:
    """The pseudo-inverse step into out (n,) from J's thin SVD, directions below cut ignored."""
    out[:] = 0.0
    if s.shape[0] == 0 or s[0] <= 0.0:
        return
    for i in range(s.shape[0]):
        if s[i] > cut * s[0]:
            out += dot(u[:, i], e) / s[i] * vt[i]


@njit(cache=True)
def svd_solve(jac: np.ndarray, e: np.ndarray, cut: float) -> np.ndarray:
    """Pseudo-inverse step sum over s_i > cut * s_max of (u_i . e / s_i) v_i.

    A J with a non-finite entry gives a NaN step (the solve loop never takes one): nothing
    here may raise, as the loop's views of its buffers cannot unwind an exception.
    """
    out = np.empty(jac.shape[1])
    if not _finite_matrix(jac):
        out[:] = np.nan
        return out
    u, s, vt = np.linalg.svd(jac, full_matrices=False)
    _pinv_into(u, s, vt, e, cut, out)
    return out


@njit(cache=True)
def inverse_step(jac: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, bool]:
    """J^-1 e for J (m, n) square on its free columns; True when J is singular.

    Frozen and limit-locked DOFs leave zero columns, so J is m x n with m free ones, and its
    inverse on those is the pseudo-inverse of J. Singular: fewer than m singular values
    above `_SINGULAR` times the largest; the step then is the pseudo-inverse's, which
    ignores the others. Never raises (see `svd_solve`): a non-finite J gives a NaN step.
    """
    out = np.empty(jac.shape[1])
    if not _finite_matrix(jac):
        out[:] = np.nan
        return out, True
    u, s, vt = np.linalg.svd(jac, full_matrices=False)
    _pinv_into(u, s, vt, e, _SINGULAR, out)
    m = jac.shape[0]
    return out, m == 0 or m > s.shape[0] or s[m - 1] <= _SINGULAR * max(s[0], 1e-300)


@njit(cache=True)
def transpose_step(jac: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Alpha J^T e with the optimal alpha = <e, J J^T e> / |J J^T e|^2 (Buss)."""
    out = np.empty(jac.shape[1])
    rmatvec_into(jac, e, out)  # the gradient J^T e, scaled in place below
    jg = matvec(jac, out)
    denom = dot(jg, jg)
    alpha = dot(e, jg) / denom if denom > 1e-300 else 0.0
    for j in range(out.shape[0]):
        out[j] = alpha * out[j]
    return out


@njit(cache=True)
def barzilai_borwein_step_into(jac: np.ndarray, e: np.ndarray, last_step: np.ndarray,
                               last_gradient: np.ndarray, gradient: np.ndarray,
                               jg: np.ndarray, out: np.ndarray) -> None:
    """Alpha J^T e into out (n,), alpha from the last step (Barzilai & Borwein's first).

    alpha = |s|^2 / <s, y>, s (n,) the last step taken and y = last_gradient - J^T e the
    change of J^T e since (the cost's gradient is -J^T e): a steepest-descent step whose
    length copies the curvature along the last step, which converges in far fewer steps
    than the optimal alpha of `transpose_step` on ill-conditioned J. Where <s, y> <= 0 (the
    first step of an attempt, s = 0, or no curvature seen) alpha is that optimal one.
    `gradient` (n,) gets J^T e; jg (m,) is a work buffer.
    """
    rmatvec_into(jac, e, gradient)
    ss, sy = 0.0, 0.0
    for j in range(gradient.shape[0]):
        ss += last_step[j] * last_step[j]
        sy += last_step[j] * (last_gradient[j] - gradient[j])
    if sy > 0.0:
        alpha = ss / sy
    else:
        matvec_into(jac, gradient, jg)
        denom = dot(jg, jg)
        alpha = dot(e, jg) / denom if denom > 1e-300 else 0.0
    for j in range(out.shape[0]):
        out[j] = alpha * gradient[j]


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
    if (m == 6 and n >= 6) or (m == 3 and n >= 3):  # one pose or point goal, in registers
        done = (_damped_step_6_into(jac, e, damping_sq, out) if m == 6
                else _damped_step_3_into(jac, e, damping_sq, out))
        if not done:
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


@njit(cache=True)  # a call, not inlined: inlined, it slowed the general path
def _damped_step_3_into(jac: np.ndarray, e: np.ndarray, damping_sq: float,
                        out: np.ndarray) -> bool:
    """`_damped_step_6_into` for three rows (one position goal)."""
    n = jac.shape[1]
    s00 = s10 = s11 = s20 = s21 = s22 = 0.0
    for v in range(n):  # lower triangle of J J^T, column by column of J
        c0, c1, c2 = jac[0, v], jac[1, v], jac[2, v]
        s00 += c0 * c0
        s10 += c1 * c0
        s11 += c1 * c1
        s20 += c2 * c0
        s21 += c2 * c1
        s22 += c2 * c2
    s00 += damping_sq
    s11 += damping_sq
    s22 += damping_sq
    floor = 1e-13 * max(s00, s11, s22)
    if not s00 > floor:
        return False
    i0 = 1.0 / np.sqrt(s00)
    l10, l20 = s10 * i0, s20 * i0
    d = s11 - l10 * l10
    if not d > floor:
        return False
    i1 = 1.0 / np.sqrt(d)
    l21 = (s21 - l20 * l10) * i1
    d = s22 - l20 * l20 - l21 * l21
    if not d > floor:
        return False
    i2 = 1.0 / np.sqrt(d)
    y0 = e[0] * i0
    y1 = (e[1] - l10 * y0) * i1
    x2 = (e[2] - l20 * y0 - l21 * y1) * i2 * i2
    x1 = (y1 - l21 * x2) * i1
    x0 = (y0 - l10 * x1 - l20 * x2) * i0
    for v in range(n):  # out = J^T x
        out[v] = jac[0, v] * x0 + jac[1, v] * x1 + jac[2, v] * x2
    return True


@njit(cache=True)  # a call, not inlined: inlined, it slowed the general path
def _damped_step_6_into(jac: np.ndarray, e: np.ndarray, damping_sq: float,
                        out: np.ndarray) -> bool:
    """`damped_step_into` for six rows into out (n,); False when J J^T + damping is singular.

    The same arithmetic in the same order as the general loops (so the same numbers), but
    the 21 entries of J J^T and of its Cholesky factor L are local scalars the compiler keeps
    in registers. The general loops store and reload every partial sum, because their
    buffers share one pool and may overlap as far as the compiler knows; that cost about
    as much as the rest of an iteration. The pivots are checked as `cholesky_solve_into`
    checks them.
    """
    n = jac.shape[1]
    s00 = s10 = s11 = s20 = s21 = s22 = s30 = s31 = s32 = s33 = s40 = s41 = s42 = 0.0
    s43 = s44 = s50 = s51 = s52 = s53 = s54 = s55 = 0.0
    for v in range(n):  # lower triangle of J J^T, column by column of J
        c0, c1, c2 = jac[0, v], jac[1, v], jac[2, v]
        c3, c4, c5 = jac[3, v], jac[4, v], jac[5, v]
        s00 += c0 * c0
        s10 += c1 * c0
        s11 += c1 * c1
        s20 += c2 * c0
        s21 += c2 * c1
        s22 += c2 * c2
        s30 += c3 * c0
        s31 += c3 * c1
        s32 += c3 * c2
        s33 += c3 * c3
        s40 += c4 * c0
        s41 += c4 * c1
        s42 += c4 * c2
        s43 += c4 * c3
        s44 += c4 * c4
        s50 += c5 * c0
        s51 += c5 * c1
        s52 += c5 * c2
        s53 += c5 * c3
        s54 += c5 * c4
        s55 += c5 * c5
    s00 += damping_sq
    s11 += damping_sq
    s22 += damping_sq
    s33 += damping_sq
    s44 += damping_sq
    s55 += damping_sq
    floor = 1e-13 * max(s00, s11, s22, s33, s44, s55)
    # L column by column; i_j = 1 / L[j, j]
    if not s00 > floor:
        return False
    i0 = 1.0 / np.sqrt(s00)
    l10, l20, l30, l40, l50 = s10 * i0, s20 * i0, s30 * i0, s40 * i0, s50 * i0
    d = s11 - l10 * l10
    if not d > floor:
        return False
    i1 = 1.0 / np.sqrt(d)
    l21 = (s21 - l20 * l10) * i1
    l31 = (s31 - l30 * l10) * i1
    l41 = (s41 - l40 * l10) * i1
    l51 = (s51 - l50 * l10) * i1
    d = s22 - l20 * l20 - l21 * l21
    if not d > floor:
        return False
    i2 = 1.0 / np.sqrt(d)
    l32 = (s32 - l30 * l20 - l31 * l21) * i2
    l42 = (s42 - l40 * l20 - l41 * l21) * i2
    l52 = (s52 - l50 * l20 - l51 * l21) * i2
    d = s33 - l30 * l30 - l31 * l31 - l32 * l32
    if not d > floor:
        return False
    i3 = 1.0 / np.sqrt(d)
    l43 = (s43 - l40 * l30 - l41 * l31 - l42 * l32) * i3
    l53 = (s53 - l50 * l30 - l51 * l31 - l52 * l32) * i3
    d = s44 - l40 * l40 - l41 * l41 - l42 * l42 - l43 * l43
    if not d > floor:
        return False
    i4 = 1.0 / np.sqrt(d)
    l54 = (s54 - l50 * l40 - l51 * l41 - l52 * l42 - l53 * l43) * i4
    d = s55 - l50 * l50 - l51 * l51 - l52 * l52 - l53 * l53 - l54 * l54
    if not d > floor:
        return False
    i5 = 1.0 / np.sqrt(d)
    # forward L y = e, then back L^T x = y
    y0 = e[0] * i0
    y1 = (e[1] - l10 * y0) * i1
    y2 = (e[2] - l20 * y0 - l21 * y1) * i2
    y3 = (e[3] - l30 * y0 - l31 * y1 - l32 * y2) * i3
    y4 = (e[4] - l40 * y0 - l41 * y1 - l42 * y2 - l43 * y3) * i4
    x5 = (e[5] - l50 * y0 - l51 * y1 - l52 * y2 - l53 * y3 - l54 * y4) * i5 * i5
    x4 = (y4 - l54 * x5) * i4
    x3 = (y3 - l43 * x4 - l53 * x5) * i3
    x2 = (y2 - l32 * x3 - l42 * x4 - l52 * x5) * i2
    x1 = (y1 - l21 * x2 - l31 * x3 - l41 * x4 - l51 * x5) * i1
    x0 = (y0 - l10 * x1 - l20 * x2 - l30 * x3 - l40 * x4 - l50 * x5) * i0
    for v in range(n):  # out = J^T x
        out[v] = (jac[0, v] * x0 + jac[1, v] * x1 + jac[2, v] * x2 + jac[3, v] * x3
                  + jac[4, v] * x4 + jac[5, v] * x5)
    return True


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
    if not _finite_matrix(jac):  # (a NaN step, not an exception: see `svd_solve`)
        return np.full(n, np.nan)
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
