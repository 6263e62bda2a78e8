"""Vectorisable sine and cosine for the compiled evaluator.

numba compiles ``np.sin`` in a loop to one libm call per element, which LLVM
cannot turn into SIMD code; with ``+ - * sin cos`` the trigonometric nodes
then cost several times the arithmetic ones.  These loops are written without
calls or branches so that LLVM vectorises them: Cody-Waite reduction by
``pi/2`` (three-part constant, exact for ``|x| <= FAST_LIMIT``) and the
minimax polynomials of fdlibm's ``__kernel_sin``/``__kernel_cos`` on
``[-pi/4, pi/4]``.  The error is within about one ulp of the correctly rounded
value.  Elements beyond ``FAST_LIMIT`` (and non-finite ones) are recomputed
with ``np.sin``/``np.cos`` in a second pass.

No maintained package offers SIMD trigonometry to numba-compiled code on the
PyPI build of llvmlite (it lacks SVML), hence this module.
"""

import numpy as np
from numba import njit

FAST_LIMIT = 1.0e5

_TWO_OVER_PI = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_PIO2_3T = 8.47842766036889956997e-32

_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10

_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11


@njit(cache=True, nogil=True, inline="always")
def _sin_or_cos(x, shift):
    """``sin(x)`` for ``shift == 0``, ``cos(x)`` for ``shift == 1`` (``|x| <= FAST_LIMIT``)."""
    q = np.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - q * _PIO2_1) - q * _PIO2_2) - q * _PIO2_3
    r = r - q * _PIO2_3T
    z = r * r
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    c = (1.0 - 0.5 * z) + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    # Quadrant arithmetic without branches (so the loop vectorises); the blend
    # by exact 0/1 weights and the sign by exact +-1 factors lose no precision.
    quadrant = q + shift
    half = np.floor(quadrant * 0.5)
    odd = quadrant - 2.0 * half
    negate = half - 2.0 * np.floor(half * 0.5)
    return (odd * c + (1.0 - odd) * s) * (1.0 - 2.0 * negate)


@njit(cache=True, nogil=True, inline="always")
def _into(a, out, shift):
    n = out.shape[0]
    for s in range(n):
        out[s] = _sin_or_cos(a[s], shift)
    for s in range(n):
        if not abs(a[s]) <= FAST_LIMIT:
            out[s] = np.sin(a[s]) if shift == 0.0 else np.cos(a[s])


@njit(cache=True, nogil=True, inline="always")
def sin_into(a, out):
    """``out[:] = sin(a)``."""
    _into(a, out, 0.0)


@njit(cache=True, nogil=True, inline="always")
def cos_into(a, out):
    """``out[:] = cos(a)``."""
    _into(a, out, 1.0)
