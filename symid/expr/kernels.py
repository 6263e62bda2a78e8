"""Compiled, sample-vectorised evaluation of one operation, and its one-point twin.

:func:`apply_op` is the single place where the numeric meaning of every opcode
lives; the SNGP engine and :class:`~symid.expr.LinearModel` prediction both call
it, so a model predicts exactly what the search measured.  :func:`op_point` is
the same meaning for one value (it calls the very same scalar sine and cosine),
for compiled loops that evaluate a model at one state at a time (trajectory
integration, filtering), where the per-sample loops would only cost overhead.
"""

import numpy as np
from numba import njit

from symid.expr import opcodes as oc
from symid.expr._functions import DIV_EPS, EXP_MAX
from symid.expr._trig import FAST_LIMIT, _sin_or_cos, cos_into, sin_into

_ADD, _SUB, _MUL, _DIV = oc.ADD, oc.SUB, oc.MUL, oc.DIV
_SQUARE, _CUBE, _SIN, _COS, _TAN = oc.SQUARE, oc.CUBE, oc.SIN, oc.COS, oc.TAN
_SIGN, _EXP, _LOG, _SQRT, _TANH = oc.SIGN, oc.EXP, oc.LOG, oc.SQRT, oc.TANH


@njit(cache=True, nogil=True, inline="always")
def _sign(v):
    if v > 0.0:
        return 1.0
    if v < 0.0:
        return -1.0
    return 0.0


@njit(cache=True, nogil=True)
def apply_op(op, a, b, out):  # noqa: C901 - one flat dispatch keeps each loop tight
    """Write ``op(a, b)`` (or ``op(a)``) into ``out``, element by element.

    Parameters
    ----------
    op : int
        A function opcode (see :mod:`symid.expr.opcodes`).
    a, b : ndarray of shape (n_samples,)
        Operand values; ``b`` is ignored by unary functions.
    out : ndarray of shape (n_samples,)
        Destination; may not alias ``a`` or ``b``.
    """
    n = out.shape[0]
    if op == _ADD:
        for s in range(n):
            out[s] = a[s] + b[s]
    elif op == _SUB:
        for s in range(n):
            out[s] = a[s] - b[s]
    elif op == _MUL:
        for s in range(n):
            out[s] = a[s] * b[s]
    elif op == _DIV:
        for s in range(n):
            d = b[s]
            out[s] = a[s] / d if abs(d) >= DIV_EPS else 1.0
    elif op == _SQUARE:
        for s in range(n):
            out[s] = a[s] * a[s]
    elif op == _CUBE:
        for s in range(n):
            out[s] = a[s] * a[s] * a[s]
    elif op == _SIN:
        sin_into(a, out)
    elif op == _COS:
        cos_into(a, out)
    elif op == _TAN:
        for s in range(n):
            out[s] = np.tan(a[s])
    elif op == _SIGN:
        for s in range(n):
            out[s] = _sign(a[s])
    elif op == _EXP:
        for s in range(n):
            out[s] = np.exp(min(a[s], EXP_MAX))
    elif op == _LOG:
        for s in range(n):
            v = abs(a[s])
            out[s] = np.log(v) if v != 0.0 else 0.0
    elif op == _SQRT:
        for s in range(n):
            out[s] = np.sqrt(abs(a[s]))
    elif op == _TANH:
        for s in range(n):
            out[s] = np.tanh(a[s])


