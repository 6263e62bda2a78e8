"""Models safe on their whole domain: interval arithmetic over expression trees.

A feature is *safe* on a box of inputs when, anywhere in the box, it has no pole
(``tan`` at ``pi/2 + k pi``, ``/`` by zero, ``log`` of zero), no overflow (a bound
that is not finite, ``exp`` past its clamp) and no switch of a protected operator's
branch (``/`` whose denominator enters ``|b| < 1e-12``, ``log(|a|)`` and
``sqrt(|a|)`` whose operand changes sign).  ``sign`` is a true discontinuity of the
function set (dry friction), not a protection, and is allowed.

The check is interval arithmetic: each node gets an enclosure ``[lo, hi]`` of its
values over the box from its operands' enclosures, in O(1) per node
(:func:`interval_op`).  An enclosure may be wider than the true range (the
dependency problem: ``x - x`` gets ``[-w, w]``), so a safe feature can be rejected,
never an unsafe one accepted (up to round-to-nearest at the bounds, which only
matters for a bound within an ulp of a pole).  An unsafe node gets the enclosure
``[nan, nan]``, and so does every node that uses it.  ``benchmarks/domain_safety.py``
measures how often the enclosure rejects a safe feature, against dense sampling.

The box is the training inputs' span plus a margin (:func:`training_box`, default
10 % of each input's range on each side; an input of one sign keeps it).  The SNGP
engine carries every population node's enclosure beside its cached values
(:mod:`symid.sr.core._population`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from symid.expr import opcodes as oc
from symid.expr._functions import DIV_EPS, EXP_MAX
from symid.expr._tree import compile_trees

MARGIN = 0.1
"""Default margin of the training box: this fraction of each input's range on each side."""
SIGN_KEEP = 0.5
"""A one-signed input's box ends no nearer zero than this fraction of its smallest value."""

_ADD, _SUB, _MUL, _DIV = oc.ADD, oc.SUB, oc.MUL, oc.DIV
_SQUARE, _CUBE, _SIN, _COS, _TAN = oc.SQUARE, oc.CUBE, oc.SIN, oc.COS, oc.TAN
_SIGN, _EXP, _LOG, _SQRT, _TANH = oc.SIGN, oc.EXP, oc.LOG, oc.SQRT, oc.TANH
_TWO_PI = 2.0 * np.pi
_HALF_PI = 0.5 * np.pi
#: beyond this magnitude a trigonometric argument's period is lost in rounding
_TRIG_EXACT = 1e15


@njit(cache=True, nogil=True, inline="always")
def _contains(lo, hi, point, period):
    """Whether ``[lo, hi]`` contains some ``point + k * period``."""
    k = np.ceil((lo - point) / period)
    return point + k * period <= hi


@njit(cache=True, nogil=True)
def _sin_range(lo, hi, phase):
    """Enclosure of ``sin(a + phase)`` for ``a`` in ``[lo, hi]``."""
    lo, hi = lo + phase, hi + phase
    if hi - lo >= _TWO_PI or abs(lo) > _TRIG_EXACT or abs(hi) > _TRIG_EXACT:
        return -1.0, 1.0
    a, b = np.sin(lo), np.sin(hi)
    low, high = min(a, b), max(a, b)
    if _contains(lo, hi, _HALF_PI, _TWO_PI):
        high = 1.0
    if _contains(lo, hi, -_HALF_PI, _TWO_PI):
        low = -1.0
    return low, high


@njit(cache=True, nogil=True)
def _tan_range(lo, hi):
    if hi - lo >= np.pi or abs(lo) > _TRIG_EXACT or abs(hi) > _TRIG_EXACT:
        return np.nan, np.nan
    if _contains(lo, hi, _HALF_PI, np.pi):
        return np.nan, np.nan
    return np.tan(lo), np.tan(hi)


@njit(cache=True, nogil=True)
def _mul_range(alo, ahi, blo, bhi):
    p, q, r, s = alo * blo, alo * bhi, ahi * blo, ahi * bhi
    return min(min(p, q), min(r, s)), max(max(p, q), max(r, s))


@njit(cache=True, nogil=True)
def _power_range(lo, hi, even):
    """Enclosure of ``a**2`` (``even``) or ``a**3``."""
    if not even:
        return lo * lo * lo, hi * hi * hi
    a, b = lo * lo, hi * hi
    if lo <= 0.0 <= hi:
        return 0.0, max(a, b)
    return min(a, b), max(a, b)


