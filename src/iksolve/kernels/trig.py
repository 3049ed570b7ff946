"""Cosine and sine of one angle together, in code the compiled kinematics inline.

Forward kinematics of an n-joint chain needs n of them per call, and the C library's
``sincos`` (about a tenth of a Panda solve's samples) is a call that the compiler can neither
inline nor overlap with the matrix products around it. Here the angle is reduced by pi/2 in
three parts (Cody and Waite), fdlibm's minimax polynomials (their published coefficients)
evaluate on [-pi/4, pi/4], and the quadrant is chosen without branches. Within 2 ulp of
NumPy's for |x| <= 1e5 (tests; a zero sine may lose its sign); larger angles, infinities and
NaN go to the C library. A median Panda pose solve took 13.0-13.4 us instead of 14.0-14.2.
"""

from __future__ import annotations

import numpy as np
from numba import njit

_TWO_OVER_PI = 6.36619772367581382433e-01
# pi/2 in three parts of 33 bits: k * part is exact for |k| < 2^20
_PIO2_1 = 1.57079632673412561417e+00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_LARGEST = 1e5  # |x| beyond this goes to the C library
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@njit(cache=True, inline="always")
def cos_sin(x: float) -> tuple[float, float]:
    """cos(x) and sin(x), x in radians."""
    if not abs(x) <= _LARGEST:
        return np.cos(x), np.sin(x)
    k = np.floor(x * _TWO_OVER_PI + 0.5)  # x = k pi/2 + r, |r| <= pi/4
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    z = r * r
    sin_r = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    cos_r = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    n = int(k)
    odd = (n & 1) == 1
    # quadrant n: (cos, sin) = (c, s), (-s, c), (-c, -s), (s, -c)
    cos_x = (sin_r if odd else cos_r) * (1 - 2 * (((n + 1) >> 1) & 1))
    sin_x = (cos_r if odd else sin_r) * (1 - 2 * ((n >> 1) & 1))
    return cos_x, sin_x