@njit(cache=True, nogil=True)
def run_program(ops, arg0, arg1, constants, X, values):
    """Evaluate a feed-forward node program over all samples.

    Parameters
    ----------
    ops, arg0, arg1 : ndarray of shape (n_nodes,), int
        Node opcodes and operands.  A ``VAR`` node reads column ``arg0`` of
        ``X``, a ``CONST`` node the constant ``constants[arg0]``; a function
        node reads the rows ``arg0`` (and ``arg1``) of ``values``, which must
        lie to its left.
    constants : ndarray of shape (n_constants,)
    X : ndarray of shape (n_samples, n_variables)
    values : ndarray of shape (n_nodes, n_samples)
        Output: every node's value on every sample.
    """
    n_nodes = ops.shape[0]
    for k in range(n_nodes):
        op = ops[k]
        if op == oc.VAR:
            a = arg0[k]
            for s in range(values.shape[1]):
                values[k, s] = X[s, a]
        elif op == oc.CONST:
            values[k, :] = constants[arg0[k]]
        else:
            apply_op(op, values[arg0[k]], values[arg1[k]], values[k])


# ---------------------------------------------------------------- one value
# The scalar meaning of each function, for op_point and for generated straight-line
# code (symid.estimation's compiled trajectories): the same protections as apply_op.
@njit(cache=True, nogil=True)
def s_div(a, b):
    return a / b if abs(b) >= DIV_EPS else 1.0


@njit(cache=True, nogil=True)
def s_sin(a):
    return _sin_or_cos(a, 0.0) if abs(a) <= FAST_LIMIT else np.sin(a)


@njit(cache=True, nogil=True)
def s_cos(a):
    return _sin_or_cos(a, 1.0) if abs(a) <= FAST_LIMIT else np.cos(a)


@njit(cache=True, nogil=True)
def s_exp(a):
    return np.exp(min(a, EXP_MAX))


@njit(cache=True, nogil=True)
def s_log(a):
    v = abs(a)
    return np.log(v) if v != 0.0 else 0.0


@njit(cache=True, nogil=True)
def s_sqrt(a):
    return np.sqrt(abs(a))


SCALAR_CODE = {oc.ADD: "({0} + {1})", oc.SUB: "({0} - {1})", oc.MUL: "({0} * {1})",
               oc.DIV: "s_div({0}, {1})", oc.SQUARE: "({0} * {0})",
               oc.CUBE: "({0} * {0} * {0})", oc.SIN: "s_sin({0})", oc.COS: "s_cos({0})",
               oc.TAN: "np.tan({0})", oc.SIGN: "_sign({0})", oc.EXP: "s_exp({0})",
               oc.LOG: "s_log({0})", oc.SQRT: "s_sqrt({0})", oc.TANH: "np.tanh({0})"}
"""Python source of each opcode on scalar operands, in terms of the helpers above."""


@njit(cache=True, nogil=True)
def op_point(op, a, b):  # noqa: C901 - the same flat dispatch as apply_op
    """``op(a, b)`` (or ``op(a)``) of two floats, exactly as :func:`apply_op` computes it."""
    if op == _ADD:
        return a + b
    if op == _SUB:
        return a - b
    if op == _MUL:
        return a * b
    if op == _DIV:
        return s_div(a, b)
    if op == _SQUARE:
        return a * a
    if op == _CUBE:
        return a * a * a
    if op == _SIN:
        return s_sin(a)
    if op == _COS:
        return s_cos(a)
    if op == _TAN:
        return np.tan(a)
    if op == _SIGN:
        return _sign(a)
    if op == _EXP:
        return s_exp(a)
    if op == _LOG:
        return s_log(a)
    if op == _SQRT:
        return s_sqrt(a)
    if op == _TANH:
        return np.tanh(a)
    return np.nan


@njit(cache=True, nogil=True)
def run_program_point(ops, arg0, arg1, constants, x, values):
    """:func:`run_program` at one point ``x`` of shape ``(n_variables,)``.

    ``values`` of shape ``(n_nodes,)`` receives every node's value.
    """
    for k in range(ops.shape[0]):
        op = ops[k]
        if op == oc.VAR:
            values[k] = x[arg0[k]]
        elif op == oc.CONST:
            values[k] = constants[arg0[k]]
        else:
            values[k] = op_point(op, values[arg0[k]], values[arg1[k]])