@njit(cache=True, nogil=True)
def _abs_range(lo, hi):
    """``|a|``'s enclosure for an interval that does not change sign (else nan)."""
    if lo >= 0.0:
        return lo, hi
    if hi <= 0.0:
        return -hi, -lo
    return np.nan, np.nan


@njit(cache=True, nogil=True)
def _binary_range(op, alo, ahi, blo, bhi):
    if op == _ADD:
        return alo + blo, ahi + bhi
    if op == _SUB:
        return alo - bhi, ahi - blo
    if op == _MUL:
        return _mul_range(alo, ahi, blo, bhi)
    # division: the denominator must keep clear of the protection band |b| < DIV_EPS
    if blo < DIV_EPS and bhi > -DIV_EPS:
        return np.nan, np.nan
    return _mul_range(alo, ahi, 1.0 / bhi, 1.0 / blo)


@njit(cache=True, nogil=True)
def _unary_range(op, lo, hi):  # noqa: C901 - one flat dispatch, as apply_op
    if op == _SQUARE or op == _CUBE:
        return _power_range(lo, hi, op == _SQUARE)
    if op == _SIN:
        return _sin_range(lo, hi, 0.0)
    if op == _COS:
        return _sin_range(lo, hi, _HALF_PI)
    if op == _TAN:
        return _tan_range(lo, hi)
    if op == _SIGN:
        return np.sign(lo), np.sign(hi)
    if op == _EXP:
        if hi > EXP_MAX:
            return np.nan, np.nan
        return np.exp(lo), np.exp(hi)
    if op == _LOG:
        a, b = _abs_range(lo, hi)
        if not a > 0.0:  # zero inside, or a sign change: pole and switch of log(|a|)
            return np.nan, np.nan
        return np.log(a), np.log(b)
    if op == _SQRT:
        a, b = _abs_range(lo, hi)
        return np.sqrt(a), np.sqrt(b)
    if op == _TANH:
        return np.tanh(lo), np.tanh(hi)
    return np.nan, np.nan


@njit(cache=True, nogil=True)
def interval_op(op, alo, ahi, blo, bhi):
    """Enclosure ``(lo, hi)`` of ``op(a, b)`` (or ``op(a)``) for ``a`` in ``[alo, ahi]``,
    ``b`` in ``[blo, bhi]``; ``(nan, nan)`` when the result is unsafe somewhere there
    or an operand already is.

    Parameters
    ----------
    op : int
        A function opcode (see :mod:`symid.expr.opcodes`).
    alo, ahi, blo, bhi : float
        Operand enclosures; ``blo, bhi`` are ignored by unary functions.
    """
    if not alo <= ahi:  # also catches nan
        return np.nan, np.nan
    if op < oc.FIRST_UNARY:
        if not blo <= bhi:
            return np.nan, np.nan
        lo, hi = _binary_range(op, alo, ahi, blo, bhi)
    else:
        lo, hi = _unary_range(op, alo, ahi)
    if not (np.isfinite(lo) and np.isfinite(hi)):  # overflow (or unsafe: nan)
        return np.nan, np.nan
    return lo, hi


@njit(cache=True, nogil=True)
def run_program_interval(ops, arg0, arg1, constants, lower, upper, bounds):
    """Enclosures of every node of a node program (:func:`symid.expr.kernels.run_program`)
    over the box ``lower <= x <= upper``; ``bounds`` of shape ``(2, n_nodes)`` receives
    them (``nan`` marks an unsafe node)."""
    for k in range(ops.shape[0]):
        op = ops[k]
        if op == oc.VAR:
            bounds[0, k], bounds[1, k] = lower[arg0[k]], upper[arg0[k]]
        elif op == oc.CONST:
            bounds[0, k] = bounds[1, k] = constants[arg0[k]]
        else:
            a, b = arg0[k], arg1[k]
            bounds[0, k], bounds[1, k] = interval_op(op, bounds[0, a], bounds[1, a],
                                                     bounds[0, b], bounds[1, b])


