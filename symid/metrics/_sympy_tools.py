"""SymPy helpers of the solution criteria: parsing, normalising, rounding."""

from __future__ import annotations

import numbers
from collections.abc import Iterable

import sympy

from symid.expr import parse_sympy

_NON_FINITE = (sympy.S.NaN, sympy.S.ComplexInfinity, sympy.S.Infinity, sympy.S.NegativeInfinity)


def expression_size(expr) -> int:
    """Number of nodes of a SymPy expression (SRBench's ``complexity``).

    Every node of the expression tree counts once: operators, functions,
    symbols and numbers (``preorder_traversal``).

    Parameters
    ----------
    expr : sympy.Expr or str
        The expression (text is parsed).

    Returns
    -------
    int

    Examples
    --------
    >>> expression_size("x + 0.05*vf*cos(phi)")
    7
    """
    if isinstance(expr, str):
        expr = to_sympy(expr, what="expression")
    return sum(1 for _ in sympy.preorder_traversal(expr))


def to_sympy(value, *, what: str, names: Iterable[str] = ()) -> sympy.Expr:
    """``value`` as a SymPy expression whose symbols are real and named as in the input.

    Parameters
    ----------
    value : sympy.Expr, str, number, or object with a ``sympy()`` method
        A string is read by symid's expression parser (:func:`symid.expr.parse_sympy`,
        with ``Piecewise``; text is never evaluated): every name that is not a
        function is a variable, ``pi`` and ``E`` are constants unless listed in
        ``names``; a fitted symid estimator or a :class:`~symid.expr.LinearModel`
        gives its model.
    what : str
        How error messages call the value (``"truth"``, ``"model"``).
    names : iterable of str, optional
        Names that are variables, not constants (``E``).

    Raises
    ------
    ValueError
        If the text does not parse to one expression, or uses a construct or function
        outside the parser's allow-list; the message quotes the text.
    """
    if isinstance(value, str):
        expr = _parse(value, what, names)
    elif isinstance(value, sympy.Basic):
        expr = value
    elif hasattr(value, "sympy") and callable(value.sympy):
        expr = value.sympy()
    elif hasattr(value, "model_") and hasattr(value.model_, "sympy"):
        expr = value.model_.sympy()
    elif isinstance(value, numbers.Integral) and not isinstance(value, bool):
        expr = sympy.Integer(int(value))
    elif isinstance(value, numbers.Real) and not isinstance(value, bool):
        expr = sympy.Float(float(value))
    else:
        raise TypeError(f"the {what} must be a SymPy expression, a string or a fitted "
                        f"model, got {type(value).__name__}")
    if not isinstance(expr, sympy.Expr):
        raise ValueError(f"the {what} {value!r} is not one expression "
                         f"(it is a {type(expr).__name__})")
    return _real_symbols(expr)


def _parse(text: str, what: str, names: Iterable[str]) -> sympy.Expr:
    return parse_sympy(text, [str(n) for n in names], what=f"the {what}", closed=False,
                       piecewise=True)


def _real_symbols(expr: sympy.Expr) -> sympy.Expr:
    """The same expression over real symbols of the same names (matching is by name)."""
    reps = {s: sympy.Symbol(s.name, real=True) for s in expr.free_symbols
            if isinstance(s, sympy.Symbol)}
    return expr.xreplace(reps) if reps else expr


def evaluate_numeric_subtrees(expr: sympy.Expr) -> sympy.Expr:
    """Replace every maximal subtree without symbols (``sqrt(2)``, ``pi/4``) by a Float."""
    if not expr.args or isinstance(expr, sympy.Number):
        return expr
    if not isinstance(expr, sympy.Expr):   # Piecewise pairs, conditions: their parts only
        return expr.func(*[evaluate_numeric_subtrees(a) for a in expr.args])
    if not expr.free_symbols:
        value = expr.evalf()
        if isinstance(value, sympy.Float) and value.is_finite:
            return value
        return expr
    return expr.func(*[evaluate_numeric_subtrees(a) for a in expr.args])


def zero_debris(expr: sympy.Expr, rel_tol: float) -> sympy.Expr:
    """Set to zero the Floats of magnitude ``<= rel_tol`` times the largest Float."""
    floats = [f for f in expr.atoms(sympy.Float) if f.is_finite]
    if not floats or rel_tol <= 0:
        return expr
    largest = max(abs(float(f)) for f in floats)
    reps = {f: sympy.Integer(0) for f in floats if abs(float(f)) <= rel_tol * largest}
    return expr.xreplace(reps) if reps else expr


def round_numbers(expr: sympy.Expr, digits: int) -> sympy.Expr:
    """Every number rounded to ``digits`` significant digits, as an exact Rational.

    Floats, Rationals, integers of more than ``digits`` digits and the constants
    ``pi``, ``E`` and the like are rounded; small integers (exponents, ``-1``)
    are exact already.  Rationals make ``1.00*x - x`` cancel exactly and turn
    ``x**2.0`` into ``x**2``.
    """
    reps = {}
    for a in expr.atoms(sympy.Number, sympy.NumberSymbol):
        if isinstance(a, sympy.Integer) and abs(int(a)) < 10**digits:
            continue
        try:
            v = float(a)
        except (TypeError, OverflowError):
            continue
        if v != v or v in (float("inf"), float("-inf")):
            continue
        reps[a] = sympy.Integer(0) if v == 0 else sympy.Rational(f"{v:.{digits - 1}e}")
    return expr.xreplace(reps) if reps else expr


def has_big_power(expr: sympy.Expr, limit: int) -> bool:
    """Whether a sum is raised to an integer power above ``limit`` (expanding it explodes)."""
    for p in expr.atoms(sympy.Pow):
        e = p.exp
        if isinstance(e, sympy.Integer) and abs(int(e)) > limit and p.base.is_Add:
            return True
    return False


def is_constant(expr: sympy.Expr, *, nonzero: bool) -> bool:
    """No free symbols, finite, and (with ``nonzero``) different from zero."""
    if expr.free_symbols or expr.has(*_NON_FINITE):
        return False
    if not nonzero:
        return True
    if expr.is_zero is not None:
        return not expr.is_zero
    try:
        return abs(complex(expr.evalf())) > 0.0
    except (TypeError, ValueError):
        return False
