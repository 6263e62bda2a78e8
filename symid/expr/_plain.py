"""NumPy values of the plain SymPy expressions that the parser builds.

Plain means unprotected: ``sqrt`` of a negative number is NaN, ``log(0)`` is
``-inf``, ``1/0`` is ``inf``.  That is how a prior feature or a constraint bound is
checked on the data as its author wrote it (the search then uses the protected
functions of :mod:`symid.expr._functions`).  The expression is walked node by node;
no source code is generated or run.
"""

from __future__ import annotations

import numpy as np
import sympy

_FUNCTIONS = {
    sympy.sin: np.sin, sympy.cos: np.cos, sympy.tan: np.tan, sympy.exp: np.exp,
    sympy.log: np.log, sympy.tanh: np.tanh, sympy.sinh: np.sinh, sympy.cosh: np.cosh,
    sympy.asin: np.arcsin, sympy.acos: np.arccos, sympy.atan: np.arctan,
    sympy.Abs: np.abs, sympy.sign: np.sign,
}


def plain_values(expr: sympy.Expr, X, variables) -> np.ndarray:
    """Values of ``expr`` at the rows of ``X`` (columns named ``variables``), shape ``(n,)``.

    Raises
    ------
    ValueError
        If ``expr`` names a variable that is not a column, or uses a function the
        parser does not build.

    Examples
    --------
    >>> import numpy as np
    >>> x = sympy.Symbol("x")
    >>> plain_values(sympy.sqrt(x) + 1, np.array([[4.0], [-1.0]]), ["x"])
    array([ 3., nan])
    """
    X = np.asarray(X, dtype=float)
    columns = {str(v): X[:, j] for j, v in enumerate(variables)}
    with np.errstate(all="ignore"):
        out = np.asarray(_values(expr, columns), dtype=float)
    return np.broadcast_to(out, (X.shape[0],)).copy()


def _number(expr) -> float:
    try:
        value = complex(expr.evalf())
    except (TypeError, ValueError):   # zoo, nan and the like
        return float("nan")
    return value.real if value.imag == 0.0 else float("nan")


def _values(expr, columns):
    if expr.is_Symbol:
        if expr.name not in columns:
            raise ValueError(f"unknown variable {expr.name!r}; known: {sorted(columns)}")
        return columns[expr.name]
    if expr.is_number:
        return _number(expr)
    if expr.is_Add:
        return sum(_values(a, columns) for a in expr.args)
    if expr.is_Mul:
        out = 1.0
        for a in expr.args:
            out = out * _values(a, columns)
        return out
    if expr.is_Pow:
        base, exponent = (np.asarray(_values(a, columns), dtype=float) for a in expr.args)
        return np.power(base, exponent)
    fn = _FUNCTIONS.get(expr.func)
    if fn is None or len(expr.args) != 1:
        raise ValueError(f"cannot evaluate {expr} ({type(expr).__name__} is not a function "
                         "of the expression parser)")
    return fn(np.asarray(_values(expr.args[0], columns), dtype=float))


def resolve_abs(expr: sympy.Expr, X, variables) -> sympy.Expr:
    """``expr`` with every ``Abs(a)`` whose argument keeps one sign on the rows of ``X``
    replaced by ``a`` or ``-a`` (innermost first).

    The protected ``sqrt`` and ``log`` of a model read ``sqrt(Abs(a))`` and
    ``log(Abs(a))``; where ``a`` is positive on every training row the model is
    ``sqrt(a)`` there, which is how it would be written by hand, and how SymPy can
    simplify it.  The result equals ``expr`` on those rows (and wherever the arguments
    keep their signs), not necessarily elsewhere.

    Parameters
    ----------
    expr : sympy.Expr
    X : array-like of shape (n_samples, n_variables)
        The rows (the model's training rows).
    variables : sequence of str
        The names of the columns of ``X``.

    Returns
    -------
    sympy.Expr

    Examples
    --------
    >>> import numpy as np
    >>> x, y = sympy.symbols("x y", real=True)
    >>> X = np.array([[1.0, -1.0], [2.0, 1.0]])
    >>> resolve_abs(sympy.sqrt(sympy.Abs(x + 1)) + sympy.Abs(y), X, ["x", "y"])
    sqrt(x + 1) + Abs(y)
    """
    X = np.asarray(X, dtype=float)
    columns = {str(v): X[:, j] for j, v in enumerate(variables)}

    def walk(e):
        if not e.args or not isinstance(e, sympy.Expr):
            return e
        e = e.func(*(walk(a) for a in e.args))
        if not isinstance(e, sympy.Abs):
            return e
        with np.errstate(all="ignore"):
            try:
                a = np.broadcast_to(_values(e.args[0], columns), (X.shape[0],))
            except ValueError:
                return e
        if np.all(np.isfinite(a)) and np.all(a > 0):
            return e.args[0]
        if np.all(np.isfinite(a)) and np.all(a < 0):
            return -e.args[0]
        return e

    return walk(expr)