def training_box(X, margin: float = MARGIN) -> tuple[np.ndarray, np.ndarray]:
    """The box spanned by the training inputs plus ``margin`` of each input's range.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_variables)
        Training inputs (finite).
    margin : float, default=0.1
        Fraction of each column's range (``max - min``) added on each side.

    Returns
    -------
    lower, upper : ndarray of shape (n_variables,)

    Notes
    -----
    An input whose training values all have one sign keeps it: its margin toward zero
    stops at half its smallest magnitude.  A level, speed or distance that stays
    positive in the data stays positive in the box, so ``1/v`` or ``log(h)`` is not
    rejected for a pole at a value the data never approach; an input whose values reach
    zero or cross it gets the full margin.

    Raises
    ------
    ValueError
        For a negative margin, or inputs that are not a finite 2-D array (naming the
        column).
    """
    X = np.asarray(X, dtype=np.float64)
    if not margin >= 0:
        raise ValueError(f"margin must be a number >= 0, got {margin!r}")
    if X.ndim != 2 or X.shape[0] == 0:
        raise ValueError(f"X must be a non-empty 2-D array, got shape {X.shape}")
    bad = np.flatnonzero(~np.all(np.isfinite(X), axis=0))
    if bad.size:
        raise ValueError(f"column {int(bad[0])} of X has non-finite values")
    low, high = X.min(axis=0), X.max(axis=0)
    pad = margin * (high - low)
    lower, upper = low - pad, high + pad
    # an input of one sign keeps it: the margin toward zero stops at half the way there
    lower = np.where(low > 0, np.maximum(lower, SIGN_KEEP * low), lower)
    upper = np.where(high < 0, np.minimum(upper, SIGN_KEEP * high), upper)
    return lower, upper


def tree_bounds(tree, variables, lower, upper) -> tuple[float, float]:
    """Enclosure of one tree's values over the box; ``(nan, nan)`` when it is unsafe.

    ``variables`` name the entries of ``lower`` and ``upper``.
    """
    program = compile_trees([tree], list(variables))
    bounds = _program_bounds(program, lower, upper)
    root = program.roots[0]
    return float(bounds[0, root]), float(bounds[1, root])


def _program_bounds(program, lower, upper) -> np.ndarray:
    lower = np.ascontiguousarray(lower, dtype=np.float64)
    upper = np.ascontiguousarray(upper, dtype=np.float64)
    bounds = np.empty((2, program.ops.shape[0]))
    run_program_interval(program.ops, program.arg0, program.arg1, program.constants, lower,
                         upper, bounds)
    return bounds


def feature_safe(tree, variables, lower, upper) -> bool:
    """Whether a feature tree is safe on the box ``lower <= x <= upper``.

    Parameters
    ----------
    tree : Expr
        The feature.
    variables : sequence of str
        Names of the box's coordinates (the columns of ``X``).
    lower, upper : array-like of shape (n_variables,)
        The box, e.g. from :func:`training_box`.

    Returns
    -------
    bool
        False when the feature may have a pole, overflow or a protected-operator
        switch somewhere in the box (interval arithmetic: conservative).
    """
    lo, hi = tree_bounds(tree, variables, lower, upper)
    return bool(np.isfinite(lo) and np.isfinite(hi))


def unsafe_trees(trees, variables, lower, upper) -> list[int]:
    """Indices of the ``trees`` (over ``variables``) that are not safe on the box; one
    compiled interval pass over all of them."""
    if not trees:
        return []
    program = compile_trees(list(trees), list(variables))
    bounds = _program_bounds(program, lower, upper)
    ok = np.isfinite(bounds[0, program.roots]) & np.isfinite(bounds[1, program.roots])
    return [int(j) for j in np.flatnonzero(~ok)]


def unsafe_features(model, lower, upper) -> list[int]:
    """Indices of the features of a :class:`~symid.expr.LinearModel` that are not safe on
    the box (coordinates in the order of ``model.variables``)."""
    return unsafe_trees(model.features, model.variables, lower, upper)


def model_safe(model, lower, upper) -> bool:
    """Whether every feature of a fitted :class:`~symid.expr.LinearModel` is safe on the
    box ``lower <= x <= upper`` (coordinates in the order of ``model.variables``).

    Cheap: the features are compiled into one node program and enclosed in one compiled
    pass (microseconds per node after the first call's compilation).

    Parameters
    ----------
    model : LinearModel
    lower, upper : array-like of shape (n_variables,)
        The box, e.g. ``training_box(X_train)``.

    Returns
    -------
    bool
    """
    return not unsafe_features(model, lower, upper)
